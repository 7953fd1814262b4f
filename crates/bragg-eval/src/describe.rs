//! A rejected frame's reason in words, with the plan's column and node names; the
//! warning a coarse output grid gets.

use bragg_compile::Plan;
use bragg_engine::FrameError;
use bragg_model::Sensor;

/// The warning for a sensor sampled on `samples` output points when the grid is coarse
/// ([`bragg_io::coarse_grid`] at the sensor's largest readable curvature, the largest node
/// `max_curvature_per_mm`); `None` when it is not. The command line prints it after
/// `warning: --samples N: `, the Python package warns with it.
pub fn coarse_grid_warning(sensor: &Sensor, samples: usize) -> Option<String> {
    let kappa = sensor
        .nodes()
        .iter()
        .map(|node| node.max_curvature_per_mm())
        .fold(0.0, f64::max);
    let length = sensor.manipulator().flexible_length_mm;
    let g = bragg_io::coarse_grid(length, samples, kappa)?;
    Some(format!(
        "the output step of {} mm turns the tangent by up to {:.1}° at the sensor's largest readable curvature {} 1/mm; the centreline (and the tip) is a coarse approximation — use at least {} samples for at most {:.1}° per step",
        bragg_io::number(g.step_mm),
        g.turn_rad.to_degrees(),
        bragg_io::number(kappa),
        g.samples_needed,
        bragg_io::COARSE_TURN_RAD.to_degrees()
    ))
}

/// A rejected frame's reason in words, naming its column or node rather than an index.
///
/// The words of `bragg reconstruct`'s error records, which call this (numbers as
/// [`bragg_io::number`] writes them).
pub fn describe_frame_error(e: &FrameError, plan: &Plan) -> String {
    let name = |c: usize| plan.columns().get(c).map_or("?", String::as_str).to_owned();
    let node = |j: usize| plan.nodes().get(j).map_or("?", |n| n.id()).to_owned();
    match *e {
        FrameError::NonFinite { column, value } => {
            format!(
                "column `{}`: wavelength {} is not a finite number",
                name(column),
                bragg_io::number(value)
            )
        }
        FrameError::Implausible {
            column,
            value_nm,
            low_nm,
            high_nm,
        } => format!(
            "column `{}`: wavelength {} nm is outside the grating's plausible window [{low_nm:.3}, {high_nm:.3}] nm (a lost peak?)",
            name(column),
            bragg_io::number(value_nm)
        ),
        FrameError::OffsetExceeded {
            node: j,
            curvature_per_mm,
            offset_mm,
        } => format!(
            "node `{}`: curvature {curvature_per_mm:.6} 1/mm bends tighter than the channel offset {offset_mm} mm allows (1 + d·k ≤ 0)",
            node(j)
        ),
        FrameError::ArcOrder { node: j } => format!(
            "node `{}`: the curvature is too large for the offset mapping (node arc positions on the manipulator cross)",
            node(j)
        ),
        ref other => other.to_string(),
    }
}
