//! A planar Kirchhoff rod against a point obstacle: the `contact-*` shape families.
//!
//! The rod (uniform bending stiffness EI, inextensible, unshearable) is clamped at s' = 0
//! along +y in the manipulator frame and loaded by a tip moment M (the cable). A lateral
//! point obstacle on the +x side (the positive bending side) holds the rod at x = 0 at arc
//! s_c while it pushes, with a force P ≥ 0 along −x. Only loads over EI matter, so the rod
//! is described by M̂ = M/EI (1/mm) and P̂ = P/EI (1/mm²).
//!
//! Equilibrium: beyond the contact the internal moment is the tip moment, κ = M̂. Before
//! it, the moment about a point of the rod changes by the lever of the contact force,
//! dκ/ds = P̂·cos θ = P̂·dy/ds, so κ(s) = κ₀ + P̂·y(s) (with θ from +y toward +x, a push
//! toward −x bends the proximal part toward −x). With θ' = κ, x' = sin θ, y' = cos θ from
//! θ = x = y = 0, the unknowns (κ₀, P̂) are fixed by shooting: κ(s_c) = M̂ (the moment at
//! the tip equals the applied one) and x(s_c) = 0. The curvature is continuous with a slope
//! kink at the contact.
//!
//! The contact is active when the free rod (P = 0, a circular arc of curvature M̂) would
//! reach x > 0 at s_c — for 0 < M̂·s_c < 2π — and otherwise the rod bends freely.
//!
//! The shooting integrates the state and its sensitivities to (κ₀, P̂) by the classical
//! Runge–Kutta method on a fine grid (at most [`STEP_MM`]) and solves the two conditions by
//! Newton's method with the exact Jacobian of the integrated map, starting from linear beam
//! theory (κ₀ = −M̂/2, P̂ = 3M̂/(2s_c)) and falling back to continuation in the load.

use std::fmt;

/// Largest Runge–Kutta step, mm.
pub const STEP_MM: f64 = 0.02;

/// A solved rod.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRod {
    length_mm: f64,
    contact_arc_mm: f64,
    tip_curvature: f64,
    base_curvature: f64,
    force: f64,
    in_contact: bool,
    /// Runge–Kutta step on [0, table_end].
    step: f64,
    /// End of the tabulated span: s_c, or L when the obstacle is off the rod.
    table_end: f64,
    /// (θ, x, y) at i·step.
    states: Vec<[f64; 3]>,
}

/// Why a rod could not be solved.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RodError {
    /// A length, arc or load is not a finite number, or the length is not positive.
    BadInput,
    /// Newton's method did not converge (the load is beyond what the shooting can follow).
    NoConvergence {
        /// M̂ = M/EI, 1/mm.
        tip_curvature_per_mm: f64,
        /// s_c, mm.
        contact_arc_mm: f64,
    },
}

impl fmt::Display for RodError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RodError::BadInput => write!(
                f,
                "rod: the length must be positive and the loads and contact arc finite"
            ),
            RodError::NoConvergence {
                tip_curvature_per_mm,
                contact_arc_mm,
            } => write!(
                f,
                "rod: the contact at s' = {contact_arc_mm} mm under M/EI = {tip_curvature_per_mm} 1/mm did not converge"
            ),
        }
    }
}

impl std::error::Error for RodError {}

/// The right-hand side of the shooting system: state (θ, x, y) and its sensitivities to
/// κ₀ and P̂.
fn rhs(z: &[f64; 9], base: f64, force: f64) -> [f64; 9] {
    let (s, c) = z[0].sin_cos();
    [
        base + force * z[2],
        s,
        c,
        1.0 + force * z[5],
        c * z[3],
        -s * z[3],
        z[2] + force * z[8],
        c * z[6],
        -s * z[6],
    ]
}

