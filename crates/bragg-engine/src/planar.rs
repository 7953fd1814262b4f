//! Steps 12–13 for a planar manipulator, eight grid points at a time.
//!
//! The centreline is the Euler–Maclaurin corrected trapezoidal rule on f = e^{iθ}
//! (see [`Engine`](crate::Engine)'s planar integration). Carried point by point, its
//! e^{iθ} update and running sum form one chain of dependent multiplications — a latency
//! bound of about 8 cycles per point however wide the machine. Here the grid points
//! 1, 2, …, N−1 are taken in groups of [`LANES`]: lane l of group g is point 1 + 8g + l.
//!
//! It runs in three passes over the grid, each a loop whose iterations do not wait on one
//! another except through a short carry:
//!
//! 1. the spline's jet: θ and the end-correction terms (elementwise);
//! 2. e^{i(θ_i − θ_{i−8})} for each point's eight-step turn, by a four-term series for
//!    that still small angle (elementwise: the long chain of the series overlaps across
//!    groups);
//! 3. the walk: e^{iθ} advanced per lane by that factor (eight independent chains), the
//!    running sum Σ f_k as an in-group prefix sum plus a carry, and the points.
//!
//! The walk is written once, generic over [`Lanes`]: eight `f64` lanes with the handful
//! of operations it needs. [`Portable`] holds them in `[f64; 8]` and leaves vectorising
//! to the compiler (the baseline build); [`avx2::Avx2`] holds them in two AVX2 registers
//! and [`avx512::Avx512`] in one AVX-512 register. The fastest the processor has is
//! chosen at run time. Every operation is the same IEEE operation in each implementation
//! (a·b + c rounded once, with FMA), so all of them give bit-identical results (tested):
//! a frame's numbers do not depend on the machine — except on an x86-64 processor without
//! FMA, where the baseline rounds a·b + c twice (see [`Simd::Baseline`]).

use bragg_numeric::rotation::{SMALL_ANGLE, cis};
use bragg_numeric::spline::{Ascending, PiecewiseCubic};

/// Grid points per group.
pub(crate) const LANES: usize = 8;

/// |δ| up to which the four-term series is used: at 1/16 the first omitted terms are
/// δ¹⁰/10! ≈ 2.5e-19 (cosine) and δ¹¹/11! ≈ 7.1e-22 (sine), far below one rounding.
/// Eight steps of the reference grid turn by at most ≈ 0.04 rad.
const SERIES_LIMIT: f64 = 1.0 / 16.0;

// Taylor coefficients (−1)^k/(2k)! and (−1)^k/(2k+1)!, each a correctly rounded division.
const C2: f64 = -1.0 / 2.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5_040.0;
const S9: f64 = 1.0 / 362_880.0;
const C10: f64 = -1.0 / 3_628_800.0;
const C12: f64 = 1.0 / 479_001_600.0;
const S11: f64 = -1.0 / 39_916_800.0;
const S13: f64 = 1.0 / 6_227_020_800.0;

type V = [f64; LANES];

/// The planar integration's scratch: on the output grid (padded with copies of its last
/// point to a whole number of groups), θ and the two parts of the end correction F, in
/// columns.
#[derive(Debug, Clone)]
pub(crate) struct PlanarScratch {
    grid: Ascending,
    integral: Vec<f64>,
    /// Re F = −3c4·κκ'.
    q: Vec<f64>,
    /// Im F = c4·(κ'' − κ³) − c2·κ.
    p: Vec<f64>,
    /// e^{iδ} of each point's eight-step turn δ_i = θ_i − θ_{i−8} (θ_{i−8} = 0 before the
    /// grid), from point 1 on.
    step_cos: Vec<f64>,
    step_sin: Vec<f64>,
}

impl PlanarScratch {
    /// Scratch for the output grid `grid` (N ≥ 2 points).
    pub(crate) fn new(grid: &[f64]) -> PlanarScratch {
        let groups = (grid.len() - 1).div_ceil(LANES);
        let padded = 1 + groups * LANES;
        let last = grid[grid.len() - 1];
        let mut g = grid.to_vec();
        g.resize(padded, last);
        PlanarScratch {
            grid: Ascending::new(g).expect("the output grid ascends"),
            integral: vec![0.0; padded],
            q: vec![0.0; padded],
            p: vec![0.0; padded],
            step_cos: vec![0.0; padded - 1],
            step_sin: vec![0.0; padded - 1],
        }
    }
}

/// The end of the planar walk: the tip's direction e^{iθ} and angle θ.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlanarTip {
    pub cos: f64,
    pub sin: f64,
    pub angle_rad: f64,
}

/// The builds of the planar walk, fastest first. All give the same bits, except the
/// x86-64 baseline (see [`Simd::Baseline`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// One AVX-512 register per eight lanes (x86-64 with AVX-512F).
    Avx512,
    /// Two AVX2 registers per eight lanes, with FMA (x86-64 from about 2013 on).
    Avx2,
    /// The portable lanes for the target's baseline. On x86-64 (unless compiled for FMA)
    /// a·b + c is rounded twice, so this build's last bits differ from the others'.
    Baseline,
}

impl Simd {
    /// Every build, fastest first.
    pub const ALL: [Simd; 3] = [Simd::Avx512, Simd::Avx2, Simd::Baseline];

