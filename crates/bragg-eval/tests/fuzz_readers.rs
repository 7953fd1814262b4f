//! Fuzzing the jig CSV and truth JSON readers, as property tests (cargo-fuzz needs a
//! nightly compiler): arbitrary bytes and mutations of valid files give a `Jig`/`Truth`
//! or a typed error, never a panic. Bounded: inputs of a few KiB, 128 cases each.

use bragg_calibrate::Jig;
use bragg_eval::jig_file::read_jig;
use bragg_eval::truth_file::parse_truth;
use bragg_model::Sensor;
use proptest::prelude::*;

/// The reference sensor, loaded once.
fn sensor() -> &'static Sensor {
    static SENSOR: std::sync::OnceLock<Sensor> = std::sync::OnceLock::new();
    SENSOR.get_or_init(|| {
        bragg_model::load(bragg_eval::REFERENCE_SENSOR.as_bytes())
            .expect("the reference sensor is valid")
            .sensor
    })
}

/// A valid jig for `sensor`: grooves −60…60 every 30, two trials each.
fn valid_jig(sensor: &Sensor) -> Vec<u8> {
    let columns: Vec<String> = Jig::columns(sensor).into_iter().map(|c| c.name).collect();
    let reference = Jig::reference_wavelengths(sensor);
    let mut text = format!(
        "trial,groove_deg,arc_length_mm,direction_deg,{}\n",
        columns.join(",")
    );
    for g in [-60, -30, 0, 30, 60] {
        for t in 0..2 {
            let row: Vec<String> = reference
                .iter()
                .enumerate()
                .map(|(c, l)| {
                    let sign = if c % 2 == 0 { 1.0 } else { -1.0 };
                    format!("{}", l + sign * f64::from(g) / 20.0)
                })
                .collect();
            text.push_str(&format!("{t},{g},35,0,{}\n", row.join(",")));
        }
    }
    text.into_bytes()
}

fn valid_truth() -> Vec<u8> {
    br#"{"sensor": "s", "columns": ["f1.aa1"], "frames": [
        {"frame": 0, "centerline_mm": [[0, 0], [0, 1.5]], "tip_mm": [0, 1.5], "tip_angle_deg": 90},
        {"frame": "b", "centerline_mm": [[0, 0, 0], [1e-3, 2, 0.5]], "tip_mm": [1e-3, 2, 0.5], "tip_angle_deg": -1.25}
    ]}"#
    .to_vec()
}

/// Mutations: insertions of characters that matter to the formats, deletions,
/// replacements, truncation.
fn mutate(mut bytes: Vec<u8>, edits: &[(u8, usize, u8)]) -> Vec<u8> {
    const SPECIAL: &[u8] = b"\",\n\r-e.{}[]:0 9\xff";
    for &(kind, at, b) in edits {
        let n = bytes.len();
        let byte = if b % 2 == 0 {
            SPECIAL[usize::from(b / 2) % SPECIAL.len()]
        } else {
            b
        };
        match kind % 4 {
            0 => bytes.insert(at % (n + 1), byte),
            1 if n > 0 => {
                let p = at % n;
                bytes.drain(p..(p + usize::from(b % 8) + 1).min(n));
            }
            2 if n > 0 => bytes[at % n] = byte,
            3 => bytes.truncate(at % (n + 1)),
            _ => {}
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn jig_reader_never_panics(input in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let sensor = sensor();
        let reference = Jig::reference_wavelengths(sensor);
        let _ = read_jig(&input[..], sensor, &reference);
    }

    #[test]
    fn mutated_jigs_read_or_fail_typed(
        edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 0..6)
    ) {
        let sensor = sensor();
        let reference = Jig::reference_wavelengths(sensor);
        let input = mutate(valid_jig(sensor), &edits);
        match read_jig(&input[..], sensor, &reference) {
            Ok(file) => {
                prop_assert!(file.rows > 0);
                prop_assert!(!file.jig.observations().is_empty());
                // Whatever was read, calibrating it is a result or a typed error.
                let _ = bragg_calibrate::calibrate(
                    bragg_calibrate::Kind::Gains, sensor, &file.jig, None,
                );
            }
            Err(e) => prop_assert!(e.message.len() < 600, "{}", e),
        }
    }

    #[test]
    fn truth_reader_never_panics(input in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let _ = parse_truth(&input);
    }

    #[test]
    fn mutated_truths_read_or_fail_typed(
        edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 0..6)
    ) {
        // Byte edits cannot make a third complete frame object.
        if let Ok(truth) = parse_truth(&mutate(valid_truth(), &edits)) {
            prop_assert!(truth.len() <= 2);
        }
    }
}

