//! Composite Gauss–Legendre quadrature and a safeguarded Newton root finder, written here
//! (not taken from `bragg-numeric`) so that the forward model shares no numerics with the
//! reconstruction it checks.
//!
//! The rule has [`POINTS`] nodes, exact for polynomials of degree 2·[`POINTS`] − 1; on the
//! panels used here (at most [`PANEL_MM`] wide) the error for the smooth curvature
//! profiles of this crate is at round-off level (≲ 10⁻¹⁴ relative). Discontinuities and
//! kinks must be passed as break points so that no panel straddles one.

use std::sync::OnceLock;

/// Nodes of the Gauss–Legendre rule.
pub const POINTS: usize = 10;

/// Widest panel, mm, of the composite rule.
pub const PANEL_MM: f64 = 0.5;

/// Nodes on [−1, 1] and weights of the [`POINTS`]-point Gauss–Legendre rule, computed
/// once by Newton's method on the Legendre polynomial P_n (to round-off).
fn rule() -> &'static ([f64; POINTS], [f64; POINTS]) {
    static RULE: OnceLock<([f64; POINTS], [f64; POINTS])> = OnceLock::new();
    RULE.get_or_init(|| {
        let n = POINTS;
        let mut nodes = [0.0; POINTS];
        let mut weights = [0.0; POINTS];
        for i in 0..n {
            // Tricomi's initial guess for the i-th largest root.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (p, dp) = legendre(n, x);
                derivative = dp;
                let dx = p / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre(n, x);
            if dp.is_finite() {
                derivative = dp;
            }
            nodes[i] = x;
            weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
        }
        (nodes, weights)
    })
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, dp)
}

/// ∫_a^b f by one Gauss–Legendre panel.
pub fn panel(f: &mut impl FnMut(f64) -> f64, a: f64, b: f64) -> f64 {
    let (nodes, weights) = rule();
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut sum = 0.0;
    for (x, w) in nodes.iter().zip(weights) {
        sum += w * f(mid + half * x);
    }
    sum * half
}

/// The Gauss–Legendre nodes and weights mapped to [a, b]: calls `visit(t, w)` per node.
pub fn panel_nodes(a: f64, b: f64, mut visit: impl FnMut(f64, f64)) {
    let (nodes, weights) = rule();
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    for (x, w) in nodes.iter().zip(weights) {
        visit(mid + half * x, w * half);
    }
}

/// The pieces of [a, b] (a ≤ b) cut at the break points strictly inside it and then into
/// panels at most `max_panel` wide: calls `visit(lo, hi)` in increasing order.
pub fn pieces(a: f64, b: f64, breaks: &[f64], max_panel: f64, mut visit: impl FnMut(f64, f64)) {
    let mut cuts: Vec<f64> = breaks.iter().copied().filter(|&t| t > a && t < b).collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut lo = a;
    for hi in cuts.into_iter().chain(std::iter::once(b)) {
        let width = hi - lo;
        let count = (width / max_panel).ceil().max(1.0) as usize;
        for p in 0..count {
            let p_lo = lo + width * p as f64 / count as f64;
            let p_hi = if p + 1 == count {
                hi
            } else {
                lo + width * (p + 1) as f64 / count as f64
            };
            visit(p_lo, p_hi);
        }
        lo = hi;
    }
}

/// ∫_a^b f by the composite rule, cut at `breaks` and into panels at most [`PANEL_MM`]
/// wide. `b < a` gives the negated integral over [b, a].
pub fn integrate(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, breaks: &[f64]) -> f64 {
    if b < a {
        return -integrate(f, b, a, breaks);
    }
    let mut sum = 0.0;
    pieces(a, b, breaks, PANEL_MM, |lo, hi| {
        sum += panel(&mut f, lo, hi)
    });
    sum
}

