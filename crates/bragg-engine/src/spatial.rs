//! Steps 12–13 for a spatial manipulator: the Bishop frame and the centreline.
//!
//! The frame R(s') = [N₁ T N₂] (columns in {cm_p}, right-handed, R(0) = I: N₁ = +x,
//! T = +y, N₂ = +z) turns with the body-frame rate ω = (k₂, 0, −k₁) in the basis
//! (N₁, T, N₂): R' = R·[ω]ₓ, which is T' = k₁N₁ + k₂N₂, N₁' = −k₁T, N₂' = −k₂T — the
//! rotation-minimising (Bishop) frame. The engine has no twist in the transport (the
//! spline profiles k₁ along N₁ = output x and k₂ along N₂ = output z; an estimated twist
//! rate turns the node curvatures into this frame before the profiles are fitted).
//!
//! **The walk: the frame's Taylor series, interval by interval.** The profiles are
//! piecewise cubics, so R' = R·[ω]ₓ is a linear equation whose coefficient is a cubic
//! polynomial on every stretch between the profiles' breaks (interior knots, and the
//! outer knots where values are held). There its solution is an entire function, and
//! about the centre c of an interval of half-width ρ the frame is R(c + u) = R(c)·Σ R_k u^k
//! with R₀ = I and, for ω = Σ_{j≤3} w_j u^j (the piece's exact Taylor coefficients),
//!
//! ```text
//! (k+1)·T_{k+1} = Σ_j (w₁ⱼ·N₁,ₖ₋ⱼ + w₂ⱼ·N₂,ₖ₋ⱼ),   (k+1)·N₁,ₖ₊₁ = −Σ_j w₁ⱼ·Tₖ₋ⱼ,
//! (k+1)·N₂,ₖ₊₁ = −Σ_j w₂ⱼ·Tₖ₋ⱼ,                      p(c + u) = p(c) + R(c)·Σ_k Tₖ·u^{k+1}/(k+1).
//! ```
//!
//! The series is cut where a majorant proves the rest negligible: with
//! W_j = |w_j|·ρ^{j+1}, m₀ = 1 and (k+1)·m_{k+1} = Σ_j W_j·m_{k−j}, ‖R_k‖·ρ^k ≤ m_k (the
//! recurrence with norms), the frame's series — which chains the intervals — is cut at
//! the least D with Σ_{k>D} m_k ≤ 10⁻¹⁵, and the points' positions at the least D with
//! ρ·Σ_{k>D} m_k/(k+1) ≤ 10⁻¹³ mm. So the walk has no step-size error: on any grid it
//! is within the RK4 reference's own accuracy (4e-14–3.3e-12 mm, grids of 12 to 1001
//! points; the sixth-order Magnus walk it replaced was 1.7e-11–2.4e-11 mm at 351 points
//! and second-order-in-h worse on coarse grids). Intervals are cut between the breaks so
//! that each turns by a majorant of at most [`TURN`] rad, and their number is rounded up
//! to whole groups of eight (the lanes), the most-turning ones split further; the
//! shipped sensors' simulated frames then take degrees 6–9 for the frame and 5–8 for the
//! points (sampled in `bragg bench`).
//!
//! **Lanes.** Eight intervals at a time, one per `f64` lane: their series R_k (nine
//! components, in each interval's own frame R(c) = I), the frame and position at both ends
//! from the series' even and odd parts, then a short scalar pass that chains the intervals
//! (R(c) from the previous interval's end), then the position coefficients turned into the
//! output frame. Each grid point is then three Horner chains of degree D + 1 in
//! u = s − c, eight consecutive points of one interval per vector.
//! The walk is written over the planar walk's [`Lanes`] and run by [`Simd::run`] in the
//! build chosen at run time (AVX-512, AVX2, the baseline): every build performs the same
//! IEEE operations with the same fused multiply-adds (the scalar planning and chaining are
//! plain `f64` arithmetic, the same in every build), so the results are the same bits on
//! every machine (tested) — but for the x86-64 baseline, which has no FMA and rounds
//! a·b + c twice (tested against the RK4 reference like the others). Closures are kept out
//! of the lane code: they are compiled without the build's target features, and LLVM does
//! not always inline them.

use bragg_numeric::spline::PiecewiseCubic;

use crate::planar::{Kernel, LANES, Lanes, Simd};

/// The turning (majorant Σ_j |w_j|·ρ^{j+1}) an interval is cut to at most, rad.
pub(crate) const TURN: f64 = 0.25;
/// The highest degree of the frame's series; frames that would need more (curvatures far
/// beyond any sensor's, turning more than [`MIN_INTERVALS`] × [`TURN`] rad over few knots)
/// are cut there, and lose accuracy rather than time: their interval ends are
/// re-orthonormalised, so the chain stays a rotation and the points finite.
const MAX_DEGREE: usize = 48;
/// Majorant terms summed for the tail.
const MAJORANT_TERMS: usize = MAX_DEGREE + 12;
/// The bound on the omitted terms of the frame's series (a few roundings of 1).
const TAIL: f64 = 1e-15;
/// The fewest intervals a frame may be cut into at most (more where the profiles have
/// many breaks).
const MIN_INTERVALS: usize = 512;

