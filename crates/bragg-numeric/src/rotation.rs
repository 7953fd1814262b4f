//! Unit complex numbers as `(re, im)` pairs: a cheap small-angle `cis` and the product.
//!
//! The pipeline integrates the bending angle θ(s) on a fine grid s_0 < s_1 < … and needs the
//! direction e^{iθ_k} at every grid point. Calling `sin_cos` at each of ~700 points per frame
//! costs more than the whole frame budget; instead the direction is advanced by
//! multiplication,
//!
//! ```text
//! e^{iθ_{k+1}} = e^{iθ_k} · e^{iδ_k},   δ_k = θ_{k+1} − θ_k,
//! ```
//!
//! where δ_k is small, so e^{iδ_k} = ([`cis`]) is a short polynomial. Each product adds
//! about one rounding (≈1.1e-16) to the modulus; [`renormalize`] removes the drift without a
//! square root when a long walk needs it.

/// |δ| at or below which [`cis`] uses its Taylor polynomials instead of [`f64::sin_cos`].
///
/// At δ = 1/4 the first omitted terms are δ¹⁴/14! ≈ 4.3e-20 (cosine) and δ¹⁵/15! ≈ 7.1e-22
/// (sine), so the truncation is far below one rounding and the result is within one unit in
/// the last place of `sin_cos` (< 2e-16 absolute; tested on a dense sweep).
pub const SMALL_ANGLE: f64 = 0.25;

/// |δ| at or below which [`cis`] needs only three terms of each series: at δ = 1/64 the
/// first omitted terms are δ⁸/8! ≈ 8.7e-20 (cosine) and δ⁹/9! ≈ 1.5e-22 (sine). The steps
/// of a fine grid (κ·h/2 ≈ 0.005 rad for the reference sensor) all fall here.
pub const TINY_ANGLE: f64 = 1.0 / 64.0;

// Taylor coefficients (−1)^k / (2k)! and (−1)^k / (2k+1)!, k ≥ 1, each a correctly rounded
// constant division.
const C2: f64 = -1.0 / 2.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;
const C10: f64 = -1.0 / 3_628_800.0;
const C12: f64 = 1.0 / 479_001_600.0;
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5_040.0;
const S9: f64 = 1.0 / 362_880.0;
const S11: f64 = -1.0 / 39_916_800.0;
const S13: f64 = 1.0 / 6_227_020_800.0;

/// (cos δ, sin δ).
///
/// For |δ| ≤ [`TINY_ANGLE`] three terms of each series; for |δ| ≤ [`SMALL_ANGLE`] the
/// truncated Taylor series in z = δ²,
///
/// ```text
/// cos δ = 1 + z·(−1/2 + z·(1/4! + z·(−1/6! + z·(1/8! + z·(−1/10! + z/12!)))))
/// sin δ = δ + δ·z·(−1/3! + z·(1/5! + z·(−1/7! + z·(1/9! + z·(−1/11! + z/13!)))))
/// ```
///
/// evaluated by Horner's rule, with the leading 1 and δ added last so that the only
/// rounding that matters is the final one. The error against [`f64::sin_cos`] is below
/// 2e-16 absolute over the whole small range. Larger |δ|, infinities and NaN go to
/// [`f64::sin_cos`] unchanged (bit for bit).
#[inline]
pub fn cis(delta: f64) -> (f64, f64) {
    if delta.abs() <= TINY_ANGLE {
        let z = delta * delta;
        let pc = z * (C2 + z * (C4 + z * C6));
        let ps = z * (S3 + z * (S5 + z * S7));
        (1.0 + pc, (delta + delta * ps).copysign(delta))
    } else if delta.abs() <= SMALL_ANGLE {
        let z = delta * delta;
        let pc = z * (C2 + z * (C4 + z * (C6 + z * (C8 + z * (C10 + z * C12)))));
        let ps = z * (S3 + z * (S5 + z * (S7 + z * (S9 + z * (S11 + z * S13)))));
        // sin δ has the sign of δ here; copysign keeps sin(−0) = −0 (−0 + 0 would be +0).
        (1.0 + pc, (delta + delta * ps).copysign(delta))
    } else {
        let (s, c) = delta.sin_cos();
        (c, s)
    }
}

