//! A planar Kirchhoff rod under a cable moment and loads fixed in space: the shape
//! families of mechanics that a reconstruction may or may not assume ([`MECHANICS_SHAPES`]).
//!
//! The rod (inextensible, unshearable, bending stiffness EI(s) piecewise constant) is
//! clamped at s' = 0 along +y in the manipulator frame, θ from +y toward +x. It carries
//!
//! * a **cable moment** m_c(s) = M·e^{−c(L − s)}: M at the tip, decaying toward the base at
//!   c ≥ 0 per mm (c = 0: uniform; c > 0 models the tension lost to sheath friction), a
//!   function of arc length only (a cable inside the body loads it by a moment, not by a
//!   force fixed in space);
//! * **dead loads** fixed in space: point forces F_i at arcs a_i (the tip force is the
//!   point force at L) and uniform distributed loads q over spans [u, v].
//!
//! Equilibrium of the part distal to s: the internal moment is
//!
//! ```text
//! EI(s)·κ(s) = m_c(s) + M_F(s),
//! M_F(s) = Σ_{a_i > s} [(y(a_i) − y(s))·F_x − (x(a_i) − x(s))·F_y] + ∫ (same with q) du
//! ```
//!
//! (positive κ bends toward +x). With the resultant of the distal loads
//! N(s) = Σ_{a_i > s} F_i + ∫_{max(s,u)}^{v} q, M_F' = −cos θ·N_x + sin θ·N_y and
//! M_F(L) = 0. The boundary value problem θ' = (m_c + M_F)/EI, x' = sin θ, y' = cos θ,
//! M_F' = −cos θ·N_x + sin θ·N_y from θ = x = y = 0 at the clamp is solved by shooting on
//! the one unknown M_F(0): classical Runge–Kutta on a grid of steps ≤ [`STEP_MM`] cut at
//! every load arc, span end and stiffness break (so every step is smooth), with the
//! sensitivity d(state)/dM_F(0) integrated alongside and Newton's method on M_F(L) = 0,
//! from the straight rod's moment, with continuation in the load when that fails.
//!
//! Written apart from the engine's rod (`bragg-engine`, which fits loads to node
//! curvatures): this one makes the truth shapes, the engine's reconstructs them, and the
//! tests compare the two.

use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::sync::Arc;

use crate::profile::Profile;
use crate::rod::RodError;

/// Largest Runge–Kutta step, mm.
pub const STEP_MM: f64 = 0.02;

/// A load fixed in space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// A point force at arc `arc_mm` (the tip force: `arc_mm` = L), N per N·mm² of EI when
    /// the stiffness is normalised.
    Point {
        /// Arc s' where it acts, mm (0 < s' ≤ L).
        arc_mm: f64,
        /// (F_x, F_y) in the manipulator frame, N.
        force_n: [f64; 2],
    },
    /// A uniform load over [from, to].
    Distributed {
        /// Start of the span, mm.
        from_mm: f64,
        /// End of the span, mm.
        to_mm: f64,
        /// (q_x, q_y), N/mm.
        force_n_per_mm: [f64; 2],
    },
}

/// What loads the rod.
#[derive(Debug, Clone, PartialEq)]
pub struct RodSpec {
    /// Flexible length L, mm.
    pub length_mm: f64,
    /// Bending stiffness, piecewise constant: (from s', EI in N·mm²), the first from 0,
    /// increasing arcs.
    pub stiffness: Vec<(f64, f64)>,
    /// Cable moment at the tip, N·mm (positive bends toward +x).
    pub cable_moment_nmm: f64,
    /// Decay of the cable moment toward the base, 1/mm: m_c(s) = M·e^{−c(L−s)}.
    pub cable_decay_per_mm: f64,
    /// Loads fixed in space.
    pub loads: Vec<Load>,
}

