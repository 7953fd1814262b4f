//! A planar sensor with a dense array of `n` nodes, for the large-sensor test and the
//! `build-dense` bench (one description, included by both).

/// Two single-core fibers in a tube, `n` nodes 1 mm apart from s = 1 mm, 0.5 mm gratings,
/// a planar sliding mount with a 2.45 mm channel offset, L = n + 5 mm.
pub fn description(n: usize) -> String {
    let mut yaml = String::from(
        "name: dense-array
sensor_length_mm: SENSOR
optics:
  strain_response: { kind: photo_elastic, photo_elastic_coefficient: 0.22 }
  temperature_coefficient_per_k: 6.45e-6
  temperature_compensation: common_mode
  strain_limit_percent: 1.5
  min_peak_spacing_nm: 0.001
cross_section:
  elements:
    - { kind: solid, id: tube, diameter_mm: 0.5, center: { x_mm: 0.0, z_mm: 0.1 }, youngs_modulus_gpa: 2.6 }
    - { kind: hole, id: lumen-1, diameter_mm: 0.15, center: { x_mm: 0.0866, z_mm: 0.15 }, host: tube }
    - { kind: hole, id: lumen-2, diameter_mm: 0.15, center: { x_mm: -0.0866, z_mm: 0.15 }, host: tube }
    - { kind: core, id: core-1, diameter_mm: 0.12, center: { x_mm: 0.0866, z_mm: 0.15 }, youngs_modulus_gpa: 70.0, host: lumen-1 }
    - { kind: core, id: core-2, diameter_mm: 0.12, center: { x_mm: -0.0866, z_mm: 0.15 }, youngs_modulus_gpa: 70.0, host: lumen-2 }
fibers:
",
    )
    .replace("SENSOR", &format!("{}.0", 2 * n + 20));
    for (fiber, offset) in [(1, 0.0), (2, 0.004)] {
        yaml.push_str(&format!(
            "  - id: f{fiber}\n    core: core-{fiber}\n    gratings:\n"
        ));
        for j in 0..n {
            yaml.push_str(&format!(
                "      - {{ node: n{j}, reference_wavelength_nm: {:.4}, length_mm: 0.5 }}\n",
                1530.0 + offset + 0.008 * j as f64
            ));
        }
    }
    yaml.push_str("nodes:\n");
    for j in 0..n {
        yaml.push_str(&format!(
            "  - {{ id: n{j}, arc_position_mm: {}.0, lever_arms: {{ kind: cross_section }}, compensation: {{ friction: {{ kind: none }}, twist_offset_deg: 0.0 }} }}\n",
            j + 1
        ));
    }
    yaml.push_str(&format!(
        "manipulator: {{ kind: planar, flexible_length_mm: {}.0, channel_offset_mm: 2.45, mount: tip_fixed_sliding }}\nreconstruction: {{ samples: 351 }}\n",
        n + 5
    ));
    yaml
}
