//! `bragg calibrate`, end to end through the binary: a jig CSV written from the strain
//! law for known friction gains (the paper's Table III) on the design sensor, whose
//! symmetric cores make B = A⁺Λ read an in-plane bend exactly, so the gains must come
//! back to round-off; the written description validates, starts with the schema line,
//! carries the gains and a provenance note and is otherwise the input; trials are
//! averaged and `--reference` replaces the description's reference wavelengths; bad
//! input exits 1 with a message and writes nothing.
//!
//! Expected numbers come from the strain law and Table III, never from the program.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");
const SCHEMA_LINE: &str = "# yaml-language-server: $schema=../schemas/sensor.schema.json";
/// Table III: (C_p, C_n) per node, from the paper's data (`bragg::eval::paper`).
fn table_iii() -> [(f64, f64); 3] {
    bragg::eval::paper::TABLE_III.map(|r| (r.positive, r.negative))
}
const OFFSET_MM: f64 = 2.45;
const K_EPS: f64 = 0.78;

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("calibrate_cli");
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn bragg(args: &[&std::ffi::OsStr]) -> Run {
    let output = Command::new(BIN).args(args).output().expect("run bragg");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "bragg panicked:\n{stderr}");
    Run {
        code: output.status.code().expect("bragg exited normally"),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr,
    }
}

fn os<P: AsRef<std::ffi::OsStr> + ?Sized>(p: &P) -> &std::ffi::OsStr {
    p.as_ref()
}

/// The design sensor's gratings: (column name, reference λ₀ nm, lever arm (ℓx, ℓz)).
fn gratings() -> Vec<(String, f64, (f64, f64))> {
    let bytes = std::fs::read(repo("sensors/reference-cdm-design.yaml")).expect("read");
    let sensor = bragg_model::load(&bytes).expect("valid").sensor;
    sensor
        .nodes()
        .iter()
        .flat_map(|n| {
            let fibers = sensor.fibers();
            n.cores().iter().map(move |c| {
                (
                    format!("{}.{}", fibers[c.fiber()].id(), n.id()),
                    c.reference_wavelength_nm(),
                    (c.lever_arm().x, c.lever_arm().y),
                )
            })
        })
        .collect()
}

/// A jig CSV for the manipulator in in-plane grooves: the sensor has k = κ_g/(1 − d κ_g)
/// and, with friction gain C, its gratings read κ' = |k|/C at φ' = 0 or π. Columns in a
/// shuffled order, no `direction_deg`; each groove `trials` times with offsets that
/// average to zero; wavelengths against `reference` (per column).
fn write_jig(path: &Path, grooves: &[f64], trials: usize, reference: &[f64]) {
    let g = gratings();
    let order = [3, 0, 5, 1, 4, 2];
    let mut text = String::from("trial,");
    for &c in &order {
        let _ = write!(text, "{},", g[c].0);
    }
    text.push_str("arc_length_mm,groove_deg\n");
    for &groove in grooves {
        let kg = groove.to_radians() / 35.0;
        let k = kg / (1.0 - OFFSET_MM * kg);
        for t in 0..trials {
            let _ = write!(text, "{t},");
            for &c in &order {
                let (cp, cn) = table_iii()[c / 2];
                let (kappa, phi) = if k >= 0.0 {
                    (k / cp, 0.0f64)
                } else {
                    (-k / cn, std::f64::consts::PI)
                };
                let (x, z) = g[c].2;
                let strain = K_EPS * kappa * (x * phi.cos() - z * phi.sin());
                // Trial offsets ±1 pm that cancel in the mean.
                let offset = if trials > 1 {
                    1e-3 * if t % 2 == 0 { 1.0 } else { -1.0 }
                } else {
                    0.0
                };
                let _ = write!(text, "{},", reference[c] * (1.0 + strain) + offset);
            }
            let _ = writeln!(text, "35,{groove}");
        }
    }
    std::fs::write(path, text).expect("write the jig");
}

fn grooves(from: i32, to: i32) -> Vec<f64> {
    (from..=to).step_by(10).map(f64::from).collect()
}