fn rk4_step(z: &[f64; 9], h: f64, base: f64, force: f64) -> [f64; 9] {
    let add = |a: &[f64; 9], k: &[f64; 9], t: f64| -> [f64; 9] {
        let mut out = *a;
        for (o, k) in out.iter_mut().zip(k) {
            *o += t * k;
        }
        out
    };
    let k1 = rhs(z, base, force);
    let k2 = rhs(&add(z, &k1, 0.5 * h), base, force);
    let k3 = rhs(&add(z, &k2, 0.5 * h), base, force);
    let k4 = rhs(&add(z, &k3, h), base, force);
    let mut out = *z;
    for i in 0..9 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// One Runge–Kutta step of the state alone.
fn rk4_state(z: [f64; 3], h: f64, base: f64, force: f64) -> [f64; 3] {
    let f = |z: [f64; 3]| {
        let (s, c) = z[0].sin_cos();
        [base + force * z[2], s, c]
    };
    let add =
        |a: [f64; 3], k: [f64; 3], t: f64| [a[0] + t * k[0], a[1] + t * k[1], a[2] + t * k[2]];
    let k1 = f(z);
    let k2 = f(add(z, k1, 0.5 * h));
    let k3 = f(add(z, k2, 0.5 * h));
    let k4 = f(add(z, k3, h));
    let mut out = z;
    for i in 0..3 {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// Integrate from the clamp to `end` in `steps` steps; the end state with sensitivities.
fn shoot(base: f64, force: f64, end: f64, steps: usize) -> [f64; 9] {
    let h = end / steps as f64;
    let mut z = [0.0; 9];
    for _ in 0..steps {
        z = rk4_step(&z, h, base, force);
    }
    z
}

/// Newton's method for (κ₀, P̂) from `guess`; `None` when it does not converge.
fn newton(tip: f64, end: f64, steps: usize, guess: (f64, f64)) -> Option<(f64, f64)> {
    let (mut base, mut force) = guess;
    let scale = tip.abs().max(1e-300);
    for _ in 0..60 {
        let z = shoot(base, force, end, steps);
        let r1 = base + force * z[2] - tip;
        let r2 = z[1];
        if !(r1.is_finite() && r2.is_finite()) {
            return None;
        }
        // Jacobian of (r1, r2) in (κ₀, P̂).
        let j11 = 1.0 + force * z[5];
        let j12 = z[2] + force * z[8];
        let (j21, j22) = (z[4], z[7]);
        let det = j11 * j22 - j12 * j21;
        if !(det.is_finite() && det != 0.0) {
            return None;
        }
        let d_base = (r1 * j22 - r2 * j12) / det;
        let d_force = (j11 * r2 - j21 * r1) / det;
        base -= d_base;
        force -= d_force;
        // Quadratic convergence: once a step is this small the next is at round-off.
        if d_base.abs() <= 1e-13 * scale && (d_force * end).abs() <= 1e-13 * scale {
            return Some((base, force));
        }
    }
    None
}

impl ContactRod {
    /// Solve the rod of flexible length `length_mm` with the obstacle at arc
    /// `contact_arc_mm` under the tip load M/EI = `tip_curvature_per_mm`. An obstacle off
    /// the rod (s_c ≤ 0 or s_c > L) never touches it.
    pub fn solve(
        length_mm: f64,
        contact_arc_mm: f64,
        tip_curvature_per_mm: f64,
    ) -> Result<ContactRod, RodError> {
        let tip = tip_curvature_per_mm;
        if !(length_mm > 0.0
            && length_mm.is_finite()
            && contact_arc_mm.is_finite()
            && tip.is_finite())
        {
            return Err(RodError::BadInput);
        }
        let on_rod = contact_arc_mm > 0.0 && contact_arc_mm <= length_mm;
        let table_end = if on_rod { contact_arc_mm } else { length_mm };
        let steps = ((table_end / STEP_MM).ceil() as usize).max(8);
        // Where the free arc would be at the obstacle: (1 − cos M̂s_c)/M̂ = s_c·sin(u)·sinc(u), u = M̂s_c/2.
        let u = 0.5 * tip * contact_arc_mm;
        let free_x = contact_arc_mm * u.sin() * sinc(u);
        let (mut base, mut force, mut in_contact) = (tip, 0.0, false);
        if on_rod && free_x > 0.0 {
            let end = contact_arc_mm;
            let linear = (-0.5 * tip, 1.5 * tip / end);
            let mut solved = newton(tip, end, steps, linear);
            // Continuation in the load when the linear guess is too far off.
            let mut increments = 4;
            while solved.is_none() && increments <= 256 {
                let mut current = Some((0.0, 0.0));
                for i in 1..=increments {
                    let load = tip * i as f64 / increments as f64;
                    current = current.and_then(|g| newton(load, end, steps, g));
                }
                solved = current;
                increments *= 4;
            }
            let Some((b, p)) = solved else {
                return Err(RodError::NoConvergence {
                    tip_curvature_per_mm: tip,
                    contact_arc_mm,
                });
            };
            // The obstacle can only push.
            if p >= 0.0 {
                (base, force, in_contact) = (b, p, true);
            }
        }
        let step = table_end / steps as f64;
        let mut states = Vec::with_capacity(steps + 1);
        let mut z = [0.0; 3];
        states.push(z);
        for _ in 0..steps {
            z = rk4_state(z, step, base, force);
            states.push(z);
        }
        Ok(ContactRod {
            length_mm,
            contact_arc_mm,
            tip_curvature: tip,
            base_curvature: base,
            force,
            in_contact,
            step,
            table_end,
            states,
        })
    }

    /// Flexible length L, mm.
    pub fn length_mm(&self) -> f64 {
        self.length_mm
    }

    /// Arc s_c of the obstacle, mm.
    pub fn contact_arc_mm(&self) -> f64 {
        self.contact_arc_mm
    }

    /// Tip load M/EI, 1/mm (the curvature beyond the contact).
    pub fn tip_curvature_per_mm(&self) -> f64 {
        self.tip_curvature
    }

    /// Curvature at the clamp κ₀, 1/mm.
    pub fn base_curvature_per_mm(&self) -> f64 {
        self.base_curvature
    }

    /// Contact force over EI, P/EI in 1/mm² (≥ 0, pushing toward −x; 0 without contact).
    pub fn force_per_mm2(&self) -> f64 {
        self.force
    }

    /// Is the obstacle touching (and pushing)?
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// (θ, x, y) at arc `s` ∈ [0, L] from the integrated equilibrium (not from a quadrature
    /// of the curvature): Runge–Kutta up to s_c, the exact arc of curvature M/EI beyond.
    pub fn state(&self, s: f64) -> [f64; 3] {
        let s = s.clamp(0.0, self.length_mm);
        if s <= self.table_end {
            let n = self.states.len() - 1;
            let i = ((s / self.step).floor() as usize).min(n.saturating_sub(1));
            let h = s - i as f64 * self.step;
            rk4_state(self.states[i], h, self.base_curvature, self.force)
        } else {
            let end = self.states[self.states.len() - 1];
            let t = s - self.table_end;
            let half = 0.5 * self.tip_curvature * t;
            let chord = t * sinc(half);
            let mid = end[0] + half;
            [
                end[0] + 2.0 * half,
                end[1] + chord * mid.sin(),
                end[2] + chord * mid.cos(),
            ]
        }
    }

    /// Curvature κ(s), 1/mm: κ₀ + P̂·y(s) before the contact, M/EI from it on.
    pub fn curvature(&self, s: f64) -> f64 {
        if !self.in_contact || s >= self.contact_arc_mm {
            return self.tip_curvature;
        }
        let y = self.state(s)[2];
        self.base_curvature + self.force * y
    }
}

/// sin(u)/u, 1 at 0.
fn sinc(u: f64) -> f64 {
    if u.abs() < 1e-4 {
        1.0 - u * u / 6.0
    } else {
        u.sin() / u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_contact_is_the_closed_form_arc() {
        // M < 0: the rod bends away from the obstacle; constant curvature M/EI.
        let k = -std::f64::consts::FRAC_PI_2 / 35.0;
        let rod = ContactRod::solve(35.0, 20.0, k).expect("solves");
        assert!(!rod.in_contact());
        for &s in &[0.0, 3.3, 12.0, 19.99, 20.0, 27.5, 35.0] {
            let [theta, x, y] = rod.state(s);
            assert!((theta - k * s).abs() < 1e-13, "θ({s})");
            assert!(
                (x - (1.0 - (k * s).cos()) / k).abs() < 1e-12,
                "x({s}) = {x}"
            );
            assert!((y - (k * s).sin() / k).abs() < 1e-12, "y({s}) = {y}");
            assert_eq!(rod.curvature(s), k);
        }
    }

    #[test]
    fn small_loads_follow_linear_beam_theory() {
        // Cantilever with tip moment M and a point force P at a, held at x(a) = 0:
        // EI x'' = M − P(a − s) for s < a, M beyond, so x(a) = M a²/2 − P a³/3 = 0 gives
        // P = 3M/(2a), κ(0) = M − P a = −M/2, tip angle M L − P a²/2 = M (L − 3a/4).
        let (length, a) = (35.0, 20.0);
        let m = 1e-4 / length; // a free tip angle of 10⁻⁴ rad
        let rod = ContactRod::solve(length, a, m).expect("solves");
        assert!(rod.in_contact());
        let rel = |got: f64, want: f64| ((got - want) / want).abs();
        // Non-linear corrections are O((M a)²) ≈ 3·10⁻⁹.
        assert!(
            rel(rod.force_per_mm2(), 1.5 * m / a) < 1e-6,
            "{}",
            rod.force_per_mm2()
        );
        assert!(rel(rod.base_curvature_per_mm(), -0.5 * m) < 1e-6);
        let [tip_angle, _, _] = rod.state(length);
        assert!(
            rel(tip_angle, m * (length - 0.75 * a)) < 1e-6,
            "{tip_angle}"
        );
        // Deflection midway: x(s) = κ₀ s²/2 + P s³/6.
        let s = 0.5 * a;
        let want = -0.5 * m * s * s / 2.0 + 1.5 * m / a * s.powi(3) / 6.0;
        assert!(
            rel(rod.state(s)[1], want) < 1e-6,
            "{} vs {want}",
            rod.state(s)[1]
        );
        assert!(rod.state(a)[1].abs() < 1e-15);
    }

    #[test]
    fn large_contact_satisfies_both_conditions_and_kinks() {
        for a in [10.0, 20.0, 30.0] {
            let m = std::f64::consts::FRAC_PI_2 / 35.0;
            let rod = ContactRod::solve(35.0, a, m).expect("solves");
            assert!(rod.in_contact());
            assert!(rod.force_per_mm2() > 0.0);
            assert!(
                rod.state(a)[1].abs() < 1e-13,
                "x(s_c) = {}",
                rod.state(a)[1]
            );
            // Continuous curvature at the contact, with a slope kink P̂·cos θ(s_c).
            let below = rod.curvature(a - 1e-9);
            assert!((below - m).abs() < 1e-10, "{below} vs {m}");
            let h = 1e-4;
            let slope_below = (rod.curvature(a - h) - rod.curvature(a - 2.0 * h)) / h;
            let theta_c = rod.state(a)[0];
            assert!((slope_below - rod.force_per_mm2() * theta_c.cos()).abs() < 1e-6);
            assert_eq!(rod.curvature(a + h), m);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(ContactRod::solve(0.0, 1.0, 0.1), Err(RodError::BadInput));
        assert_eq!(
            ContactRod::solve(35.0, f64::NAN, 0.1),
            Err(RodError::BadInput)
        );
    }
}
