//! Reference capture (`bragg reference`) from the simulator servers over loopback and
//! from a file: the mean and spread against closed forms, and every refusal.

mod common;

use bragg_acq::reference::{self, Refusal, Settings};
use bragg_acq::server::{self, Faults, Peaks};
use bragg_acq::{Limits, Source, SourceSpec};
use common::{REF_NM, columns, limits, map, options};

/// Capture `n` frames of `rows` served by an sm130 (or a Hyperion) with `faults`.
fn capture(
    rows: &[Vec<f64>],
    n: u64,
    hyperion: bool,
    faults: Faults,
) -> Result<reference::Reference, Box<reference::Refused>> {
    let peaks = Peaks::new(&map(), &columns(), rows).expect("laid out");
    let srv = if hyperion {
        server::serve_hyperion(peaks, &options(faults))
    } else {
        server::serve_sm130(peaks, &options(faults))
    }
    .expect("binds");
    let a = srv.addrs();
    let url = if hyperion {
        format!("hyperion://{}?stream_port={}", a[0], a[1].port())
    } else {
        format!("sm130://{}", a[0])
    };
    let spec = SourceSpec::parse(&url).expect("a URL");
    let mut source = Source::open(&spec, &columns(), Some(&map()), limits(n)).expect("opens");
    let settings = Settings {
        frames: Some(n),
        ..Settings::default()
    };
    reference::capture(&mut source, &columns(), &settings, |_| {})
}

/// Row i: every grating at λ₀ ± a, the sign alternating. Over an even number N of rows
/// the mean is λ₀ and the sample standard deviation a·√(N/(N − 1)).
fn alternating(n: usize, a_nm: f64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            REF_NM.iter().map(|l0| l0 + sign * a_nm).collect()
        })
        .collect()
}

#[test]
fn a_still_sensor_gives_its_mean_and_the_noise_as_spread() {
    let n = 20;
    for hyperion in [false, true] {
        let r = capture(
            &alternating(n, 0.001),
            n as u64,
            hyperion,
            Faults::default(),
        )
        .expect("accepted");
        let want_std_pm = 1.0 * (n as f64 / (n as f64 - 1.0)).sqrt();
        let s = r.spread();
        assert_eq!(s.frames, n as u64);
        for (c, l0) in columns()
            .iter()
            .zip([1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0])
        {
            let k = s.columns.iter().position(|x| x == c).expect("a column");
            assert!(
                (r.mean_nm()[k] - l0).abs() < 1e-9,
                "{c}: {}",
                r.mean_nm()[k]
            );
            assert!(
                (s.std_pm[k] - want_std_pm).abs() < 1e-6,
                "{c}: {} pm",
                s.std_pm[k]
            );
        }
        assert_eq!((s.rejected, s.lost_frames, s.ghost_peaks), (0, 0, 0));
    }
}

#[test]
fn a_moving_sensor_is_refused_with_its_spread() {
    // Every grating ramps by d per frame: the sample standard deviation of 0, d, …,
    // (N − 1)d is d·√(N(N + 1)/12).
    let (n, d) = (20usize, 0.002);
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| REF_NM.iter().map(|l0| l0 + d * i as f64).collect())
        .collect();
    let refused = capture(&rows, n as u64, false, Faults::default()).expect_err("refused");
    let want_pm = d * 1e3 * ((n * (n + 1)) as f64 / 12.0).sqrt();
    match &refused.reason {
        Refusal::Moving {
            columns,
            max_std_pm,
        } => {
            assert_eq!(columns.len(), 6);
            assert_eq!(*max_std_pm, 5.0);
            for (_, s) in columns {
                assert!((s - want_pm).abs() < 1e-6, "{s} pm, want {want_pm}");
            }
        }
        other => panic!("refused for {other:?}"),
    }
    assert!(refused.reason.to_string().contains("the sensor moved"));
}

#[test]
fn rejected_frames_refuse_the_capture() {
    let faults = Faults {
        drop_every: Some(7),
        ..Faults::default()
    };
    let refused = capture(&alternating(20, 0.001), 20, true, faults).expect_err("refused");
    match &refused.reason {
        Refusal::Rejected { count, first } => {
            assert_eq!(*count, 2); // frames 7 and 14
            assert!(first.1.contains("no peak in its window"), "{}", first.1);
        }
        other => panic!("refused for {other:?}"),
    }
}

