//! The calibration section of `bragg demo` (paper §IV-C, Tables II–III), rendered from
//! [`bragg_eval::demo::CalibrationReport`] (the protocol is documented there).

use std::fmt::Write as _;

use bragg_eval::demo::CalibrationReport;
use bragg_eval::paper::CALIBRATION_VALIDATION as PAPER;

/// Append the calibration tables to `out`.
pub fn render(out: &mut String, c: &CalibrationReport) {
    let _ = writeln!(
        out,
        "\n### Calibration protocol, σ = {} pm, {} trials per groove — Tables II and III\n\nThe design-form sensor (lever arms from the lumen geometry, gains 1) is calibrated against frames of the\nshipped calibrated sensor, which plays the built one. Fit: grooves −90°…90° every 10°; validation: −85°…85°.",
        c.sigma_pm, c.trials
    );
    let _ = writeln!(
        out,
        "\nNode geometry (eq. 21, Levenberg–Marquardt from the design values):\n\n| node | fiber | fitted ℓx (mm) | true ℓx | fitted ℓz (mm) | true ℓz | parameters fixed | Jacobian condition |\n|---|---|---|---|---|---|---|---|"
    );
    for r in &c.geometry {
        let _ = writeln!(
            out,
            "| {} | {} | {:.5} | {:.5} | {:.5} | {:.5} | {} of {} | {} |",
            r.node,
            r.fiber,
            r.fitted_lever_x_mm,
            r.true_lever_x_mm,
            r.fitted_lever_z_mm,
            r.true_lever_z_mm,
            r.structural_rank,
            r.parameters,
            r.condition_number
                .map_or_else(|| "∞".to_owned(), |cond| format!("{cond:.3e}"))
        );
    }
    if let Some(v) = &c.geometry_validation {
        let _ = writeln!(
            out,
            "\nValidation: κ error {:.3e} ± {:.3e} 1/mm, φ error {:.4} ± {:.4}° (paper: {:.3e} ± {:.3e} 1/mm, {:.3} ± {:.3}°).",
            v.curvature_mean_per_mm,
            v.curvature_std_per_mm,
            v.direction_mean_deg,
            v.direction_std_deg,
            PAPER.geometry_curvature_per_mm.mean,
            PAPER.geometry_curvature_per_mm.std,
            PAPER.geometry_direction_deg.mean,
            PAPER.geometry_direction_deg.std
        );
    }
    for note in &c.geometry_notes {
        let _ = writeln!(out, "- {note}");
    }
    let _ = writeln!(
        out,
        "\nFriction gains (eq. 22, closed form), on the geometry-calibrated sensor:\n\n| node | fitted C_p | true C_p (Table III) | fitted C_n | true C_n (Table III) |\n|---|---|---|---|---|"
    );
    for r in &c.gains {
        let _ = writeln!(
            out,
            "| {} | {:.4} | {:.3} | {:.4} | {:.3} |",
            r.node, r.fitted_positive, r.true_positive, r.fitted_negative, r.true_negative
        );
    }
    if let Some(v) = &c.gains_validation {
        let _ = writeln!(
            out,
            "\nValidation: κ error {:.3e} ± {:.3e} 1/mm (paper: {:.3e} ± {:.3e} positive, {:.3e} ± {:.3e} negative).",
            v.curvature_mean_per_mm,
            v.curvature_std_per_mm,
            PAPER.gains_positive_curvature_per_mm.mean,
            PAPER.gains_positive_curvature_per_mm.std,
            PAPER.gains_negative_curvature_per_mm.mean,
            PAPER.gains_negative_curvature_per_mm.std
        );
    }
    for note in &c.gains_notes {
        let _ = writeln!(out, "- {note}");
    }
}
