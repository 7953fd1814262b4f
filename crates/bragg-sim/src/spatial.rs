//! Spatial manipulator curvature profiles and the space curve they bend into.
//!
//! A spatial manipulator's bending is its **curvature vector** κ(s') = (κ₁, κ₂), 1/mm, on
//! s' ∈ [0, L] from the proximal end, expressed in the rotation-minimising (Bishop) frame
//! (T, N₁, N₂) that starts at the base aligned with the sensor's section frame and the
//! engine's output frame: T(0) = +y, N₁(0) = +x (the φ = 0 direction), N₂(0) = +z
//! (φ = 90°). The frame obeys
//!
//! ```text
//! T' = κ₁ N₁ + κ₂ N₂,   N₁' = −κ₁ T,   N₂' = −κ₂ T,   p' = T,   p(0) = 0,
//! ```
//!
//! so N₁ and N₂ never turn about T: a section direction fixed in the manipulator's cross
//! section (the sensor channel, the sensor's own cores) stays at a constant angle in the
//! (N₁, N₂) plane. The bend direction is ψ(s') = atan2(κ₂, κ₁), measured from +x toward
//! +z like the sensor's φ.
//!
//! A planar [`Profile`] κ(s') bent toward the fixed direction ψ ([`SpatialProfile::Directed`])
//! has κ = κ(s')·(cos ψ, sin ψ) and the centreline (X cos ψ, Y, X sin ψ) of its planar curve
//! (X, Y); a curvature vector of constant magnitude κ turning at a constant rate τ in the
//! Bishop frame ([`SpatialProfile::helix`]) is a circular helix of curvature κ and torsion
//! of magnitude |τ|.
//!
//! [`SpatialProfile::centerline`] integrates the frame ODE by the three-stage
//! Gauss–Legendre collocation method (order 6, A-stable, and — the ODE being linear with a
//! skew generator — orthonormality-preserving up to the fixed-point tolerance of its
//! stages) with steps of at most [`STEP_MM`], cut at the profile's break points so that no
//! step straddles a discontinuity; the collocation points are interior, so a step function
//! is integrated exactly piece by piece. It shares no code with the engine's Bishop-frame
//! walk (Rodrigues rotations and Simpson's rule).

use std::fmt;
use std::sync::Arc;

use crate::profile::Profile;
use crate::quadrature;

/// Largest collocation step of [`SpatialProfile::centerline`], mm.
pub const STEP_MM: f64 = 0.05;

/// A spatial manipulator curvature profile: the curvature vector κ(s') = (κ₁, κ₂), 1/mm,
/// in the Bishop frame from the base (see the module documentation).
#[derive(Clone)]
#[non_exhaustive]
pub enum SpatialProfile {
    /// A planar profile bent toward a fixed direction ψ: κ = κ(s')·(cos ψ, sin ψ).
    Directed {
        /// The signed curvature along ψ, 1/mm.
        profile: Profile,
        /// ψ, rad, from +x toward +z.
        direction_rad: f64,
    },
    /// A magnitude profile whose bend direction turns linearly along the length:
    /// κ = m(s')·(cos ψ(s'), sin ψ(s')) with ψ(s') = ψ₀ + rate·s'. A constant m is a helix.
    Turning {
        /// m(s'), 1/mm (signed: a negative m bends toward ψ + π).
        magnitude: Profile,
        /// ψ₀ = ψ(0), rad.
        direction_rad: f64,
        /// dψ/ds', rad/mm.
        rate_per_mm: f64,
    },
    /// Each component its own planar profile: κ = (first(s'), second(s')).
    Components {
        /// κ₁, along N₁ (+x at the base), 1/mm.
        first: Profile,
        /// κ₂, along N₂ (+z at the base), 1/mm.
        second: Profile,
    },
    /// Any function of s' giving (κ₁, κ₂), with the points where it or its slope jumps.
    Custom {
        /// κ(s'), 1/mm.
        curvature: Arc<dyn Fn(f64) -> [f64; 2] + Send + Sync>,
        /// Discontinuities of κ or κ', mm.
        breaks: Vec<f64>,
    },
}

impl fmt::Debug for SpatialProfile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpatialProfile::Directed {
                profile,
                direction_rad,
            } => f
                .debug_struct("Directed")
                .field("profile", profile)
                .field("direction_rad", direction_rad)
                .finish(),
            SpatialProfile::Turning {
                magnitude,
                direction_rad,
                rate_per_mm,
            } => f
                .debug_struct("Turning")
                .field("magnitude", magnitude)
                .field("direction_rad", direction_rad)
                .field("rate_per_mm", rate_per_mm)
                .finish(),
            SpatialProfile::Components { first, second } => f
                .debug_struct("Components")
                .field("first", first)
                .field("second", second)
                .finish(),
            SpatialProfile::Custom { breaks, .. } => f
                .debug_struct("Custom")
                .field("breaks", breaks)
                .finish_non_exhaustive(),
        }
    }
}

