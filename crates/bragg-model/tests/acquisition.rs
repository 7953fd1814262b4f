//! The `acquisition` section: default windows from the reference wavelengths, and every
//! check `bragg check` must make (each error naming its field path).

use bragg_model::acquisition::peak_map;

const REFERENCE: &str = include_str!("../../../sensors/reference-cdm.yaml");

/// The reference sensor with its `acquisition` section replaced by `section`.
fn with(section: &str) -> bragg_desc::SensorDescription {
    let base = REFERENCE
        .split("\nacquisition:")
        .next()
        .expect("the reference sensor has an acquisition section");
    bragg_desc::parse(format!("{base}\n{section}").as_bytes()).expect("parses")
}

fn errors(section: &str) -> Vec<(String, String)> {
    peak_map(&with(section))
        .expect_err("invalid")
        .into_iter()
        .map(|d| (d.path, d.message))
        .collect()
}

#[test]
fn the_shipped_sensor_puts_f1_on_channel_1_and_f2_on_channel_2() {
    let d = bragg_desc::parse(REFERENCE.as_bytes()).expect("parses");
    let map = peak_map(&d).expect("valid").expect("present");
    let channels = map.channels();
    assert_eq!(channels.len(), 2);
    assert_eq!(channels[0].channel, 1);
    assert_eq!(channels[1].channel, 2);
    // Each grating λ₀ ± λ₀·K_ε·ε_max (K_ε = 1 − 0.22, ε_max = 1.5 %), cut at the midpoints
    // between a fiber's neighbours 10 nm apart: only the outer edges keep the full shift.
    let h = |l0: f64| l0 * 0.78 * 0.015;
    let f1: Vec<(&str, f64, f64)> = channels[0]
        .windows
        .iter()
        .map(|w| (w.column.as_str(), w.low_nm, w.high_nm))
        .collect();
    assert_eq!(f1.len(), 3);
    let want = [
        ("f1.aa1", 1535.0 - h(1535.0), 1540.0),
        ("f1.aa2", 1540.0, 1550.0),
        ("f1.aa3", 1550.0, 1555.0 + h(1555.0)),
    ];
    for (got, want) in f1.iter().zip(want) {
        assert_eq!(got.0, want.0);
        assert!(
            (got.1 - want.1).abs() < 1e-9 && (got.2 - want.2).abs() < 1e-9,
            "{got:?} vs {want:?}"
        );
    }
    let (ch, w) = map.window_of("f2.aa3").expect("mapped");
    assert_eq!((ch, w.low_nm), (2, 1555.0));
    assert!(
        (w.high_nm - (1560.0 + h(1560.0))).abs() < 1e-9,
        "{}",
        w.high_nm
    );
    // And the whole validation accepts it, the validated sensor carrying the same map
    // (what the CLI and the Python package read, rather than the description again).
    let sensor = bragg_model::validate(&d).expect("valid").sensor;
    assert_eq!(sensor.acquisition(), Some(&map));
}

#[test]
fn no_section_is_no_map() {
    let base = REFERENCE.split("\nacquisition:").next().expect("split");
    let d = bragg_desc::parse(base.as_bytes()).expect("parses");
    assert_eq!(peak_map(&d), Ok(None));
    let sensor = bragg_model::validate(&d).expect("valid").sensor;
    assert_eq!(sensor.acquisition(), None);
}

#[test]
fn an_explicit_window_replaces_only_its_own_default() {
    let map = peak_map(&with(
        "acquisition:\n  channels:\n    - { fiber: f1, channel: 1, windows: [ { grating: aa2, low_nm: 1542.0, high_nm: 1548.0 } ] }\n    - { fiber: f2, channel: 2 }\n",
    ))
    .expect("valid")
    .expect("present");
    let (_, w) = map.window_of("f1.aa2").expect("mapped");
    assert!(w.explicit);
    assert_eq!((w.low_nm, w.high_nm), (1542.0, 1548.0));
    let (_, w) = map.window_of("f1.aa1").expect("mapped");
    assert!(!w.explicit);
    assert_eq!(w.high_nm, 1540.0);
    assert!((w.low_nm - (1535.0 - 1535.0 * 0.78 * 0.015)).abs() < 1e-9);
}

/// The warnings of the `acquisition` section when the whole reference sensor validates.
fn acquisition_warnings(text: &str) -> Vec<String> {
    let d = bragg_desc::parse(text.as_bytes()).expect("parses");
    bragg_model::validate(&d)
        .expect("valid")
        .warnings
        .into_iter()
        .filter(|w| w.path.starts_with("acquisition"))
        .map(|w| w.message)
        .collect()
}

