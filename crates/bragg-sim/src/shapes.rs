//! Named families of curvature profiles, `steps` frames each.
//!
//! L is the flexible length; "a sweep from u to v" means `steps` values evenly spaced with
//! both ends included (a single step takes the midpoint).
//!
//! | name | κ_cm(s') | swept |
//! | --- | --- | --- |
//! | `constant` | θ_tip/L | θ_tip from −90° to +90° |
//! | `linear` | 2κ̄(1 − s'/L), κ̄ = θ_tip/L | θ_tip from −90° to +90° |
//! | `s-curve` | a·cos(πs'/L) | a from −π/(2L) to +π/(2L) |
//! | `obstacle-proximal`, `-middle`, `-distal` | 0 on [5, 15), [15, 25), [25, 35) mm × L/35; a elsewhere | a from −π/(2L) to +π/(2L) |
//! | `bend-straighten` | θ_tip/L | θ_tip 0 → 90° → 0 in equal steps (odd `steps` reach 90°) |
//! | `contact-proximal`, `-middle`, `-distal` | Kirchhoff rod, tip moment, point obstacle at 10, 20, 30 mm × L/35 ([`ContactRod`]) | free tip angle M·L/EI from −90° to +90° |
//! | `random-smooth` | Σ_{m=0}^{3} (a_m cos(mπs'/L) + b_m sin(mπs'/L)), seeded | max |κ| between ¼ and 1 of the bound |
//!
//! `random-smooth` draws a_m, b_m ~ N(0, 1)/(1 + m) from ChaCha8 (seeded, stream
//! [`SHAPE_STREAM`]) and scales them so that Σ|a_m| + Σ|b_m| — a bound on |κ| — equals a
//! uniform fraction in [¼, 1] of the curvature bound (by default π/(2L), 90° over L; the
//! CLI also caps it at the truth sensor's strain limit, [`crate::strain_bound`]).

use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::profile::Profile;
use crate::rod::{ContactRod, RodError};

/// The ChaCha8 stream of `random-smooth` shapes (noise uses other streams of the seed).
pub const SHAPE_STREAM: u64 = 0;

/// The names of the shape families, in documentation order.
pub const SHAPES: [&str; 11] = [
    "constant",
    "linear",
    "s-curve",
    "obstacle-proximal",
    "obstacle-middle",
    "obstacle-distal",
    "bend-straighten",
    "contact-proximal",
    "contact-middle",
    "contact-distal",
    "random-smooth",
];

/// Why a family could not be made.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ShapeError {
    /// No family has this name.
    Unknown(UnknownShape),
    /// The flexible length is not a finite positive number, or the curvature bound not a
    /// finite non-negative one.
    BadLength,
    /// A contact rod could not be solved.
    Rod(RodError),
}

/// A shape name that is not one of [`SHAPES`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownShape {
    /// The name asked for.
    pub name: String,
}

impl fmt::Display for UnknownShape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown shape `{}`; the shapes are {}",
            self.name,
            SHAPES.join(", ")
        )
    }
}