impl SpatialProfile {
    /// The circular helix of curvature κ whose curvature vector turns at the rate τ in the
    /// Bishop frame from the bend direction ψ₀ at the base: κ(s') = κ·(cos(τs' + ψ₀),
    /// sin(τs' + ψ₀)). Radius κ/(κ² + τ²), pitch 2π|τ|/(κ² + τ²).
    pub fn helix(curvature_per_mm: f64, torsion_per_mm: f64, phase_rad: f64) -> SpatialProfile {
        SpatialProfile::Turning {
            magnitude: Profile::Constant(curvature_per_mm),
            direction_rad: phase_rad,
            rate_per_mm: torsion_per_mm,
        }
    }

    /// Constant curvature κ toward the fixed direction ψ.
    pub fn constant(curvature_per_mm: f64, direction_rad: f64) -> SpatialProfile {
        SpatialProfile::Directed {
            profile: Profile::Constant(curvature_per_mm),
            direction_rad,
        }
    }

    /// A profile from any function of s' and the points where it or its slope jumps.
    pub fn custom(
        curvature: impl Fn(f64) -> [f64; 2] + Send + Sync + 'static,
        breaks: Vec<f64>,
    ) -> SpatialProfile {
        SpatialProfile::Custom {
            curvature: Arc::new(curvature),
            breaks,
        }
    }

    /// The curvature vector (κ₁, κ₂) at s', 1/mm.
    pub fn curvature(&self, s: f64) -> [f64; 2] {
        match self {
            SpatialProfile::Directed {
                profile,
                direction_rad,
            } => {
                let k = profile.curvature(s);
                let (sin, cos) = direction_rad.sin_cos();
                [k * cos, k * sin]
            }
            SpatialProfile::Turning {
                magnitude,
                direction_rad,
                rate_per_mm,
            } => {
                let m = magnitude.curvature(s);
                let (sin, cos) = (direction_rad + rate_per_mm * s).sin_cos();
                [m * cos, m * sin]
            }
            SpatialProfile::Components { first, second } => {
                [first.curvature(s), second.curvature(s)]
            }
            SpatialProfile::Custom { curvature, .. } => curvature(s),
        }
    }

    /// Where κ or its slope is discontinuous, mm (the quadrature and the integrator cut
    /// there).
    pub fn breaks(&self) -> Vec<f64> {
        match self {
            SpatialProfile::Directed { profile, .. } => profile.breaks(),
            SpatialProfile::Turning { magnitude, .. } => magnitude.breaks(),
            SpatialProfile::Components { first, second } => {
                let mut all = first.breaks();
                all.extend(second.breaks());
                all.sort_by(f64::total_cmp);
                all.dedup();
                all
            }
            SpatialProfile::Custom { breaks, .. } => breaks.clone(),
        }
    }

    /// The centreline of a manipulator of flexible length `length_mm` bent into this
    /// profile, at `samples` points evenly spaced on [0, L] (ends included), by
    /// Gauss–Legendre collocation with steps of at most [`STEP_MM`].
    pub fn centerline(&self, length_mm: f64, samples: usize) -> SpatialCurve {
        self.centerline_with_step(length_mm, samples, STEP_MM)
    }

    /// [`SpatialProfile::centerline`] with the largest step given, mm (for convergence
    /// studies; a step that is not a finite positive number takes [`STEP_MM`]).
    pub fn centerline_with_step(
        &self,
        length_mm: f64,
        samples: usize,
        max_step_mm: f64,
    ) -> SpatialCurve {
        let step = if max_step_mm > 0.0 && max_step_mm.is_finite() {
            max_step_mm
        } else {
            STEP_MM
        };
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
        let mut state = Carried::new(State::base());
        let mut points = vec![[0.0; 3]; samples];
        let mut tangents = vec![[0.0, 1.0, 0.0]; samples];
        for i in 1..samples {
            quadrature::pieces(arc[i - 1], arc[i], &breaks, step, |a, b| {
                let increment = gauss_step(self, &state.value(), a, b);
                state.add(&increment);
            });
            let value = state.value();
            points[i] = value.p();
            tangents[i] = value.t();
        }
        SpatialCurve {
            arc,
            points,
            tangents,
        }
    }
}

