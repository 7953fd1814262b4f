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
//! commutator terms only. Measured against an RK4 reference at 351 samples: 1.8e-11 mm
//! (165 mm needle-like), 3e-13 (35 mm), 5e-12 (200 mm), 2.6e-11 mm (400 mm), for bends
//! whose direction turns once or twice along the length. exp is the unit quaternion
//! exp(Ω/2) by its series, the frame a quaternion product.
//!
//! **Position: Euler–Maclaurin, O(h⁶).** p = ∫ T by the corrected trapezoidal rule of the
//! planar walk on the vector T:
//!
//! ```text
//! ∫_{s_a}^{s_i} T = h·[Σ_{k=a}^{i} T_k − (T_a + T_i)/2] − h²/12·(T'_i − T'_a) + h⁴/720·(T'''_i − T'''_a)
//! ```
//!
//! with T^{(n)} = R·β_n in body coordinates: β₁ = ω × e_T = (k₁, 0, k₂), and for τ = 0
//! β₃ = (k₁'' − k₁K, −3(k₁k₁' + k₂k₂'), k₂'' − k₂K), K = k₁² + k₂².
//!
//! **Lanes.** The grid steps 1…N−1 are cut into eight consecutive segments of M steps
//! (padded at the end with zero-length steps at s' = L, which turn nothing). Lane l walks
//! segment l from the identity: eight independent chains, in eight `f64` lanes. A short
//! scalar pass chains the segments' end frames, and a last pass moves each segment's
//! local points into place. The lanes are plain `[f64; 8]` arrays ([`Portable`] without
//! fused multiply-adds): every operation is one IEEE operation, the same in every build,
//! so the results are the same bits on every machine.

use bragg_numeric::spline::{Ascending, JetColumns, PiecewiseCubic};

use crate::planar::{LANES, Lanes, Portable};

/// |Ω|² up to which exp(Ω/2) is taken by its series (|Ω| ≤ 1/4, so x = |Ω|/2 ≤ 1/8 and
/// the first omitted term x¹²/12! ≈ 3e-20 is below one rounding). Steps of the default grids turn by
/// ≈ 0.02 rad; coarser grids take sin/cos.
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

/// The spatial walk's scratch: the padded grid, the two profiles' jets on it, and each
/// segment's local points.
#[derive(Debug, Clone)]
pub(crate) struct SpatialScratch {
    /// Steps per segment.
    segment: usize,
    /// The output grid padded with copies of its last point to 1 + 8M points.
    grid: Ascending,
    /// Per component: A = ∫k, k, k', k'' on `grid`.
    jet: [[Vec<f64>; 4]; 2],
    /// Local points of the segments, lane-interleaved: slot 8(g − 1) + l is step g of
    /// segment l, in segment l's starting frame.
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
        let column = || vec![0.0; padded];
        let local = || vec![0.0; segment * LANES];
        SpatialScratch {
            segment,
            grid: Ascending::new(g).expect("the output grid ascends"),
            jet: [
                [column(), column(), column(), column()],
                [column(), column(), column(), column()],
            ],
            local: [local(), local(), local()],
        }
    }
}

/// The end of the spatial walk: the tip's tangent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpatialTip {
    pub tangent: [f64; 3],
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
    walk(Portable::<false>, k1, k2, scratch, h, points)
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