impl RodSpec {
    /// A rod of length `length_mm` with uniform EI = 1 N·mm² (loads then read as load
    /// over EI) under the uniform cable moment `moment_over_ei` (1/mm).
    pub fn normalised(length_mm: f64, moment_over_ei: f64) -> RodSpec {
        RodSpec {
            length_mm,
            stiffness: vec![(0.0, 1.0)],
            cable_moment_nmm: moment_over_ei,
            cable_decay_per_mm: 0.0,
            loads: Vec::new(),
        }
    }

    fn stiffness_at(&self, s: f64) -> f64 {
        let i = self.stiffness.partition_point(|&(from, _)| from <= s);
        self.stiffness[i.saturating_sub(1)].1
    }

    fn cable(&self, s: f64) -> f64 {
        self.cable_moment_nmm * (-self.cable_decay_per_mm * (self.length_mm - s)).exp()
    }

    /// N(s): the resultant of the loads distal to s; `mid` decides which point loads are
    /// distal (the midpoint of the grid cell, which no point load lies inside).
    fn resultant(&self, s: f64, mid: f64) -> [f64; 2] {
        let mut n = [0.0; 2];
        for load in &self.loads {
            match *load {
                Load::Point { arc_mm, force_n } => {
                    if arc_mm > mid {
                        n[0] += force_n[0];
                        n[1] += force_n[1];
                    }
                }
                Load::Distributed {
                    from_mm,
                    to_mm,
                    force_n_per_mm,
                } => {
                    let span = (to_mm - s.max(from_mm)).max(0.0);
                    n[0] += force_n_per_mm[0] * span;
                    n[1] += force_n_per_mm[1] * span;
                }
            }
        }
        n
    }

    /// Every arc where a load, a span or the stiffness changes, with 0 and L, sorted.
    fn breaks(&self) -> Vec<f64> {
        let l = self.length_mm;
        let mut b = vec![0.0, l];
        for &(from, _) in &self.stiffness {
            b.push(from);
        }
        for load in &self.loads {
            match *load {
                Load::Point { arc_mm, .. } => b.push(arc_mm),
                Load::Distributed { from_mm, to_mm, .. } => {
                    b.push(from_mm);
                    b.push(to_mm);
                }
            }
        }
        b.retain(|&s| (0.0..=l).contains(&s));
        b.sort_by(f64::total_cmp);
        b.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        b
    }

    fn valid(&self) -> bool {
        let l = self.length_mm;
        let finite = |v: f64| v.is_finite();
        l > 0.0
            && l.is_finite()
            && !self.stiffness.is_empty()
            && self.stiffness[0].0 <= 0.0
            && self
                .stiffness
                .iter()
                .all(|&(s, ei)| finite(s) && ei > 0.0 && finite(ei))
            && self.stiffness.windows(2).all(|w| w[1].0 > w[0].0)
            && finite(self.cable_moment_nmm)
            && finite(self.cable_decay_per_mm)
            && self.loads.iter().all(|load| match *load {
                Load::Point { arc_mm, force_n } => {
                    arc_mm > 0.0 && arc_mm <= l && force_n.iter().all(|f| f.is_finite())
                }
                Load::Distributed {
                    from_mm,
                    to_mm,
                    force_n_per_mm,
                } => {
                    from_mm >= 0.0
                        && to_mm <= l
                        && to_mm > from_mm
                        && force_n_per_mm.iter().all(|f| f.is_finite())
                }
            })
    }
}

/// The rod's state (θ, x, y, M_F) and its sensitivity to M_F(0).
type State = [f64; 8];

/// The solved rod: its equilibrium tabulated on the shooting grid.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedRod {
    spec: RodSpec,
    breaks: Vec<f64>,
    /// Grid arcs (every break included).
    grid: Vec<f64>,
    /// Midpoint of the cell each grid step belongs to (which point loads are distal).
    mids: Vec<f64>,
    /// (θ, x, y, M_F) at the grid arcs.
    states: Vec<[f64; 4]>,
}