impl From<Profile> for SpatialProfile {
    /// A planar profile bent toward ψ = 0 (+x).
    fn from(profile: Profile) -> Self {
        SpatialProfile::Directed {
            profile,
            direction_rad: 0.0,
        }
    }
}

/// A space curve sampled on an arc-length grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialCurve {
    /// Arc length s' of each sample, mm (0 and L exactly at the ends).
    pub arc: Vec<f64>,
    /// Points, mm, in the manipulator frame (base at the origin, base tangent +y).
    pub points: Vec<[f64; 3]>,
    /// Unit tangents.
    pub tangents: Vec<[f64; 3]>,
}

impl SpatialCurve {
    /// The last point, mm.
    pub fn tip(&self) -> [f64; 3] {
        self.points.last().copied().unwrap_or([0.0; 3])
    }

    /// The tangent at the last point.
    pub fn tip_tangent(&self) -> [f64; 3] {
        self.tangents.last().copied().unwrap_or([0.0, 1.0, 0.0])
    }

    /// The angle between the tip tangent and the base tangent +y, rad, in [0, π].
    pub fn tip_angle(&self) -> f64 {
        let t = self.tip_tangent();
        (t[0] * t[0] + t[2] * t[2]).sqrt().atan2(t[1])
    }
}

/// The integrator's state: the Bishop frame T, N₁, N₂ and the point p, as
/// [T, N₁, N₂, p] (three components each).
#[derive(Debug, Clone, Copy)]
struct State([f64; 12]);

