//! Steps 12–13 for a spatial manipulator: the Bishop frame and the centreline.
//!
//! The frame R(s') = [N₁ T N₂] (columns in {cm_p}, right-handed, R(0) = I: N₁ = +x,
//! T = +y, N₂ = +z) turns with the body-frame rate ω = (k₂, τ, −k₁) in the basis
//! (N₁, T, N₂): R' = R·[ω]ₓ, which is T' = k₁N₁ + k₂N₂, N₁' = −k₁T − τN₂,
//! N₂' = −k₂T + τN₁ — the rotation-minimising (Bishop) frame for τ = 0, a frame twisting
//! about T at the rate τ otherwise. The engine has τ = 0 (the spline profiles k₁ along
//! N₁ = output x and k₂ along N₂ = output z); the walk takes τ as a third optional
//! profile so that a twist rate can be added without changing it.
//!
//! **Rotation: Magnus, local error O(h⁷).** Over each output step [s_i, s_i + h] the
//! frame advances by R_{i+1} = R_i·exp([Ω]ₓ). On the step ω is (up to the spline's knots)
//! a cubic in u = s − s_mid, ω = a₀ + a₁u + a₂u² + a₃u³, whose coefficients follow from
//! the jet (k, k'') at the step's ends; then
//!
//! ```text
//! Ω = ∫ω + h³/12·a₀×a₁ + h⁵/80·a₀×a₃ − h⁵/240·a₁×a₂ + h⁷/1344·a₂×a₃
//!        − h⁵/360·(a₀×a₂)×a₀ + h⁵/240·(a₀×a₁)×a₁ − h⁵/720·((a₀×a₁)×a₀)×a₀
//! ```
//!
//! — the exact curvature integral (the spline's antiderivative), the second Magnus term
//! of the cubic exactly, and the h⁵ parts of the third and fourth (coefficients by exact
//! rational integration over the ordered simplices; R' = R·[ω]ₓ flips the sign of the
//! even terms). The first omitted terms are O(h⁷) per step, so the global error is
//! O(h⁶); a step that straddles a knot of the profile loses the cubic's exactness in the
//! commutator terms only. Measured against an RK4 reference at 351 samples: 1.7e-11 mm
//! (165 mm needle-like), 2e-13 (35 mm), 6e-12 (200 mm), 2.4e-11 mm (400 mm), for bends
//! whose direction turns once or twice along the length, in every build. The walk
//! evaluates it on scaled coefficients A₀ = 2a₀, A₁ = h·a₁, E = 4a₂, F = 6h·a₃ (so
//! A₀ = S − h²E/8, A₁ = D − h²F/24 with S, D the sum and difference of k at the ends, E,
//! F those of k''), the powers of h and the rational factors folded into per-frame
//! constants. exp is the unit quaternion exp(Ω/2): the shortest series (cos and
//! sin x / x to x⁴) when every lane's |Ω| ≤ 1/128 (fine grids on gentle bends), a short
//! one (cos to x⁸, sin x / x to x⁶) up to |Ω| ≤ 1/16 (the default grids turn ≈ 0.02 rad
//! a step), a longer one up to |Ω| ≤ 1/4, sin/cos lane by lane beyond — each dropping
//! only terms below a twentieth of a rounding. The frame is a quaternion
//! product; its rotation matrix is taken from it with fused multiply-adds.
//!
//! **Position: Euler–Maclaurin, O(h⁶).** p = ∫ T by the corrected trapezoidal rule of the
//! planar walk on the vector T:
//!
//! ```text
//! ∫_{s_a}^{s_i} T = h·[Σ_{k=a}^{i} T_k − (T_a + T_i)/2] − h²/12·(T'_i − T'_a) + h⁴/720·(T'''_i − T'''_a)
//! ```
//!
//! with T^{(n)} = R·β_n in body coordinates: β₁ = ω × e_T = (k₁, 0, k₂), and for τ = 0
//! β₃ = (k₁'' − k₁K, −3(k₁k₁' + k₂k₂'), k₂'' − k₂K), K = k₁² + k₂². The walk carries
//! Σ T_k − v_a/h (v the end correction less h/2·e_T) so that each point is one h·Σ + R·v.
//! k' at a grid point is the derivative of the step's cubic (the step ending there; at a
//! segment's start, the step beginning there) — the spline's own k' but where the step
//! straddles a knot, a difference of order h²·Δk''' weighted by h⁴/240·k.
//!
//! **Lanes.** The grid steps 1…N−1 are cut into eight consecutive segments of M steps
//! (padded at the end with zero-length steps at s' = L; the tip's tangent is taken at its
//! own step, so they enter nothing). Lane l walks segment l from the identity: eight
//! independent chains, in eight `f64` lanes. The spline's jets (A, k, k'' of both
//! profiles) are taken in grid order and moved into the lanes by 8 × 8 transposes; a
//! short scalar pass chains the segments' end frames, and a last pass in the lanes moves
//! each segment's local points into place. The walk is written over the planar walk's
//! [`Lanes`] and run by [`Simd::run`] in the build chosen at run time (AVX-512, AVX2,
//! the baseline): every build performs the same IEEE operations with the same fused
//! multiply-adds, so the results are the same bits on every machine (tested) — but for
//! the x86-64 baseline, which has no FMA and rounds a·b + c twice (tested against the
//! RK4 reference like the others). Closures are kept out of the per-step code: they are
//! compiled without the build's target features, and LLVM does not always inline them.