#[test]
fn windows_narrower_than_the_strain_limit_are_reported_and_wide_spacing_is_not() {
    // Gratings 10 nm apart: each inner window reaches 5 nm, the strain
    // 5 / (λ₀·K_ε) — at f1.aa3 (λ₀ 1555, its inner edge 1550): 5/(1555·0.78) = 0.41 %.
    let w = acquisition_warnings(REFERENCE);
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].contains("`f1` admit a strain of only 0.41 %"),
        "{}",
        w[0]
    );
    assert!(w[0].contains("grating `aa3`"), "{}", w[0]);
    assert!(w[0].contains("±18.2 nm"), "{}", w[0]);
    // 40 nm apart (more than twice the largest shift, 2 · 1595 · 0.78 · 0.015 = 37.3 nm):
    // every window the full λ₀ ± λ₀·K_ε·ε_max, no warning.
    let mut wide = REFERENCE.to_owned();
    // In an order that touches each grating once: f1 1510/1550/1590, f2 1515/1555/1595.
    for (from, to) in [
        ("1555", "1590"),
        ("1560", "1595"),
        ("1550", "1555"),
        ("1545", "1550"),
        ("1540", "1515"),
        ("1535", "1510"),
    ] {
        let key = |nm: &str| format!("reference_wavelength_nm: {nm}.0");
        assert_eq!(wide.matches(&key(from)).count(), 1, "{from}");
        wide = wide.replace(&key(from), &key(to));
    }
    assert_eq!(acquisition_warnings(&wide), Vec::<String>::new());
    let d = bragg_desc::parse(wide.as_bytes()).expect("parses");
    let map = peak_map(&d).expect("valid").expect("present");
    for c in map.channels() {
        for w in &c.windows {
            let h = w.reference_nm * 0.78 * 0.015;
            assert!(
                (w.low_nm - (w.reference_nm - h)).abs() < 1e-9
                    && (w.high_nm - (w.reference_nm + h)).abs() < 1e-9,
                "{w:?}"
            );
        }
    }
}

#[test]
fn overlapping_windows_are_rejected() {
    let e = errors(
        "acquisition:\n  channels:\n    - { fiber: f1, channel: 1, windows: [ { grating: aa1, low_nm: 1530.0, high_nm: 1542.0 } ] }\n    - { fiber: f2, channel: 2 }\n",
    );
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, "acquisition.channels[0].windows");
    assert!(e[0].1.contains("overlap"), "{}", e[0].1);
}

#[test]
fn a_window_must_contain_its_reference() {
    let e = errors(
        "acquisition:\n  channels:\n    - { fiber: f1, channel: 1, windows: [ { grating: aa1, low_nm: 1536.0, high_nm: 1539.0 } ] }\n    - { fiber: f2, channel: 2 }\n",
    );
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, "acquisition.channels[0].windows[0]");
    assert!(e[0].1.contains("1535"), "{}", e[0].1);
}

#[test]
fn two_fibers_on_one_channel_with_colliding_windows_are_rejected() {
    // f1: 1535/1545/1555, f2: 1540/1550/1560 interleave: their default windows collide.
    let e = errors(
        "acquisition:\n  channels:\n    - { fiber: f1, channel: 1 }\n    - { fiber: f2, channel: 1 }\n",
    );
    assert!(!e.is_empty());
    assert!(e.iter().all(|(_, m)| m.contains("collides")), "{e:?}");
    // With disjoint explicit windows they may share a channel.
    let ok = with(
        "acquisition:\n  channels:\n    - fiber: f1\n      channel: 1\n      windows:\n        - { grating: aa1, low_nm: 1533.0, high_nm: 1537.0 }\n        - { grating: aa2, low_nm: 1543.0, high_nm: 1547.0 }\n        - { grating: aa3, low_nm: 1553.0, high_nm: 1557.0 }\n    - fiber: f2\n      channel: 1\n      windows:\n        - { grating: aa1, low_nm: 1538.0, high_nm: 1542.0 }\n        - { grating: aa2, low_nm: 1548.0, high_nm: 1552.0 }\n        - { grating: aa3, low_nm: 1558.0, high_nm: 1562.0 }\n",
    );
    let map = peak_map(&ok).expect("valid").expect("present");
    assert_eq!(map.channels().len(), 1);
    assert_eq!(map.channels()[0].windows.len(), 6);
}

#[test]
fn names_and_channels_are_checked() {
    let e = errors(
        "acquisition:\n  channels:\n    - { fiber: f9, channel: 1 }\n    - { fiber: f2, channel: 0 }\n    - { fiber: f2, core: c1, channel: 3 }\n",
    );
    let paths: Vec<&str> = e.iter().map(|(p, _)| p.as_str()).collect();
    assert!(paths.contains(&"acquisition.channels[0].fiber"), "{e:?}");
    assert!(paths.contains(&"acquisition.channels[1].channel"), "{e:?}");
    assert!(paths.contains(&"acquisition.channels[2].core"), "{e:?}");
    // f1 is then on no channel.
    assert!(
        e.iter().any(|(_, m)| m.contains("`f1` has no channel")),
        "{e:?}"
    );
}

#[test]
fn bragg_check_reports_acquisition_problems_with_the_rest() {
    let d = with("acquisition:\n  channels:\n    - { fiber: f1, channel: 1 }\n");
    let problems = bragg_model::validate(&d).expect_err("f2 has no channel");
    assert!(
        problems
            .iter()
            .any(|p| p.message.contains("`f2` has no channel"))
    );
}
