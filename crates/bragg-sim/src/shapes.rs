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
//! **Spatial families** ([`spatial_family`], [`SPATIAL_SHAPES`]; each frame labelled): the
//! curvature vector κ(s') = (κ₁, κ₂) in the Bishop frame ([`SpatialProfile`]), with
//! κ̄ = π/(2L) (90° of turning over L) and u(ψ) = (cos ψ, sin ψ):
//!
//! | name | κ(s') | swept |
//! | --- | --- | --- |
//! | `bend-direction` | κ̄·u(ψ) | ψ = 360°·i/steps, i = 0 … steps − 1 |
//! | `bend-twisting` | 2κ̄(1 − s'/L)·u(Δψ·s'/L): the `linear` taper, its direction turning | Δψ from −180° to +180° |
//! | `helix` | κ̄·u(τs'): constant curvature and torsion | τL from 0 to 360° |
//! | `s-curve-3d` | κ̄·[½(1 + cos(πs'/L))·u(0) + ½(1 − cos(πs'/L))·u(Δ)]: a bend toward 0° at the base, toward Δ at the tip (Δ = ±180° is the planar `s-curve`) | Δ from −180° to +180° |
//! | `random-smooth-3d` | each component a `random-smooth` series | max |κ| between ¼ and 1 of the bound |
//!
//! `random-smooth-3d` draws both components' coefficients as `random-smooth` does (stream
//! [`SPATIAL_SHAPE_STREAM`]) and scales them together so that √(B₁² + B₂²), B_i = Σ|a| + Σ|b|
//! of component i — a bound on |κ| — is the uniform fraction of the bound (by default
//! π/(2L); the CLI also caps it at [`crate::strain_bound_any_direction`]).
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
use crate::spatial::SpatialProfile;

/// The ChaCha8 stream of `random-smooth` shapes (noise uses other streams of the seed).
pub const SHAPE_STREAM: u64 = 0;

/// The ChaCha8 stream of `random-smooth-3d` shapes.
pub const SPATIAL_SHAPE_STREAM: u64 = 3;

/// The names of the spatial shape families ([`spatial_family`]), in documentation order.
pub const SPATIAL_SHAPES: [&str; 5] = [
    "bend-direction",
    "bend-twisting",
    "helix",
    "s-curve-3d",
    "random-smooth-3d",
];

/// Every family name: [`SHAPES`] then [`SPATIAL_SHAPES`].
pub const ALL_SHAPES: [&str; 16] = [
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
    "bend-direction",
    "bend-twisting",
    "helix",
    "s-curve-3d",
    "random-smooth-3d",
];

/// Is `name` one of the spatial families?
pub fn is_spatial_shape(name: &str) -> bool {
    SPATIAL_SHAPES.contains(&name)
}

/// The names of the planar shape families ([`family`]), in documentation order.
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

