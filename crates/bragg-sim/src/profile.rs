//! Manipulator curvature profiles κ_cm(s') and the planar curve they bend into.

use std::fmt;
use std::sync::Arc;

use crate::quadrature;
use crate::rod::ContactRod;

/// A planar, signed manipulator curvature profile κ_cm(s'), 1/mm, on s' ∈ [0, L] from the
/// proximal end; positive bends toward the sensor channel (+x).
#[derive(Clone)]
#[non_exhaustive]
pub enum Profile {
    /// κ = c.
    Constant(f64),
    /// κ = base + slope·s'.
    Linear {
        /// κ at s' = 0, 1/mm.
        base_per_mm: f64,
        /// dκ/ds', 1/mm².
        slope_per_mm2: f64,
    },
    /// κ = Σ_m (cos_m·cos(mπs'/L) + sin_m·sin(mπs'/L)), m = 0, 1, …
    Fourier {
        /// L, mm (the period is 2L).
        length_mm: f64,
        /// Cosine coefficients, 1/mm, for m = 0, 1, …
        cos: Vec<f64>,
        /// Sine coefficients, 1/mm, for m = 0, 1, … (the m = 0 term is ignored).
        sin: Vec<f64>,
    },
    /// A step function: `values[0]` below `breaks[0]`, `values[i]` on
    /// [`breaks[i−1]`, `breaks[i]`), the last value from the last break on.
    Steps {
        /// Increasing break points, mm.
        breaks: Vec<f64>,
        /// One more value than break points, 1/mm.
        values: Vec<f64>,
    },
    /// A Kirchhoff rod against a point obstacle ([`ContactRod`]).
    Rod(Arc<ContactRod>),
    /// Any function, with the points where it or its slope jumps (for the quadrature).
    Custom {
        /// κ(s'), 1/mm.
        curvature: Arc<dyn Fn(f64) -> f64 + Send + Sync>,
        /// Discontinuities of κ or κ', mm.
        breaks: Vec<f64>,
    },
}

impl fmt::Debug for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Profile::Constant(c) => f.debug_tuple("Constant").field(c).finish(),
            Profile::Linear {
                base_per_mm,
                slope_per_mm2,
            } => f
                .debug_struct("Linear")
                .field("base_per_mm", base_per_mm)
                .field("slope_per_mm2", slope_per_mm2)
                .finish(),
            Profile::Fourier {
                length_mm,
                cos,
                sin,
            } => f
                .debug_struct("Fourier")
                .field("length_mm", length_mm)
                .field("cos", cos)
                .field("sin", sin)
                .finish(),
            Profile::Steps { breaks, values } => f
                .debug_struct("Steps")
                .field("breaks", breaks)
                .field("values", values)
                .finish(),
            Profile::Rod(rod) => f.debug_tuple("Rod").field(rod).finish(),
            Profile::Custom { breaks, .. } => f
                .debug_struct("Custom")
                .field("breaks", breaks)
                .finish_non_exhaustive(),
        }
    }
}

impl Profile {
    /// A profile from any function of s' and the points where it or its slope jumps.
    pub fn custom(
        curvature: impl Fn(f64) -> f64 + Send + Sync + 'static,
        breaks: Vec<f64>,
    ) -> Profile {
        Profile::Custom {
            curvature: Arc::new(curvature),
            breaks,
        }
    }

    /// κ_cm(s'), 1/mm.
    pub fn curvature(&self, s: f64) -> f64 {
        match self {
            Profile::Constant(c) => *c,
            Profile::Linear {
                base_per_mm,
                slope_per_mm2,
            } => base_per_mm + slope_per_mm2 * s,
            Profile::Fourier {
                length_mm,
                cos,
                sin,
            } => {
                let w = std::f64::consts::PI * s / length_mm;
                let mut sum = 0.0;
                for (m, c) in cos.iter().enumerate() {
                    sum += c * (m as f64 * w).cos();
                }
                for (m, c) in sin.iter().enumerate().skip(1) {
                    sum += c * (m as f64 * w).sin();
                }
                sum
            }
            Profile::Steps { breaks, values } => {
                let i = breaks.partition_point(|&b| b <= s);
                values.get(i).copied().unwrap_or(f64::NAN)
            }
            Profile::Rod(rod) => rod.curvature(s),
            Profile::Custom { curvature, .. } => curvature(s),
        }
    }

    /// Where κ or its slope is discontinuous, mm (the quadrature cuts there).
    pub fn breaks(&self) -> Vec<f64> {
        match self {
            Profile::Steps { breaks, .. } | Profile::Custom { breaks, .. } => breaks.clone(),
            Profile::Rod(rod) => vec![rod.contact_arc_mm()],
            _ => Vec::new(),
        }
    }