use bragg_numeric::spline::{Ascending, PiecewiseCubic};

use crate::planar::{Kernel, LANES, Lanes, Simd};

/// |Ω|² up to which exp(Ω/2) is taken by the shortest series, cos x to x⁴ and sin x / x
/// to x⁴ (|Ω| ≤ 1/128, so x = |Ω|/2 ≤ 1/256: the first omitted terms x⁶/6! ≈ 4.9e-18 and
/// x⁶/7! ≈ 7e-19 are below a twentieth of a rounding). Steps of fine grids on gentle
/// bends (three-fiber-120 at 351 samples: ≤ 0.005 rad) stay below it.
const TINY_LIMIT: f64 = 1.0 / 16_384.0;
/// |Ω|² up to which exp(Ω/2) is taken by the short series (|Ω| ≤ 1/16, so x = |Ω|/2 ≤
/// 1/32: the first omitted terms x¹⁰/10! ≈ 2.4e-22 and x⁸/9! ≈ 2.5e-18 are below a
/// fortieth of a rounding). Steps of the default grids turn by ≈ 0.02 rad.
const SHORT_LIMIT: f64 = 1.0 / 256.0;
/// |Ω|² up to which the long series is used (|Ω| ≤ 1/4, x ≤ 1/8: x¹²/12! ≈ 3e-20);
/// coarser grids take sin/cos.
const SERIES_LIMIT: f64 = 1.0 / 16.0;

// cos x = Σ (−1)^k x^{2k}/(2k)!, sin x / x = Σ (−1)^k x^{2k}/(2k+1)!.
const C2: f64 = -1.0 / 2.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;
const C10: f64 = -1.0 / 3_628_800.0;
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5_040.0;
const S9: f64 = 1.0 / 362_880.0;
const S11: f64 = -1.0 / 39_916_800.0;

/// The spatial walk's scratch: the padded grid, the two profiles' jets on it (in grid
/// order and lane-interleaved), and each segment's local points.
#[derive(Debug, Clone)]
pub(crate) struct SpatialScratch {
    /// Steps per segment, M.
    segment: usize,
    /// The output grid padded with copies of its last point to 1 + 8M points.
    grid: Ascending,
    /// Per profile: A = ∫k, k, k'' on `grid`.
    jet: [[Vec<f64>; 3]; 2],
    /// The six columns of `jet` lane-interleaved: slot 8g + l is grid point l·M + g
    /// (g = 0…M), step g of segment l.
    lanes: [Vec<f64>; 6],
    /// Local points of the segments, lane-interleaved: slot 8(g − 1) + l is step g of
    /// segment l, in segment l's starting frame (padded with zeros to whole blocks of
    /// eight steps).
    local: [Vec<f64>; 3],
}

impl SpatialScratch {
    /// Scratch for the output grid `grid` (N ≥ 2 points).
    pub(crate) fn new(grid: &[f64]) -> SpatialScratch {
        let segment = (grid.len() - 1).div_ceil(LANES).max(1);
        let padded = 1 + segment * LANES;
        let last = grid[grid.len() - 1];
        let mut g = grid.to_vec();
        g.resize(padded, last);
        // Room for the 8 × 8 blocks of the transpose: steps 0…M in whole blocks of eight,
        // read from grid point l·M + g up to 7M + 8·⌈(M + 1)/8⌉ − 1.
        let blocks = (segment + 1).div_ceil(LANES);
        let column = || vec![0.0; (LANES - 1) * segment + blocks * LANES];
        SpatialScratch {
            segment,
            grid: Ascending::new(g).expect("the output grid ascends"),
            jet: std::array::from_fn(|_| std::array::from_fn(|_| column())),
            lanes: std::array::from_fn(|_| vec![0.0; blocks * LANES * LANES]),
            // Whole blocks of eight steps for the transpose of the last pass.
            local: std::array::from_fn(|_| vec![0.0; segment.div_ceil(LANES) * LANES * LANES]),
        }
    }
}

/// The end of the spatial walk: the tip's tangent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpatialTip {
    /// The tip's Bishop frame: columns are the images of x (N₁), y (T) and z (N₂).
    pub rotation: [[f64; 3]; 3],
}

impl SpatialTip {
    /// The tip tangent: the frame's y column.
    pub fn tangent(&self) -> [f64; 3] {
        let r = &self.rotation;
        [r[0][1], r[1][1], r[2][1]]
    }
}

/// Fill `points` (the N grid points, step `h`) from the curvature profiles `k1` (along
/// N₁) and `k2` (along N₂), with no twist.
pub(crate) fn integrate(
    k1: &PiecewiseCubic,
    k2: &PiecewiseCubic,
    scratch: &mut SpatialScratch,
    h: f64,
    points: &mut [[f64; 3]],
) -> SpatialTip {
    integrate_with(Simd::in_use(), k1, k2, scratch, h, points)
}

/// [`integrate`] with the given build (the baseline if this processor lacks it).
pub(crate) fn integrate_with(
    simd: Simd,
    k1: &PiecewiseCubic,
    k2: &PiecewiseCubic,
    scratch: &mut SpatialScratch,
    h: f64,
    points: &mut [[f64; 3]],
) -> SpatialTip {
    simd.run(Walk {
        k1,
        k2,
        scratch,
        h,
        points,
    })
}

