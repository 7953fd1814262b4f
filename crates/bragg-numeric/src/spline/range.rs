//! The range of a fitted spline over an interval, exactly: a cubic piece takes its
//! extreme values at the interval's ends or where its derivative vanishes (a quadratic's
//! roots), and a held end value is constant.

use super::PiecewiseCubic;

impl PiecewiseCubic {
    /// Visit the parts of [a, b] (a ≤ b) that one piece evaluates, in order, as
    /// `(piece, u, v)`: the split points are the interior knots, and, with
    /// [`Extrapolation::Constant`](super::Extrapolation::Constant), the end knots where
    /// the held values begin. Nothing is visited for an unfitted spline or NaN ends.
    pub fn for_each_part(&self, a: f64, b: f64, mut visit: impl FnMut(usize, f64, f64)) {
        if self.n == 0 || !(a <= b) {
            return;
        }
        let mut u = a;
        let mut piece = self.locate(a);
        // Break points above u, in order: interior knots 1 … pieces − 1, then the held
        // regions' edges x_0 and x_{n−1} (which only matter under `Constant`).
        loop {
            let mut next = b;
            if piece + 1 < self.pieces {
                next = next.min(self.knots[piece + 1]);
            }
            if u < self.x_first && self.x_first < next {
                next = self.x_first;
            }
            if u < self.x_last && self.x_last < next {
                next = self.x_last;
            }
            visit(piece, u, next);
            if next >= b {
                break;
            }
            u = next;
            piece = self.locate(u);
        }
    }

    /// The smallest and largest value of the spline on [a, b], exact up to round-off
    /// (both NaN when unfitted or for NaN ends).
    pub fn range_on(&self, a: f64, b: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut seen = false;
        self.for_each_part(a, b, |piece, u, v| {
            seen = true;
            let mut take = |x: f64| {
                let y = self.eval_in(piece, x);
                lo = lo.min(y);
                hi = hi.max(y);
            };
            take(u);
            take(v);
            let mid = 0.5 * (u + v);
            if self.held(mid).is_some() {
                return;
            }
            let [_, c1, c2, c3] = self.coeffs[piece.min(self.pieces - 1)];
            let x0 = self.knots[piece.min(self.pieces - 1)];
            for t in quadratic_roots(3.0 * c3, 2.0 * c2, c1)
                .into_iter()
                .flatten()
            {
                let x = x0 + t;
                if x > u && x < v {
                    take(x);
                }
            }
        });
        if seen { (lo, hi) } else { (f64::NAN, f64::NAN) }
    }
}

/// Real roots of a·t² + b·t + c (a linear or constant polynomial included), computed
/// without cancellation.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    if a == 0.0 {
        return if b == 0.0 {
            [None, None]
        } else {
            [Some(-c / b), None]
        };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return [Some(0.0), None];
    }
    [Some(q / a), Some(c / q)]
}

#[cfg(test)]
mod tests {
    use super::super::{Extrapolation, SplineKind};
    use super::*;

    /// Brute force on a fine grid bounds the exact range from inside.
    fn brute(s: &PiecewiseCubic, a: f64, b: f64) -> (f64, f64) {
        let n = 200_000;
        (0..=n)
            .map(|i| s.eval(a + (b - a) * i as f64 / n as f64))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
                (l.min(y), h.max(y))
            })
    }

    #[test]
    fn range_matches_a_fine_grid_and_the_closed_form() {
        let knots = [2.0, 7.0, 11.0, 20.0];
        let values = [0.01, -0.02, 0.015, 0.0];
        for kind in [
            SplineKind::NotAKnot,
            SplineKind::Natural,
            SplineKind::Linear,
        ] {
            for extrapolation in [Extrapolation::Extend, Extrapolation::Constant] {
                let mut s = PiecewiseCubic::with_capacity(4);
                s.fit(kind, extrapolation, &knots, &values).expect("fit");
                let (lo, hi) = s.range_on(0.0, 35.0);
                let (blo, bhi) = brute(&s, 0.0, 35.0);
                // The grid sees no more than the exact extremes, and nearly them.
                assert!(
                    lo <= blo + 1e-15 && hi >= bhi - 1e-15,
                    "{kind:?} {extrapolation:?} {lo} {blo} {hi} {bhi}"
                );
                // Smooth extremes are within O(Δ²) of a grid point; the broken line's
                // kinks at the knots within slope·Δ (Δ = 1.75e-4 mm).
                let tol = if kind == SplineKind::Linear {
                    1e-5
                } else {
                    1e-9
                };
                assert!((lo - blo).abs() < tol && (hi - bhi).abs() < tol, "{kind:?}");
            }
        }
        // A parabola through (0, 0), (1, 1), (2, 0): y = 2t − t², maximum 1 at t = 1 and,
        // extended, −(35 − 1)² + 1 at the far end.
        let mut s = PiecewiseCubic::with_capacity(3);
        s.fit(
            SplineKind::NotAKnot,
            Extrapolation::Extend,
            &[0.0, 1.0, 2.0],
            &[0.0, 1.0, 0.0],
        )
        .expect("fit");
        let (lo, hi) = s.range_on(0.5, 35.0);
        assert!((hi - 1.0).abs() < 1e-14);
        assert!((lo - (2.0 * 35.0 - 35.0 * 35.0)).abs() < 1e-9);
    }

    #[test]
    fn parts_cover_the_interval_in_order() {
        let mut s = PiecewiseCubic::with_capacity(4);
        s.fit(
            SplineKind::NotAKnot,
            Extrapolation::Constant,
            &[2.0, 7.0, 11.0, 20.0],
            &[1.0, 2.0, 3.0, 4.0],
        )
        .expect("fit");
        let mut parts = Vec::new();
        s.for_each_part(0.0, 35.0, |p, u, v| parts.push((p, u, v)));
        let ends: Vec<f64> = parts.iter().map(|p| p.2).collect();
        assert_eq!(ends, [2.0, 7.0, 11.0, 20.0, 35.0]);
        assert_eq!(parts[0].1, 0.0);
        for w in parts.windows(2) {
            assert_eq!(w[0].2, w[1].1);
        }
    }
}