fn rhs(spec: &RodSpec, s: f64, mid: f64, ei: f64, z: &State) -> State {
    let (sin, cos) = z[0].sin_cos();
    let n = spec.resultant(s, mid);
    [
        (spec.cable(s) + z[3]) / ei,
        sin,
        cos,
        -cos * n[0] + sin * n[1],
        z[7] / ei,
        cos * z[4],
        -sin * z[4],
        (sin * n[0] + cos * n[1]) * z[4],
    ]
}

fn rk4(spec: &RodSpec, s: f64, h: f64, mid: f64, z: &State) -> State {
    let ei = spec.stiffness_at(mid);
    let add = |a: &State, k: &State, t: f64| -> State {
        let mut out = *a;
        for (o, k) in out.iter_mut().zip(k) {
            *o += t * k;
        }
        out
    };
    let k1 = rhs(spec, s, mid, ei, z);
    let k2 = rhs(spec, s + 0.5 * h, mid, ei, &add(z, &k1, 0.5 * h));
    let k3 = rhs(spec, s + 0.5 * h, mid, ei, &add(z, &k2, 0.5 * h));
    let k4 = rhs(spec, s + h, mid, ei, &add(z, &k3, h));
    let mut out = *z;
    for i in 0..8 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// The grid: each cell between breaks in equal steps ≤ [`STEP_MM`]; per step its cell's
/// midpoint.
fn grid(breaks: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut grid = vec![breaks[0]];
    let mut mids = Vec::new();
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let steps = ((b - a) / STEP_MM).ceil().max(1.0) as usize;
        for i in 1..=steps {
            grid.push(if i == steps {
                b
            } else {
                a + (b - a) * i as f64 / steps as f64
            });
            mids.push(0.5 * (a + b));
        }
    }
    (grid, mids)
}

fn shoot(spec: &RodSpec, grid: &[f64], mids: &[f64], base: f64) -> State {
    let mut z: State = [0.0, 0.0, 0.0, base, 0.0, 0.0, 0.0, 1.0];
    for (i, &mid) in mids.iter().enumerate() {
        z = rk4(spec, grid[i], grid[i + 1] - grid[i], mid, &z);
    }
    z
}

fn newton(spec: &RodSpec, grid: &[f64], mids: &[f64], guess: f64) -> Option<f64> {
    let mut base = guess;
    let scale = spec.cable_moment_nmm.abs() + base.abs() + 1e-300;
    for _ in 0..50 {
        let z = shoot(spec, grid, mids, base);
        if !(z[3].is_finite() && z[7].is_finite() && z[7] != 0.0) {
            return None;
        }
        let step = z[3] / z[7];
        base -= step;
        if step.abs() <= 1e-14 * scale.max(base.abs()) {
            return Some(base);
        }
    }
    None
}

