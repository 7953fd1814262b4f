//! The calibration protocol of `bragg demo` (paper §IV-C, Tables II–III).
//!
//! The shipped calibrated sensor plays the real, built sensor (its Table II lever arms and
//! Table III gains are the "truth"); the design-form sensor is what a lab starts from. Jig
//! frames come from the forward model with seeded noise: the sensing unit alone in grooves
//! for the node geometry, the manipulator with the sensor in its channel for the gains.
//! Fit on −90°…90° every 10°, validate on −85°…85° every 10°, as the paper does.

use std::fmt::Write as _;

use bragg_calibrate::{Calibration, Fitted, Groove, Jig};
use bragg_model::{FrictionGains, Sensor};
use bragg_sim::{ForwardOptions, Noise, Profile};

use crate::demo::{DESIGN_SENSOR, REFERENCE_SENSOR, Request, embedded};
use crate::reconstruct::Fatal;

/// Groove angles from `from` to `to` every 10°.
fn grooves(from: i32, to: i32) -> Vec<f64> {
    (from..=to).step_by(10).map(f64::from).collect()
}

/// The truth sensor lying alone in a groove: no channel offset, no friction.
fn alone(truth: &Sensor) -> Sensor {
    let mut s = truth.clone();
    s.manipulator.channel_offset_mm = 0.0;
    for n in &mut s.nodes {
        n.friction = FrictionGains {
            positive: 1.0,
            negative: 1.0,
        };
    }
    s
}

/// A jig of `trials` noisy frames per groove: `truth` bent to constant curvature
/// groove/arc by the forward model.
fn jig(
    truth: &Sensor,
    model: &Sensor,
    angles: &[f64],
    trials: usize,
    noise: &mut Noise,
) -> Result<Jig, Fatal> {
    let arc = 35.0;
    let reference = Jig::reference_wavelengths(model);
    let mut rows = Vec::new();
    for &angle in angles {
        let profile = Profile::Constant(angle.to_radians() / arc);
        let sim = bragg_sim::simulate(truth, &profile, &ForwardOptions::default())
            .map_err(|e| Fatal(format!("jig groove {angle}°: {e}")))?;
        for _ in 0..trials {
            let mut w = sim.wavelengths_nm.clone();
            noise.apply(&mut w);
            rows.push((Groove::new(angle, arc), w));
        }
    }
    Jig::from_wavelengths(model, rows, &reference).map_err(|e| Fatal(format!("jig: {e}")))
}

fn calibrate(
    kind: bragg_calibrate::Kind,
    model: &Sensor,
    fit: &Jig,
    validate: &Jig,
) -> Result<Calibration, Fatal> {
    bragg_calibrate::calibrate(kind, model, fit, Some(validate))
        .map_err(|e| Fatal(format!("{} calibration: {e}", kind.name())))
}

/// Append the calibration tables to `out`.
pub fn report(out: &mut String, request: &Request) -> Result<(), Fatal> {
    let truth = embedded(REFERENCE_SENSOR)?;
    let design = embedded(DESIGN_SENSOR)?;
    let sigma = request
        .noise_pm
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .min(1.0);
    let trials = request.trials.max(1);
    let _ = writeln!(
        out,
        "\n### Calibration protocol, σ = {sigma} pm, {trials} trials per groove — Tables II and III\n\nThe design-form sensor (lever arms from the lumen geometry, gains 1) is calibrated against frames of the\nshipped calibrated sensor, which plays the built one. Fit: grooves −90°…90° every 10°; validation: −85°…85°."
    );
    // Node geometry (eq. 21): the sensing unit alone in the grooves.
    let mut noise = Noise::new(sigma, request.seed, 2_000)
        .map_err(|e| Fatal(format!("noise {}: not a valid σ", e.0)))?;
    let bare = alone(&truth);
    let fit = jig(&bare, &design, &grooves(-90, 90), trials, &mut noise)?;
    let val = jig(&bare, &design, &grooves(-85, 85), trials, &mut noise)?;
    let geometry = calibrate(bragg_calibrate::Kind::Geometry, &design, &fit, &val)?;
    let _ = writeln!(
        out,
        "\nNode geometry (eq. 21, Levenberg–Marquardt from the design values):\n\n| node | fiber | fitted ℓx (mm) | true ℓx | fitted ℓz (mm) | true ℓz | parameters fixed | Jacobian condition |\n|---|---|---|---|---|---|---|---|"
    );
    for n in &geometry.nodes {
        if let Fitted::Geometry(g) = &n.fitted {
            for (k, arm) in g.lever_arms.iter().enumerate() {
                let t = truth.nodes[n.node].cores[k].lever_arm;
                let (rank, cond) = (
                    g.identifiability.structural_rank,
                    g.identifiability.condition_number,
                );
                let _ = writeln!(
                    out,
                    "| {} | {} | {:.5} | {:.5} | {:.5} | {:.5} | {rank} of {} | {} |",
                    n.id,
                    truth.fibers[truth.nodes[n.node].cores[k].fiber].id,
                    arm.x,
                    t.x,
                    arm.y,
                    t.y,
                    g.identifiability.parameters,
                    if cond.is_finite() {
                        format!("{cond:.3e}")
                    } else {
                        "∞".to_owned()
                    }
                );
            }
        }
    }
    if let Some(v) = geometry.validation {
        let _ = writeln!(
            out,
            "\nValidation: κ error {:.3e} ± {:.3e} 1/mm, φ error {:.4} ± {:.4}° (paper: 4.704e-4 ± 5.730e-4 1/mm, 0.057 ± 0.019°).",
            v.curvature_mean_per_mm,
            v.curvature_std_per_mm,
            v.direction_mean_rad.to_degrees(),
            v.direction_std_rad.to_degrees()
        );
    }
    for note in &geometry.notes {
        let _ = writeln!(out, "- {note}");
    }
    // Friction gains (eq. 22): the manipulator with the sensor in its channel.
    let model = geometry.sensor;
    let fit = jig(&truth, &model, &grooves(-90, 90), trials, &mut noise)?;
    let val = jig(&truth, &model, &grooves(-85, 85), trials, &mut noise)?;
    let gains = calibrate(bragg_calibrate::Kind::Gains, &model, &fit, &val)?;
    let _ = writeln!(
        out,
        "\nFriction gains (eq. 22, closed form), on the geometry-calibrated sensor:\n\n| node | fitted C_p | true C_p (Table III) | fitted C_n | true C_n (Table III) |\n|---|---|---|---|---|"
    );
    for n in &gains.nodes {
        if let Fitted::Gains(g) = &n.fitted {
            let t = truth.nodes[n.node].friction;
            let _ = writeln!(
                out,
                "| {} | {:.4} | {:.3} | {:.4} | {:.3} |",
                n.id, g.gains.positive, t.positive, g.gains.negative, t.negative
            );
        }
    }
    if let Some(v) = gains.validation {
        let _ = writeln!(
            out,
            "\nValidation: κ error {:.3e} ± {:.3e} 1/mm (paper: 4.295e-4 ± 4.585e-4 positive, 4.414e-4 ± 3.842e-4 negative).",
            v.curvature_mean_per_mm, v.curvature_std_per_mm
        );
    }
    for note in &gains.notes {
        let _ = writeln!(out, "- {note}");
    }
    Ok(())
}