/// A root of `f` in [lo, hi], where `f` returns (value, derivative) and f(lo), f(hi) have
/// opposite signs (or one is 0). Newton steps, replaced by bisection whenever they would
/// leave the current bracket; stops when the bracket or the step is below `tol`.
/// `None` if the end values do not bracket a root or are not finite.
pub fn find_root(mut f: impl FnMut(f64) -> (f64, f64), lo: f64, hi: f64, tol: f64) -> Option<f64> {
    let (a, b) = (lo.min(hi), lo.max(hi));
    let (fa, _) = f(a);
    let (fb, _) = f(b);
    if !(fa.is_finite() && fb.is_finite()) {
        return None;
    }
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    // The ends where f is negative and positive; the root lies between them.
    let (mut neg, mut pos) = if fa < 0.0 { (a, b) } else { (b, a) };
    let mut x = 0.5 * (a + b);
    for _ in 0..200 {
        let (value, derivative) = f(x);
        if value == 0.0 {
            return Some(x);
        }
        if value.is_nan() {
            return None;
        }
        if value < 0.0 {
            neg = x;
        } else {
            pos = x;
        }
        let (low, high) = (neg.min(pos), neg.max(pos));
        let newton = x - value / derivative;
        let next = if newton.is_finite() && newton > low && newton < high {
            newton
        } else {
            0.5 * (low + high)
        };
        let step = (next - x).abs();
        x = next;
        if step <= tol || high - low <= tol {
            return Some(x);
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_two_and_nodes_are_symmetric() {
        let (nodes, weights) = rule();
        let sum: f64 = weights.iter().sum();
        assert!((sum - 2.0).abs() < 1e-14, "{sum}");
        for i in 0..POINTS {
            assert!((nodes[i] + nodes[POINTS - 1 - i]).abs() < 1e-14);
            assert!((weights[i] - weights[POINTS - 1 - i]).abs() < 1e-14);
        }
    }

    #[test]
    fn exact_for_degree_19_and_accurate_for_smooth_functions() {
        // ∫_0^1 x^19 = 1/20 on one panel.
        let got = panel(&mut |x: f64| x.powi(19), 0.0, 1.0);
        assert!((got - 0.05).abs() < 1e-15, "{got}");
        // ∫_0^35 cos(πs/35) sin(s) ds against the closed form.
        let k = std::f64::consts::PI / 35.0;
        let f = |s: f64| (k * s).cos() * s.sin();
        let exact = {
            // cos(ks) sin(s) = ½[sin((1+k)s) + sin((1−k)s)]
            let anti = |s: f64| {
                -0.5 * (((1.0 + k) * s).cos() / (1.0 + k) + ((1.0 - k) * s).cos() / (1.0 - k))
            };
            anti(35.0) - anti(0.0)
        };
        let got = integrate(f, 0.0, 35.0, &[]);
        assert!((got - exact).abs() < 1e-13, "{got} vs {exact}");
        assert!((integrate(f, 35.0, 0.0, &[]) + exact).abs() < 1e-13);
    }

    #[test]
    fn break_points_make_step_functions_exact() {
        let f = |s: f64| if s < 1.3 { 2.0 } else { -1.0 };
        let got = integrate(f, 0.0, 3.0, &[1.3, 7.0, -1.0]);
        assert!((got - (2.0 * 1.3 - 1.7)).abs() < 1e-14, "{got}");
    }

    #[test]
    fn root_finder_brackets_and_converges() {
        let root = find_root(|x| (x * x - 2.0, 2.0 * x), 0.0, 5.0, 1e-15).expect("a root");
        assert!((root - 2f64.sqrt()).abs() < 1e-14);
        // Decreasing function, and a derivative that sends Newton out of the bracket.
        let root = find_root(
            |x| (-(x - 0.3).powi(3), -3.0 * (x - 0.3).powi(2)),
            -1.0,
            1.0,
            1e-13,
        )
        .expect("a root");
        assert!((root - 0.3).abs() < 1e-4, "{root}");
        assert!(find_root(|x| (x * x + 1.0, 2.0 * x), -1.0, 1.0, 1e-12).is_none());
    }
}