/// The most frames (steps) of one family: 10 000. A family is held in memory whole, and
/// `bragg simulate` keeps each frame's truth centreline (24 B per output sample) until
/// it writes the truth file.
pub const MAX_STEPS: usize = 10_000;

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
    /// More frames than [`MAX_STEPS`] (or none).
    Steps(usize),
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
            "unknown shape `{}`; the planar shapes are {}; the spatial shapes are {}",
            self.name,
            SHAPES.join(", "),
            SPATIAL_SHAPES.join(", ")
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
            ShapeError::Steps(n) => write!(
                f,
                "{n} frames: a family has 1 to {MAX_STEPS} frames (steps)"
            ),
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
    if !(1..=MAX_STEPS).contains(&steps) {
        return Err(ShapeError::Steps(steps));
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

/// One frame of a spatial family: its profile and a label naming the swept value.
#[derive(Debug, Clone)]
pub struct SpatialFrame {
    /// What this frame's sweep value is, e.g. `ψ = 90°`.
    pub label: String,
    /// The curvature vector profile.
    pub profile: SpatialProfile,
}

/// `steps` frames of the spatial family `name` for a flexible length of `length_mm`;
/// `seed` drives `random-smooth-3d` (bounded by π/(2L)). See the module table.
pub fn spatial_family(
    name: &str,
    steps: usize,
    length_mm: f64,
    seed: u64,
) -> Result<Vec<SpatialFrame>, ShapeError> {
    spatial_family_with(name, steps, length_mm, seed, FRAC_PI_2 / length_mm)
}

/// [`spatial_family`] with the bound on |κ| of `random-smooth-3d` given (1/mm); the other
/// families ignore it.
pub fn spatial_family_with(
    name: &str,
    steps: usize,
    length_mm: f64,
    seed: u64,
    random_bound_per_mm: f64,
) -> Result<Vec<SpatialFrame>, ShapeError> {
    if !is_spatial_shape(name) {
        return Err(ShapeError::Unknown(UnknownShape {
            name: name.to_owned(),
        }));
    }
    if !(1..=MAX_STEPS).contains(&steps) {
        return Err(ShapeError::Steps(steps));
    }
    let length = length_mm;
    let finite_length = length > 0.0 && length.is_finite();
    let finite_bound = random_bound_per_mm >= 0.0 && random_bound_per_mm.is_finite();
    if !(finite_length && finite_bound) {
        return Err(ShapeError::BadLength);
    }
    let kappa = FRAC_PI_2 / length;
    let half_turn = std::f64::consts::PI;
    let frame = |label: String, profile: SpatialProfile| SpatialFrame { label, profile };
    let degrees = |rad: f64| format!("{:.1}°", rad.to_degrees() + 0.0);
    Ok(match name {
        "bend-direction" => (0..steps)
            .map(|i| {
                let psi = std::f64::consts::TAU * i as f64 / steps as f64;
                frame(
                    format!("ψ = {}", degrees(psi)),
                    SpatialProfile::constant(kappa, psi),
                )
            })
            .collect(),
        "bend-twisting" => (0..steps)
            .map(|i| {
                let turn = sweep(-half_turn, half_turn, i, steps);
                frame(
                    format!("Δψ = {}", degrees(turn)),
                    SpatialProfile::Turning {
                        magnitude: Profile::Linear {
                            base_per_mm: 2.0 * kappa,
                            slope_per_mm2: -2.0 * kappa / length,
                        },
                        direction_rad: 0.0,
                        rate_per_mm: turn / length,
                    },
                )
            })
            .collect(),
        "helix" => (0..steps)
            .map(|i| {
                let turn = sweep(0.0, 2.0 * half_turn, i, steps);
                frame(
                    format!("τL = {}", degrees(turn)),
                    SpatialProfile::helix(kappa, turn / length, 0.0),
                )
            })
            .collect(),
        "s-curve-3d" => (0..steps)
            .map(|i| {
                let delta = sweep(-half_turn, half_turn, i, steps);
                // κ̄/2·[(u(0) + u(Δ)) + cos(πs'/L)·(u(0) − u(Δ))], component by component.
                let (sin, cos) = delta.sin_cos();
                let series = |mean: f64, wave: f64| Profile::Fourier {
                    length_mm: length,
                    cos: vec![0.5 * kappa * mean, 0.5 * kappa * wave],
                    sin: vec![0.0, 0.0],
                };
                frame(
                    format!("Δ = {}", degrees(delta)),
                    SpatialProfile::Components {
                        first: series(1.0 + cos, 1.0 - cos),
                        second: series(sin, -sin),
                    },
                )
            })
            .collect(),
        _ => random_smooth_3d(steps, length, seed, random_bound_per_mm),
    })
}

/// The coefficients of one `random-smooth` series (unscaled): a_m, b_m ~ N(0, 1)/(1 + m).
fn random_series(rng: &mut ChaCha8Rng, modes: usize) -> (Vec<f64>, Vec<f64>) {
    let mut cos = vec![0.0; modes];
    let mut sin = vec![0.0; modes];
    for m in 0..modes {
        let weight = 1.0 / (1.0 + m as f64);
        let c: f64 = StandardNormal.sample(rng);
        cos[m] = c * weight;
        if m > 0 {
            let s: f64 = StandardNormal.sample(rng);
            sin[m] = s * weight;
        }
    }
    (cos, sin)
}

/// Seeded smooth random curvature vectors (see the module documentation).
fn random_smooth_3d(steps: usize, length: f64, seed: u64, bound: f64) -> Vec<SpatialFrame> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SPATIAL_SHAPE_STREAM);
    const MODES: usize = 4;
    (0..steps)
        .map(|i| {
            let (mut c1, mut s1) = random_series(&mut rng, MODES);
            let (mut c2, mut s2) = random_series(&mut rng, MODES);
            let fraction: f64 = rng.random_range(0.25..=1.0);
            let sum = |a: &[f64], b: &[f64]| a.iter().chain(b).map(|c| c.abs()).sum::<f64>();
            let total = sum(&c1, &s1).hypot(sum(&c2, &s2));
            let factor = if total > 0.0 {
                fraction * bound / total
            } else {
                0.0
            };
            for c in c1.iter_mut().chain(&mut s1).chain(&mut c2).chain(&mut s2) {
                *c *= factor;
            }
            let series = |cos, sin| Profile::Fourier {
                length_mm: length,
                cos,
                sin,
            };
            SpatialFrame {
                label: format!("random {i}, |κ| ≤ {:.5} 1/mm", fraction * bound),
                profile: SpatialProfile::Components {
                    first: series(c1, s1),
                    second: series(c2, s2),
                },
            }
        })
        .collect()
}