/// A stretch between two consecutive breaks of the profiles.
#[derive(Debug, Clone, Copy, Default)]
struct Span {
    a: f64,
    b: f64,
    /// The pieces of the two profiles that evaluate it.
    pieces: [usize; 2],
    /// Bound on |ω| over the disc of radius (b − a)/2 about the middle, times that
    /// radius: the turning of the span as one interval.
    turn: f64,
    /// Intervals it is cut into.
    count: usize,
}

/// One interval of the walk: its centre, half-width, the curvature's Taylor coefficients
/// at the centre (per profile) and the grid points it places, `first..end`.
#[derive(Debug, Clone, Copy, Default)]
struct Interval {
    centre: f64,
    radius: f64,
    w: [[f64; 4]; 2],
    first: usize,
    end: usize,
}

/// The spatial walk's scratch: the padded grid, the intervals of a frame and the series
/// of a group of eight of them.
#[derive(Debug, Clone)]
pub(crate) struct SpatialScratch {
    /// Grid points.
    n: usize,
    /// The output grid padded with sixteen copies of its last point (whole vectors of u).
    grid: Vec<f64>,
    spans: Vec<Span>,
    intervals: Vec<Interval>,
    /// Most intervals a frame is cut into (a multiple of eight).
    max_intervals: usize,
    /// The group's frame series: R_k as T (0–2), N₁ (3–5), N₂ (6–8), k = 0…MAX_DEGREE.
    series: Vec<[[f64; LANES]; 9]>,
    /// The group's position coefficients, k = 0…MAX_DEGREE + 1: local, then in the
    /// output frame.
    position: Vec<[[f64; LANES]; 3]>,
    /// The group's majorant terms m_k, k = 0…MAJORANT_TERMS.
    majorant: Vec<[f64; LANES]>,
}

impl SpatialScratch {
    /// Scratch for the output grid `grid` (N ≥ 2 points) and profiles of at most
    /// `max_knots` knots each.
    pub(crate) fn new(grid: &[f64], max_knots: usize) -> SpatialScratch {
        let last = grid[grid.len() - 1];
        let mut g = grid.to_vec();
        g.resize(grid.len() + 2 * LANES, last);
        // Breaks: at most n knots per profile, so spans ≤ 2n + 1.
        let spans = 2 * max_knots + 2;
        let max_intervals = MIN_INTERVALS.max((2 * spans).div_ceil(LANES) * LANES);
        SpatialScratch {
            n: grid.len(),
            grid: g,
            spans: Vec::with_capacity(spans),
            intervals: Vec::with_capacity(max_intervals),
            max_intervals,
            series: vec![[[0.0; LANES]; 9]; MAX_DEGREE + 1],
            position: vec![[[0.0; LANES]; 3]; MAX_DEGREE + 2],
            majorant: vec![[0.0; LANES]; MAJORANT_TERMS + 1],
        }
    }
}

/// The end of the spatial walk: the tip's frame.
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

/// Fill `points` (the N grid points of the scratch's grid, the last at the length) from
/// the curvature profiles `k1` (along N₁) and `k2` (along N₂), with no twist.
pub(crate) fn integrate(
    k1: &PiecewiseCubic,
    k2: &PiecewiseCubic,
    scratch: &mut SpatialScratch,
    points: &mut [[f64; 3]],
) -> SpatialTip {
    integrate_with(Simd::in_use(), k1, k2, scratch, points)
}

/// [`integrate`] with the given build (the baseline if this processor lacks it).
pub(crate) fn integrate_with(
    simd: Simd,
    k1: &PiecewiseCubic,
    k2: &PiecewiseCubic,
    scratch: &mut SpatialScratch,
    points: &mut [[f64; 3]],
) -> SpatialTip {
    plan(k1, k2, scratch);
    simd.run(Walk { scratch, points })
}

/// The walk's arguments, as a [`Kernel`].
struct Walk<'a> {
    scratch: &'a mut SpatialScratch,
    points: &'a mut [[f64; 3]],
}

impl Kernel for Walk<'_> {
    type Output = SpatialTip;
    #[inline(always)]
    fn run<L: Lanes>(self, simd: L) -> SpatialTip {
        walk(simd, self.scratch, self.points)
    }
}

/// Σ |c_j|·r^j: a bound on the cubic Σ c_j·u^j over |u| ≤ r.
fn cubic_bound(c: [f64; 4], r: f64) -> f64 {
    c[0].abs() + r * (c[1].abs() + r * (c[2].abs() + r * c[3].abs()))
}