#[test]
fn gains_end_to_end() {
    let input = repo("sensors/reference-cdm-design.yaml");
    let reference: Vec<f64> = gratings().iter().map(|g| g.1).collect();
    let (jig, val, out) = (
        scratch("gains.csv"),
        scratch("gains-val.csv"),
        scratch("out.yaml"),
    );
    write_jig(&jig, &grooves(-90, 90), 2, &reference);
    write_jig(&val, &grooves(-85, 85), 1, &reference);
    let run = bragg(&[
        os("calibrate"),
        os("gains"),
        os(&input),
        os(&jig),
        os("--validate"),
        os(&val),
        os("-o"),
        os(&out),
    ]);
    assert_eq!(run.code, 0, "stderr:\n{}", run.stderr);
    assert!(
        run.stdout.contains("node aa2") && run.stdout.contains("C_n"),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("validation:"), "{}", run.stdout);
    assert!(
        run.stdout.contains("(19 grooves, 38 rows)"),
        "{}",
        run.stdout
    );

    let text = std::fs::read_to_string(&out).expect("written");
    assert_eq!(text.lines().next(), Some(SCHEMA_LINE));
    let validated = bragg_model::load(text.as_bytes()).expect("the written file validates");
    for (node, (cp, cn)) in validated.sensor.nodes().iter().zip(table_iii()) {
        assert!(
            (node.friction().positive - cp).abs() < 1e-6,
            "{}: {:?}",
            node.id(),
            node.friction()
        );
        assert!(
            (node.friction().negative - cn).abs() < 1e-6,
            "{}: {:?}",
            node.id(),
            node.friction()
        );
    }
    // Otherwise the input: put the old gains back and drop the new note.
    let before = bragg_desc::parse(&std::fs::read(&input).expect("read")).expect("parses");
    let mut after = bragg_desc::parse(text.as_bytes()).expect("parses");
    let note = after.provenance.pop().expect("a provenance note");
    assert!(
        note.contains("bragg calibrate gains") && note.contains("gains.csv"),
        "{note}"
    );
    assert!(note.contains("gains-val.csv"), "{note}");
    for (a, b) in after.nodes.iter_mut().zip(&before.nodes) {
        assert!(matches!(
            a.compensation.friction,
            bragg_desc::Friction::PerSign { .. }
        ));
        a.compensation.friction = b.compensation.friction;
    }
    assert_eq!(after, before);
    // And `bragg check` agrees.
    assert_eq!(bragg(&[os("check"), os(&out)]).code, 0);
}

/// `--reference`: the mean of its rows replaces the description's reference wavelengths.
/// The jig is made against a reference 0.2 nm above the description's (its two rows
/// average to it); read against the description's instead, the gains would be off.
#[test]
fn reference_file_replaces_the_description_reference() {
    let input = repo("sensors/reference-cdm-design.yaml");
    let g = gratings();
    let shifted: Vec<f64> = g.iter().map(|g| g.1 + 0.2).collect();
    let (jig, refs, out) = (
        scratch("ref-jig.csv"),
        scratch("ref.csv"),
        scratch("ref-out.yaml"),
    );
    write_jig(&jig, &grooves(-90, 90), 3, &shifted);
    let mut text = String::from("frame,");
    text.push_str(&g.iter().map(|g| g.0.clone()).collect::<Vec<_>>().join(","));
    text.push('\n');
    for (frame, delta) in [(0, 0.05), (1, -0.05)] {
        let row: Vec<String> = shifted.iter().map(|l| format!("{}", l + delta)).collect();
        let _ = writeln!(text, "{frame},{}", row.join(","));
    }
    std::fs::write(&refs, text).expect("write the reference");
    let run = bragg(&[
        os("calibrate"),
        os("gains"),
        os(&input),
        os(&jig),
        os("--reference"),
        os(&refs),
        os("-o"),
        os(&out),
    ]);
    assert_eq!(run.code, 0, "stderr:\n{}", run.stderr);
    let validated = bragg_model::load(&std::fs::read(&out).expect("written")).expect("valid");
    for (node, (cp, cn)) in validated.sensor.nodes().iter().zip(table_iii()) {
        assert!(
            (node.friction().positive - cp).abs() < 1e-6,
            "{:?}",
            node.friction()
        );
        assert!(
            (node.friction().negative - cn).abs() < 1e-6,
            "{:?}",
            node.friction()
        );
    }
    let note = bragg_desc::parse(&std::fs::read(&out).expect("written"))
        .expect("parses")
        .provenance
        .pop()
        .expect("note");
    assert!(
        note.contains("reference wavelengths from ref.csv"),
        "{note}"
    );
}