/// Seeded smooth random profiles (see the module documentation).
fn random_smooth(steps: usize, length: f64, seed: u64, bound: f64) -> Vec<Profile> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SHAPE_STREAM);
    const MODES: usize = 4;
    (0..steps)
        .map(|_| {
            let (mut cos, mut sin) = random_series(&mut rng, MODES);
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
    fn shape_lists_agree() {
        let joined: Vec<&str> = SHAPES.iter().chain(&SPATIAL_SHAPES).copied().collect();
        assert_eq!(joined, ALL_SHAPES);
        for name in SPATIAL_SHAPES {
            assert!(is_spatial_shape(name));
            assert!(family(name, 3, 35.0, 0).is_err(), "{name}");
            let frames = spatial_family(name, 6, 35.0, 1).expect(name);
            assert_eq!(frames.len(), 6);
            assert!(frames.iter().all(|f| !f.label.is_empty()));
        }
        assert!(spatial_family("constant", 3, 35.0, 0).is_err());
        assert_eq!(
            spatial_family("helix", 3, f64::NAN, 0).expect_err("length"),
            ShapeError::BadLength
        );
    }

    #[test]
    fn spatial_families_have_their_definitions() {
        let l = 35.0;
        let k = FRAC_PI_2 / l;
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 1e-16;
        let dirs = spatial_family("bend-direction", 4, l, 0).expect("dirs");
        assert!(close(dirs[1].profile.curvature(7.0), [0.0, k]));
        assert!(close(dirs[2].profile.curvature(7.0), [-k, 0.0]));
        assert_eq!(dirs[1].label, "ψ = 90.0°");
        // bend-twisting at Δψ = +180°: magnitude 2κ̄(1 − s'/L), direction πs'/L.
        let twist = spatial_family("bend-twisting", 3, l, 0).expect("twist");
        let at_half = twist[2].profile.curvature(l / 2.0);
        assert!(close(at_half, [0.0, k]), "{at_half:?}");
        // Its middle frame (Δψ = 0) is the planar `linear` frame at +90°.
        let linear = &family("linear", 3, l, 0).expect("linear")[2];
        for s in [0.0, 10.0, 35.0] {
            assert!(close(
                twist[1].profile.curvature(s),
                [linear.curvature(s), 0.0]
            ));
        }
        // helix: τL = 360° in the last frame, so the tip curvature is back at +x.
        let helix = spatial_family("helix", 3, l, 0).expect("helix");
        assert!(close(helix[2].profile.curvature(l), [k, 0.0]));
        assert!(close(helix[2].profile.curvature(l / 4.0), [0.0, k]));
        // s-curve-3d: κ̄·u(0) at the base, κ̄·u(Δ) at the tip; Δ = 180° is the s-curve.
        let s3 = spatial_family("s-curve-3d", 5, l, 0).expect("s3");
        assert!(close(s3[3].profile.curvature(0.0), [k, 0.0]));
        let d = FRAC_PI_2; // frame 3 of 5 from −180° to 180°
        assert!(close(
            s3[3].profile.curvature(l),
            [k * d.cos(), k * d.sin()]
        ));
        let planar = &family("s-curve", 3, l, 0).expect("s")[2];
        for s in [0.0, 5.0, 20.0, 35.0] {
            assert!(close(
                s3[4].profile.curvature(s),
                [planar.curvature(s), 0.0]
            ));
        }
    }

    #[test]
    fn random_smooth_3d_is_seeded_and_bounded() {
        let bound = 0.03;
        let a = spatial_family_with("random-smooth-3d", 12, 35.0, 5, bound).expect("a");
        let b = spatial_family_with("random-smooth-3d", 12, 35.0, 5, bound).expect("b");
        let c = spatial_family_with("random-smooth-3d", 12, 35.0, 6, bound).expect("c");
        let sample = |p: &SpatialProfile| {
            (0..=70)
                .map(|i| p.curvature(i as f64 * 0.5))
                .collect::<Vec<_>>()
        };
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(sample(&p.profile), sample(&q.profile));
        }
        assert_ne!(sample(&a[0].profile), sample(&c[0].profile));
        let mut largest: f64 = 0.0;
        let mut out_of_plane: f64 = 0.0;
        for p in &a {
            for k in sample(&p.profile) {
                let m = k[0].hypot(k[1]);
                assert!(m <= bound * (1.0 + 1e-12));
                largest = largest.max(m);
                out_of_plane = out_of_plane.max(k[1].abs());
            }
        }
        assert!(
            largest > 0.25 * bound && out_of_plane > 0.1 * bound,
            "{largest}"
        );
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