/// 1/k for the series and the majorant (INV[0] unused).
const INV: [f64; MAJORANT_TERMS + 2] = {
    let mut a = [0.0; MAJORANT_TERMS + 2];
    let mut k = 1;
    while k < a.len() {
        a[k] = 1.0 / k as f64;
        k += 1;
    }
    a
};

/// The bound on the omitted terms of a point's position series, mm.
const POINT_TAIL: f64 = 1e-13;

/// The least degrees whose omitted terms the majorant bounds in every lane (at most
/// [`MAX_DEGREE`], at least 1), for curvature coefficients of norms `norms` (|w_j|, per
/// lane) on half-widths `r`: of the frame's series by [`TAIL`] (the intervals' ends, which
/// chain the frame on) and of the position's by [`POINT_TAIL`] (the points, which chain
/// nothing). `m` holds the majorant's terms. The flag: the frame's series would need more
/// than [`MAX_DEGREE`].
#[inline(always)]
fn degrees<L: Lanes>(
    simd: L,
    norms: &[[f64; LANES]; 4],
    r: L::V,
    m: &mut [[f64; LANES]],
) -> (usize, usize, bool) {
    let zero = simd.splat(0.0);
    let mut big_w = [zero; 4];
    let mut rj = r;
    for j in 0..4 {
        big_w[j] = simd.mul(simd.load(&norms[j]), rj);
        rj = simd.mul(rj, r);
    }
    let total = simd.add(simd.add(big_w[0], big_w[1]), simd.add(big_w[2], big_w[3]));
    m[0] = simd.store(simd.splat(1.0));
    // Past k + 1 ≥ 2·ΣW every term is at most half the largest of the four before it, so
    // once four in a row are negligible the rest is too.
    let negligible = 1e-6 * POINT_TAIL.min(TAIL);
    let mut top = MAJORANT_TERMS;
    // m_k, m_{k−1}, m_{k−2}, m_{k−3} (zero before m₀); the terms of the older three first,
    // off the chain through m_k.
    let mut recent = [simd.splat(1.0), zero, zero, zero];
    for k in 0..MAJORANT_TERMS {
        let older = simd.fma(
            big_w[3],
            recent[3],
            simd.fma(big_w[2], recent[2], simd.mul(big_w[1], recent[1])),
        );
        let next = simd.mul(simd.fma(big_w[0], recent[0], older), simd.splat(INV[k + 1]));
        recent = [next, recent[0], recent[1], recent[2]];
        m[k + 1] = simd.store(next);
        if k >= 3 {
            let four = simd.add(
                simd.add(recent[0], recent[1]),
                simd.add(recent[2], recent[3]),
            );
            let room = simd.fms(simd.splat(2.0), total, simd.splat((k + 1) as f64));
            if simd.all_le(room, 0.0) && simd.all_le(four, negligible) {
                top = k + 1;
                break;
            }
        }
    }
    // The least D with the tail Σ_{k>D} within the bound in every lane (NaN: the
    // largest). Position coefficients are P_{k+1} = T_k/(k + 1), so theirs is
    // ρ·Σ_{k>D} m_k/(k + 1).
    let (mut frame, mut point) = (top, top);
    let (mut tail, mut tail_point) = (zero, zero);
    let (mut frame_open, mut point_open) = (true, true);
    let mut d = top;
    while d > 1 && (frame_open || point_open) {
        let md = simd.load(&m[d]);
        if frame_open {
            let with = simd.add(tail, md);
            frame_open = simd.all_le(with, TAIL);
            if frame_open {
                (tail, frame) = (with, d - 1);
            }
        }
        if point_open {
            let with = simd.fma(simd.mul(r, md), simd.splat(INV[d + 1]), tail_point);
            point_open = simd.all_le(with, POINT_TAIL);
            if point_open {
                (tail_point, point) = (with, d - 1);
            }
        }
        d -= 1;
    }
    let capped = frame > MAX_DEGREE;
    (
        frame.min(MAX_DEGREE),
        point.min(frame).min(MAX_DEGREE),
        capped,
    )
}

