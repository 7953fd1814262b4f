//! Shape and tip errors of reconstructed centrelines (the paper's Tables IV–V).
//!
//! The shape error of a frame is, for every ground-truth centreline point, its distance
//! to the reconstructed centreline taken as a polyline (the nearest point on the nearest
//! segment); its mean, standard deviation and maximum summarise the frame. The tip error
//! is the distance between the two tips. Over several frames the shape figures pool all
//! point errors and the tip figures take the frames' tip errors.
//!
//! Standard deviations are **population** standard deviations (divide by n) throughout.

/// Distance from `p` to the segment [a, b].
pub fn point_segment_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = sub(b, a);
    let ap = sub(p, a);
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 {
        (dot(ap, ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]];
    norm(sub(p, q))
}

/// Distance from `p` to the polyline through `points` (to the single point if there is
/// one; infinite if there are none).
pub fn point_polyline_distance(p: [f64; 3], points: &[[f64; 3]]) -> f64 {
    match points {
        [] => f64::INFINITY,
        [only] => norm(sub(p, *only)),
        _ => points
            .windows(2)
            .map(|w| point_segment_distance(p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min),
    }
}

/// The errors of one frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMetrics {
    /// Ground-truth points compared.
    pub points: usize,
    /// Mean shape error.
    pub shape_mean_mm: f64,
    /// Population standard deviation of the shape error.
    pub shape_std_mm: f64,
    /// Largest shape error.
    pub shape_max_mm: f64,
    /// Distance between the tips.
    pub tip_mm: f64,
}

/// The errors of a reconstructed centreline against the truth.
pub fn frame_metrics(
    truth: &[[f64; 3]],
    truth_tip: [f64; 3],
    reconstructed: &[[f64; 3]],
    reconstructed_tip: [f64; 3],
) -> FrameMetrics {
    let errors: Vec<f64> = truth
        .iter()
        .map(|&p| point_polyline_distance(p, reconstructed))
        .collect();
    let (mean, std) = mean_std(&errors);
    FrameMetrics {
        points: errors.len(),
        shape_mean_mm: mean,
        shape_std_mm: std,
        shape_max_mm: errors.iter().copied().fold(0.0, f64::max),
        tip_mm: norm(sub(truth_tip, reconstructed_tip)),
    }
}

/// The figures over several frames, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overall {
    /// Frames summarised.
    pub frames: usize,
    /// Mean of all point errors of all frames.
    pub shape_mean_mm: f64,
    /// Population standard deviation of all point errors of all frames.
    pub shape_std_mm: f64,
    /// Largest point error.
    pub shape_max_mm: f64,
    /// Mean tip error.
    pub tip_mean_mm: f64,
    /// Population standard deviation of the tip errors.
    pub tip_std_mm: f64,
}

/// Pool frames' metrics. The pooled variance is Σ nᵢ(σᵢ² + (μᵢ − μ)²)/Σ nᵢ, exactly the
/// population variance of all point errors together. No frames: every figure NaN.
pub fn overall(frames: &[FrameMetrics]) -> Overall {
    let total: usize = frames.iter().map(|f| f.points).sum();
    let n = total as f64;
    let mean = frames
        .iter()
        .map(|f| f.points as f64 * f.shape_mean_mm)
        .sum::<f64>()
        / n;
    let var = frames
        .iter()
        .map(|f| f.points as f64 * (f.shape_std_mm.powi(2) + (f.shape_mean_mm - mean).powi(2)))
        .sum::<f64>()
        / n;
    let tips: Vec<f64> = frames.iter().map(|f| f.tip_mm).collect();
    let (tip_mean, tip_std) = mean_std(&tips);
    Overall {
        frames: frames.len(),
        shape_mean_mm: mean,
        shape_std_mm: var.max(0.0).sqrt(),
        shape_max_mm: if frames.is_empty() {
            f64::NAN
        } else {
            frames.iter().map(|f| f.shape_max_mm).fold(0.0, f64::max)
        },
        tip_mean_mm: tip_mean,
        tip_std_mm: tip_std,
    }
}

/// Mean and population standard deviation (two passes); NaN for no values.
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(x: f64, n: usize) -> Vec<[f64; 3]> {
        (0..n).map(|i| [x, i as f64 * 0.1, 0.0]).collect()
    }

    #[test]
    fn parallel_line_one_mm_away() {
        let truth = line(0.0, 351);
        let shifted = line(1.0, 351);
        let m = frame_metrics(&truth, truth[350], &shifted, shifted[350]);
        assert_eq!(m.points, 351);
        assert!((m.shape_mean_mm - 1.0).abs() < 1e-15);
        assert!(m.shape_std_mm < 1e-15);
        assert!((m.shape_max_mm - 1.0).abs() < 1e-15);
        assert!((m.tip_mm - 1.0).abs() < 1e-15);
    }

    #[test]
    fn nearest_point_may_lie_inside_a_segment_or_at_a_vertex() {
        let poly = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
        // Between vertices, perpendicular to the second segment.
        assert_eq!(point_polyline_distance([2.0, 0.5, 0.0], &poly), 1.0);
        // Inside the corner: 0.5 from both segments.
        assert_eq!(point_polyline_distance([0.5, 0.5, 0.0], &poly), 0.5);
        // Outside the corner: the vertex is nearest.
        let d = point_polyline_distance([2.0, -1.0, 0.0], &poly);
        assert!((d - 2f64.sqrt()).abs() < 1e-15);
        // Off the plane.
        assert_eq!(point_polyline_distance([0.5, 0.0, 3.0], &poly), 3.0);
        // A point between two coarse samples of the truth is at distance 0 from the chord.
        assert_eq!(point_polyline_distance([0.25, 0.0, 0.0], &poly), 0.0);
    }

    #[test]
    fn pooling_equals_the_population_figures_of_all_points() {
        let a = FrameMetrics {
            points: 2,
            shape_mean_mm: 1.0,
            shape_std_mm: 1.0, // errors 0 and 2
            shape_max_mm: 2.0,
            tip_mm: 1.0,
        };
        let b = FrameMetrics {
            points: 1,
            shape_mean_mm: 4.0,
            shape_std_mm: 0.0, // error 4
            shape_max_mm: 4.0,
            tip_mm: 3.0,
        };
        let o = overall(&[a, b]);
        // All errors {0, 2, 4}: mean 2, population std √(8/3).
        assert!((o.shape_mean_mm - 2.0).abs() < 1e-15);
        assert!((o.shape_std_mm - (8.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(o.shape_max_mm, 4.0);
        assert_eq!((o.tip_mean_mm, o.tip_std_mm), (2.0, 1.0));
        assert_eq!(o.frames, 2);
        assert!(overall(&[]).shape_mean_mm.is_nan());
    }
}
