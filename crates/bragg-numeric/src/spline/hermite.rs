//! A piecewise cubic from each piece's end values and slopes: for a profile known with
//! its derivative (the mechanics reconstruction's rod), whose value or slope may jump at
//! the knots.

use super::{Extrapolation, PiecewiseCubic, SplineError, SplineKind};
use crate::dual::Real;

/// The input checks of a Hermite fit, for [`PiecewiseCubic::fit_hermite`] and
/// [`GenericCubic::fit_hermite`](crate::generic_spline::GenericCubic::fit_hermite) alike:
/// at least two knots, one `ends` row per piece, at most `capacity` knots, finite strictly
/// increasing knots whose spacings (written into `spacing`) are finite, finite ends. The
/// first failure in that order is the error.
pub(crate) fn check_hermite<T: Real>(
    x: &[T],
    ends: &[[T; 4]],
    capacity: usize,
    spacing: &mut [T],
) -> Result<(), SplineError> {
    let n = x.len();
    if n < 2 {
        return Err(SplineError::Empty);
    }
    if ends.len() + 1 != n {
        return Err(SplineError::LengthMismatch {
            knots: n,
            values: ends.len() + 1,
        });
    }
    if n > capacity {
        return Err(SplineError::TooManyKnots { knots: n, capacity });
    }
    for i in 0..n {
        if !x[i].is_finite() {
            return Err(SplineError::NonFiniteKnot { index: i });
        }
        if i > 0 {
            if x[i].value() <= x[i - 1].value() {
                return Err(SplineError::NotIncreasing { index: i });
            }
            let h = x[i] - x[i - 1];
            if !h.is_finite() {
                return Err(SplineError::Overflow);
            }
            spacing[i - 1] = h;
        }
    }
    if let Some(i) = ends.iter().position(|e| !e.iter().all(|v| v.is_finite())) {
        return Err(SplineError::NonFiniteValue { index: i });
    }
    Ok(())
}

impl PiecewiseCubic {
    /// Fit the cubic Hermite pieces on the knots `x` (strictly increasing, n ≥ 2):
    /// piece i runs from `x[i]` to `x[i+1]` with `ends[i]` = [y(x_i⁺), y(x_{i+1}⁻),
    /// y'(x_i⁺), y'(x_{i+1}⁻)], so the value and the slope may jump at a knot.
    /// `extrapolation` as for [`fit`](Self::fit) (Constant holds the first piece's start
    /// value and the last piece's end value). Never allocates. [`kind`](Self::kind) reports
    /// [`SplineKind::Linear`] only when every piece is linear, [`SplineKind::NotAKnot`]
    /// otherwise (the kind plays no part in evaluation).
    ///
    /// Errors as [`fit`](Self::fit): [`SplineError::LengthMismatch`] when
    /// `ends.len() != x.len() − 1`, [`SplineError::Empty`] for fewer than two knots.
    pub fn fit_hermite(
        &mut self,
        extrapolation: Extrapolation,
        x: &[f64],
        ends: &[[f64; 4]],
    ) -> Result<(), SplineError> {
        let n = x.len();
        check_hermite(x, ends, self.capacity, &mut self.spacing)?;
        self.n = n;
        self.pieces = n - 1;
        self.extrapolation = extrapolation;
        self.knots[..n].copy_from_slice(x);
        self.x_first = x[0];
        self.x_last = x[n - 1];
        self.y_first = ends[0][0];
        self.y_last = ends[n - 2][1];
        let mut linear = true;
        for (i, &[y0, y1, d0, d1]) in ends.iter().enumerate() {
            let h = self.spacing[i];
            let m = (y1 - y0) / h;
            let tau = (d0 + d1 - 2.0 * m) / h;
            let c = [y0, d0, (m - d0) / h - tau, tau / h];
            linear &= c[2] == 0.0 && c[3] == 0.0;
            self.secant[i] = m;
            self.coeffs[i] = c;
        }
        self.kind = if linear {
            SplineKind::Linear
        } else {
            SplineKind::NotAKnot
        };
        self.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_pieces_reproduce_a_cubic_and_keep_jumps() {
        // A cubic y = 1 + 2x − x² + 0.5x³ is reproduced exactly by its Hermite pieces.
        let y = |x: f64| 1.0 + 2.0 * x - x * x + 0.5 * x * x * x;
        let dy = |x: f64| 2.0 - 2.0 * x + 1.5 * x * x;
        let x = [0.0, 0.7, 1.5, 3.0];
        let ends: Vec<[f64; 4]> = x
            .windows(2)
            .map(|w| [y(w[0]), y(w[1]), dy(w[0]), dy(w[1])])
            .collect();
        let mut s = PiecewiseCubic::with_capacity(4);
        s.fit_hermite(Extrapolation::Extend, &x, &ends)
            .expect("fits");
        for t in [0.0, 0.3, 0.7, 1.1, 2.9, 3.0] {
            assert!((s.eval(t) - y(t)).abs() < 1e-13);
            assert!((s.derivative(t) - dy(t)).abs() < 1e-12);
        }
        // ∫₀³ y = 3 + 9 − 9 + 0.5·81/4.
        assert!((s.integral(0.0, 3.0) - (3.0 + 9.0 - 9.0 + 10.125)).abs() < 1e-12);
        // A step: 1 on [0, 1), 2 on [1, 2].
        let mut s = PiecewiseCubic::with_capacity(3);
        s.fit_hermite(
            Extrapolation::Constant,
            &[0.0, 1.0, 2.0],
            &[[1.0, 1.0, 0.0, 0.0], [2.0, 2.0, 0.0, 0.0]],
        )
        .expect("fits");
        assert_eq!(s.kind(), SplineKind::Linear);
        assert_eq!(s.eval(0.5), 1.0);
        assert_eq!(s.eval(1.5), 2.0);
        assert!((s.integral(0.0, 2.0) - 3.0).abs() < 1e-15);
        assert_eq!(s.eval(5.0), 2.0);
        assert_eq!(
            s.fit_hermite(Extrapolation::Extend, &[0.0], &[]),
            Err(SplineError::Empty)
        );
        assert!(matches!(
            s.fit_hermite(Extrapolation::Extend, &[0.0, 1.0], &[[f64::NAN; 4]]),
            Err(SplineError::NonFiniteValue { index: 0 })
        ));
    }
}