impl LoadedRod {
    /// Solve the rod's equilibrium.
    pub fn solve(spec: RodSpec) -> Result<LoadedRod, RodError> {
        if !spec.valid() {
            return Err(RodError::BadInput);
        }
        let breaks = spec.breaks();
        let (grid, mids) = grid(&breaks);
        // The straight rod's moment of the loads about the clamp: Σ a·F_x (+ ∫ u·q_x du).
        let linear: f64 = spec
            .loads
            .iter()
            .map(|load| match *load {
                Load::Point { arc_mm, force_n } => arc_mm * force_n[0],
                Load::Distributed {
                    from_mm,
                    to_mm,
                    force_n_per_mm,
                } => 0.5 * (to_mm * to_mm - from_mm * from_mm) * force_n_per_mm[0],
            })
            .sum();
        let mut solved = newton(&spec, &grid, &mids, linear);
        let mut increments = 4;
        while solved.is_none() && increments <= 256 {
            let mut current = Some(0.0);
            for i in 1..=increments {
                let t = i as f64 / increments as f64;
                let mut partial = spec.clone();
                partial.cable_moment_nmm *= t;
                for load in &mut partial.loads {
                    match load {
                        Load::Point { force_n, .. } => force_n.iter_mut().for_each(|f| *f *= t),
                        Load::Distributed { force_n_per_mm, .. } => {
                            force_n_per_mm.iter_mut().for_each(|f| *f *= t)
                        }
                    }
                }
                current = current.and_then(|g| newton(&partial, &grid, &mids, g));
            }
            solved = current;
            increments *= 4;
        }
        let Some(base) = solved else {
            return Err(RodError::NoConvergence {
                tip_curvature_per_mm: spec.cable_moment_nmm / spec.stiffness_at(spec.length_mm),
                contact_arc_mm: f64::NAN,
            });
        };
        let mut states = Vec::with_capacity(grid.len());
        let mut z: State = [0.0, 0.0, 0.0, base, 0.0, 0.0, 0.0, 1.0];
        states.push([z[0], z[1], z[2], z[3]]);
        for (i, &mid) in mids.iter().enumerate() {
            z = rk4(&spec, grid[i], grid[i + 1] - grid[i], mid, &z);
            states.push([z[0], z[1], z[2], z[3]]);
        }
        Ok(LoadedRod {
            spec,
            breaks,
            grid,
            mids,
            states,
        })
    }

    /// What loads the rod.
    pub fn spec(&self) -> &RodSpec {
        &self.spec
    }

    /// The moment of the loads at the clamp, M_F(0), N·mm.
    pub fn base_load_moment_nmm(&self) -> f64 {
        self.states[0][3]
    }

    /// (θ, x, y, M_F) at arc `s` ∈ [0, L]: a partial Runge–Kutta step from the grid.
    pub fn state(&self, s: f64) -> [f64; 4] {
        let s = s.clamp(0.0, self.spec.length_mm);
        let i = self.grid.partition_point(|&g| g <= s).saturating_sub(1);
        let i = i.min(self.mids.len() - 1);
        let [t, x, y, m] = self.states[i];
        let h = s - self.grid[i];
        if h == 0.0 {
            return self.states[i];
        }
        let z = rk4(
            &self.spec,
            self.grid[i],
            h,
            self.mids[i],
            &[t, x, y, m, 0.0, 0.0, 0.0, 0.0],
        );
        [z[0], z[1], z[2], z[3]]
    }

    /// κ(s) = (m_c(s) + M_F(s))/EI(s), 1/mm (at a stiffness break: the distal side's).
    pub fn curvature(&self, s: f64) -> f64 {
        let m = self.state(s)[3];
        (self.spec.cable(s) + m) / self.spec.stiffness_at(s)
    }

    /// Where the curvature or its slope jumps (loads, span ends, stiffness breaks), mm.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// The rod's curvature as a profile for the forward model.
    pub fn profile(self: &Arc<Self>) -> Profile {
        let rod = Arc::clone(self);
        let breaks = self.breaks.clone();
        Profile::custom(move |s| rod.curvature(s), breaks)
    }
}

/// The families of [`mechanics_family`], in documentation order.
pub const MECHANICS_SHAPES: [&str; 5] = [
    "rod-tip-force",
    "rod-distributed",
    "rod-opposing",
    "rod-friction",
    "rod-stiff-proximal",
];

/// Why a mechanics family could not be made.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MechanicsShapeError {
    /// No family has this name.
    Unknown(String),
    /// The length is not finite and positive, or no frames (or more than
    /// [`crate::MAX_STEPS`]) were asked for.
    BadInput,
    /// A rod could not be solved.
    Rod(RodError),
}