/// The walk's arguments, as a [`Kernel`].
struct Walk<'a> {
    k1: &'a PiecewiseCubic,
    k2: &'a PiecewiseCubic,
    scratch: &'a mut SpatialScratch,
    h: f64,
    points: &'a mut [[f64; 3]],
}

impl Kernel for Walk<'_> {
    type Output = SpatialTip;
    #[inline(always)]
    fn run<L: Lanes>(self, simd: L) -> SpatialTip {
        walk(simd, self.k1, self.k2, self.scratch, self.h, self.points)
    }
}

/// A unit quaternion [w, x, y, z] (rotation v ↦ q·v·q̄).
type Quat = [f64; 4];

/// a·b (Hamilton): the rotation of b, then of a.
fn quat_mul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The rotation matrix of q, rows.
fn quat_matrix(q: Quat) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz) = (x * y, x * z, y * z);
    let (wx, wy, wz) = (w * x, w * y, w * z);
    [
        [1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)],
        [2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)],
        [2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)],
    ]
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// (cos x, ½·sin x / x) for x = |Ω|/2 with z = |Ω|² > [`SERIES_LIMIT`]: coarse grids.
#[cold]
#[inline(never)]
fn half_angle_each(z: &[f64; LANES]) -> ([f64; LANES], [f64; LANES]) {
    let mut c = [0.0; LANES];
    let mut s = [0.0; LANES];
    for l in 0..LANES {
        let x = 0.5 * z[l].sqrt();
        if x > 0.0 {
            let (sin, cos) = x.sin_cos();
            (c[l], s[l]) = (cos, 0.5 * (sin / x));
        } else {
            (c[l], s[l]) = (1.0, 0.5);
        }
    }
    (c, s)
}

/// v = −h²/12·β₁ + h⁴/720·β₃ − (h/2)·e_T at a grid point in body coordinates, from each
/// profile's (k, k'', h·k'); `c` = [−h²/12, h⁴/720, −3h³/720, −h/2].
#[inline(always)]
fn body_vector<L: Lanes>(simd: L, c: [L::V; 4], p1: [L::V; 3], p2: [L::V; 3]) -> [L::V; 3] {
    let [cc2, cc4, c3c4, half_h] = c;
    let [k1, e1, d1] = p1;
    let [k2, e2, d2] = p2;
    let kk = simd.fma(k1, k1, simd.mul(k2, k2));
    let vx = simd.fma(cc4, simd.fnma(k1, kk, e1), simd.mul(cc2, k1));
    let vy = simd.fma(c3c4, simd.fma(k1, d1, simd.mul(k2, d2)), half_h);
    let vz = simd.fma(cc4, simd.fnma(k2, kk, e2), simd.mul(cc2, k2));
    [vx, vy, vz]
}

/// The step's cubic ω = a₀ + a₁u + a₂u² + a₃u³ (u = s − s_mid) of one component, from the
/// value k and k'' at the step's ends a and b (exact for a cubic piece), scaled:
/// [2a₀, h·a₁, 4a₂, 6h·a₃] = [S − h²/8·E, D − h²/24·F, E, F] with S = k_b + k_a,
/// D = k_b − k_a, E = k''_b + k''_a, F = k''_b − k''_a; `c_a0` = h²/8, `c_a1` = h²/24.
#[inline(always)]
fn scaled_coefficients<L: Lanes>(
    simd: L,
    c_a0: L::V,
    c_a1: L::V,
    kb: L::V,
    ka: L::V,
    eb: L::V,
    ea: L::V,
) -> [L::V; 4] {
    let (e, f) = (simd.add(eb, ea), simd.sub(eb, ea));
    let a0 = simd.fnma(c_a0, e, simd.add(kb, ka));
    let a1 = simd.fnma(c_a1, f, simd.sub(kb, ka));
    [a0, a1, e, f]
}

/// Block `b` of a lane-interleaved column: its eight rows, for [`Lanes::transpose`].
#[inline(always)]
fn block_rows(c: &[[f64; LANES]], b: usize) -> [&[f64; LANES]; LANES] {
    let rows = &c[b * LANES..(b + 1) * LANES];
    [
        &rows[0], &rows[1], &rows[2], &rows[3], &rows[4], &rows[5], &rows[6], &rows[7],
    ]
}