#[test]
fn valid_files_read() {
    let sensor = sensor();
    let reference = Jig::reference_wavelengths(sensor);
    let file = read_jig(&valid_jig(sensor)[..], sensor, &reference).expect("valid jig");
    assert_eq!(file.rows, 10);
    assert_eq!(file.jig.observations().len(), 5);
    assert!(file.jig.observations().iter().all(|o| o.trials == 2));
    let truth = parse_truth(&valid_truth()).expect("valid truth");
    assert_eq!(truth.len(), 2);
    assert_eq!(truth.sensor(), Some("s"));
    assert_eq!(truth.frame("0").map(|f| f.tip), Some([0.0, 1.5, 0.0]));
    assert_eq!(truth.frame("b").map(|f| f.tip), Some([1e-3, 2.0, 0.5]));
}

/// Issue 10's crashes for these readers: a stray quote in a jig is its line's error; a
/// jig cut mid-number is refused, not averaged in; an unknown or missing column is
/// named; truth JSON nested 100 000 deep is an error (serde_json's recursion limit), not
/// a stack overflow; a point of 4 coordinates, an empty centreline and a repeated id are
/// errors.
#[test]
fn regressions() {
    let sensor = sensor();
    let reference = Jig::reference_wavelengths(sensor);
    let good = String::from_utf8(valid_jig(sensor)).expect("UTF-8");
    let quoted = good.replacen("\n1,-60", "\n1,\"-60", 1);
    let e = read_jig(quoted.as_bytes(), sensor, &reference).expect_err("stray quote");
    assert_eq!(e.line, Some(3), "{e}");
    let cut = &good[..good.len() - 5];
    let e = read_jig(cut.as_bytes(), sensor, &reference).expect_err("cut");
    assert_eq!(e.line, Some(11), "{e}");
    let renamed = good.replacen("arc_length_mm", "trial2", 1);
    let e = read_jig(renamed.as_bytes(), sensor, &reference).expect_err("unknown column");
    assert!(e.message.contains("unknown column `trial2`"), "{e}");
    let header = good
        .lines()
        .next()
        .expect("header")
        .replace(",arc_length_mm", "");
    let body: Vec<String> = good
        .lines()
        .skip(1)
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(2);
            f.join(",")
        })
        .collect();
    let missing = format!("{header}\n{}\n", body.join("\n"));
    let e = read_jig(missing.as_bytes(), sensor, &reference).expect_err("missing");
    assert!(e.message.contains("missing column `arc_length_mm`"), "{e}");
    let zero_arc = good.replace(",35,", ",0,");
    let e = read_jig(zero_arc.as_bytes(), sensor, &reference).expect_err("zero arc");
    assert!(e.message.contains("not greater than zero"), "{e}");

    let deep = "[".repeat(100_000);
    assert!(parse_truth(deep.as_bytes()).is_err());
    let deep_frame = format!(
        r#"{{"frames": [{{"frame": {}, "centerline_mm": [[0, 0]], "tip_mm": [0, 0], "tip_angle_deg": 0}}]}}"#,
        "[".repeat(100_000)
    );
    assert!(parse_truth(deep_frame.as_bytes()).is_err());
    let four = br#"{"frames": [{"frame": 0, "centerline_mm": [[0, 0, 0, 0]], "tip_mm": [0, 0], "tip_angle_deg": 0}]}"#;
    assert!(
        parse_truth(four)
            .expect_err("4 coordinates")
            .0
            .contains("2 or 3 coordinates")
    );
    let twice = br#"{"frames": [
        {"frame": 1, "centerline_mm": [[0, 0]], "tip_mm": [0, 0], "tip_angle_deg": 0},
        {"frame": 1, "centerline_mm": [[0, 0]], "tip_mm": [0, 0], "tip_angle_deg": 0}]}"#;
    assert!(
        parse_truth(twice)
            .expect_err("twice")
            .0
            .contains("appears twice")
    );
    let empty =
        br#"{"frames": [{"frame": 1, "centerline_mm": [], "tip_mm": [0, 0], "tip_angle_deg": 0}]}"#;
    assert!(parse_truth(empty).expect_err("empty").0.contains("empty"));
}
