//! The warning for a long stretch beyond the outer nodes says what the reconstruction
//! does there: the interpolated profile's extrapolation, or with `interpolation:
//! mechanics` the fitted rod's equilibrium (the extrapolation only for frames whose fit
//! falls back).

fn proximal_warning(text: &str) -> String {
    let v = bragg_model::load(text.as_bytes()).expect("a shipped sensor is valid");
    v.warnings
        .iter()
        .find(|w| w.path == "nodes[2].arc_position_mm")
        .map(|w| format!("{} | {}", w.message, w.hint.clone().unwrap_or_default()))
        .expect("the reference layout leaves the proximal 10 mm beyond its last node")
}

#[test]
fn the_warning_names_what_covers_the_unmeasured_stretch() {
    let plain = proximal_warning(include_str!("../../../sensors/reference-cdm.yaml"));
    assert!(plain.contains("proximal 10 mm of the 35 mm"), "{plain}");
    assert!(
        plain.contains("`extrapolation: extend` continues the end piece"),
        "{plain}"
    );
    assert!(!plain.contains("rod"), "{plain}");
    let rod = proximal_warning(include_str!(
        "../../../sensors/reference-cdm-mechanics.yaml"
    ));
    assert!(rod.contains("proximal 10 mm of the 35 mm"), "{rod}");
    assert!(rod.contains("fitted rod's equilibrium there"), "{rod}");
    assert!(
        rod.contains("falls back uses `extrapolation: extend`"),
        "{rod}"
    );
    assert!(
        !rod.contains("choose `reconstruction.extrapolation: constant`"),
        "{rod}"
    );
}