/// The complex product a·b of `(re, im)` pairs:
/// (a_r + i a_i)(b_r + i b_i) = (a_r b_r − a_i b_i) + i (a_r b_i + a_i b_r).
///
/// Plain multiplications and additions (no `mul_add`, which is a library call on targets
/// built without FMA).
#[inline]
pub fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// Pull a nearly unit `(re, im)` pair back onto the unit circle without a square root:
/// one Newton step for 1/√r², z ← z · (3 − |z|²)/2.
///
/// If |z| = 1 + ε the result has modulus 1 − (3/2)ε² + O(ε³), so an error of 1e-12 becomes
/// ≈1e-24 (i.e. the modulus is 1 to rounding). Meant for |ε| ≪ 1; far from the circle it
/// does not converge in one step.
#[inline]
pub fn renormalize(z: (f64, f64)) -> (f64, f64) {
    let r2 = z.0 * z.0 + z.1 * z.1;
    let k = 1.5 - 0.5 * r2;
    (z.0 * k, z.1 * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cis_error(delta: f64) -> f64 {
        let (c, s) = cis(delta);
        let (s_ref, c_ref) = delta.sin_cos();
        (c - c_ref).abs().max((s - s_ref).abs())
    }

    #[test]
    fn cis_matches_sin_cos_on_a_dense_sweep_of_small_angles() {
        // 2,000,001 evenly spaced angles over [−1/4, 1/4], both ends included.
        let steps = 1_000_000;
        let mut worst = 0.0_f64;
        for k in -steps..=steps {
            let delta = SMALL_ANGLE * f64::from(k) / f64::from(steps);
            worst = worst.max(cis_error(delta));
        }
        assert!(worst < 2e-16, "worst error {worst:e}");
    }

    #[test]
    fn cis_matches_sin_cos_near_the_threshold_and_for_tiny_angles() {
        let mut points = vec![
            SMALL_ANGLE,
            -SMALL_ANGLE,
            SMALL_ANGLE.next_down(),
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-300,
            1e-20,
            1e-9,
            -3.3e-5,
        ];
        // Powers of two from 2^-60 up to 2^-2 and their neighbours.
        for e in -60..=-2 {
            let p = 2.0_f64.powi(e);
            points.extend([p, p.next_up(), p.next_down(), -p]);
        }
        for &delta in &points {
            let err = cis_error(delta);
            assert!(err < 2e-16, "δ = {delta:e}: error {err:e}");
        }
        // Signed zero and the tiniest angles come back exactly.
        let (c, s) = cis(-0.0);
        assert_eq!(
            (c.to_bits(), s.to_bits()),
            (1.0_f64.to_bits(), (-0.0_f64).to_bits())
        );
        let (c, s) = cis(5e-324);
        assert_eq!(
            (c.to_bits(), s.to_bits()),
            (1.0_f64.to_bits(), 5e-324_f64.to_bits())
        );
    }

    #[test]
    fn cis_delegates_exactly_to_sin_cos_above_the_threshold() {
        let mut points = vec![
            SMALL_ANGLE.next_up(),
            -SMALL_ANGLE.next_up(),
            0.3,
            1.0,
            -2.5,
            std::f64::consts::PI,
            1e6,
            -1e300,
            f64::MAX,
        ];
        points.extend((0..1000).map(|k| 0.2501 + 0.01 * f64::from(k)));
        for &delta in &points {
            let (c, s) = cis(delta);
            let (s_ref, c_ref) = delta.sin_cos();
            assert_eq!(c.to_bits(), c_ref.to_bits(), "cos at {delta}");
            assert_eq!(s.to_bits(), s_ref.to_bits(), "sin at {delta}");
        }
        for delta in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (c, s) = cis(delta);
            assert!(c.is_nan() && s.is_nan());
        }
    }

    #[test]
    fn cmul_is_the_complex_product() {
        // (1 + 2i)(3 − 4i) = 3 − 4i + 6i + 8 = 11 + 2i, exact in f64.
        let p = cmul((1.0, 2.0), (3.0, -4.0));
        assert_eq!(
            (p.0.to_bits(), p.1.to_bits()),
            (11.0_f64.to_bits(), 2.0_f64.to_bits())
        );
        // i · i = −1.
        let p = cmul((0.0, 1.0), (0.0, 1.0));
        assert!((p.0 + 1.0).abs() < 1e-300 && p.1.abs() < 1e-300);
    }

    #[test]
    fn walking_by_cis_tracks_the_direct_angle() {
        // θ(s) = 0.02 s + 0.3 sin(s/40) on s = 0, 1, …, 700: δ_k ≤ 0.03, 700 products.
        let theta = |s: f64| 0.02 * s + 0.3 * (s / 40.0).sin();
        let mut z = (1.0, 0.0);
        let mut worst = 0.0_f64;
        for k in 1..=700 {
            let (s0, s1) = (f64::from(k - 1), f64::from(k));
            z = cmul(z, cis(theta(s1) - theta(s0)));
            let (sd, cd) = theta(s1).sin_cos();
            worst = worst.max((z.0 - cd).abs()).max((z.1 - sd).abs());
        }
        assert!(worst < 1e-13, "drift {worst:e}");
        assert!(((z.0 * z.0 + z.1 * z.1).sqrt() - 1.0).abs() < 1e-13);
    }

    #[test]
    fn renormalize_pulls_back_onto_the_unit_circle() {
        let (s, c) = 0.7_f64.sin_cos();
        for eps in [1e-6, -1e-6, 1e-10, 3e-13] {
            let z = renormalize((c * (1.0 + eps), s * (1.0 + eps)));
            let r = (z.0 * z.0 + z.1 * z.1).sqrt();
            assert!(
                (r - 1.0).abs() < 1e-15 + 2.0 * eps * eps,
                "ε = {eps:e}: |z| − 1 = {:e}",
                r - 1.0
            );
            // The direction is untouched (a real scaling).
            assert!((z.1.atan2(z.0) - 0.7).abs() < 1e-15);
        }
    }
}