/// (cos x, sin x / x) for x = |Ω|/2 with z = |Ω|² > [`SERIES_LIMIT`]: coarse grids.
#[cold]
#[inline(never)]
fn half_angle_each(z: &[f64; LANES]) -> ([f64; LANES], [f64; LANES]) {
    let mut c = [0.0; LANES];
    let mut s = [0.0; LANES];
    for l in 0..LANES {
        let x = 0.5 * z[l].sqrt();
        if x > 0.0 {
            let (sin, cos) = x.sin_cos();
            (c[l], s[l]) = (cos, sin / x);
        } else {
            (c[l], s[l]) = (1.0, 1.0);
        }
    }
    (c, s)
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
        grid, jet, local, ..
    } = scratch;
    for (profile, [a, k, d, e]) in [k1, k2].into_iter().zip(jet.iter_mut()) {
        profile.jet_columns(
            grid,
            JetColumns {
                integral: a,
                value: k,
                slope: d,
                curvature: e,
            },
        );
    }
    let [[a1, v1, d1, e1], [a2, v2, d2, e2]] = &*jet;
    let (sub, mul, c) = (
        |a, b| simd.sub(a, b),
        |a, b| simd.mul(a, b),
        |x| simd.splat(x),
    );
    let one = c(1.0);
    let fma = |a, b, d| simd.fma(a, b, d);
    let fms = |a, b, d| simd.fms(a, b, d);
    let add = |a, b| simd.fma(a, one, b);
    // Lane l at step g reads grid point l·M + g.
    let gather =
        |col: &[f64], g: usize| -> L::V { simd.load(&std::array::from_fn(|l| col[l * m + g])) };
    let (c2, c4) = (h * h / 12.0, h * h * h * h / 720.0);
    let (cc2, cc4, c3c4, half_h) = (c(-c2), c(c4), c(-3.0 * c4), c(-0.5 * h));
    // v = −h²/12·β₁ + h⁴/720·β₃ − (h/2)·e_T at a grid point, body coordinates.
    let body = |k1: L::V, d1: L::V, e1: L::V, k2: L::V, d2: L::V, e2: L::V| {
        let kk = fma(k1, k1, mul(k2, k2));
        let vx = fma(cc2, k1, mul(cc4, sub(e1, mul(k1, kk))));
        let vy = fma(c3c4, fma(k1, d1, mul(k2, d2)), half_h);
        let vz = fma(cc2, k2, mul(cc4, sub(e2, mul(k2, kk))));
        [vx, vy, vz]
    };

    // Step 0 of every segment: its starting point.
    let mut prev_a = [gather(a1, 0), gather(a2, 0)];
    let mut prev_k = [gather(v1, 0), gather(v2, 0)];
    let mut prev_e = [gather(e1, 0), gather(e2, 0)];
    let start_v = body(
        prev_k[0],
        gather(d1, 0),
        prev_e[0],
        prev_k[1],
        gather(d2, 0),
        prev_e[1],
    );
    let (zero, two) = (c(0.0), c(2.0));
    // The segment's frame relative to its start, a quaternion per lane.
    let mut q = [one, zero, zero, zero];
    // Σ_{k=a+1}^{i} T_k.
    let mut sum = [zero; 3];
    let (c_a3, c_quarter) = (c(1.0 / (6.0 * h)), c(0.25));
    let (c_mq, c_inv_h) = (c(-0.25 * h * h), c(1.0 / h));
    let h3 = h * h * h;
    let h5 = h3 * h * h;
    let (c_h3_12, c_h5_80, c_h5_720) = (c(h3 / 12.0), c(h5 / 80.0), c(h5 / 720.0));
    let (c_h5_360, c_mh5_240) = (c(h5 / 360.0), c(-h5 / 240.0));
    let c_h7_1344 = c(h5 * h * h / 1344.0);
    let (ch, c_half) = (c(h), c(0.5));
    let [lx, ly, lz] = local;
    for g in 1..=m {
        let a = [gather(a1, g), gather(a2, g)];
        let k = [gather(v1, g), gather(v2, g)];
        let e = [gather(e1, g), gather(e2, g)];
        // ω on the step as a cubic in u = s − s_mid: ω = a₀ + a₁u + a₂u² + a₃u³, per
        // component from the jet at both ends (exact for a cubic piece).
        let coefficients = |kb: L::V, ka: L::V, eb: L::V, ea: L::V| {
            let a3 = mul(c_a3, sub(eb, ea));
            let a2 = mul(c_quarter, add(eb, ea));
            let a1 = fma(c_mq, a3, mul(c_inv_h, sub(kb, ka)));
            let a0 = fma(c_mq, a2, mul(c_half, add(kb, ka)));
            [a0, a1, a2, a3]
        };
        let p = coefficients(k[0], prev_k[0], e[0], prev_e[0]);
        let r = coefficients(k[1], prev_k[1], e[1], prev_e[1]);
        // ω = (k₂, 0, −k₁): a_i × a_j = t_ij·e_T with t_ij = p_j·r_i − p_i·r_j.
        let t = |i: usize, j: usize| sub(mul(p[j], r[i]), mul(p[i], r[j]));
        let (t01, t02, t03, t12, t23) = (t(0, 1), t(0, 2), t(0, 3), t(1, 2), t(2, 3));
        // Sixth-order Magnus: Ω = ∫ω (exact) + h³/12·a₀×a₁ + h⁵/80·a₀×a₃ − h⁵/240·a₁×a₂
        // + h⁷/1344·a₂×a₃ − h⁵/360·(a₀×a₂)×a₀ + h⁵/240·(a₀×a₁)×a₁
        // − h⁵/720·((a₀×a₁)×a₀)×a₀.
        let i1 = sub(a[0], prev_a[0]);
        let i2 = sub(a[1], prev_a[1]);
        let (u0, u1) = (mul(c_h5_360, t02), mul(c_mh5_240, t01));
        let ox = fma(u0, p[0], fma(u1, p[1], i2));
        let oz = fma(u0, r[0], fms(u1, r[1], i1));
        let kk0 = fma(p[0], p[0], mul(r[0], r[0]));
        let oy = fma(
            c_h3_12,
            t01,
            fma(
                c_h5_80,
                t03,
                fma(
                    c_mh5_240,
                    t12,
                    fma(c_h5_720, mul(t01, kk0), mul(c_h7_1344, t23)),
                ),
            ),
        );
        let z = fma(ox, ox, fma(oy, oy, mul(oz, oz)));
        // exp(Ω/2) = (cos x, (sin x / x)·Ω/2), x = |Ω|/2, x² = z/4.
        let (cw, sx) = if simd.all_le(z, SERIES_LIMIT) {
            let w = mul(c(0.25), z);
            let cw = fma(
                w,
                fma(
                    w,
                    fma(w, fma(w, fma(w, c(C10), c(C8)), c(C6)), c(C4)),
                    c(C2),
                ),
                one,
            );
            let sx = fma(
                w,
                fma(
                    w,
                    fma(w, fma(w, fma(w, c(S11), c(S9)), c(S7)), c(S5)),
                    c(S3),
                ),
                one,
            );
            (cw, sx)
        } else {
            let (cw, sx) = half_angle_each(&simd.store(z));
            (simd.load(&cw), simd.load(&sx))
        };
        let s = mul(c_half, sx);
        let r = [cw, mul(s, ox), mul(s, oy), mul(s, oz)];
        // q ← q·r.
        q = [
            sub(
                sub(sub(mul(q[0], r[0]), mul(q[1], r[1])), mul(q[2], r[2])),
                mul(q[3], r[3]),
            ),
            sub(
                add(add(mul(q[0], r[1]), mul(q[1], r[0])), mul(q[2], r[3])),
                mul(q[3], r[2]),
            ),
            add(
                add(sub(mul(q[0], r[2]), mul(q[1], r[3])), mul(q[2], r[0])),
                mul(q[3], r[1]),
            ),
            add(
                sub(add(mul(q[0], r[3]), mul(q[1], r[2])), mul(q[2], r[1])),
                mul(q[3], r[0]),
            ),
        ];
        // The rotation matrix of q.
        let [w, x, y, zq] = q;
        let (xx, yy, zz) = (mul(x, x), mul(y, y), mul(zq, zq));
        let (xy, xz, yz) = (mul(x, y), mul(x, zq), mul(y, zq));
        let (wx, wy, wz) = (mul(w, x), mul(w, y), mul(w, zq));
        let rm = [
            [
                sub(one, mul(two, add(yy, zz))),
                mul(two, sub(xy, wz)),
                mul(two, add(xz, wy)),
            ],
            [
                mul(two, add(xy, wz)),
                sub(one, mul(two, add(xx, zz))),
                mul(two, sub(yz, wx)),
            ],
            [
                mul(two, sub(xz, wy)),
                mul(two, add(yz, wx)),
                sub(one, mul(two, add(xx, yy))),
            ],
        ];
        let v = body(k[0], gather(d1, g), e[0], k[1], gather(d2, g), e[1]);
        let slot = (g - 1) * LANES;
        for row in 0..3 {
            sum[row] = add(sum[row], rm[row][1]);
            let rv = fma(
                rm[row][0],
                v[0],
                fma(rm[row][1], v[1], mul(rm[row][2], v[2])),
            );
            let p = sub(fma(ch, sum[row], rv), start_v[row]);
            let out: &mut [f64] = match row {
                0 => lx,
                1 => ly,
                _ => lz,
            };
            let chunk: &mut [f64; LANES] = (&mut out[slot..slot + LANES])
                .try_into()
                .expect("a whole group");
            *chunk = simd.store(p);
        }
        prev_a = a;
        prev_k = k;
        prev_e = e;
    }

    // Chain the segments: segment l starts where segment l − 1 ends.
    let q_end = q.map(|v| simd.store(v));
    let last = (m - 1) * LANES;
    let mut frame: Quat = [1.0, 0.0, 0.0, 0.0];
    let mut origin = [0.0; 3];
    points[0] = [0.0; 3];
    for l in 0..LANES {
        let rm = quat_matrix(frame);
        for g in 1..=m {
            let i = l * m + g;
            if i >= n {
                break;
            }
            let slot = (g - 1) * LANES + l;
            let p = mat_vec(&rm, [lx[slot], ly[slot], lz[slot]]);
            points[i] = [origin[0] + p[0], origin[1] + p[1], origin[2] + p[2]];
        }
        let p = mat_vec(&rm, [lx[last + l], ly[last + l], lz[last + l]]);
        origin = [origin[0] + p[0], origin[1] + p[1], origin[2] + p[2]];
        frame = quat_mul(frame, [q_end[0][l], q_end[1][l], q_end[2][l], q_end[3][l]]);
    }
    let rm = quat_matrix(frame);
    SpatialTip {
        tangent: [rm[0][1], rm[1][1], rm[2][1]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let mut scratch = SpatialScratch::new(g);
        let mut points = vec![[f64::NAN; 3]; g.len()];
        let h = g[g.len() - 1] / (g.len() - 1) as f64;
        let tip = integrate(k1, k2, &mut scratch, h, &mut points);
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
                for (got, want) in tip.tangent.iter().zip(want) {
                    assert!((got - want).abs() < 1e-13, "N {samples}: {got} vs {want}");
                }
                assert!(points.iter().flatten().all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn turning_bends_match_an_rk4_reference() {
        for s in shapes() {
            let (k1, k2) = profiles(s.kappa, s.a, s.b, s.knots, (0.0, s.length));
            let g = grid(s.samples, s.length);
            let (points, tip) = run(&k1, &k2, &g);
            let (want, want_tip) = reference(&k1, &k2, &g, 16, 1e-11);
            let err = max_error(&points, &want);
            // Measured: 1.8e-11 (needle), 3e-13 (CDM), 5e-12 (catheter), 2.6e-11 mm (400 mm).
            assert!(err < 1e-10, "{}: {err:e} mm", s.name);
            for (got, want) in tip.tangent.iter().zip(want_tip) {
                assert!((got - want).abs() < 1e-11, "{}", s.name);
            }
        }
    }
}