    /// The name `BRAGG_SIMD` takes.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Avx512 => "avx512",
            Simd::Avx2 => "avx2",
            Simd::Baseline => "baseline",
        }
    }

    /// Whether this processor runs it.
    pub fn available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => avx512::Avx512::detect().is_some(),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => avx2::Avx2::detect().is_some(),
            Simd::Baseline => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// The build named by the environment variable `BRAGG_SIMD` (`avx512`, `avx2` or
    /// `baseline`): `Ok(None)` when unset, an error naming the choices when unknown.
    pub fn from_env() -> Result<Option<Simd>, String> {
        match std::env::var("BRAGG_SIMD") {
            Err(_) => Ok(None),
            Ok(v) => Simd::ALL
                .into_iter()
                .find(|s| s.name() == v.trim())
                .map(Some)
                .ok_or_else(|| {
                    format!("BRAGG_SIMD={v:?} is not a build of the walk; expected avx512, avx2 or baseline")
                }),
        }
    }

    /// The build the engine uses, chosen once per process: the fastest available, or a
    /// slower one when `BRAGG_SIMD` asks for it (for comparing them; a build the
    /// processor lacks, or an unknown name, leaves the fastest).
    pub fn in_use() -> Simd {
        static CHOICE: std::sync::OnceLock<Simd> = std::sync::OnceLock::new();
        *CHOICE.get_or_init(|| {
            let best = Simd::ALL
                .into_iter()
                .find(|s| s.available())
                .unwrap_or(Simd::Baseline);
            match Simd::from_env() {
                Ok(Some(asked)) if asked.available() => asked,
                _ => best,
            }
        })
    }
}

/// Fill `points` (the N grid points) from the profile κ(s'), grid step `h`.
pub(crate) fn integrate(
    profile: &PiecewiseCubic,
    scratch: &mut PlanarScratch,
    h: f64,
    points: &mut [[f64; 3]],
) -> PlanarTip {
    integrate_with(Simd::in_use(), profile, scratch, h, points)
}

/// [`integrate`] with the given build (the baseline if this processor lacks it).
pub(crate) fn integrate_with(
    simd: Simd,
    profile: &PiecewiseCubic,
    scratch: &mut PlanarScratch,
    h: f64,
    points: &mut [[f64; 3]],
) -> PlanarTip {
    #[cfg(target_arch = "x86_64")]
    match simd {
        Simd::Avx512 => {
            if let Some(simd) = avx512::Avx512::detect() {
                return simd.run(profile, scratch, h, points);
            }
        }
        Simd::Avx2 => {
            if let Some(simd) = avx2::Avx2::detect() {
                return simd.run(profile, scratch, h, points);
            }
        }
        Simd::Baseline => {}
    }
    let _ = simd;
    walk(Portable::<BASELINE_FUSED>, profile, scratch, h, points)
}

/// A computation written over [`Lanes`] (another walk), run by [`Simd::run`] in the
/// build's lanes and compiled for its instruction set: `run` must be `#[inline(always)]`
/// so that it is compiled inside the build's `#[target_feature]` function.
pub(crate) trait Kernel {
    type Output;
    fn run<L: Lanes>(self, simd: L) -> Self::Output;
}

impl Simd {
    /// `kernel` in this build's lanes (the baseline's if this processor lacks it).
    pub(crate) fn run<K: Kernel>(self, kernel: K) -> K::Output {
        #[cfg(target_arch = "x86_64")]
        match self {
            Simd::Avx512 => {
                if let Some(simd) = avx512::Avx512::detect() {
                    return simd.kernel(kernel);
                }
            }
            Simd::Avx2 => {
                if let Some(simd) = avx2::Avx2::detect() {
                    return simd.kernel(kernel);
                }
            }
            Simd::Baseline => {}
        }
        kernel.run(Portable::<BASELINE_FUSED>)
    }
}