impl fmt::Display for MechanicsShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unknown(name) => write!(
                f,
                "unknown mechanics family `{name}`; the families are {}",
                MECHANICS_SHAPES.join(", ")
            ),
            Self::BadInput => write!(
                f,
                "a mechanics family needs a finite positive length and 1 to {} frames",
                crate::MAX_STEPS
            ),
            Self::Rod(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for MechanicsShapeError {}

/// The rod of frame `i` of `steps` of the family `name` (EI normalised to 1 N·mm² at the
/// nominal stiffness, so loads read as load over EI):
///
/// | name | loads (F̂ = F/EI, q̂ = q/EI) |
/// | --- | --- |
/// | `rod-tip-force` | uniform cable moment + a lateral tip force F̂L² = −0.8 (toward −x) |
/// | `rod-distributed` | uniform cable moment + a uniform lateral load over the middle third, q̂·(L/3)·L² = −1.2 |
/// | `rod-opposing` | uniform cable moment + F̂L² = +1.5 at 0.3L and −1.5 at 0.7L |
/// | `rod-friction` | a cable moment decaying toward the base, e^{−1.2(1 − s/L)}, + F̂L² = −0.8 at 0.5L |
/// | `rod-stiff-proximal` | EI × 1.6 on [0, L/2), uniform cable moment + F̂L² = −0.8 at 0.9L |
///
/// The cable's free tip angle M·L/EI sweeps −90° … +90° over the frames (one frame: 0°).
pub fn mechanics_rod(
    name: &str,
    i: usize,
    steps: usize,
    length_mm: f64,
) -> Result<RodSpec, MechanicsShapeError> {
    if !MECHANICS_SHAPES.contains(&name) {
        return Err(MechanicsShapeError::Unknown(name.to_owned()));
    }
    if !(length_mm > 0.0 && length_mm.is_finite() && (1..=crate::MAX_STEPS).contains(&steps)) {
        return Err(MechanicsShapeError::BadInput);
    }
    let l = length_mm;
    let angle = if steps <= 1 {
        0.0
    } else {
        -FRAC_PI_2 + std::f64::consts::PI * i as f64 / (steps - 1) as f64
    };
    let mut spec = RodSpec::normalised(l, angle / l);
    let point = |at: f64, f: f64| Load::Point {
        arc_mm: at * l,
        force_n: [f / (l * l), 0.0],
    };
    match name {
        "rod-tip-force" => spec.loads.push(point(1.0, -0.8)),
        "rod-distributed" => spec.loads.push(Load::Distributed {
            from_mm: l / 3.0,
            to_mm: 2.0 * l / 3.0,
            force_n_per_mm: [-1.2 * 3.0 / (l * l * l), 0.0],
        }),
        "rod-opposing" => {
            spec.loads.push(point(0.3, 1.5));
            spec.loads.push(point(0.7, -1.5));
        }
        "rod-friction" => {
            spec.cable_decay_per_mm = 1.2 / l;
            spec.loads.push(point(0.5, -0.8));
        }
        _ => {
            spec.stiffness = vec![(0.0, 1.6), (0.5 * l, 1.0)];
            spec.loads.push(point(0.9, -0.8));
        }
    }
    Ok(spec)
}

/// `steps` profiles of the mechanics family `name` ([`mechanics_rod`]).
pub fn mechanics_family(
    name: &str,
    steps: usize,
    length_mm: f64,
) -> Result<Vec<Profile>, MechanicsShapeError> {
    (0..steps)
        .map(|i| {
            let spec = mechanics_rod(name, i, steps, length_mm)?;
            let rod = LoadedRod::solve(spec).map_err(MechanicsShapeError::Rod)?;
            Ok(Arc::new(rod).profile())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rod::ContactRod;

    fn rel(got: f64, want: f64) -> f64 {
        ((got - want) / want).abs()
    }

    #[test]
    fn a_pure_moment_bends_a_circular_arc_and_steps_at_a_stiffness_break() {
        let (l, k) = (35.0, 0.03);
        let rod = LoadedRod::solve(RodSpec::normalised(l, k)).expect("solves");
        for s in [0.0, 7.3, 20.0, 35.0] {
            let [t, x, y, m] = rod.state(s);
            assert!((t - k * s).abs() < 1e-13);
            assert!((x - (1.0 - (k * s).cos()) / k).abs() < 1e-12);
            assert!((y - (k * s).sin() / k).abs() < 1e-12);
            assert!(m.abs() < 1e-15);
            assert!((rod.curvature(s) - k).abs() < 1e-15);
        }
        // EI 2 on the proximal 10 mm: κ = M/EI piecewise, θ(L) = M(10/2 + 25/1).
        let mut spec = RodSpec::normalised(l, k);
        spec.stiffness = vec![(0.0, 2.0), (10.0, 1.0)];
        let rod = LoadedRod::solve(spec).expect("solves");
        assert!((rod.curvature(5.0) - k / 2.0).abs() < 1e-15);
        assert!((rod.curvature(15.0) - k).abs() < 1e-15);
        assert!((rod.state(l)[0] - k * (5.0 + 25.0)).abs() < 1e-13);
    }

    #[test]
    fn a_decaying_cable_moment_gives_its_own_curvature() {
        // No dead load: κ = m_c/EI exactly, θ(L) = M(1 − e^{−cL})/c.
        let (l, m, c) = (35.0, 0.02, 0.04);
        let mut spec = RodSpec::normalised(l, m);
        spec.cable_decay_per_mm = c;
        let rod = LoadedRod::solve(spec).expect("solves");
        for s in [0.0, 12.0, 35.0] {
            assert!(rel(rod.curvature(s), m * (-c * (l - s)).exp()) < 1e-12);
        }
        assert!(rel(rod.state(l)[0], m * (1.0 - (-c * l).exp()) / c) < 1e-12);
    }

    #[test]
    fn small_loads_follow_euler_bernoulli() {
        // Cantilever, EI = 1: tip force F: δ = FL³/3, tip angle FL²/2, κ(0) = FL;
        // uniform load q: δ = qL⁴/8, tip angle qL³/6. Non-linear terms are O((FL²)²).
        let l = 35.0;
        let f = 1e-5 / (l * l);
        let mut spec = RodSpec::normalised(l, 0.0);
        spec.loads.push(Load::Point {
            arc_mm: l,
            force_n: [f, 0.0],
        });
        let rod = LoadedRod::solve(spec).expect("solves");
        let [t, x, _, _] = rod.state(l);
        assert!(rel(x, f * l.powi(3) / 3.0) < 1e-8, "{x}");
        assert!(rel(t, f * l * l / 2.0) < 1e-8);
        assert!(rel(rod.curvature(0.0), f * l) < 1e-8);
        // A point force at a: κ(s) = F(a − s) before it, 0 after.
        let a = 20.0;
        let mut spec = RodSpec::normalised(l, 0.0);
        spec.loads.push(Load::Point {
            arc_mm: a,
            force_n: [f, 0.0],
        });
        let rod = LoadedRod::solve(spec).expect("solves");
        assert!(rel(rod.curvature(5.0), f * (a - 5.0)) < 1e-8);
        assert!(rod.curvature(25.0).abs() < 1e-20);
        let q = 1e-5 / l.powi(3);
        let mut spec = RodSpec::normalised(l, 0.0);
        spec.loads.push(Load::Distributed {
            from_mm: 0.0,
            to_mm: l,
            force_n_per_mm: [q, 0.0],
        });
        let rod = LoadedRod::solve(spec).expect("solves");
        let [t, x, _, _] = rod.state(l);
        assert!(rel(x, q * l.powi(4) / 8.0) < 1e-8, "{x}");
        assert!(rel(t, q * l.powi(3) / 6.0) < 1e-8);
    }

    /// The elastica of a cantilever under a tip force F_x fixed in space (f = F/EI): from
    /// EI·θ'' = −F cos θ and θ'(L) = 0, θ'² = 2f(sin θ_L − sin θ). Hence, exactly,
    /// κ(0) = √(2f sin θ_L) and y(L) = ∫ cos θ dθ/θ' = √(2 sin θ_L / f); and
    /// L = ∫_0^{θ_L} dθ/√(2f(sin θ_L − sin θ)), x(L) = ∫ sin θ dθ/√(…), evaluated here by
    /// the substitution θ = θ_L(1 − u²), which removes the end singularity, and Simpson's
    /// rule.
    #[test]
    fn large_tip_force_matches_the_elastica() {
        let l = 35.0;
        for load in [0.5, 2.0, 5.0] {
            let f = load / (l * l);
            let mut spec = RodSpec::normalised(l, 0.0);
            spec.loads.push(Load::Point {
                arc_mm: l,
                force_n: [f, 0.0],
            });
            let rod = LoadedRod::solve(spec).expect("solves");
            let [tl, xl, yl, _] = rod.state(l);
            assert!(rel(rod.curvature(0.0), (2.0 * f * tl.sin()).sqrt()) < 1e-9);
            assert!(rel(yl, (2.0 * tl.sin() / f).sqrt()) < 1e-9, "{yl}");
            // θ = θ_L(1 − u²), dθ = −2θ_L u du: integrand 2θ_L u g(θ)/√(2f(sin θ_L − sin θ)).
            let integrate = |g: &dyn Fn(f64) -> f64| {
                let n = 4000;
                let h = 1.0 / n as f64;
                let w = |u: f64| {
                    if u == 0.0 {
                        // The limit: 2θ_L u/√(2f cos θ_L θ_L u²) = 2θ_L/√(2f θ_L cos θ_L).
                        g(tl) * 2.0 * tl / (2.0 * f * tl * tl.cos()).sqrt()
                    } else {
                        let th = tl * (1.0 - u * u);
                        g(th) * 2.0 * tl * u / (2.0 * f * (tl.sin() - th.sin())).sqrt()
                    }
                };
                let mut sum = w(0.0) + w(1.0);
                for k in 1..n {
                    sum += w(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
                }
                sum * h / 3.0
            };
            assert!(rel(integrate(&|_| 1.0), l) < 1e-9, "length for {load}");
            assert!(rel(integrate(&f64::sin), xl) < 1e-9, "x(L) for {load}");
        }
    }

    #[test]
    fn a_point_force_at_the_contact_rods_force_gives_the_contact_rod() {
        // Second method: the contact rod's solved force, applied as a dead load along −x
        // (at the contact the rod's tangent carries the force whatever its direction, and
        // the contact rod's force is along −x), must reproduce its curvature.
        let (l, a) = (35.0, 20.0);
        let m = FRAC_PI_2 / l;
        let contact = ContactRod::solve(l, a, m).expect("solves");
        let mut spec = RodSpec::normalised(l, m);
        spec.loads.push(Load::Point {
            arc_mm: a,
            force_n: [-contact.force_per_mm2(), 0.0],
        });
        let rod = LoadedRod::solve(spec).expect("solves");
        for s in [0.0, 5.0, 12.5, 19.9, 25.0, 35.0] {
            assert!(
                (rod.curvature(s) - contact.curvature(s)).abs() < 1e-10,
                "κ({s}): {} vs {}",
                rod.curvature(s),
                contact.curvature(s)
            );
        }
        assert!(rod.state(a)[1].abs() < 1e-10);
    }

    #[test]
    fn families_solve_and_bad_input_is_refused() {
        for name in MECHANICS_SHAPES {
            let profiles = mechanics_family(name, 3, 35.0).expect(name);
            assert_eq!(profiles.len(), 3);
            assert!(profiles.iter().all(|p| p.curvature(17.0).is_finite()));
        }
        assert!(matches!(
            mechanics_family("nope", 3, 35.0),
            Err(MechanicsShapeError::Unknown(_))
        ));
        let mut spec = RodSpec::normalised(35.0, 0.01);
        spec.stiffness = vec![(0.0, -1.0)];
        assert_eq!(LoadedRod::solve(spec), Err(RodError::BadInput));
    }
}