impl State {
    fn base() -> State {
        State([0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    }

    fn t(&self) -> [f64; 3] {
        [self.0[0], self.0[1], self.0[2]]
    }

    fn p(&self) -> [f64; 3] {
        [self.0[9], self.0[10], self.0[11]]
    }
}

/// The state carried along with Neumaier-compensated sums, so that thousands of small
/// increments add at round-off instead of drifting.
#[derive(Debug, Clone, Copy)]
struct Carried {
    sum: State,
    carry: [f64; 12],
}

impl Carried {
    fn new(state: State) -> Carried {
        Carried {
            sum: state,
            carry: [0.0; 12],
        }
    }

    /// The state, compensation included.
    fn value(&self) -> State {
        let mut v = self.sum;
        for (x, c) in v.0.iter_mut().zip(&self.carry) {
            *x += c;
        }
        v
    }

    fn add(&mut self, increment: &State) {
        for ((sum, carry), &term) in self.sum.0.iter_mut().zip(&mut self.carry).zip(&increment.0) {
            let next = *sum + term;
            *carry += if sum.abs() >= term.abs() {
                (*sum - next) + term
            } else {
                (term - next) + *sum
            };
            *sum = next;
        }
    }
}

/// One step of the three-stage Gauss–Legendre collocation method (order 6) from a to b:
/// the increment of the state.
///
/// Each coordinate row f = (T_r, N₁_r, N₂_r) of the frame obeys the same linear ODE
/// f' = f·A(s), A = [[0, −κ₁, −κ₂], [κ₁, 0, 0], [κ₂, 0, 0]], so the stage equations
/// F_i = f + h·Σ_j a_ij·F_j·A_j are one 9×9 linear system with three right-hand sides
/// (the rows), solved exactly by Gaussian elimination with partial pivoting (the matrix is
/// I − O(h·|κ|), far from singular). The increments are Δf = h·Σ b_i·F_i·A_i and, as
/// p' = T, Δp_r = h·Σ b_i·(F_i)_{r,0}.
// Index loops: the stage algebra reads as its formula.
#[allow(clippy::needless_range_loop)]
fn gauss_step(profile: &SpatialProfile, y: &State, a: f64, b: f64) -> State {
    let h = b - a;
    let r = 15f64.sqrt();
    let c = [0.5 - r / 10.0, 0.5, 0.5 + r / 10.0];
    let coef = [
        [5.0 / 36.0, 2.0 / 9.0 - r / 15.0, 5.0 / 36.0 - r / 30.0],
        [5.0 / 36.0 + r / 24.0, 2.0 / 9.0, 5.0 / 36.0 - r / 24.0],
        [5.0 / 36.0 + r / 30.0, 2.0 / 9.0 + r / 15.0, 5.0 / 36.0],
    ];
    let weights = [5.0 / 18.0, 4.0 / 9.0, 5.0 / 18.0];
    let generator = |k: [f64; 2]| [[0.0, -k[0], -k[1]], [k[0], 0.0, 0.0], [k[1], 0.0, 0.0]];
    let gens = c.map(|ci| generator(profile.curvature(a + ci * h)));
    // Unknown x[3i + m] = (F_i)_m (one row r at a time, the three rows as columns of the
    // right-hand side): x[3i + m] − h Σ_j a_ij Σ_l x[3j + l]·A_j[l][m] = f_m.
    let mut matrix = [[0.0; 9]; 9];
    for i in 0..3 {
        for m in 0..3 {
            let row = 3 * i + m;
            matrix[row][row] = 1.0;
            for j in 0..3 {
                for l in 0..3 {
                    matrix[row][3 * j + l] -= h * coef[i][j] * gens[j][l][m];
                }
            }
        }
    }
    // Right-hand sides: column r is f of coordinate row r, repeated for the three stages.
    let mut rhs = [[0.0; 3]; 9];
    for i in 0..3 {
        for m in 0..3 {
            for (row, value) in rhs[3 * i + m].iter_mut().enumerate() {
                *value = y.0[3 * m + row];
            }
        }
    }
    solve(&mut matrix, &mut rhs);
    let mut increment = [0.0; 12];
    for row in 0..3 {
        for i in 0..3 {
            let w = h * weights[i];
            let stage = [rhs[3 * i][row], rhs[3 * i + 1][row], rhs[3 * i + 2][row]];
            for m in 0..3 {
                let slope: f64 = (0..3).map(|l| stage[l] * gens[i][l][m]).sum();
                increment[3 * m + row] += w * slope;
            }
            increment[9 + row] += w * stage[0];
        }
    }
    State(increment)
}

/// Solve `matrix`·X = `rhs` in place (X in `rhs`) by Gaussian elimination with partial
/// pivoting.
#[allow(clippy::needless_range_loop)]
fn solve(matrix: &mut [[f64; 9]; 9], rhs: &mut [[f64; 3]; 9]) {
    for col in 0..9 {
        let pivot = (col..9)
            .max_by(|&p, &q| matrix[p][col].abs().total_cmp(&matrix[q][col].abs()))
            .unwrap_or(col);
        matrix.swap(col, pivot);
        rhs.swap(col, pivot);
        let diagonal = matrix[col][col];
        for row in col + 1..9 {
            let factor = matrix[row][col] / diagonal;
            if factor == 0.0 {
                continue;
            }
            for k in col..9 {
                matrix[row][k] -= factor * matrix[col][k];
            }
            for k in 0..3 {
                rhs[row][k] -= factor * rhs[col][k];
            }
        }
    }
    for col in (0..9).rev() {
        for k in 0..3 {
            let mut value = rhs[col][k];
            for j in col + 1..9 {
                value -= matrix[col][j] * rhs[j][k];
            }
            rhs[col][k] = value / matrix[col][col];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_profile_stays_on_the_axis() {
        let curve = SpatialProfile::constant(0.0, 1.0).centerline(35.0, 8);
        for (s, p) in curve.arc.iter().zip(&curve.points) {
            assert!(
                p[0].abs() < 1e-15 && (p[1] - s).abs() < 1e-13 && p[2].abs() < 1e-15,
                "{s} {p:?}"
            );
        }
        assert_eq!(curve.tip_angle(), 0.0);
    }

    #[test]
    fn frame_stays_orthonormal() {
        let profile = SpatialProfile::helix(0.06, 0.3, 0.4);
        let mut carried = Carried::new(State::base());
        for i in 0..1400 {
            let step = gauss_step(
                &profile,
                &carried.value(),
                i as f64 * 0.025,
                (i + 1) as f64 * 0.025,
            );
            carried.add(&step);
        }
        let y = carried.value().0;
        let part = |i: usize| [y[3 * i], y[3 * i + 1], y[3 * i + 2]];
        let y = (part(0), part(1), part(2));
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        for (u, v, want) in [
            (y.0, y.0, 1.0),
            (y.1, y.1, 1.0),
            (y.2, y.2, 1.0),
            (y.0, y.1, 0.0),
            (y.0, y.2, 0.0),
            (y.1, y.2, 0.0),
        ] {
            assert!((dot(u, v) - want).abs() < 1e-13, "{}", dot(u, v));
        }
    }

    #[test]
    fn components_break_points_are_merged() {
        let p = SpatialProfile::Components {
            first: Profile::Steps {
                breaks: vec![5.0, 10.0],
                values: vec![0.0, 1.0, 0.0],
            },
            second: Profile::Steps {
                breaks: vec![10.0, 20.0],
                values: vec![0.0, 1.0, 0.0],
            },
        };
        assert_eq!(p.breaks(), [5.0, 10.0, 20.0]);
        assert_eq!(p.curvature(12.0), [0.0, 1.0]);
    }
}
