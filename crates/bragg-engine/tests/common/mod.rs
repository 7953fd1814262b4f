//! Shared helpers: load shipped sensors and build wavelengths from the strain law
//! (eqs. 3–7) independently of the engine.
#![allow(dead_code)]

use bragg_model::Sensor;

pub const REFERENCE: &str = include_str!("../../../../sensors/reference-cdm.yaml");
pub const DESIGN: &str = include_str!("../../../../sensors/reference-cdm-design.yaml");
pub const THREE_FIBER: &str = include_str!("../../../../sensors/three-fiber-120.yaml");
pub const FIVE_NODE: &str = include_str!("../../../../sensors/two-fiber-five-node.yaml");
pub const NEEDLE: &str = include_str!("../../../../sensors/needle-three-fiber.yaml");
pub const MCF_4CORE: &str = include_str!("../../../../sensors/mcf-4core-catheter.yaml");
pub const MCF_7CORE: &str = include_str!("../../../../sensors/mcf-7core-helical.yaml");
pub const MECHANICS: &str = include_str!("../../../../sensors/reference-cdm-mechanics.yaml");

/// Validate a description given as YAML text (panics: tests only).
pub fn sensor(yaml: &str) -> Sensor {
    match bragg_model::load(yaml.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("fixture does not validate: {d:?}"),
    }
}

/// The design sensor without the temperature column: 2×2 node matrices.
pub fn design_2x2() -> Sensor {
    sensor(&DESIGN.replace(
        "temperature_compensation: common_mode",
        "temperature_compensation: none",
    ))
}

/// Wavelengths (plan column order = node order, fibers within) for raw curvature
/// vectors per node: Δλ/λ₀ = K_ε·κ'(ℓx cos φ' − ℓz sin φ') + K_T·ΔT (eqs. 3–7).
pub fn wavelengths(sensor: &Sensor, raw: &[(f64, f64)], delta_t: f64) -> Vec<f64> {
    let k = sensor.optics().strain_coefficient;
    let kt = sensor.optics().temperature_coefficient_per_k;
    let mut out = Vec::new();
    for (node, &(kappa, phi)) in sensor.nodes().iter().zip(raw) {
        for core in node.cores() {
            let l = core.lever_arm();
            let ratio = k * kappa * (l.x * phi.cos() - l.y * phi.sin()) + kt * delta_t;
            out.push(core.reference_wavelength_nm() * (1.0 + ratio));
        }
    }
    out
}

/// Raw in-plane readings that a constant manipulator curvature κ_cm produces at every
/// node of a sliding sensor with gains C (sensor curvature κ_cm / (1 − d·κ_cm)).
pub fn constant_curvature_readings(sensor: &Sensor, kappa_cm: f64) -> Vec<(f64, f64)> {
    let d = sensor.manipulator().channel_offset_mm;
    let k = kappa_cm / (1.0 - d * kappa_cm);
    sensor
        .nodes()
        .iter()
        .map(|n| {
            let gain = if k >= 0.0 {
                n.friction().positive
            } else {
                n.friction().negative
            };
            let phi = if k >= 0.0 { 0.0 } else { std::f64::consts::PI };
            (k.abs() / gain, phi + n.twist_offset_rad())
        })
        .collect()
}

/// The closed-form arc of constant curvature κ from the origin along +y: (x, y) at s.
pub fn arc(kappa: f64, s: f64) -> (f64, f64) {
    if kappa == 0.0 {
        (0.0, s)
    } else {
        ((1.0 - (kappa * s).cos()) / kappa, (kappa * s).sin() / kappa)
    }
}