    /// θ(b) − θ(a) = ∫_a^b κ, rad.
    pub fn turning(&self, a: f64, b: f64) -> f64 {
        quadrature::integrate(|s| self.curvature(s), a, b, &self.breaks())
    }

    /// The planar centreline of a manipulator of flexible length `length_mm` bent into
    /// this profile, at `samples` points evenly spaced on [0, L] (ends included):
    /// θ(s') = ∫₀^{s'} κ, x = ∫ sin θ, y = ∫ cos θ from the origin along +y.
    ///
    /// Nested composite Gauss–Legendre quadrature: on each panel (cut at the grid points,
    /// the break points and every [`quadrature::PANEL_MM`]) θ at the outer nodes comes from
    /// an inner rule over the panel's start, so the error stays at round-off for smooth
    /// pieces.
    pub fn centerline(&self, length_mm: f64, samples: usize) -> PlanarCurve {
        let samples = samples.max(2);
        let breaks = self.breaks();
        let arc: Vec<f64> = (0..samples)
            .map(|i| {
                if i + 1 == samples {
                    length_mm
                } else {
                    length_mm * i as f64 / (samples - 1) as f64
                }
            })
            .collect();
        let mut theta = vec![0.0; samples];
        let mut points = vec![[0.0; 2]; samples];
        let (mut t, mut x, mut y) = (0.0, 0.0, 0.0);
        let kappa = |s: f64| self.curvature(s);
        for i in 1..samples {
            quadrature::pieces(arc[i - 1], arc[i], &breaks, quadrature::PANEL_MM, |a, b| {
                quadrature::panel_nodes(a, b, |node, weight| {
                    let angle = t + quadrature::panel(&mut { kappa }, a, node);
                    let (s, c) = angle.sin_cos();
                    x += weight * s;
                    y += weight * c;
                });
                t += quadrature::panel(&mut { kappa }, a, b);
            });
            theta[i] = t;
            points[i] = [x, y];
        }
        PlanarCurve { arc, theta, points }
    }
}

/// A planar curve sampled on an arc-length grid.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarCurve {
    /// Arc length s' of each sample, mm (0 and L exactly at the ends).
    pub arc: Vec<f64>,
    /// Tangent angle θ from +y toward +x, rad.
    pub theta: Vec<f64>,
    /// (x, y), mm.
    pub points: Vec<[f64; 2]>,
}

impl PlanarCurve {
    /// The last point, mm.
    pub fn tip(&self) -> [f64; 2] {
        self.points.last().copied().unwrap_or([0.0; 2])
    }

    /// θ at the last point, rad.
    pub fn tip_angle(&self) -> f64 {
        self.theta.last().copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_curvature_is_the_closed_form_arc() {
        for k in [-0.0448, 1e-7, 0.0, 0.03] {
            let curve = Profile::Constant(k).centerline(35.0, 351);
            for (i, (&s, p)) in curve.arc.iter().zip(&curve.points).enumerate() {
                let (x, y) = if k == 0.0 {
                    (0.0, s)
                } else {
                    (2.0 * (0.5 * k * s).sin().powi(2) / k, (k * s).sin() / k)
                };
                assert!(
                    (p[0] - x).abs() < 1e-12 && (p[1] - y).abs() < 1e-12,
                    "{k} {i}"
                );
                assert!((curve.theta[i] - k * s).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn steps_and_linear_profiles_integrate_exactly() {
        let steps = Profile::Steps {
            breaks: vec![5.0, 15.0],
            values: vec![0.02, 0.0, -0.01],
        };
        assert_eq!(steps.curvature(4.999), 0.02);
        assert_eq!(steps.curvature(5.0), 0.0);
        assert_eq!(steps.curvature(15.0), -0.01);
        assert!((steps.turning(0.0, 35.0) - (0.1 - 0.2)).abs() < 1e-15);
        let curve = steps.centerline(35.0, 8); // grid 5 mm: breaks fall on grid points
        // Straight piece between 5 and 15 mm at the angle 0.1 rad.
        let (p5, p15) = (curve.points[1], curve.points[3]);
        assert!((p15[0] - p5[0] - 10.0 * 0.1f64.sin()).abs() < 1e-13);
        assert!((p15[1] - p5[1] - 10.0 * 0.1f64.cos()).abs() < 1e-13);
        let linear = Profile::Linear {
            base_per_mm: 0.04,
            slope_per_mm2: -0.04 / 35.0,
        };
        assert!((linear.turning(0.0, 35.0) - 0.04 * 35.0 / 2.0).abs() < 1e-15);
    }
}