#[test]
fn a_file_shorter_than_asked_is_too_few_and_a_whole_file_is_its_mean() {
    let path = std::env::temp_dir().join(format!("bragg-acq-reference-{}.csv", std::process::id()));
    let mut text = columns().join(",") + "\n";
    for row in alternating(4, 0.003) {
        let cells: Vec<String> = row.iter().map(f64::to_string).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(&path, text).expect("writes");
    let spec = SourceSpec::File(path.clone());
    let open = |frames| {
        Source::open(
            &spec,
            &columns(),
            None,
            Limits {
                frames,
                ..Limits::default()
            },
        )
        .expect("opens")
    };
    let wanted = Settings {
        frames: Some(10),
        ..Settings::default()
    };
    let refused =
        reference::capture(&mut open(Some(10)), &columns(), &wanted, |_| {}).expect_err("short");
    assert_eq!(refused.reason, Refusal::TooFew { got: 4, wanted: 10 });
    // All rows: a ±3 pm alternation over 4 frames, s = 3·√(4/3) pm ≈ 3.46 pm < 5 pm.
    let all = Settings {
        frames: None,
        ..Settings::default()
    };
    let r = reference::capture(&mut open(None), &columns(), &all, |_| {}).expect("accepted");
    let want = 3.0 * (4.0f64 / 3.0).sqrt();
    assert!(r.spread().std_pm.iter().all(|s| (s - want).abs() < 1e-6));
    // With a quieter interrogator declared, the same frames say the sensor moved.
    let quiet = Settings {
        frames: None,
        noise_pm: 0.5,
    };
    let refused =
        reference::capture(&mut open(None), &columns(), &quiet, |_| {}).expect_err("moved");
    assert!(matches!(refused.reason, Refusal::Moving { .. }));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn reference_obtains_a_file_mean_or_a_capture_of_the_default_frames() {
    use reference::{Obtained, Unusable};
    // A file: the plain mean of every row, even rows a capture would refuse as moving
    // (±30 pm): a reference file is what the user measured, not a capture to judge.
    let path = std::env::temp_dir().join(format!("bragg-acq-obtain-{}.csv", std::process::id()));
    let mut text = columns().join(",") + "\n";
    for row in alternating(4, 0.03) {
        let cells: Vec<String> = row.iter().map(f64::to_string).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(&path, &text).expect("writes");
    let got = reference::obtain(
        &SourceSpec::File(path.clone()),
        None,
        &columns(),
        None,
        |_| {},
    )
    .expect("a mean");
    assert!(matches!(got, Obtained::Mean(_)));
    for (m, l0) in got.wavelengths_nm().iter().zip(REF_NM) {
        assert!((m - l0).abs() < 1e-12, "{m} against {l0}");
    }
    // A bad row makes the file unusable, naming the line.
    std::fs::write(&path, text + "1535,x,1545,1550,1555,1560\n").expect("writes");
    let bad = reference::obtain(
        &SourceSpec::File(path.clone()),
        None,
        &columns(),
        None,
        |_| {},
    )
    .expect_err("a bad row");
    assert!(
        matches!(&bad, Unusable::Source(m) if m.contains("line 6")),
        "{bad}"
    );
    let _ = std::fs::remove_file(&path);
    let missing = SourceSpec::File(path.clone());
    assert!(matches!(
        reference::obtain(&missing, None, &columns(), None, |_| {}),
        Err(Unusable::Source(m)) if m.starts_with("cannot read")
    ));
    // An interrogator: a capture of DEFAULT_FRAMES frames, accepted when still.
    let n = reference::DEFAULT_FRAMES as usize;
    let peaks = Peaks::new(&map(), &columns(), &alternating(n, 0.001)).expect("laid out");
    let srv = server::serve_sm130(peaks, &options(Faults::default())).expect("binds");
    let spec = SourceSpec::parse(&format!("sm130://{}", srv.addrs()[0])).expect("a URL");
    let got = reference::obtain(&spec, Some(&map()), &columns(), None, |_| {}).expect("accepted");
    let Obtained::Captured(r) = &got else {
        panic!("a capture");
    };
    assert_eq!(r.spread().frames, reference::DEFAULT_FRAMES);
    for (m, l0) in got.wavelengths_nm().iter().zip(REF_NM) {
        assert!((m - l0).abs() < 1e-9, "{m} against {l0}");
    }
    // The same capture of a moving sensor is refused, with what it saw.
    let peaks = Peaks::new(&map(), &columns(), &alternating(n, 0.03)).expect("laid out");
    let srv = server::serve_sm130(peaks, &options(Faults::default())).expect("binds");
    let spec = SourceSpec::parse(&format!("sm130://{}", srv.addrs()[0])).expect("a URL");
    let refused =
        reference::obtain(&spec, Some(&map()), &columns(), None, |_| {}).expect_err("moving");
    assert!(
        matches!(&refused, Unusable::Refused(r) if matches!(r.reason, Refusal::Moving { .. })),
        "{refused}"
    );
    // Without an acquisition section an interrogator cannot be used.
    assert!(matches!(
        reference::obtain(&spec, None, &columns(), None, |_| {}),
        Err(Unusable::Source(m)) if m.contains("acquisition")
    ));
}