/// Cut [0, L] into intervals: the spans between the profiles' breaks, each cut into equal
/// intervals turning by at most [`TURN`] (within the scratch's bound), the count rounded
/// up to whole groups of eight by cutting the most-turning intervals further; then each
/// interval's curvature coefficients and grid points (the degrees are the walk's, per
/// group).
fn plan(k1: &PiecewiseCubic, k2: &PiecewiseCubic, scratch: &mut SpatialScratch) {
    let SpatialScratch {
        n,
        grid,
        spans,
        intervals,
        max_intervals,
        ..
    } = scratch;
    let (n, max_intervals) = (*n, *max_intervals);
    let length = grid[n - 1];
    let step = grid[1] - grid[0];
    spans.clear();
    intervals.clear();
    // The spans: merge the two profiles' ascending breaks inside (0, L).
    let mut b1 = k1.breaks().peekable();
    let mut b2 = k2.breaks().peekable();
    let mut a = 0.0;
    loop {
        let next = loop {
            let c = match (b1.peek().copied(), b2.peek().copied()) {
                (Some(x), Some(y)) if x <= y => b1.next(),
                (Some(_), Some(_)) => b2.next(),
                (Some(_), None) => b1.next(),
                (None, Some(_)) => b2.next(),
                (None, None) => None,
            };
            match c {
                None => break length,
                Some(c) if c > a && c < length => break c,
                Some(_) => {}
            }
        };
        let (m, r) = (0.5 * (a + next), 0.5 * (next - a));
        let pieces = [k1.locate(m), k2.locate(m)];
        let bound1 = cubic_bound(k1.taylor_in(pieces[0], m), r);
        let bound2 = cubic_bound(k2.taylor_in(pieces[1], m), r);
        let turn = (bound1 * bound1 + bound2 * bound2).sqrt() * r;
        spans.push(Span {
            a,
            b: next,
            pieces,
            turn,
            count: 1,
        });
        if next >= length {
            break;
        }
        a = next;
    }
    // Counts: each span cut so that an interval turns by ≤ TURN, within the bound.
    let mut total = 0usize;
    let mut demand = 0.0;
    for s in spans.iter_mut() {
        let c = (s.turn / TURN).ceil();
        s.count = if c >= 1.0 {
            c.min(max_intervals as f64) as usize
        } else {
            1
        };
        total = total.saturating_add(s.count);
        demand += s.turn;
    }
    if total > max_intervals {
        // Beyond the bound (curvatures no sensor bends to): share what is left by turning.
        let budget = (max_intervals - spans.len()) as f64;
        total = 0;
        for s in spans.iter_mut() {
            let share = (budget * (s.turn / demand)).floor();
            s.count = 1 + if share >= 1.0 { share as usize } else { 0 };
            total += s.count;
        }
    }
    // Whole groups of eight: cut the most-turning intervals (by length where nothing
    // turns) further.
    let groups = total.max(LANES).div_ceil(LANES) * LANES;
    while total < groups.min(max_intervals) {
        // The largest (turn + 10⁻³·length)/count, compared without dividing.
        let mut best = 0;
        let (mut weight, mut count) = (f64::NEG_INFINITY, 1.0);
        for (i, s) in spans.iter().enumerate() {
            let w = s.turn + 1e-3 * (s.b - s.a);
            let n = s.count as f64;
            if w * count > weight * n {
                (best, weight, count) = (i, w, n);
            }
        }
        spans[best].count += 1;
        total += 1;
    }
    // The intervals, their coefficients and grid points.
    let mut j = 0;
    for s in spans.iter() {
        let width = s.b - s.a;
        for q in 0..s.count {
            let lo = s.a + width * q as f64 / s.count as f64;
            let hi = if q + 1 == s.count {
                s.b
            } else {
                s.a + width * (q + 1) as f64 / s.count as f64
            };
            let (centre, radius) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let w = [
                k1.taylor_in(s.pieces[0], centre),
                k2.taylor_in(s.pieces[1], centre),
            ];
            let first = j;
            if hi >= length {
                j = n;
            } else {
                // The grid is even (s_i = i·h but for the last point): guess, then
                // step to the first point at or past hi.
                let guess = (hi / step).floor();
                if guess >= 0.0 {
                    j = j.max((guess as usize).min(n));
                }
                while j < n && grid[j] < hi {
                    j += 1;
                }
                while j > first && grid[j - 1] >= hi {
                    j -= 1;
                }
            }
            intervals.push(Interval {
                centre,
                radius,
                w,
                first,
                end: j,
            });
        }
    }
    // Pad the last group (only where the bound left it short).
    while intervals.len() % LANES != 0 {
        let last = intervals[intervals.len() - 1];
        intervals.push(Interval {
            centre: length,
            radius: 0.0,
            first: n,
            end: n,
            ..last
        });
    }
}

/// The component of element (r, c) of a frame: T, N₁, N₂ are its columns 1, 0, 2.
const fn at(r: usize, c: usize) -> usize {
    [3, 0, 6][c] + r
}

/// Row r, column c of a lane's frame from the nine components (T, N₁, N₂): the columns
/// of the rotation are N₁, T, N₂.
#[inline(always)]
fn matrix(v: &[[f64; LANES]; 9], l: usize) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        *row = [v[at(r, 0)][l], v[at(r, 1)][l], v[at(r, 2)][l]];
    }
    m
}