/// The walk; see the module documentation.
#[inline(always)]
fn walk<L: Lanes>(
    simd: L,
    k1: &PiecewiseCubic,
    k2: &PiecewiseCubic,
    scratch: &mut SpatialScratch,
    h: f64,
    points: &mut [[f64; 3]],
) -> SpatialTip {
    let n = points.len();
    let m = scratch.segment;
    let SpatialScratch {
        grid,
        jet,
        lanes,
        local,
        ..
    } = scratch;
    for (profile, [a, k, e]) in [k1, k2].into_iter().zip(jet.iter_mut()) {
        profile.jet_derived(L::FUSED, grid, a, [k, e], |v, _, c| [v, c]);
    }
    // Into lanes: lane l of step g is grid point l·M + g.
    for (col, out) in jet.iter().flatten().zip(lanes.iter_mut()) {
        let (out, _) = out.as_chunks_mut::<LANES>();
        for (b, out) in out.chunks_exact_mut(LANES).enumerate() {
            let row = |l: usize| -> &[f64; LANES] {
                let start = l * m + b * LANES;
                (&col[start..start + LANES])
                    .try_into()
                    .expect("columns hold whole blocks")
            };
            let t = simd.transpose([
                row(0),
                row(1),
                row(2),
                row(3),
                row(4),
                row(5),
                row(6),
                row(7),
            ]);
            for (o, t) in out.iter_mut().zip(t) {
                *o = simd.store(t);
            }
        }
    }
    let [a1, v1, e1, a2, v2, e2] = lanes.each_ref().map(|c| c.as_chunks::<LANES>().0);
    let h2 = h * h;
    let h4 = h2 * h2;
    // v = −h²/12·β₁ + h⁴/720·β₃ − (h/2)·e_T at a grid point, body coordinates.
    let (cc2, cc4, c3c4, half_h) = (
        simd.splat(-h2 / 12.0),
        simd.splat(h4 / 720.0),
        simd.splat(-h4 / (240.0 * h)),
        simd.splat(-0.5 * h),
    );
    let body_c = [cc2, cc4, c3c4, half_h];

    // Step 0 of every segment: its starting point.
    let mut prev_a = [simd.load(&a1[0]), simd.load(&a2[0])];
    let mut prev_k = [simd.load(&v1[0]), simd.load(&v2[0])];
    let mut prev_e = [simd.load(&e1[0]), simd.load(&e2[0])];
    let (c_a0, c_a1) = (simd.splat(h2 / 8.0), simd.splat(h2 / 24.0));
    // h·k' at the step's ends from its cubic: A₁ ∓ h²/4·E + h²/8·F.
    let (c_de, c_df) = (simd.splat(h2 / 4.0), simd.splat(h2 / 8.0));
    let start_v = {
        let (k, e) = (
            [simd.load(&v1[1]), simd.load(&v2[1])],
            [simd.load(&e1[1]), simd.load(&e2[1])],
        );
        let [_, p1, pe, pf] =
            scaled_coefficients(simd, c_a0, c_a1, k[0], prev_k[0], e[0], prev_e[0]);
        let [_, r1, re, rf] =
            scaled_coefficients(simd, c_a0, c_a1, k[1], prev_k[1], e[1], prev_e[1]);
        let d1 = simd.fnma(c_de, pe, simd.fma(c_df, pf, p1));
        let d2 = simd.fnma(c_de, re, simd.fma(c_df, rf, r1));
        body_vector(
            simd,
            body_c,
            [prev_k[0], prev_e[0], d1],
            [prev_k[1], prev_e[1], d2],
        )
    };
    let (zero, one) = (simd.splat(0.0), simd.splat(1.0));
    // The segment's frame relative to its start, a quaternion per lane.
    let mut q = [one, zero, zero, zero];
    // Σ_{k=a+1}^{i} T_k − v_a/h, so that p_i = h·sum + R_i·v_i.
    let inv = simd.splat(-1.0 / h);
    let mut sum = [
        simd.mul(start_v[0], inv),
        simd.mul(start_v[1], inv),
        simd.mul(start_v[2], inv),
    ];
    let (c_y1, c_y2, c_g, c_h) = (
        simd.splat(h2 / 24.0),
        simd.splat(h4 / 5760.0),
        simd.splat(h4 / 960.0),
        simd.splat(h4 * h2 / 32256.0),
    );
    let (c_u0, c_u1) = (simd.splat(h4 * h / 5760.0), simd.splat(-h2 * h / 480.0));
    let ch = simd.splat(h);
    // The step to the tip: segment l_tip, step g_tip.
    let l_tip = (n - 2) / m;
    let g_tip = n - 1 - l_tip * m;
    let mut q_tip = q;
    let [lx, ly, lz] = local;
    let (lx, _) = lx.as_chunks_mut::<LANES>();
    let (ly, _) = ly.as_chunks_mut::<LANES>();
    let (lz, _) = lz.as_chunks_mut::<LANES>();
    for g in 1..=m {
        let a = [simd.load(&a1[g]), simd.load(&a2[g])];
        let k = [simd.load(&v1[g]), simd.load(&v2[g])];
        let e = [simd.load(&e1[g]), simd.load(&e2[g])];
        // ω on the step as a cubic in u = s − s_mid, ω = a₀ + a₁u + a₂u² + a₃u³, per
        // component from the jet at both ends, scaled: A₀ = 2a₀, A₁ = h·a₁, E = 4a₂,
        // F = 6h·a₃.
        let [p0, p1, pe, pf] =
            scaled_coefficients(simd, c_a0, c_a1, k[0], prev_k[0], e[0], prev_e[0]);
        let [r0, r1, re, rf] =
            scaled_coefficients(simd, c_a0, c_a1, k[1], prev_k[1], e[1], prev_e[1]);
        // ω = (k₂, 0, −k₁): X × Y = (Y_p·X_r − X_p·Y_r)·e_T.
        let t01 = simd.fms(p1, r0, simd.mul(p0, r1));
        // (A₀ × F − A₁ × E)·e_T and (E × F)·e_T.
        let tg = simd.fma(
            p1,
            re,
            simd.fnma(pe, r1, simd.fms(pf, r0, simd.mul(p0, rf))),
        );
        let tef = simd.fms(pf, re, simd.mul(pe, rf));
        let t0e = simd.fms(pe, r0, simd.mul(p0, re));
        let kk0 = simd.fma(p0, p0, simd.mul(r0, r0));
        let i1 = simd.sub(a[0], prev_a[0]);
        let i2 = simd.sub(a[1], prev_a[1]);
        let (u0, u1) = (simd.mul(c_u0, t0e), simd.mul(c_u1, t01));
        let ox = simd.fma(u0, p0, simd.fma(u1, p1, i2));
        let oz = simd.fma(u0, r0, simd.fms(u1, r1, i1));
        let oy = simd.fma(
            t01,
            simd.fma(c_y2, kk0, c_y1),
            simd.fma(c_g, tg, simd.mul(c_h, tef)),
        );
        let z = simd.fma(ox, ox, simd.fma(oy, oy, simd.mul(oz, oz)));
        // exp(Ω/2) = (cos x, (sin x / x)·Ω/2), x = |Ω|/2, x² = z/4.
        let (cw, sx) = if simd.all_le(z, TINY_LIMIT) {
            let cw = simd.fma(
                z,
                simd.fma(z, simd.splat(C4 / 16.0), simd.splat(C2 / 4.0)),
                one,
            );
            let sx = simd.fma(
                z,
                simd.fma(z, simd.splat(S5 / 32.0), simd.splat(S3 / 8.0)),
                simd.splat(0.5),
            );
            (cw, sx)
        } else if simd.all_le(z, SHORT_LIMIT) {
            let cw = simd.fma(
                z,
                simd.fma(
                    z,
                    simd.fma(
                        z,
                        simd.fma(z, simd.splat(C8 / 256.0), simd.splat(C6 / 64.0)),
                        simd.splat(C4 / 16.0),
                    ),
                    simd.splat(C2 / 4.0),
                ),
                one,
            );
            let sx = simd.fma(
                z,
                simd.fma(
                    z,
                    simd.fma(z, simd.splat(S7 / 128.0), simd.splat(S5 / 32.0)),
                    simd.splat(S3 / 8.0),
                ),
                simd.splat(0.5),
            );
            (cw, sx)
        } else if simd.all_le(z, SERIES_LIMIT) {
            let pc = simd.fma(
                z,
                simd.fma(z, simd.splat(C10 / 1024.0), simd.splat(C8 / 256.0)),
                simd.splat(C6 / 64.0),
            );
            let cw = simd.fma(
                z,
                simd.fma(
                    z,
                    simd.fma(z, pc, simd.splat(C4 / 16.0)),
                    simd.splat(C2 / 4.0),
                ),
                one,
            );
            let ps = simd.fma(
                z,
                simd.fma(z, simd.splat(S11 / 2048.0), simd.splat(S9 / 512.0)),
                simd.splat(S7 / 128.0),
            );
            let sx = simd.fma(
                z,
                simd.fma(
                    z,
                    simd.fma(z, ps, simd.splat(S5 / 32.0)),
                    simd.splat(S3 / 8.0),
                ),
                simd.splat(0.5),
            );
            (cw, sx)
        } else {
            let (cw, sx) = half_angle_each(&simd.store(z));
            (simd.load(&cw), simd.load(&sx))
        };
        let r = [cw, simd.mul(sx, ox), simd.mul(sx, oy), simd.mul(sx, oz)];
        // q ← q·r.
        q = [
            simd.fnma(
                q[3],
                r[3],
                simd.fnma(q[2], r[2], simd.fnma(q[1], r[1], simd.mul(q[0], r[0]))),
            ),
            simd.fnma(
                q[3],
                r[2],
                simd.fma(q[2], r[3], simd.fma(q[1], r[0], simd.mul(q[0], r[1]))),
            ),
            simd.fma(
                q[3],
                r[1],
                simd.fma(q[2], r[0], simd.fnma(q[1], r[3], simd.mul(q[0], r[2]))),
            ),
            simd.fma(
                q[3],
                r[0],
                simd.fnma(q[2], r[1], simd.fma(q[1], r[2], simd.mul(q[0], r[3]))),
            ),
        ];
        if g == g_tip {
            q_tip = q;
        }
        // The rotation matrix of q (a unit quaternion).
        let [w, x, y, zq] = q;
        let (x2, y2, z2) = (simd.add(x, x), simd.add(y, y), simd.add(zq, zq));
        let (wx, wy, wz) = (simd.mul(w, x2), simd.mul(w, y2), simd.mul(w, z2));
        let tz = simd.fnma(zq, z2, one);
        let rm = [
            [
                simd.fnma(y, y2, tz),
                simd.fms(x, y2, wz),
                simd.fma(x, z2, wy),
            ],
            [
                simd.fma(x, y2, wz),
                simd.fnma(x, x2, tz),
                simd.fms(y, z2, wx),
            ],
            [
                simd.fms(x, z2, wy),
                simd.fma(y, z2, wx),
                simd.fnma(x, x2, simd.fnma(y, y2, one)),
            ],
        ];
        let v = body_vector(
            simd,
            body_c,
            [k[0], e[0], simd.fma(c_de, pe, simd.fma(c_df, pf, p1))],
            [k[1], e[1], simd.fma(c_de, re, simd.fma(c_df, rf, r1))],
        );
        let slot = g - 1;
        for (row, out) in [&mut lx[slot], &mut ly[slot], &mut lz[slot]]
            .into_iter()
            .enumerate()
        {
            sum[row] = simd.add(sum[row], rm[row][1]);
            let rv = simd.fma(
                rm[row][0],
                v[0],
                simd.fma(rm[row][1], v[1], simd.mul(rm[row][2], v[2])),
            );
            *out = simd.store(simd.fma(ch, sum[row], rv));
        }
        prev_a = a;
        prev_k = k;
        prev_e = e;
    }

    // Chain the segments: segment l starts where segment l − 1 ends.
    // No closures (`map`): they would not be compiled for the build.
    let q_end = [
        simd.store(q[0]),
        simd.store(q[1]),
        simd.store(q[2]),
        simd.store(q[3]),
    ];
    let q_tip = [
        simd.store(q_tip[0]),
        simd.store(q_tip[1]),
        simd.store(q_tip[2]),
        simd.store(q_tip[3]),
    ];
    let mut frame: Quat = [1.0, 0.0, 0.0, 0.0];
    let mut origin = [0.0; 3];
    let mut frames = [[[0.0; LANES]; 3]; 3];
    let mut origins = [[0.0; LANES]; 3];
    let mut tip_frame = frame;
    for l in 0..LANES {
        let rm = quat_matrix(frame);
        for r in 0..3 {
            origins[r][l] = origin[r];
            for col in 0..3 {
                frames[r][col][l] = rm[r][col];
            }
        }
        if l == l_tip {
            tip_frame = quat_mul(frame, [q_tip[0][l], q_tip[1][l], q_tip[2][l], q_tip[3][l]]);
        }
        let end = [lx[m - 1][l], ly[m - 1][l], lz[m - 1][l]];
        let p = mat_vec(&rm, end);
        origin = [origin[0] + p[0], origin[1] + p[1], origin[2] + p[2]];
        frame = quat_mul(frame, [q_end[0][l], q_end[1][l], q_end[2][l], q_end[3][l]]);
    }
    // Each segment's points into place, eight steps at a time: the 8 × 8 transpose of a
    // block of local points gives eight consecutive points of one segment per vector,
    // moved by that segment's frame and stored interleaved. Points l·M + 8b + 1 + j of
    // block b: blocks are taken last first and segments in order, so that the block that
    // runs past its segment's end (M not a multiple of eight) writes its surplus before
    // the segments after it write theirs.
    points[0] = [0.0; 3];
    let blocks = m.div_ceil(LANES);
    for b in (0..blocks).rev() {
        let tx = simd.transpose(block_rows(lx, b));
        let ty = simd.transpose(block_rows(ly, b));
        let tz = simd.transpose(block_rows(lz, b));
        for l in 0..LANES {
            let start = l * m + b * LANES + 1;
            if start >= n {
                break;
            }
            let (x, y, z) = (tx[l], ty[l], tz[l]);
            let mut p = [simd.splat(0.0); 3];
            for r in 0..3 {
                let f = &frames[r];
                let v = simd.fma(simd.splat(f[2][l]), z, simd.splat(origins[r][l]));
                p[r] = simd.fma(simd.splat(f[0][l]), x, simd.fma(simd.splat(f[1][l]), y, v));
            }
            match points.get_mut(start..start + LANES) {
                Some(out) => {
                    let out: &mut [[f64; 3]; LANES] = out.try_into().expect("eight points");
                    simd.points_xyz(p[0], p[1], p[2], out);
                }
                None => {
                    let mut block = [[0.0; 3]; LANES];
                    simd.points_xyz(p[0], p[1], p[2], &mut block);
                    points[start..].copy_from_slice(&block[..n - start]);
                }
            }
        }
    }
    SpatialTip {
        rotation: quat_matrix(tip_frame),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar::Portable;
    use bragg_numeric::spline::{Extrapolation, SplineKind};

    /// The output grid as the engine builds it: s = i·h, the last point exactly L.
    fn grid(samples: usize, length: f64) -> Vec<f64> {
        let half = 0.5 * (length / (samples - 1) as f64);
        let mut g: Vec<f64> = (0..samples).map(|i| (2 * i) as f64 * half).collect();
        g[samples - 1] = length;
        g
    }

    /// The curvature vector κ·(cos ψ, sin ψ), ψ = a·s + b·s², through `knots` evenly
    /// spaced knots on [x0, x1], as not-a-knot splines (the engine's profiles).
    fn profiles(
        kappa: f64,
        a: f64,
        b: f64,
        knots: usize,
        (x0, x1): (f64, f64),
    ) -> (PiecewiseCubic, PiecewiseCubic) {
        let x: Vec<f64> = (0..knots)
            .map(|i| x0 + (x1 - x0) * i as f64 / (knots - 1) as f64)
            .collect();
        let psi = |s: f64| a * s + b * s * s;
        let y1: Vec<f64> = x.iter().map(|&s| kappa * psi(s).cos()).collect();
        let y2: Vec<f64> = x.iter().map(|&s| kappa * psi(s).sin()).collect();
        let mut p1 = PiecewiseCubic::with_capacity(knots);
        let mut p2 = PiecewiseCubic::with_capacity(knots);
        p1.fit(SplineKind::NotAKnot, Extrapolation::Extend, &x, &y1)
            .expect("fit");
        p2.fit(SplineKind::NotAKnot, Extrapolation::Extend, &x, &y2)
            .expect("fit");
        (p1, p2)
    }

    fn run(k1: &PiecewiseCubic, k2: &PiecewiseCubic, g: &[f64]) -> (Vec<[f64; 3]>, SpatialTip) {
        run_in(Build::Engine, k1, k2, g)
    }

    /// Which lanes a test walks in.
    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Build {
        /// What the engine calls.
        Engine,
        /// One of the run-time builds.
        Simd(Simd),
        /// The portable lanes with fused multiply-adds (`mul_add`), on any machine.
        Fused,
        /// The portable lanes without (the x86-64 baseline build).
        Unfused,
    }

    /// Every build this machine runs, and the two portable ones.
    fn builds() -> Vec<Build> {
        let mut b = vec![Build::Engine, Build::Fused, Build::Unfused];
        b.extend(
            Simd::ALL
                .into_iter()
                .filter(|s| s.available())
                .map(Build::Simd),
        );
        b
    }

    fn run_in(
        build: Build,
        k1: &PiecewiseCubic,
        k2: &PiecewiseCubic,
        g: &[f64],
    ) -> (Vec<[f64; 3]>, SpatialTip) {
        let mut scratch = SpatialScratch::new(g);
        let mut points = vec![[f64::NAN; 3]; g.len()];
        let h = g[g.len() - 1] / (g.len() - 1) as f64;
        let s = &mut scratch;
        let tip = match build {
            Build::Engine => integrate(k1, k2, s, h, &mut points),
            Build::Simd(simd) => integrate_with(simd, k1, k2, s, h, &mut points),
            Build::Fused => walk(Portable::<true>, k1, k2, s, h, &mut points),
            Build::Unfused => walk(Portable::<false>, k1, k2, s, h, &mut points),
        };
        (points, tip)
    }

    /// An independent reference: classical RK4 on the quaternion and position ODE
    /// q' = ½·q·(0, ω), p' = R(q)·e_T, ω = (k₂, 0, −k₁), with the spline *values* at the
    /// stages, `sub` steps per output step. Returns the points and the tip tangent.
    fn rk4(
        k1: &PiecewiseCubic,
        k2: &PiecewiseCubic,
        g: &[f64],
        sub: usize,
    ) -> (Vec<[f64; 3]>, [f64; 3]) {
        type State = [f64; 7];
        let rate = |s: f64, y: &State| -> State {
            let q = [y[0], y[1], y[2], y[3]];
            let w = [0.0, k2.eval(s), 0.0, -k1.eval(s)];
            let dq = quat_mul(q, w);
            let t = quat_matrix(q);
            [
                0.5 * dq[0],
                0.5 * dq[1],
                0.5 * dq[2],
                0.5 * dq[3],
                t[0][1],
                t[1][1],
                t[2][1],
            ]
        };
        let axpy =
            |y: &State, a: f64, k: &State| -> State { std::array::from_fn(|i| y[i] + a * k[i]) };
        let mut y: State = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut out = vec![[0.0; 3]];
        for w in g.windows(2) {
            let hs = (w[1] - w[0]) / sub as f64;
            for j in 0..sub {
                let s = w[0] + j as f64 * hs;
                let r1 = rate(s, &y);
                let r2 = rate(s + 0.5 * hs, &axpy(&y, 0.5 * hs, &r1));
                let r3 = rate(s + 0.5 * hs, &axpy(&y, 0.5 * hs, &r2));
                let r4 = rate(s + hs, &axpy(&y, hs, &r3));
                y = std::array::from_fn(|i| {
                    y[i] + hs / 6.0 * (r1[i] + 2.0 * r2[i] + 2.0 * r3[i] + r4[i])
                });
            }
            out.push([y[4], y[5], y[6]]);
        }
        let t = quat_matrix([y[0], y[1], y[2], y[3]]);
        (out, [t[0][1], t[1][1], t[2][1]])
    }

    /// The RK4 reference with `sub` and 2·`sub` steps, Richardson-extrapolated; asserts
    /// that its own error estimate is below `tol`.
    fn reference(
        k1: &PiecewiseCubic,
        k2: &PiecewiseCubic,
        g: &[f64],
        sub: usize,
        tol: f64,
    ) -> (Vec<[f64; 3]>, [f64; 3]) {
        let (coarse, _) = rk4(k1, k2, g, sub);
        let (fine, tip) = rk4(k1, k2, g, 2 * sub);
        let mut worst: f64 = 0.0;
        let best: Vec<[f64; 3]> = coarse
            .iter()
            .zip(&fine)
            .map(|(c, f)| {
                std::array::from_fn(|i| {
                    let e = (f[i] - c[i]) / 15.0;
                    worst = worst.max(e.abs());
                    f[i] + e
                })
            })
            .collect();
        assert!(worst < tol, "RK4 reference not converged: {worst:e}");
        (best, tip)
    }

    fn max_error(got: &[[f64; 3]], want: &[[f64; 3]]) -> f64 {
        got.iter()
            .zip(want)
            .flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs()))
            .fold(0.0, f64::max)
    }

    struct Shape {
        name: &'static str,
        length: f64,
        samples: usize,
        kappa: f64,
        a: f64,
        b: f64,
        knots: usize,
    }

    /// Bends whose direction turns along the length: needle-like, the reference CDM,
    /// a catheter and a long sensor, all at the default 351 samples.
    fn shapes() -> Vec<Shape> {
        use std::f64::consts::TAU;
        vec![
            Shape {
                name: "needle 165 mm",
                length: 165.0,
                samples: 351,
                kappa: 0.01,
                a: TAU / 165.0,
                b: 1e-4,
                knots: 9,
            },
            Shape {
                name: "CDM 35 mm",
                length: 35.0,
                samples: 351,
                kappa: 0.045,
                a: TAU / 35.0,
                b: 2e-3,
                knots: 5,
            },
            Shape {
                name: "catheter 200 mm",
                length: 200.0,
                samples: 351,
                kappa: 0.02,
                a: 2.0 * TAU / 200.0,
                b: 0.0,
                knots: 11,
            },
            Shape {
                name: "sensor 400 mm",
                length: 400.0,
                samples: 351,
                kappa: 0.01,
                a: TAU / 200.0,
                b: 1e-5,
                knots: 15,
            },
        ]
    }

    /// A constant curvature vector turns the frame about a fixed axis, which the Magnus
    /// step gives exactly at any step: the tip tangent is the circle's, also on grids so
    /// coarse that a step turns by more than the series allow (sin/cos per lane).
    #[test]
    fn constant_curvature_gives_the_circles_tangent_at_any_step() {
        for (kappa, psi, length) in [
            (0.02_f64, 0.7_f64, 150.0_f64),
            (0.01, -2.0, 400.0),
            (0.04, 3.0, 35.0),
        ] {
            let (k1, k2) = {
                // Direction ψ: (κ cos ψ, κ sin ψ) as constants.
                let x = [0.0, length];
                let mut p1 = PiecewiseCubic::with_capacity(2);
                let mut p2 = PiecewiseCubic::with_capacity(2);
                let (c1, c2) = (kappa * psi.cos(), kappa * psi.sin());
                p1.fit(SplineKind::NotAKnot, Extrapolation::Extend, &x, &[c1, c1])
                    .expect("fit");
                p2.fit(SplineKind::NotAKnot, Extrapolation::Extend, &x, &[c2, c2])
                    .expect("fit");
                (p1, p2)
            };
            let turn = kappa * length;
            let want = [turn.sin() * psi.cos(), turn.cos(), turn.sin() * psi.sin()];
            for samples in (2..=12).chain([351]) {
                let g = grid(samples, length);
                let (points, tip) = run(&k1, &k2, &g);
                for (got, want) in tip.tangent().iter().zip(want) {
                    assert!((got - want).abs() < 1e-13, "N {samples}: {got} vs {want}");
                }
                assert!(points.iter().flatten().all(|v| v.is_finite()));
            }
        }
    }

    /// Every build, the x86-64 baseline without fused multiply-adds included.
    #[test]
    fn turning_bends_match_an_rk4_reference() {
        for s in shapes() {
            let (k1, k2) = profiles(s.kappa, s.a, s.b, s.knots, (0.0, s.length));
            let g = grid(s.samples, s.length);
            let (want, want_tip) = reference(&k1, &k2, &g, 16, 1e-11);
            for build in builds() {
                let (points, tip) = run_in(build, &k1, &k2, &g);
                let err = max_error(&points, &want);
                // Measured: 1.7e-11 (needle), 2e-13 (CDM), 6e-12 (catheter), 2.4e-11 mm (400 mm).
                assert!(err < 1e-10, "{} {build:?}: {err:e} mm", s.name);
                for (got, want) in tip.tangent().iter().zip(want_tip) {
                    assert!((got - want).abs() < 1e-11, "{} {build:?}", s.name);
                }
            }
        }
    }

    fn bits(points: &[[f64; 3]], tip: SpatialTip) -> Vec<u64> {
        let mut b: Vec<u64> = points.iter().flatten().map(|v| v.to_bits()).collect();
        b.extend(tip.tangent().map(f64::to_bits));
        b
    }

    /// The fused builds (every one but the x86-64 baseline) give the same bits as the
    /// portable lanes with `mul_add`: on the shapes above, on grids from 2 to 40 points
    /// (the short series, the long one and sin/cos per lane), with knots inside and
    /// outside the grid and held ends.
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        assert!(Simd::Baseline.available());
        assert!(Simd::in_use().available());
        let mut cases: Vec<(PiecewiseCubic, PiecewiseCubic, Vec<f64>)> = shapes()
            .into_iter()
            .map(|s| {
                let (k1, k2) = profiles(s.kappa, s.a, s.b, s.knots, (0.0, s.length));
                (k1, k2, grid(s.samples, s.length))
            })
            .collect();
        for samples in 2..=40 {
            let length = 10.0 + 3.0 * samples as f64;
            // Curvatures up to 0.3 per mm: on the coarsest grids a step turns by radians.
            let kappa = [0.01, 0.05, 0.3][samples % 3];
            let knots = 2 + samples % 5;
            let (mut k1, k2) = profiles(kappa, 0.2, 1e-3, knots, (-1.0, length + 3.0));
            if samples % 2 == 0 {
                let x: Vec<f64> = (0..knots)
                    .map(|i| length * i as f64 / knots as f64)
                    .collect();
                let y: Vec<f64> = x.iter().map(|&s| kappa * (0.3 * s).sin()).collect();
                k1.fit(SplineKind::Natural, Extrapolation::Constant, &x, &y)
                    .expect("fit");
            }
            cases.push((k1, k2, grid(samples, length)));
        }
        for (k1, k2, g) in &cases {
            let (points, tip) = run_in(Build::Fused, k1, k2, g);
            let want = bits(&points, tip);
            for build in builds() {
                let fused = !matches!(build, Build::Unfused | Build::Simd(Simd::Baseline));
                if fused || crate::planar::BASELINE_FUSED && build != Build::Unfused {
                    let (points, tip) = run_in(build, k1, k2, g);
                    assert_eq!(bits(&points, tip), want, "{build:?}, N {}", g.len());
                }
            }
        }
    }
}
