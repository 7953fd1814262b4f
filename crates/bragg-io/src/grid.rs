//! How fine the output grid is against the sensor's sharpest readable bend.

/// The largest tangent turn per output step, rad, before a grid counts as coarse: 0.1 rad
/// (5.7°). The default 351 samples of the reference sensor turn 0.011 rad per step at its
/// strain limit.
pub const COARSE_TURN_RAD: f64 = 0.1;

/// A coarse output grid: what one step is and how far the tangent can turn over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseGrid {
    /// The output step L/(samples − 1), mm.
    pub step_mm: f64,
    /// The tangent's turn over one step at the largest readable curvature, rad.
    pub turn_rad: f64,
    /// The fewest samples that keep the turn at or below [`COARSE_TURN_RAD`].
    pub samples_needed: usize,
}

/// Is a grid of `samples` points over `length_mm` coarse for a sensor that reads
/// curvatures up to `max_curvature_per_mm` (its strain limit)? The centreline is the
/// integral of the heading sampled on this grid, so a step over which the heading turns
/// far makes the shape (and the tip) an approximation of the grid, not of the sensor:
/// at 2 samples the tip of a bend at the reference sensor's limit moves by millimetres.
pub fn coarse_grid(
    length_mm: f64,
    samples: usize,
    max_curvature_per_mm: f64,
) -> Option<CoarseGrid> {
    if samples < 2 || !(length_mm > 0.0) || !(max_curvature_per_mm > 0.0) {
        return None;
    }
    let step_mm = length_mm / (samples - 1) as f64;
    let turn_rad = step_mm * max_curvature_per_mm;
    if !(turn_rad > COARSE_TURN_RAD) {
        return None;
    }
    let steps = (length_mm * max_curvature_per_mm / COARSE_TURN_RAD).ceil();
    Some(CoarseGrid {
        step_mm,
        turn_rad,
        samples_needed: steps as usize + 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_samples_are_coarse_and_the_default_is_not() {
        // Reference sensor: L = 35 mm, strain limit at 0.110935 1/mm.
        let g = coarse_grid(35.0, 2, 0.110935).expect("coarse");
        assert_eq!(g.step_mm, 35.0);
        assert!((g.turn_rad - 35.0 * 0.110935).abs() < 1e-12);
        // 35 · 0.110935 / 0.1 = 38.83 → 39 steps → 40 samples; 40 samples are fine.
        assert_eq!(g.samples_needed, 40);
        assert!(coarse_grid(35.0, 40, 0.110935).is_none());
        assert!(coarse_grid(35.0, 39, 0.110935).is_some());
        assert!(coarse_grid(35.0, 351, 0.110935).is_none());
        assert!(coarse_grid(35.0, 2, f64::NAN).is_none());
    }
}