/// Eight `f64` lanes and the operations the walk needs. Each is one IEEE operation per
/// lane (or a fixed sequence of them), the same in every implementation.
pub(crate) trait Lanes: Copy {
    type V: Copy;
    /// Whether [`fma`](Self::fma) and [`fms`](Self::fms) round once (and so the spline's
    /// jet is taken with fused multiply-adds too).
    const FUSED: bool;
    fn splat(self, x: f64) -> Self::V;
    fn load(self, a: &[f64; LANES]) -> Self::V;
    fn store(self, v: Self::V) -> [f64; LANES];
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// a·b + c with one rounding.
    fn fma(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// a·b − c with one rounding.
    fn fms(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// carry + (v_0, v_0 + v_1, …) by the three shift-and-add steps of [`prefix`].
    fn prefix(self, v: Self::V, carry: Self::V) -> Self::V;
    /// Lane 7 in every lane.
    fn last(self, v: Self::V) -> Self::V;
    /// Whether every lane is ≤ `limit` (false for NaN).
    fn all_le(self, v: Self::V, limit: f64) -> bool;
    /// The points [x_l, y_l, 0].
    fn points(self, x: Self::V, y: Self::V, out: &mut [[f64; 3]; LANES]);
    /// The points [x_l, y_l, z_l] (a move, no arithmetic).
    fn points_xyz(self, x: Self::V, y: Self::V, z: Self::V, out: &mut [[f64; 3]; LANES]);
}

/// [`Lanes`] as plain arrays, for the compiler to vectorise. `FUSED`: a·b + c with one
/// rounding (`mul_add`), as the other builds; otherwise with two.
#[derive(Clone, Copy)]
pub(crate) struct Portable<const FUSED: bool>;

/// Whether the baseline build fuses: everywhere but on x86-64 compiled without FMA, where
/// `mul_add` would be a software routine (≈ 10× slower than the whole walk). There the
/// baseline rounds a·b + c twice and its results differ from the other builds' in the
/// last bits.
pub(crate) const BASELINE_FUSED: bool =
    !cfg!(target_arch = "x86_64") || cfg!(target_feature = "fma");

impl<const FUSED: bool> Lanes for Portable<FUSED> {
    type V = V;
    const FUSED: bool = FUSED;
    #[inline(always)]
    fn splat(self, x: f64) -> V {
        [x; LANES]
    }
    #[inline(always)]
    fn load(self, a: &[f64; LANES]) -> V {
        *a
    }
    #[inline(always)]
    fn store(self, v: V) -> [f64; LANES] {
        v
    }
    #[inline(always)]
    fn add(self, a: V, b: V) -> V {
        lanes(|l| a[l] + b[l])
    }
    #[inline(always)]
    fn sub(self, a: V, b: V) -> V {
        lanes(|l| a[l] - b[l])
    }
    #[inline(always)]
    fn mul(self, a: V, b: V) -> V {
        lanes(|l| a[l] * b[l])
    }
    #[inline(always)]
    fn fma(self, a: V, b: V, c: V) -> V {
        if FUSED {
            lanes(|l| a[l].mul_add(b[l], c[l]))
        } else {
            lanes(|l| a[l] * b[l] + c[l])
        }
    }
    #[inline(always)]
    fn fms(self, a: V, b: V, c: V) -> V {
        if FUSED {
            lanes(|l| a[l].mul_add(b[l], -c[l]))
        } else {
            lanes(|l| a[l] * b[l] - c[l])
        }
    }
    #[inline(always)]
    fn prefix(self, v: V, carry: V) -> V {
        let s4 = prefix(v);
        lanes(|l| carry[l] + s4[l])
    }
    #[inline(always)]
    fn last(self, v: V) -> V {
        [v[LANES - 1]; LANES]
    }
    #[inline(always)]
    fn all_le(self, v: V, limit: f64) -> bool {
        v.iter().fold(true, |all, &x| all & (x <= limit))
    }
    #[inline(always)]
    fn points(self, x: V, y: V, out: &mut [[f64; 3]; LANES]) {
        *out = std::array::from_fn(|l| [x[l], y[l], 0.0]);
    }
    #[inline(always)]
    fn points_xyz(self, x: V, y: V, z: V, out: &mut [[f64; 3]; LANES]) {
        *out = std::array::from_fn(|l| [x[l], y[l], z[l]]);
    }
}

#[inline(always)]
fn lanes(f: impl FnMut(usize) -> f64) -> V {
    std::array::from_fn(f)
}

/// The in-group inclusive prefix sum v_0, v_0 + v_1, …: three steps, each adding the
/// lanes 1, 2 or 4 below (a fixed order, so every implementation rounds alike).
#[inline(always)]
fn prefix(v: V) -> V {
    let s1 = lanes(|l| if l >= 1 { v[l] + v[l - 1] } else { v[l] });
    let s2 = lanes(|l| if l >= 2 { s1[l] + s1[l - 2] } else { s1[l] });
    lanes(|l| if l >= 4 { s2[l] + s2[l - 4] } else { s2[l] })
}

/// (cos δ, sin δ) per lane: the four-term series when every |δ| ≤ [`SERIES_LIMIT`], the
/// six-term one of [`cis`] when every |δ| ≤ [`SMALL_ANGLE`] (coarse grids), otherwise
/// [`cis`] lane by lane.
#[inline(always)]
fn cis_lanes<L: Lanes>(simd: L, delta: L::V) -> (L::V, L::V) {
    let (fma, c) = (|a, b, d| simd.fma(a, b, d), |x| simd.splat(x));
    let z = simd.mul(delta, delta);
    // Horner in z from the highest coefficient down, then 1 + z·(…) and δ + δ·z·(…).
    let finish = |pc, ps| (fma(z, pc, c(1.0)), fma(delta, simd.mul(z, ps), delta));
    if simd.all_le(z, SERIES_LIMIT * SERIES_LIMIT) {
        let pc = fma(z, fma(z, fma(z, c(C8), c(C6)), c(C4)), c(C2));
        let ps = fma(z, fma(z, fma(z, c(S9), c(S7)), c(S5)), c(S3));
        finish(pc, ps)
    } else if simd.all_le(z, SMALL_ANGLE * SMALL_ANGLE) {
        let pc = fma(z, fma(z, c(C12), c(C10)), c(C8));
        let pc = fma(z, fma(z, fma(z, pc, c(C6)), c(C4)), c(C2));
        let ps = fma(z, fma(z, c(S13), c(S11)), c(S9));
        let ps = fma(z, fma(z, fma(z, ps, c(S7)), c(S5)), c(S3));
        finish(pc, ps)
    } else {
        let (cc, ss) = cis_each(&simd.store(delta));
        (simd.load(&cc), simd.load(&ss))
    }
}

/// [`cis`] lane by lane: steps too large for either series.
#[cold]
#[inline(never)]
fn cis_each(delta: &V) -> (V, V) {
    let mut c = [0.0; LANES];
    let mut s = [0.0; LANES];
    for ((c, s), &d) in c.iter_mut().zip(&mut s).zip(delta) {
        (*c, *s) = cis(d);
    }
    (c, s)
}

/// The walk itself; see the module documentation.
#[inline(always)]
fn walk<L: Lanes>(
    simd: L,
    profile: &PiecewiseCubic,
    scratch: &mut PlanarScratch,
    h: f64,
    points: &mut [[f64; 3]],
) -> PlanarTip {
    let n = points.len();
    let PlanarScratch {
        grid,
        integral,
        q,
        p,
        step_cos,
        step_sin,
    } = scratch;
    let (sub, mul, c) = (
        |a, b| simd.sub(a, b),
        |a, b| simd.mul(a, b),
        |x| simd.splat(x),
    );
    let (fma, fms) = (|a, b, d| simd.fma(a, b, d), |a, b, d| simd.fms(a, b, d));
    let c2 = h * h / 12.0;
    let c4 = h * h * h * h / 720.0;
    let m3c4 = -3.0 * c4;
    // The end corrections −h²/12·f' + h⁴/720·f''' = F·f with
    // F = q + i·p = c4·(−3κκ') + i·(c4·(κ'' − κ³) − c2·κ), taken where the jet is.
    profile.jet_derived(L::FUSED, grid, integral, [q, p], |k, k1, k2| {
        let r = k2 - k * k * k;
        let p = if L::FUSED {
            c4.mul_add(r, -(c2 * k))
        } else {
            c4 * r - c2 * k
        };
        [m3c4 * k * k1, p]
    });
    let base = integral[0];
    let (q0, p0) = (q[0], p[0]);
    points[0] = [0.0, 0.0, 0.0];

    // Points 1.. in groups; the columns are padded to whole groups, the points are not.
    let (ia, _) = integral[1..].as_chunks::<LANES>();
    // The eight-step turns' e^{iδ}, in a pass of their own: no group waits on another, so
    // this long chain of dependent operations overlaps across groups, and the walk below
    // is left with short ones (at the start θ = 0 in every lane, so the first group's
    // "step" is its own angle).
    let (cos_a, _) = step_cos.as_chunks_mut::<LANES>();
    let (sin_a, _) = step_sin.as_chunks_mut::<LANES>();
    let mut theta_prev = c(0.0);
    for ((a, cos), sin) in ia.iter().zip(cos_a.iter_mut()).zip(sin_a.iter_mut()) {
        let theta = sub(simd.load(a), c(base));
        let (cc, ss) = cis_lanes(simd, sub(theta, theta_prev));
        (*cos, *sin) = (simd.store(cc), simd.store(ss));
        theta_prev = theta;
    }

    // f = e^{iθ} at the previous group's points.
    let (mut fc, mut fs) = (c(1.0), c(0.0));
    // Σ_{k ≤ i} f_k less half of f_0 = 1, in every lane.
    let (mut carry_c, mut carry_s) = (c(0.5), c(0.0));
    let (qa, _) = q[1..].as_chunks::<LANES>();
    let (pa, _) = p[1..].as_chunks::<LANES>();
    let (cos_a, _) = step_cos.as_chunks::<LANES>();
    let (sin_a, _) = step_sin.as_chunks::<LANES>();
    let (full, rest) = points[1..].as_chunks_mut::<LANES>();
    let mut full = full.iter_mut();
    let mut tip = [0.0; 3];
    for (((q, p), cc), ss) in qa.iter().zip(pa).zip(cos_a).zip(sin_a) {
        let (cc, ss) = (simd.load(cc), simd.load(ss));
        (fc, fs) = (fms(fc, cc, mul(fs, ss)), fma(fs, cc, mul(fc, ss)));
        let sum_c = simd.prefix(fc, carry_c);
        let sum_s = simd.prefix(fs, carry_s);
        (carry_c, carry_s) = (simd.last(sum_c), simd.last(sum_s));
        // y + i·x = h·(Σf − f/2) + F·f − F_0.
        let (q, p) = (simd.load(q), simd.load(p));
        let y = fms(q, fc, fma(p, fs, c(q0)));
        let y = fma(c(h), fma(c(-0.5), fc, sum_c), y);
        let x = fma(q, fs, fms(p, fc, c(p0)));
        let x = fma(c(h), fma(c(-0.5), fs, sum_s), x);
        match full.next() {
            Some(out) => {
                simd.points(x, y, out);
                tip = out[LANES - 1];
            }
            None => {
                let (x, y) = (simd.store(x), simd.store(y));
                for (l, point) in rest.iter_mut().enumerate() {
                    *point = [x[l], y[l], 0.0];
                    tip = *point;
                }
            }
        }
    }
    debug_assert_eq!(tip, points[n - 1]);
    // The tip is point N − 1: lane (N − 2) mod 8 of the last group.
    let l = (n - 2) % LANES;
    let (fc, fs) = (simd.store(fc), simd.store(fs));
    PlanarTip {
        cos: fc[l],
        sin: fs[l],
        angle_rad: integral[n - 1] - base,
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx512 {
    //! [`Lanes`] in one AVX-512 register.

    use std::arch::x86_64::*;

    use super::{Kernel, LANES, Lanes, PiecewiseCubic, PlanarScratch, PlanarTip, walk};

    /// Proof that the processor has AVX-512F: made only by [`detect`](Self::detect),
    /// which is what makes the intrinsics below sound to call.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(());

    impl Avx512 {
        pub(crate) fn detect() -> Option<Avx512> {
            std::arch::is_x86_feature_detected!("avx512f").then_some(Avx512(()))
        }

        /// The walk, compiled for AVX-512.
        pub(crate) fn run(
            self,
            profile: &PiecewiseCubic,
            scratch: &mut PlanarScratch,
            h: f64,
            points: &mut [[f64; 3]],
        ) -> PlanarTip {
            #[target_feature(enable = "avx512f")]
            fn run(
                simd: Avx512,
                p: &PiecewiseCubic,
                s: &mut PlanarScratch,
                h: f64,
                out: &mut [[f64; 3]],
            ) -> PlanarTip {
                walk(simd, p, s, h, out)
            }
            // SAFETY: `self` exists, so the processor has AVX-512F.
            unsafe { run(self, profile, scratch, h, points) }
        }

        /// `kernel` over these lanes, compiled for AVX-512.
        pub(crate) fn kernel<K: Kernel>(self, kernel: K) -> K::Output {
            #[target_feature(enable = "avx512f")]
            fn run<K: Kernel>(simd: Avx512, kernel: K) -> K::Output {
                kernel.run(simd)
            }
            // SAFETY: `self` exists, so the processor has AVX-512F.
            unsafe { run(self, kernel) }
        }
    }

    /// Lane indices as a vector.
    #[inline(always)]
    fn indices(i: [i64; LANES]) -> __m512i {
        // SAFETY: AVX-512F is present (an `Avx512` exists wherever this is called); `i`
        // holds the eight values read.
        unsafe { _mm512_loadu_epi64(i.as_ptr()) }
    }

    // SAFETY (every `unsafe` below): an `Avx512` exists only when the processor has
    // AVX-512F; loads and stores read and write exactly the eight (or 24) `f64` of the
    // array they are given.
    impl Lanes for Avx512 {
        type V = __m512d;
        const FUSED: bool = true;
        #[inline(always)]
        fn splat(self, x: f64) -> __m512d {
            unsafe { _mm512_set1_pd(x) }
        }
        #[inline(always)]
        fn load(self, a: &[f64; LANES]) -> __m512d {
            unsafe { _mm512_loadu_pd(a.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, v: __m512d) -> [f64; LANES] {
            let mut a = [0.0; LANES];
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), v) };
            a
        }
        #[inline(always)]
        fn add(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_add_pd(a, b) }
        }
        #[inline(always)]
        fn sub(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_sub_pd(a, b) }
        }
        #[inline(always)]
        fn mul(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_mul_pd(a, b) }
        }
        #[inline(always)]
        fn fma(self, a: __m512d, b: __m512d, c: __m512d) -> __m512d {
            unsafe { _mm512_fmadd_pd(a, b, c) }
        }
        #[inline(always)]
        fn fms(self, a: __m512d, b: __m512d, c: __m512d) -> __m512d {
            unsafe { _mm512_fmsub_pd(a, b, c) }
        }
        #[inline(always)]
        fn prefix(self, v: __m512d, carry: __m512d) -> __m512d {
            // Lane l ≥ k adds lane l − k; the lanes below k keep their value (as `prefix`).
            unsafe {
                let up1 = _mm512_permutexvar_pd(indices([0, 0, 1, 2, 3, 4, 5, 6]), v);
                let s1 = _mm512_mask_add_pd(v, 0b1111_1110, v, up1);
                let up2 = _mm512_permutexvar_pd(indices([0, 0, 0, 1, 2, 3, 4, 5]), s1);
                let s2 = _mm512_mask_add_pd(s1, 0b1111_1100, s1, up2);
                let up4 = _mm512_permutexvar_pd(indices([0, 0, 0, 0, 0, 1, 2, 3]), s2);
                let s4 = _mm512_mask_add_pd(s2, 0b1111_0000, s2, up4);
                _mm512_add_pd(carry, s4)
            }
        }
        #[inline(always)]
        fn last(self, v: __m512d) -> __m512d {
            unsafe { _mm512_permutexvar_pd(_mm512_set1_epi64(7), v) }
        }
        #[inline(always)]
        fn all_le(self, v: __m512d, limit: f64) -> bool {
            unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(v, _mm512_set1_pd(limit)) == 0xff }
        }
        #[inline(always)]
        fn points(self, x: __m512d, y: __m512d, out: &mut [[f64; 3]; LANES]) {
            // [x0 y0 0 x1 y1 0 x2 y2 | 0 x3 y3 0 x4 y4 0 x5 | y5 0 x6 y6 0 x7 y7 0];
            // index 8 + l picks y_l, masked-out lanes are 0.
            unsafe {
                let a = _mm512_maskz_permutex2var_pd(
                    0b1101_1011,
                    x,
                    indices([0, 8, 0, 1, 9, 0, 2, 10]),
                    y,
                );
                let b = _mm512_maskz_permutex2var_pd(
                    0b1011_0110,
                    x,
                    indices([0, 3, 11, 0, 4, 12, 0, 5]),
                    y,
                );
                let c = _mm512_maskz_permutex2var_pd(
                    0b0110_1101,
                    x,
                    indices([13, 0, 6, 14, 0, 7, 15, 0]),
                    y,
                );
                let p = out.as_mut_ptr().cast::<f64>();
                _mm512_storeu_pd(p, a);
                _mm512_storeu_pd(p.add(8), b);
                _mm512_storeu_pd(p.add(16), c);
            }
        }
        #[inline(always)]
        fn points_xyz(self, x: __m512d, y: __m512d, z: __m512d, out: &mut [[f64; 3]; LANES]) {
            // Through memory: no closures here (they would not be compiled for AVX-512).
            let (x, y, z) = (self.store(x), self.store(y), self.store(z));
            for l in 0..LANES {
                out[l] = [x[l], y[l], z[l]];
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod avx2 {
    //! [`Lanes`] in two AVX2 registers: lanes 0–3 and 4–7.
    //!
    //! Left to the compiler, the `[f64; 8]` lanes come out largely scalar under AVX2 (the
    //! prefix sum and the interleaved store do not map onto its in-lane shuffles), about
    //! twice as slow as this.

    use std::arch::x86_64::*;

    use super::{Kernel, LANES, Lanes, PiecewiseCubic, PlanarScratch, PlanarTip, walk};

    /// Proof that the processor has AVX2 and FMA: made only by [`detect`](Self::detect),
    /// which is what makes the intrinsics below sound to call.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(());

    /// Lanes 0–3 and 4–7.
    #[derive(Clone, Copy)]
    pub(crate) struct Pair(__m256d, __m256d);

    impl Avx2 {
        pub(crate) fn detect() -> Option<Avx2> {
            (std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma"))
            .then_some(Avx2(()))
        }

        /// The walk, compiled for AVX2 and FMA.
        pub(crate) fn run(
            self,
            profile: &PiecewiseCubic,
            scratch: &mut PlanarScratch,
            h: f64,
            points: &mut [[f64; 3]],
        ) -> PlanarTip {
            #[target_feature(enable = "avx2,fma")]
            fn run(
                simd: Avx2,
                p: &PiecewiseCubic,
                s: &mut PlanarScratch,
                h: f64,
                out: &mut [[f64; 3]],
            ) -> PlanarTip {
                walk(simd, p, s, h, out)
            }
            // SAFETY: `self` exists, so the processor has AVX2 and FMA.
            unsafe { run(self, profile, scratch, h, points) }
        }

        /// `kernel` over these lanes, compiled for AVX2 and FMA.
        pub(crate) fn kernel<K: Kernel>(self, kernel: K) -> K::Output {
            #[target_feature(enable = "avx2,fma")]
            fn run<K: Kernel>(simd: Avx2, kernel: K) -> K::Output {
                kernel.run(simd)
            }
            // SAFETY: `self` exists, so the processor has AVX2 and FMA.
            unsafe { run(self, kernel) }
        }
    }

    /// `f` on both halves.
    #[inline(always)]
    fn each(a: Pair, b: Pair, f: impl Fn(__m256d, __m256d) -> __m256d) -> Pair {
        Pair(f(a.0, b.0), f(a.1, b.1))
    }

    /// The points [x_l, y_l, 0] of four lanes, as three stores of four `f64` at `p`.
    ///
    /// # Safety
    /// AVX2 is present and `p` is valid for writing 12 `f64`.
    #[inline(always)]
    unsafe fn points4(x: __m256d, y: __m256d, p: *mut f64) {
        unsafe {
            let z = _mm256_setzero_pd();
            let xy = _mm256_unpacklo_pd(x, y); // x0 y0 x2 y2
            let y0 = _mm256_unpackhi_pd(y, z); // y1 0 y3 0
            let x0 = _mm256_blend_pd::<0b0101>(x, z); // 0 x1 0 x3
            _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(xy, x0)); // x0 y0 0 x1
            _mm256_storeu_pd(p.add(4), _mm256_permute2f128_pd::<0x30>(y0, xy)); // y1 0 x2 y2
            _mm256_storeu_pd(p.add(8), _mm256_permute2f128_pd::<0x31>(x0, y0)); // 0 x3 y3 0
        }
    }

    /// The points [x_l, y_l, z_l] of four lanes, as three stores of four `f64` at `p`.
    ///
    /// # Safety
    /// AVX2 is present and `p` is valid for writing 12 `f64`.
    #[inline(always)]
    unsafe fn points4_xyz(x: __m256d, y: __m256d, z: __m256d, p: *mut f64) {
        unsafe {
            let a = _mm256_unpacklo_pd(x, y); // x0 y0 x2 y2
            let b = _mm256_unpackhi_pd(x, y); // x1 y1 x3 y3
            let c = _mm256_shuffle_pd::<0b0000>(z, b); // z0 x1 z2 x3
            let d = _mm256_shuffle_pd::<0b1111>(b, z); // y1 z1 y3 z3
            _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(a, c)); // x0 y0 z0 x1
            _mm256_storeu_pd(p.add(4), _mm256_permute2f128_pd::<0x30>(d, a)); // y1 z1 x2 y2
            _mm256_storeu_pd(p.add(8), _mm256_permute2f128_pd::<0x31>(c, d)); // z2 x3 y3 z3
        }
    }

    // SAFETY (every `unsafe` below): an `Avx2` exists only when the processor has AVX2
    // and FMA; loads and stores read and write exactly the eight (or 24) `f64` of the
    // array they are given.
    impl Lanes for Avx2 {
        type V = Pair;
        const FUSED: bool = true;
        #[inline(always)]
        fn splat(self, x: f64) -> Pair {
            let v = unsafe { _mm256_set1_pd(x) };
            Pair(v, v)
        }
        #[inline(always)]
        fn load(self, a: &[f64; LANES]) -> Pair {
            unsafe {
                Pair(
                    _mm256_loadu_pd(a.as_ptr()),
                    _mm256_loadu_pd(a.as_ptr().add(4)),
                )
            }
        }
        #[inline(always)]
        fn store(self, v: Pair) -> [f64; LANES] {
            let mut a = [0.0; LANES];
            unsafe {
                _mm256_storeu_pd(a.as_mut_ptr(), v.0);
                _mm256_storeu_pd(a.as_mut_ptr().add(4), v.1);
            }
            a
        }
        #[inline(always)]
        fn add(self, a: Pair, b: Pair) -> Pair {
            each(a, b, |a, b| unsafe { _mm256_add_pd(a, b) })
        }
        #[inline(always)]
        fn sub(self, a: Pair, b: Pair) -> Pair {
            each(a, b, |a, b| unsafe { _mm256_sub_pd(a, b) })
        }
        #[inline(always)]
        fn mul(self, a: Pair, b: Pair) -> Pair {
            each(a, b, |a, b| unsafe { _mm256_mul_pd(a, b) })
        }
        #[inline(always)]
        fn fma(self, a: Pair, b: Pair, c: Pair) -> Pair {
            unsafe {
                Pair(
                    _mm256_fmadd_pd(a.0, b.0, c.0),
                    _mm256_fmadd_pd(a.1, b.1, c.1),
                )
            }
        }
        #[inline(always)]
        fn fms(self, a: Pair, b: Pair, c: Pair) -> Pair {
            unsafe {
                Pair(
                    _mm256_fmsub_pd(a.0, b.0, c.0),
                    _mm256_fmsub_pd(a.1, b.1, c.1),
                )
            }
        }
        #[inline(always)]
        fn prefix(self, v: Pair, carry: Pair) -> Pair {
            // Lane l ≥ k adds lane l − k. The lanes below k add −0, which leaves every
            // value as it is (−0 + −0 = −0, +0 + −0 = +0), as `prefix` leaves them.
            unsafe {
                let nz = _mm256_set1_pd(-0.0);
                let Pair(lo, hi) = v;
                // Up by one: (−0, lo0, lo1, lo2) and (lo3, hi0, hi1, hi2).
                let up_lo = _mm256_shuffle_pd::<0b0101>(_mm256_permute2f128_pd::<0x02>(lo, nz), lo);
                let up_hi = _mm256_shuffle_pd::<0b0101>(_mm256_permute2f128_pd::<0x21>(lo, hi), hi);
                let (lo, hi) = (_mm256_add_pd(lo, up_lo), _mm256_add_pd(hi, up_hi));
                // Up by two: (−0, −0, lo0, lo1) and (lo2, lo3, hi0, hi1).
                let up_lo = _mm256_permute2f128_pd::<0x02>(lo, nz);
                let up_hi = _mm256_permute2f128_pd::<0x21>(lo, hi);
                let (lo, hi) = (_mm256_add_pd(lo, up_lo), _mm256_add_pd(hi, up_hi));
                // Up by four: the upper half adds the lower; the lower keeps its value.
                let hi = _mm256_add_pd(hi, lo);
                Pair(_mm256_add_pd(carry.0, lo), _mm256_add_pd(carry.1, hi))
            }
        }
        #[inline(always)]
        fn last(self, v: Pair) -> Pair {
            let l = unsafe { _mm256_permute4x64_pd::<0xff>(v.1) };
            Pair(l, l)
        }
        #[inline(always)]
        fn all_le(self, v: Pair, limit: f64) -> bool {
            unsafe {
                let limit = _mm256_set1_pd(limit);
                let le = _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_LE_OQ>(v.0, limit),
                    _mm256_cmp_pd::<_CMP_LE_OQ>(v.1, limit),
                );
                _mm256_movemask_pd(le) == 0b1111
            }
        }
        #[inline(always)]
        fn points(self, x: Pair, y: Pair, out: &mut [[f64; 3]; LANES]) {
            let p = out.as_mut_ptr().cast::<f64>();
            // SAFETY: also, `out` is 24 contiguous `f64`: 12 from `p` and 12 from `p + 12`.
            unsafe {
                points4(x.0, y.0, p);
                points4(x.1, y.1, p.add(12));
            }
        }
        #[inline(always)]
        fn points_xyz(self, x: Pair, y: Pair, z: Pair, out: &mut [[f64; 3]; LANES]) {
            let p = out.as_mut_ptr().cast::<f64>();
            // SAFETY: also, `out` is 24 contiguous `f64`: 12 from `p` and 12 from `p + 12`.
            unsafe {
                points4_xyz(x.0, y.0, z.0, p);
                points4_xyz(x.1, y.1, z.1, p.add(12));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bragg_numeric::spline::{Extrapolation, SplineKind};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The output grid as the engine builds it: s = i·h, the last point exactly L.
    fn grid(samples: usize, length: f64) -> Vec<f64> {
        let half = 0.5 * (length / (samples - 1) as f64);
        let mut g: Vec<f64> = (0..samples).map(|i| (2 * i) as f64 * half).collect();
        g[samples - 1] = length;
        g
    }

    struct Case {
        profile: PiecewiseCubic,
        grid: Vec<f64>,
        h: f64,
    }

    /// Profiles with 1–5 knots on [0, L], every kind and extrapolation, curvatures up to
    /// `k_max` per mm, lengths 5–40 mm, and N from 2 to 40 plus the reference 351.
    fn cases(k_max: f64, seed: u64) -> Vec<Case> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::new();
        let samples = (2..=40).chain([351]);
        for (c, samples) in samples.enumerate() {
            let length = rng.random_range(5.0..40.0);
            let knots = 1 + c % 5;
            let mut x: Vec<f64> = (0..knots)
                .map(|_| rng.random_range(-2.0..length + 2.0))
                .collect();
            x.sort_by(f64::total_cmp);
            x.dedup();
            let y: Vec<f64> = x.iter().map(|_| rng.random_range(-k_max..k_max)).collect();
            let kind = [
                SplineKind::NotAKnot,
                SplineKind::Natural,
                SplineKind::Linear,
            ][c % 3];
            let extrapolation = [Extrapolation::Extend, Extrapolation::Constant][c % 2];
            let mut profile = PiecewiseCubic::with_capacity(5);
            profile.fit(kind, extrapolation, &x, &y).expect("fit");
            let g = grid(samples, length);
            out.push(Case {
                profile,
                h: length / (samples - 1) as f64,
                grid: g,
            });
        }
        out
    }

    fn run_portable(case: &Case) -> (Vec<[f64; 3]>, PlanarTip) {
        let mut scratch = PlanarScratch::new(&case.grid);
        let mut points = vec![[f64::NAN; 3]; case.grid.len()];
        let tip = walk(
            Portable::<true>,
            &case.profile,
            &mut scratch,
            case.h,
            &mut points,
        );
        (points, tip)
    }

    /// The walk without fused multiply-adds (the x86-64 baseline build).
    fn run_unfused(case: &Case) -> (Vec<[f64; 3]>, PlanarTip) {
        let mut scratch = PlanarScratch::new(&case.grid);
        let mut points = vec![[f64::NAN; 3]; case.grid.len()];
        let tip = walk(
            Portable::<false>,
            &case.profile,
            &mut scratch,
            case.h,
            &mut points,
        );
        (points, tip)
    }

    fn bits(points: &[[f64; 3]], tip: PlanarTip) -> Vec<u64> {
        let mut b: Vec<u64> = points.iter().flatten().map(|v| v.to_bits()).collect();
        b.extend([tip.cos, tip.sin, tip.angle_rad].map(f64::to_bits));
        b
    }

    /// The same walk by the textbook route: e^{iθ} from `sin_cos` at every point and the
    /// corrected trapezoidal sum one point after another.
    fn reference(case: &Case) -> Vec<[f64; 2]> {
        let h = case.h;
        let (c2, c4) = (h * h / 12.0, h.powi(4) / 720.0);
        let p = &case.profile;
        let a0 = p.antiderivative(case.grid[0]);
        let f = |s: f64| {
            let (k, k1, k2) = (p.eval(s), p.derivative(s), p.second_derivative(s));
            let (sin, cos) = (p.antiderivative(s) - a0).sin_cos();
            // F·f with F = −3c4·κκ' + i·(c4·(κ'' − κ³) − c2·κ).
            let (q, r) = (-3.0 * c4 * k * k1, c4 * (k2 - k * k * k) - c2 * k);
            ([cos, sin], [q * cos - r * sin, q * sin + r * cos])
        };
        let (_, corr0) = f(case.grid[0]);
        let mut sum = [0.5, 0.0];
        let mut out = vec![[0.0, 0.0]];
        for &s in &case.grid[1..] {
            let (fi, corr) = f(s);
            sum = [sum[0] + fi[0], sum[1] + fi[1]];
            let y = h * (sum[0] - 0.5 * fi[0]) + corr[0] - corr0[0];
            let x = h * (sum[1] - 0.5 * fi[1]) + corr[1] - corr0[1];
            out.push([x, y]);
        }
        out
    }

    /// Curvatures for each tier of `cis_lanes`: the four-term series (eight steps turn
    /// < 1/16), the six-term one, and `cis` lane by lane (coarse grids, tight bends).
    const TIERS: [f64; 3] = [0.02, 0.1, 1.0];

    /// The largest turn over eight grid steps (what decides the tier), first group included.
    fn largest_eight_step(case: &Case) -> f64 {
        let a: Vec<f64> = case
            .grid
            .iter()
            .map(|&s| case.profile.antiderivative(s))
            .collect();
        (1..a.len())
            .map(|i| (a[i] - if i > 8 { a[i - 8] } else { a[0] }).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_cases_reach_every_tier() {
        let turns: Vec<f64> = (0..TIERS.len())
            .flat_map(|t| cases(TIERS[t], 7 + t as u64))
            .map(|c| largest_eight_step(&c))
            .collect();
        for (lo, hi) in [
            (0.0, SERIES_LIMIT),
            (SERIES_LIMIT, SMALL_ANGLE),
            (SMALL_ANGLE, f64::INFINITY),
        ] {
            let count = turns.iter().filter(|&&d| d > lo && d <= hi).count();
            assert!(
                count >= 5,
                "{count} cases with the largest eight-step turn in ({lo}, {hi}]"
            );
        }
    }

    #[test]
    fn the_grouped_walk_matches_a_point_by_point_walk_with_sin_cos() {
        for (t, k_max) in TIERS.into_iter().enumerate() {
            for (case, run) in cases(k_max, 7 + t as u64)
                .iter()
                .flat_map(|c| [(c, run_portable(c)), (c, run_unfused(c))])
            {
                let (points, tip) = run;
                let want = reference(case);
                let n = points.len();
                for (i, (got, want)) in points.iter().zip(&want).enumerate() {
                    // Rounding only: at most ~1e-15 of the magnitudes per point walked.
                    let scale = case.grid[n - 1].max(want[0].abs()).max(want[1].abs());
                    // θ itself carries ~1e-16·|θ| and so does every angle derived from it.
                    let theta = case.profile.antiderivative(case.grid[i])
                        - case.profile.antiderivative(case.grid[0]);
                    let tol = 1e-15 * (i + 8) as f64 * scale * (1.0 + theta.abs());
                    assert!(
                        (got[0] - want[0]).abs() <= tol && (got[1] - want[1]).abs() <= tol,
                        "k_max {k_max}, N {n}, point {i}: {got:?} vs {want:?}"
                    );
                    assert_eq!(got[2], 0.0);
                }
                let theta = case.profile.antiderivative(case.grid[n - 1])
                    - case.profile.antiderivative(case.grid[0]);
                assert!((tip.angle_rad - theta).abs() <= 1e-12 * theta.abs().max(1.0));
                assert!((tip.cos - theta.cos()).abs() < 1e-13, "{k_max} {n}");
                assert!((tip.sin - theta.sin()).abs() < 1e-13, "{k_max} {n}");
            }
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        assert!(Simd::Baseline.available());
        assert!(Simd::in_use().available());
        for (t, k_max) in TIERS.into_iter().enumerate() {
            for case in cases(k_max, 100 + t as u64) {
                let (points, tip) = run_portable(&case);
                let want = bits(&points, tip);
                let mut scratch = PlanarScratch::new(&case.grid);
                let mut out = vec![[f64::NAN; 3]; case.grid.len()];
                let same_bits = |s: &Simd| *s != Simd::Baseline || BASELINE_FUSED;
                for simd in Simd::ALL
                    .into_iter()
                    .filter(|s| s.available() && same_bits(s))
                {
                    out.fill([f64::NAN; 3]);
                    let tip = integrate_with(simd, &case.profile, &mut scratch, case.h, &mut out);
                    assert_eq!(
                        bits(&out, tip),
                        want,
                        "{simd:?}, k_max {k_max}, N {}",
                        out.len()
                    );
                }
                // What the engine calls, whichever it picks.
                out.fill([f64::NAN; 3]);
                let tip = integrate(&case.profile, &mut scratch, case.h, &mut out);
                assert_eq!(bits(&out, tip), want, "dispatch, N {}", out.len());
            }
        }
    }
}