/// The rotation nearest-by-Gram–Schmidt to `m` (columns N₁, T, N₂): T normalised, N₁
/// made orthogonal to it and normalised, N₂ = N₁ × T. For frames whose series was cut
/// short ([`MAX_DEGREE`]), which are wrong but must stay rotations.
fn orthonormal(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let col = |c: usize| [m[0][c], m[1][c], m[2][c]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let unit = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        if n > 0.0 && n.is_finite() {
            [a[0] / n, a[1] / n, a[2] / n]
        } else {
            [f64::NAN; 3]
        }
    };
    let t = unit(col(1));
    let n1 = col(0);
    let along = dot(n1, t);
    let n1 = unit([
        n1[0] - along * t[0],
        n1[1] - along * t[1],
        n1[2] - along * t[2],
    ]);
    let n2 = [
        n1[1] * t[2] - n1[2] * t[1],
        n1[2] * t[0] - n1[0] * t[2],
        n1[0] * t[1] - n1[1] * t[0],
    ];
    let mut out = [[0.0; 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        *row = [n1[r], t[r], n2[r]];
    }
    out
}

/// Three Horner chains of degree `d` + 1 in u for lane `l`'s position coefficients.
#[inline(always)]
fn horner<L: Lanes>(simd: L, q: &[[[f64; LANES]; 3]], l: usize, d: usize, u: L::V) -> [L::V; 3] {
    let top = &q[d + 1];
    let mut p = [
        simd.splat(top[0][l]),
        simd.splat(top[1][l]),
        simd.splat(top[2][l]),
    ];
    let mut k = d + 1;
    while k > 0 {
        k -= 1;
        let c = &q[k];
        p[0] = simd.fma(p[0], u, simd.splat(c[0][l]));
        p[1] = simd.fma(p[1], u, simd.splat(c[1][l]));
        p[2] = simd.fma(p[2], u, simd.splat(c[2][l]));
    }
    p
}

/// A series of `terms` coefficients (`coef(k)`, k = 0…terms − 1) at ∓ρ, from its even
/// and odd parts by Horner's rule in ρ² (`r2`): [E − ρ·O, E + ρ·O].
#[inline(always)]
fn both_ends<L: Lanes>(
    simd: L,
    terms: usize,
    r: L::V,
    r2: L::V,
    coef: impl Fn(usize) -> L::V,
) -> [[f64; LANES]; 2] {
    let zero = simd.splat(0.0);
    let (mut e, mut od) = (zero, zero);
    let mut k = terms;
    while k > 0 {
        k -= 1;
        let v = coef(k);
        if k.is_multiple_of(2) {
            e = simd.fma(e, r2, v);
        } else {
            od = simd.fma(od, r2, v);
        }
    }
    let od = simd.mul(od, r);
    [simd.store(simd.sub(e, od)), simd.store(simd.add(e, od))]
}

/// The walk; see the module documentation.
#[inline(always)]
fn walk<L: Lanes>(simd: L, scratch: &mut SpatialScratch, points: &mut [[f64; 3]]) -> SpatialTip {
    let SpatialScratch {
        grid,
        intervals,
        series,
        position,
        majorant,
        ..
    } = scratch;
    let (zero, one) = (simd.splat(0.0), simd.splat(1.0));
    // The frame and position at the start of the next interval, in the output frame.
    let mut frame = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut origin = [0.0; 3];
    for group in intervals.chunks_exact(LANES) {
        let mut w = [[[0.0; LANES]; 4]; 2];
        let mut norms = [[0.0; LANES]; 4];
        let mut rho = [0.0; LANES];
        for (l, iv) in group.iter().enumerate() {
            rho[l] = iv.radius;
            for j in 0..4 {
                w[0][j][l] = iv.w[0][j];
                w[1][j][l] = iv.w[1][j];
                norms[j][l] = (iv.w[0][j] * iv.w[0][j] + iv.w[1][j] * iv.w[1][j]).sqrt();
            }
        }
        let w1 = [
            simd.load(&w[0][0]),
            simd.load(&w[0][1]),
            simd.load(&w[0][2]),
            simd.load(&w[0][3]),
        ];
        let w2 = [
            simd.load(&w[1][0]),
            simd.load(&w[1][1]),
            simd.load(&w[1][2]),
            simd.load(&w[1][3]),
        ];
        let r = simd.load(&rho);
        let (d, dp, capped) = degrees(simd, &norms, r, majorant);
        // R₀ = I: T = e_y, N₁ = e_x, N₂ = e_z.
        let (z, o) = (simd.store(zero), simd.store(one));
        series[0] = [z, o, z, o, z, z, z, z, o];
        for k in 0..d {
            let mut st = [zero; 3];
            let mut s1 = [zero; 3];
            let mut s2 = [zero; 3];
            for j in 0..=k.min(3) {
                let r = &series[k - j];
                for c in 0..3 {
                    let (t, n1, n2) =
                        (simd.load(&r[c]), simd.load(&r[3 + c]), simd.load(&r[6 + c]));
                    st[c] = simd.fma(w2[j], n2, simd.fma(w1[j], n1, st[c]));
                    s1[c] = simd.fma(w1[j], t, s1[c]);
                    s2[c] = simd.fma(w2[j], t, s2[c]);
                }
            }
            let inv = simd.splat(1.0 / (k + 1) as f64);
            let next = &mut series[k + 1];
            for c in 0..3 {
                next[c] = simd.store(simd.mul(inv, st[c]));
                next[3 + c] = simd.store(simd.mul(simd.sub(zero, inv), s1[c]));
                next[6 + c] = simd.store(simd.mul(simd.sub(zero, inv), s2[c]));
            }
        }
        // Local position coefficients P_{k+1} = T_k/(k + 1), P₀ = 0.
        position[0] = [z, z, z];
        for k in 0..=d {
            let inv = simd.splat(1.0 / (k + 1) as f64);
            let t = &series[k];
            position[k + 1] = [
                simd.store(simd.mul(inv, simd.load(&t[0]))),
                simd.store(simd.mul(inv, simd.load(&t[1]))),
                simd.store(simd.mul(inv, simd.load(&t[2]))),
            ];
        }
        // Both ends from the even and odd parts: R(±ρ) = E ± O.
        let r2 = simd.mul(r, r);
        let mut ends = [[[0.0; LANES]; 9]; 2];
        for c in 0..9 {
            let [minus, plus] = both_ends(simd, d + 1, r, r2, |k| simd.load(&series[k][c]));
            (ends[0][c], ends[1][c]) = (minus, plus);
        }
        let mut reach = [[[0.0; LANES]; 3]; 2];
        for c in 0..3 {
            let [minus, plus] = both_ends(simd, d + 2, r, r2, |k| simd.load(&position[k][c]));
            (reach[0][c], reach[1][c]) = (minus, plus);
        }
        if capped {
            // A series cut short of its terms: keep the chain a rotation.
            for end in ends.iter_mut() {
                for l in 0..LANES {
                    let m = orthonormal(&matrix(end, l));
                    for r in 0..3 {
                        (end[3 + r][l], end[r][l], end[6 + r][l]) = (m[r][0], m[r][1], m[r][2]);
                    }
                }
            }
        }
        let (back, ahead) = (&ends[0], &ends[1]);
        // Each interval's own transfer, in the lanes: from its start to its end
        // Δ = R(−ρ)ᵀ·R(ρ) and d = R(−ρ)ᵀ·(p(ρ) − p(−ρ)), and from its start to its centre
        // e = −R(−ρ)ᵀ·p(−ρ).
        let mut delta = [[0.0; LANES]; 9];
        let mut step = [[0.0; LANES]; 3];
        let mut to_centre = [[0.0; LANES]; 3];
        for r in 0..3 {
            let b = [
                simd.load(&back[at(0, r)]),
                simd.load(&back[at(1, r)]),
                simd.load(&back[at(2, r)]),
            ];
            for c in 0..3 {
                let mut v = simd.mul(b[0], simd.load(&ahead[at(0, c)]));
                v = simd.fma(b[1], simd.load(&ahead[at(1, c)]), v);
                v = simd.fma(b[2], simd.load(&ahead[at(2, c)]), v);
                delta[3 * r + c] = simd.store(v);
            }
            let mut d = zero;
            let mut e = zero;
            for k in 0..3 {
                let (pb, pa) = (simd.load(&reach[0][k]), simd.load(&reach[1][k]));
                d = simd.fma(b[k], simd.sub(pa, pb), d);
                e = simd.fma(b[k], pb, e);
            }
            step[r] = simd.store(d);
            to_centre[r] = simd.store(simd.sub(zero, e));
        }
        // Chain (scalar): each interval starts where the previous one ends.
        let mut rs = [[0.0; LANES]; 9];
        let mut ps = [[0.0; LANES]; 3];
        for l in 0..LANES {
            let mut moved = [0.0; 3];
            for r in 0..3 {
                for c in 0..3 {
                    rs[3 * r + c][l] = frame[r][c];
                }
                ps[r][l] = origin[r];
                moved[r] =
                    frame[r][0] * step[0][l] + frame[r][1] * step[1][l] + frame[r][2] * step[2][l];
            }
            let mut next = [[0.0; 3]; 3];
            for (r, row) in next.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = frame[r][0] * delta[c][l]
                        + frame[r][1] * delta[3 + c][l]
                        + frame[r][2] * delta[6 + c][l];
                }
            }
            frame = next;
            origin = [
                origin[0] + moved[0],
                origin[1] + moved[1],
                origin[2] + moved[2],
            ];
        }
        // Each interval's centre frame and point, in the lanes: R(c) = R_start·R(−ρ)ᵀ,
        // p(c) = p_start + R_start·e.
        let mut rc = [[0.0; LANES]; 9];
        let mut pc = [[0.0; LANES]; 3];
        for r in 0..3 {
            let f = [
                simd.load(&rs[3 * r]),
                simd.load(&rs[3 * r + 1]),
                simd.load(&rs[3 * r + 2]),
            ];
            for c in 0..3 {
                let mut v = simd.mul(f[0], simd.load(&back[at(c, 0)]));
                v = simd.fma(f[1], simd.load(&back[at(c, 1)]), v);
                v = simd.fma(f[2], simd.load(&back[at(c, 2)]), v);
                rc[3 * r + c] = simd.store(v);
            }
            let mut p = simd.load(&ps[r]);
            for k in 0..3 {
                p = simd.fma(f[k], simd.load(&to_centre[k]), p);
            }
            pc[r] = simd.store(p);
        }
        // The position coefficients in the output frame: Q_k = R(c)·P_k, Q₀ = p(c).
        let m: [L::V; 9] = [
            simd.load(&rc[0]),
            simd.load(&rc[1]),
            simd.load(&rc[2]),
            simd.load(&rc[3]),
            simd.load(&rc[4]),
            simd.load(&rc[5]),
            simd.load(&rc[6]),
            simd.load(&rc[7]),
            simd.load(&rc[8]),
        ];
        for pk in &mut position[1..=dp + 1] {
            let (x, y, zz) = (simd.load(&pk[0]), simd.load(&pk[1]), simd.load(&pk[2]));
            for (row, o) in pk.iter_mut().enumerate() {
                let v = simd.fma(
                    m[3 * row],
                    x,
                    simd.fma(m[3 * row + 1], y, simd.mul(m[3 * row + 2], zz)),
                );
                *o = simd.store(v);
            }
        }
        position[0] = pc;
        // The points, eight at a time.
        for (l, iv) in group.iter().enumerate() {
            let c = simd.splat(iv.centre);
            let mut j = iv.first;
            while j < iv.end {
                let g: &[f64; LANES] = grid[j..j + LANES].try_into().expect("padded grid");
                let p = horner(simd, position, l, dp, simd.sub(simd.load(g), c));
                match points.get_mut(j..j + LANES) {
                    Some(out) if j + LANES <= iv.end => {
                        let out: &mut [[f64; 3]; LANES] = out.try_into().expect("eight points");
                        simd.points_xyz(p[0], p[1], p[2], out);
                    }
                    _ => {
                        let mut block = [[0.0; 3]; LANES];
                        simd.points_xyz(p[0], p[1], p[2], &mut block);
                        points[j..iv.end].copy_from_slice(&block[..iv.end - j]);
                    }
                }
                j += LANES;
            }
        }
    }
    points[0] = [0.0; 3];
    SpatialTip { rotation: frame }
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
        let mut scratch = SpatialScratch::new(g, k1.capacity().max(k2.capacity()));
        let mut points = vec![[f64::NAN; 3]; g.len()];
        let s = &mut scratch;
        let tip = match build {
            Build::Engine => integrate(k1, k2, s, &mut points),
            Build::Simd(simd) => integrate_with(simd, k1, k2, s, &mut points),
            Build::Fused => {
                plan(k1, k2, s);
                walk(Portable::<true>, s, &mut points)
            }
            Build::Unfused => {
                plan(k1, k2, s);
                walk(Portable::<false>, s, &mut points)
            }
        };
        (points, tip)
    }

    /// A unit quaternion [w, x, y, z] (rotation v ↦ q·v·q̄), for the reference.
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

    /// An independent reference: classical RK4 on the quaternion and position ODE
    /// q' = ½·q·(0, ω), p' = R(q)·e_T, ω = (k₂, 0, −k₁), with the spline *values* at the
    /// stages, about `sub` steps per output step (split at the profiles' knots). Returns
    /// the points and the tip tangent.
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
        // Every knot of either profile splits the steps it falls in: the curvature's
        // third derivative jumps there, and where values are held its first.
        let mut knots: Vec<f64> = k1.knots().iter().chain(k2.knots()).copied().collect();
        knots.sort_by(f64::total_cmp);
        for w in g.windows(2) {
            let mut edges = vec![w[0]];
            edges.extend(knots.iter().filter(|&&k| k > w[0] && k < w[1]));
            edges.push(w[1]);
            for e in edges.windows(2) {
                let steps = ((sub as f64 * (e[1] - e[0]) / (w[1] - w[0])).ceil() as usize).max(1);
                let hs = (e[1] - e[0]) / steps as f64;
                for j in 0..steps {
                    let s = e[0] + j as f64 * hs;
                    let r1 = rate(s, &y);
                    let r2 = rate(s + 0.5 * hs, &axpy(&y, 0.5 * hs, &r1));
                    let r3 = rate(s + 0.5 * hs, &axpy(&y, 0.5 * hs, &r2));
                    let r4 = rate(s + hs, &axpy(&y, hs, &r3));
                    y = std::array::from_fn(|i| {
                        y[i] + hs / 6.0 * (r1[i] + 2.0 * r2[i] + 2.0 * r3[i] + r4[i])
                    });
                }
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

    /// Asserts the points within `tol` mm and the tip tangent within 1e-11 of the
    /// reference's.
    #[track_caller]
    fn assert_near(
        (points, tip): (Vec<[f64; 3]>, SpatialTip),
        (want, want_tip): &(Vec<[f64; 3]>, [f64; 3]),
        tol: f64,
        what: &str,
    ) {
        let err = max_error(&points, want);
        assert!(err < tol, "{what}: {err:e} mm");
        for (got, want) in tip.tangent().iter().zip(want_tip) {
            assert!(
                (got - want).abs() < 1e-11,
                "{what}: tangent {got} vs {want}"
            );
        }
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
            let want = reference(&k1, &k2, &g, 16, 1e-11);
            for build in builds() {
                // Measured: 5.7e-13 (needle), 1.4e-13 (CDM), 3.7e-13 (catheter), 1.8e-12 mm
                // (400 mm) — the reference's own error (its Richardson estimate is held
                // below 1e-11); the sixth-order Magnus walk this replaced was 1.7e-11,
                // 2e-13, 6e-12 and 2.4e-11 mm.
                let what = format!("{} {build:?}", s.name);
                assert_near(run_in(build, &k1, &k2, &g), &want, 1e-11, &what);
            }
        }
    }

    /// The series has no step-size error: on grids from 12 to 1001 points the walk is
    /// the RK4 reference's to the reference's own accuracy, with the profiles' knots inside
    /// the length, values held beyond the outer knots (so the curvature's slope jumps
    /// there) and natural as well as not-a-knot splines.
    #[test]
    fn every_grid_matches_an_rk4_reference() {
        for (n, s) in shapes().into_iter().enumerate() {
            let (mut k1, mut k2) = profiles(s.kappa, s.a, s.b, s.knots, (0.0, s.length));
            if n % 2 == 1 {
                // Knots from 10 % to 90 % of the length, values held outside.
                let x: Vec<f64> = (0..s.knots)
                    .map(|i| s.length * (0.1 + 0.8 * i as f64 / (s.knots - 1) as f64))
                    .collect();
                let kind = [SplineKind::NotAKnot, SplineKind::Natural][n / 2];
                let y1: Vec<f64> = x.iter().map(|&v| k1.eval(v)).collect();
                let y2: Vec<f64> = x.iter().map(|&v| k2.eval(v)).collect();
                k1.fit(kind, Extrapolation::Constant, &x, &y1).expect("fit");
                k2.fit(kind, Extrapolation::Constant, &x, &y2).expect("fit");
            }
            for samples in [12, 41, 1001] {
                let g = grid(samples, s.length);
                // Sub-steps of about 0.03 mm.
                let sub = (s.length / (samples - 1) as f64 / 0.03).ceil() as usize;
                let want = reference(&k1, &k2, &g, sub, 1e-11);
                // Measured: 4e-14–3.3e-12 mm, the reference's own error, on every grid.
                let what = format!("{} N {samples}", s.name);
                assert_near(run(&k1, &k2, &g), &want, 1e-11, &what);
            }
        }
    }

    /// Curvatures no sensor bends to (5 and 50 /mm over 400 mm: 2000 and 20 000 rad) cut
    /// the frame into at most the scratch's intervals: the walk allocates nothing and stays
    /// finite, its frame a rotation, however far the frame turns (at 50 /mm the series is
    /// cut short of its terms and the shape is wrong; no sensor gets there, the offset
    /// check rejects curvatures beyond 1/d).
    #[test]
    fn extreme_curvatures_stay_bounded() {
        let g = grid(351, 400.0);
        for kappa in [5.0, 50.0] {
            let (k1, k2) = profiles(kappa, 0.3, 1e-3, 9, (0.0, 400.0));
            let mut scratch = SpatialScratch::new(&g, 9);
            let capacity = scratch.intervals.capacity();
            let mut points = vec![[0.0; 3]; g.len()];
            let tip = integrate(&k1, &k2, &mut scratch, &mut points);
            assert!(scratch.intervals.len() <= scratch.max_intervals);
            assert_eq!(scratch.intervals.capacity(), capacity);
            assert!(points.iter().flatten().all(|v| v.is_finite()), "κ {kappa}");
            // Still a rotation: the tangent has unit length.
            let t = tip.tangent();
            let norm = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
            assert!((norm - 1.0).abs() < 1e-9, "κ {kappa}: |T| = {norm}");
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