impl std::error::Error for UnknownShape {}

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShapeError::Unknown(e) => e.fmt(f),
            ShapeError::BadLength => write!(
                f,
                "the flexible length must be a finite positive number and the curvature bound finite and non-negative"
            ),
            ShapeError::Rod(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ShapeError {}

impl From<UnknownShape> for ShapeError {
    fn from(e: UnknownShape) -> Self {
        ShapeError::Unknown(e)
    }
}

/// The value i of `steps` evenly spaced from `lo` to `hi`, ends included (one step: the
/// midpoint).
fn sweep(lo: f64, hi: f64, i: usize, steps: usize) -> f64 {
    if steps <= 1 {
        0.5 * (lo + hi)
    } else {
        let t = i as f64 / (steps - 1) as f64;
        lo + (hi - lo) * t
    }
}

/// `steps` profiles of the family `name` for a flexible length of `length_mm`; `seed`
/// drives `random-smooth` (bounded by π/(2L)). See the module table for the definitions.
pub fn family(
    name: &str,
    steps: usize,
    length_mm: f64,
    seed: u64,
) -> Result<Vec<Profile>, ShapeError> {
    family_with(name, steps, length_mm, seed, FRAC_PI_2 / length_mm)
}

/// [`family`] with the bound on |κ| of `random-smooth` given (1/mm); the other families
/// ignore it.
pub fn family_with(
    name: &str,
    steps: usize,
    length_mm: f64,
    seed: u64,
    random_bound_per_mm: f64,
) -> Result<Vec<Profile>, ShapeError> {
    let unknown = || {
        ShapeError::Unknown(UnknownShape {
            name: name.to_owned(),
        })
    };
    if !SHAPES.contains(&name) {
        return Err(unknown());
    }
    let length = length_mm;
    let finite_length = length > 0.0 && length.is_finite();
    let finite_bound = random_bound_per_mm >= 0.0 && random_bound_per_mm.is_finite();
    if !(finite_length && finite_bound) {
        return Err(ShapeError::BadLength);
    }
    let scale = length / 35.0;
    let amplitude = FRAC_PI_2 / length;
    let tip_angle = |i| sweep(-FRAC_PI_2, FRAC_PI_2, i, steps);
    let a = |i| sweep(-amplitude, amplitude, i, steps);
    let obstacle = |lo: f64, hi: f64| -> Vec<Profile> {
        (0..steps)
            .map(|i| Profile::Steps {
                breaks: vec![lo * scale, hi * scale],
                values: vec![a(i), 0.0, a(i)],
            })
            .collect()
    };
    let contact = |at: f64| -> Result<Vec<Profile>, ShapeError> {
        (0..steps)
            .map(|i| {
                ContactRod::solve(length, at * scale, tip_angle(i) / length)
                    .map(|rod| Profile::Rod(Arc::new(rod)))
                    .map_err(ShapeError::Rod)
            })
            .collect()
    };
    Ok(match name {
        "constant" => (0..steps)
            .map(|i| Profile::Constant(tip_angle(i) / length))
            .collect(),
        "linear" => (0..steps)
            .map(|i| {
                let mean = tip_angle(i) / length;
                Profile::Linear {
                    base_per_mm: 2.0 * mean,
                    slope_per_mm2: -2.0 * mean / length,
                }
            })
            .collect(),
        "s-curve" => (0..steps)
            .map(|i| Profile::Fourier {
                length_mm: length,
                cos: vec![0.0, a(i)],
                sin: vec![0.0, 0.0],
            })
            .collect(),
        "obstacle-proximal" => obstacle(5.0, 15.0),
        "obstacle-middle" => obstacle(15.0, 25.0),
        "obstacle-distal" => obstacle(25.0, 35.0),
        "bend-straighten" => (0..steps)
            .map(|i| {
                // A triangle 0 → 1 → 0 over the frames.
                let t = if steps <= 1 {
                    1.0
                } else {
                    1.0 - (2.0 * i as f64 / (steps - 1) as f64 - 1.0).abs()
                };
                Profile::Constant(FRAC_PI_2 * t / length)
            })
            .collect(),
        "contact-proximal" => contact(10.0)?,
        "contact-middle" => contact(20.0)?,
        "contact-distal" => contact(30.0)?,
        "random-smooth" => random_smooth(steps, length, seed, random_bound_per_mm),
        _ => return Err(unknown()),
    })
}

/// Seeded smooth random profiles (see the module documentation).
fn random_smooth(steps: usize, length: f64, seed: u64, bound: f64) -> Vec<Profile> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SHAPE_STREAM);
    const MODES: usize = 4;
    (0..steps)
        .map(|_| {
            let mut cos = vec![0.0; MODES];
            let mut sin = vec![0.0; MODES];
            for m in 0..MODES {
                let weight = 1.0 / (1.0 + m as f64);
                let c: f64 = StandardNormal.sample(&mut rng);
                cos[m] = c * weight;
                if m > 0 {
                    let s: f64 = StandardNormal.sample(&mut rng);
                    sin[m] = s * weight;
                }
            }
            let fraction: f64 = rng.random_range(0.25..=1.0);
            let total: f64 = cos.iter().chain(&sin).map(|c| c.abs()).sum();
            let factor = if total > 0.0 {
                fraction * bound / total
            } else {
                0.0
            };
            for c in cos.iter_mut().chain(sin.iter_mut()) {
                *c *= factor;
            }
            Profile::Fourier {
                length_mm: length,
                cos,
                sin,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_makes_its_frames() {
        for name in SHAPES {
            let frames = family(name, 7, 35.0, 3).expect(name);
            assert_eq!(frames.len(), 7, "{name}");
        }
        assert_eq!(
            family("spiral", 3, 35.0, 0).expect_err("unknown"),
            ShapeError::Unknown(UnknownShape {
                name: "spiral".into()
            })
        );
    }

    #[test]
    fn sweeps_hit_their_ends() {
        let l = 35.0;
        let c = family("constant", 5, l, 0).expect("constant");
        assert_eq!(c[0].curvature(3.0), -FRAC_PI_2 / l);
        assert_eq!(c[2].curvature(3.0), 0.0);
        assert_eq!(c[4].curvature(3.0), FRAC_PI_2 / l);
        let lin = family("linear", 5, l, 0).expect("linear");
        assert!((lin[4].turning(0.0, l) - FRAC_PI_2).abs() < 1e-14);
        assert_eq!(lin[4].curvature(l), 0.0);
        let s = family("s-curve", 3, l, 0).expect("s");
        assert!((s[2].curvature(0.0) - FRAC_PI_2 / l).abs() < 1e-16);
        assert!(s[2].curvature(l / 2.0).abs() < 1e-17);
        let b = family("bend-straighten", 5, l, 0).expect("bs");
        let angles: Vec<f64> = b.iter().map(|p| p.curvature(0.0) * l).collect();
        assert_eq!(
            angles,
            [0.0, FRAC_PI_2 / 2.0, FRAC_PI_2, FRAC_PI_2 / 2.0, 0.0]
        );
    }

    #[test]
    fn obstacle_bounds_scale_with_length() {
        let o = family("obstacle-middle", 2, 70.0, 0).expect("o");
        assert_eq!(o[1].curvature(29.99), FRAC_PI_2 / 70.0);
        assert_eq!(o[1].curvature(30.0), 0.0);
        assert_eq!(o[1].curvature(49.99), 0.0);
        assert_eq!(o[1].curvature(50.0), FRAC_PI_2 / 70.0);
    }

    #[test]
    fn contact_is_free_on_the_negative_side() {
        let frames = family("contact-middle", 5, 35.0, 0).expect("contact");
        let rods: Vec<&ContactRod> = frames
            .iter()
            .map(|p| match p {
                Profile::Rod(rod) => rod.as_ref(),
                other => panic!("{other:?}"),
            })
            .collect();
        assert!(!rods[0].in_contact() && !rods[1].in_contact() && !rods[2].in_contact());
        assert!(rods[3].in_contact() && rods[4].in_contact());
        assert_eq!(rods[0].curvature(1.0), -FRAC_PI_2 / 35.0);
    }

    #[test]
    fn random_smooth_is_seeded_and_bounded() {
        let bound = 0.02;
        let a = family_with("random-smooth", 20, 35.0, 42, bound).expect("a");
        let b = family_with("random-smooth", 20, 35.0, 42, bound).expect("b");
        let c = family_with("random-smooth", 20, 35.0, 43, bound).expect("c");
        let sample = |p: &Profile| {
            (0..=70)
                .map(|i| p.curvature(i as f64 * 0.5))
                .collect::<Vec<_>>()
        };
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(sample(p), sample(q));
        }
        assert_ne!(sample(&a[0]), sample(&c[0]));
        let mut largest: f64 = 0.0;
        for p in &a {
            for k in sample(p) {
                assert!(k.abs() <= bound * (1.0 + 1e-12));
                largest = largest.max(k.abs());
            }
        }
        assert!(largest > 0.25 * bound, "{largest}");
    }
}