#[test]
fn unusable_input_exits_1_and_writes_nothing() {
    let input = repo("sensors/reference-cdm-design.yaml");
    let reference: Vec<f64> = gratings().iter().map(|g| g.1).collect();
    let jig = scratch("bad-jig.csv");
    write_jig(&jig, &grooves(-90, 90), 1, &reference);
    // In-plane grooves cannot fix a node matrix: an error with a hint.
    let out = scratch("bad-out.yaml");
    let run = bragg(&[
        os("calibrate"),
        os("matrix"),
        os(&input),
        os(&jig),
        os("-o"),
        os(&out),
    ]);
    assert_eq!(run.code, 1);
    assert!(
        run.stderr.contains("one direction") && run.stderr.contains("hint"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
    // A missing grating column is named.
    let text = std::fs::read_to_string(&jig).expect("read");
    let cut: String = text
        .lines()
        .map(|l| l.split(',').filter(|_| true).collect::<Vec<_>>())
        .map(|f| {
            let mut f = f;
            f.remove(1);
            f.join(",") + "\n"
        })
        .collect();
    let short = scratch("short-jig.csv");
    std::fs::write(&short, cut).expect("write");
    let run = bragg(&[
        os("calibrate"),
        os("gains"),
        os(&input),
        os(&short),
        os("-o"),
        os(&out),
    ]);
    assert_eq!(run.code, 1);
    assert!(
        run.stderr.contains("missing grating column f2.aa2"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
    // `-o` is required: a usage error.
    let run = bragg(&[os("calibrate"), os("gains"), os(&input), os(&jig)]);
    assert_eq!(run.code, 2);
}

/// `bragg simulate --jig` records what a lab's jig gives: a sensor with the design
/// geometry (symmetric cores: B = A⁺Λ reads an in-plane bend exactly) and the paper's
/// Table III gains, in its manipulator, laid noise-free into grooves from −90° to +90°,
/// yields jig data from which `calibrate gains` on the design sensor recovers Table III
/// (the gains the forward model applied); the sensor alone in grooves in two directions
/// feeds `calibrate matrix`, and an out-of-plane groove with a planar manipulator in it
/// is refused.
#[test]
fn simulated_jigs_calibrate_back_to_table_iii() {
    // The truth: the design sensor with Table III's gains, node by node.
    let mut text =
        std::fs::read_to_string(repo("sensors/reference-cdm-design.yaml")).expect("read");
    for (cp, cn) in table_iii() {
        text = text.replacen(
            "friction: { kind: none }",
            &format!("friction: {{ kind: per_sign, positive: {cp}, negative: {cn} }}"),
            1,
        );
    }
    assert!(!text.contains("kind: none }"));
    let truth = scratch("sim-jig-truth.yaml");
    std::fs::write(&truth, text).expect("write");
    let jig = scratch("sim-jig.csv");
    let run = bragg(&[
        os("simulate"),
        truth.as_os_str(),
        os("--jig"),
        os("--grooves=-90:90:10"),
        os("-o"),
        jig.as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(&jig).expect("jig written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "groove_deg,arc_length_mm,direction_deg,trial,f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3"
        )
    );
    assert_eq!(lines.count(), 19);
    let out = scratch("sim-jig-calibrated.yaml");
    let run = bragg(&[
        os("calibrate"),
        os("gains"),
        repo("sensors/reference-cdm-design.yaml").as_os_str(),
        jig.as_os_str(),
        os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let calibrated = bragg_model::load(&std::fs::read(&out).expect("written"))
        .expect("valid")
        .sensor;
    for (node, (cp, cn)) in calibrated.nodes().iter().zip(table_iii()) {
        let g = node.friction();
        assert!(
            (g.positive - cp).abs() < 1e-9,
            "{}: C_p {} vs {cp}",
            node.id(),
            g.positive
        );
        assert!(
            (g.negative - cn).abs() < 1e-9,
            "{}: C_n {} vs {cn}",
            node.id(),
            g.negative
        );
    }
    // The sensor alone, two directions: a jig `calibrate matrix` takes.
    let alone = scratch("sim-jig-alone.csv");
    let run = bragg(&[
        os("simulate"),
        repo("sensors/reference-cdm.yaml").as_os_str(),
        os("--jig"),
        os("--alone"),
        os("--directions"),
        os("0,90"),
        os("--trials"),
        os("2"),
        os("--noise-pm"),
        os("1"),
        os("-o"),
        alone.as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let rows = std::fs::read_to_string(&alone).expect("written");
    assert_eq!(rows.lines().count(), 1 + 19 * 2 * 2);
    assert!(
        rows.lines()
            .nth(1)
            .expect("a row")
            .starts_with("-90,35,0,0,")
    );
    let run = bragg(&[
        os("calibrate"),
        os("matrix"),
        repo("sensors/reference-cdm-design.yaml").as_os_str(),
        alone.as_os_str(),
        os("-o"),
        scratch("sim-jig-matrix.yaml").as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    // Out of the plane with the planar manipulator in the groove: refused, nothing written.
    let refused = scratch("sim-jig-refused.csv");
    let run = bragg(&[
        os("simulate"),
        repo("sensors/reference-cdm.yaml").as_os_str(),
        os("--jig"),
        os("--directions"),
        os("0,90"),
        os("-o"),
        refused.as_os_str(),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("bends in its plane only"),
        "{}",
        run.stderr
    );
    assert!(!refused.exists());
}

/// The shipped example jig pair (`examples/jig-gains*.csv`, from `bragg simulate --jig`
/// with 1 pm of noise) is what the README's calibration example reads.
#[test]
fn the_shipped_example_jigs_calibrate() {
    let out = scratch("example-calibrated.yaml");
    let run = bragg(&[
        os("calibrate"),
        os("gains"),
        repo("sensors/reference-cdm-design.yaml").as_os_str(),
        repo("examples/jig-gains.csv").as_os_str(),
        os("--validate"),
        repo("examples/jig-gains-validate.csv").as_os_str(),
        os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stdout.contains("validation"), "{}", run.stdout);
    bragg_model::load(&std::fs::read(&out).expect("written")).expect("valid");
}

/// A jig of straight grooves only determines nothing of the geometry (Jacobian rank 0 of
/// 4 at every node): refused, exit 1, the report shows why, nothing is written.
#[test]
fn geometry_that_determines_nothing_is_refused() {
    let input = repo("sensors/reference-cdm-design.yaml");
    let reference: Vec<f64> = gratings().iter().map(|g| g.1).collect();
    let (jig, out) = (scratch("straight-jig.csv"), scratch("straight-out.yaml"));
    write_jig(&jig, &[0.0], 3, &reference);
    let run = bragg(&[
        os("calibrate"),
        os("geometry"),
        os(&input),
        os(&jig),
        os("-o"),
        os(&out),
    ]);
    assert_eq!(
        run.code, 1,
        "stdout:\n{}\nstderr:\n{}",
        run.stdout, run.stderr
    );
    assert!(
        run.stderr.contains("determine nothing") && run.stderr.contains("rank 0 of 4"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("not written"), "{}", run.stderr);
    assert!(run.stdout.contains("NOT identifiable"), "{}", run.stdout);
    assert!(!run.stdout.contains("wrote"), "{}", run.stdout);
    assert!(!out.exists());
}

/// The same jig as `gains_end_to_end` with every `groove_deg` sign flipped: every groove
/// reads with the other sign; refused unless `--allow-sign-flip`.
#[test]
fn gains_from_a_sign_flipped_jig_need_allow_sign_flip() {
    let input = repo("sensors/reference-cdm-design.yaml");
    let reference: Vec<f64> = gratings().iter().map(|g| g.1).collect();
    let (jig, out) = (scratch("flipped-jig.csv"), scratch("flipped-out.yaml"));
    write_jig(&jig, &grooves(-90, 90), 1, &reference);
    let text = std::fs::read_to_string(&jig).expect("read");
    let mut flipped = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            flipped.push_str(line);
        } else {
            let (head, groove) = line.rsplit_once(',').expect("fields");
            let g: f64 = groove.parse().expect("a number");
            let _ = write!(flipped, "{head},{}", -g);
        }
        flipped.push('\n');
    }
    std::fs::write(&jig, flipped).expect("write");
    let args = [
        os("calibrate"),
        os("gains"),
        os(&input),
        os(&jig),
        os("-o"),
        os(&out),
    ];
    let run = bragg(&args);
    assert_eq!(run.code, 1, "stderr:\n{}", run.stderr);
    assert!(
        run.stderr
            .contains("18 of 18 grooves read with the opposite deflection sign")
            && run.stderr.contains("--allow-sign-flip"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
    let mut allowed = args.to_vec();
    allowed.push(os("--allow-sign-flip"));
    let run = bragg(&allowed);
    assert_eq!(run.code, 0, "stderr:\n{}", run.stderr);
    assert!(bragg_model::load(&std::fs::read(&out).expect("written")).is_ok());
}

/// `-o` onto the jig (or the sensor) is refused before anything is written.
#[test]
fn output_onto_an_input_is_refused() {
    let input = repo("sensors/reference-cdm-design.yaml");
    let reference: Vec<f64> = gratings().iter().map(|g| g.1).collect();
    let jig = scratch("own-jig.csv");
    write_jig(&jig, &grooves(-90, 90), 1, &reference);
    let before = std::fs::read(&jig).expect("read");
    let run = bragg(&[
        os("calibrate"),
        os("gains"),
        os(&input),
        os(&jig),
        os("-o"),
        os(&jig),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("the jig"), "{}", run.stderr);
    assert_eq!(std::fs::read(&jig).expect("read"), before);
}
