//! The fits of [`PiecewiseCubic`](crate::spline::PiecewiseCubic) over any [`Real`] scalar,
//! for differentiating through them.
//!
//! [`GenericCubic<T>`] builds the same interpolants — [`SplineKind::NotAKnot`] (with its
//! n = 1…4 special cases), [`SplineKind::Natural`], [`SplineKind::Linear`], either
//! [`Extrapolation`] — by the same equations in the same order of operations, with knots
//! *and* values of type `T`. With `T = f64` its coefficients, integrals and jets are those
//! of `PiecewiseCubic` bit for bit (tested); with `T =` [`Dual`](crate::dual::Dual) they
//! carry their derivatives with respect to whatever the knots and values depend on, which
//! is how the engine differentiates a profile whose knots move with the input.
//!
//! The f64 `PiecewiseCubic` stays the per-frame path (its evaluation loops are tuned for
//! f64 and it is not touched by this module); this one allocates once in
//! [`GenericCubic::with_capacity`] and then neither fits nor evaluations allocate.
//!
//! Pieces are located by the knots' values; a query point is an `f64` (a fixed grid), so
//! the local coordinate t = x − x_i carries the knot's derivatives.

use crate::dual::Real;
use crate::spline::{Extrapolation, SplineError, SplineKind};

/// The antiderivative, value and first two derivatives of a [`GenericCubic`] at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericJet<T> {
    /// A(x) = ∫_{x_0}^{x} p.
    pub integral: T,
    /// p(x).
    pub value: T,
    /// p'(x).
    pub slope: T,
    /// p''(x).
    pub curvature: T,
}

/// A piecewise cubic interpolant over scalar type `T`; see the [module](self).
#[derive(Debug, Clone)]
pub struct GenericCubic<T> {
    capacity: usize,
    n: usize,
    pieces: usize,
    kind: SplineKind,
    extrapolation: Extrapolation,
    /// y_{n−1} of the current fit.
    y_last: T,
    knots: Vec<T>,
    coeffs: Vec<[T; 4]>,
    /// Per piece [I_i, c0, c1/2, c2/3, c3/4].
    primitives: Vec<[T; 5]>,
    cumulative: Vec<T>,
    spacing: Vec<T>,
    secant: Vec<T>,
    sweep: Vec<T>,
    slopes: Vec<T>,
}

impl<T: Real> GenericCubic<T> {
    /// An unfitted spline for up to `max_knots` knots. The only allocation.
    pub fn with_capacity(max_knots: usize) -> Self {
        let knots = max_knots.max(1);
        let pieces = max_knots.saturating_sub(1).max(1);
        let nan = T::constant(f64::NAN);
        let zero = T::constant(0.0);
        Self {
            capacity: max_knots,
            n: 0,
            pieces: 1,
            kind: SplineKind::default(),
            extrapolation: Extrapolation::default(),
            y_last: nan,
            knots: vec![nan; knots],
            coeffs: vec![[nan; 4]; pieces],
            primitives: vec![[nan; 5]; pieces],
            cumulative: vec![nan; knots],
            spacing: vec![zero; pieces],
            secant: vec![zero; pieces],
            sweep: vec![zero; knots],
            slopes: vec![zero; knots],
        }
    }

    /// Fit the interpolant of `kind` through (x_i, y_i), as
    /// [`PiecewiseCubic::fit`](crate::spline::PiecewiseCubic::fit) does (same errors,
    /// judged on the values; derivatives must be finite too). On an error the spline is
    /// left unfitted.
    pub fn fit(
        &mut self,
        kind: SplineKind,
        extrapolation: Extrapolation,
        x: &[T],
        y: &[T],
    ) -> Result<(), SplineError> {
        self.n = 0;
        self.check(x, y)?;
        let n = x.len();
        self.pieces = n.saturating_sub(1).max(1);
        self.kind = kind;
        self.extrapolation = extrapolation;
        self.knots[..n].copy_from_slice(x);
        self.y_last = y[n - 1];
        let zero = T::constant(0.0);
        match (kind, n) {
            (_, 1) => self.coeffs[0] = [y[0], zero, zero, zero],
            (SplineKind::Linear, _) | (_, 2) => {
                for (i, c) in self.coeffs[..n - 1].iter_mut().enumerate() {
                    *c = [y[i], self.secant[i], zero, zero];
                }
            }
            (SplineKind::NotAKnot, 3 | 4) => self.single_polynomial(n, y),
            (SplineKind::NotAKnot, _) => {
                self.solve_not_a_knot(n);
                self.hermite(n, y);
            }
            (SplineKind::Natural, _) => {
                self.solve_natural(n, y);
                self.hermite(n, y);
            }
        }
        self.finish(n)
    }

    /// Fit cubic Hermite pieces from each piece's end values and slopes, as
    /// [`PiecewiseCubic::fit_hermite`](crate::spline::PiecewiseCubic::fit_hermite) does
    /// (same layout of `ends`: [y(x_i⁺), y(x_{i+1}⁻), y'(x_i⁺), y'(x_{i+1}⁻)], same
    /// errors): the mechanics reconstruction's rod profile, carried on duals.
    pub fn fit_hermite(
        &mut self,
        extrapolation: Extrapolation,
        x: &[T],
        ends: &[[T; 4]],
    ) -> Result<(), SplineError> {
        self.n = 0;
        let n = x.len();
        crate::spline::check_hermite(x, ends, self.capacity, &mut self.spacing)?;
        self.pieces = n - 1;
        self.kind = SplineKind::NotAKnot;
        self.extrapolation = extrapolation;
        self.knots[..n].copy_from_slice(x);
        self.y_last = ends[n - 2][1];
        for (i, &[y0, y1, d0, d1]) in ends.iter().enumerate() {
            let h = self.spacing[i];
            let m = (y1 - y0) / h;
            let tau = (d0 + d1 - m * 2.0) / h;
            self.secant[i] = m;
            self.coeffs[i] = [y0, d0, (m - d0) / h - tau, tau / h];
        }
        self.finish(n)
    }

    /// The primitives and cumulative integrals of the pieces in `coeffs`; the fit counts
    /// only when every coefficient and the total are finite.
    fn finish(&mut self, n: usize) -> Result<(), SplineError> {
        let zero = T::constant(0.0);
        let mut total = zero;
        let mut finite = true;
        for i in 0..self.pieces {
            let [c0, c1, c2, c3] = self.coeffs[i];
            finite &= c0.is_finite() && c1.is_finite() && c2.is_finite() && c3.is_finite();
            let p = [total, c0, c1 * 0.5, c2 / 3.0, c3 * 0.25];
            self.primitives[i] = p;
            self.cumulative[i] = total;
            if i + 1 < n {
                total += primitive(&p, self.spacing[i]);
            }
        }
        self.cumulative[n - 1] = total;
        if finite && total.is_finite() {
            self.n = n;
            Ok(())
        } else {
            Err(SplineError::Overflow)
        }
    }

    fn check(&mut self, x: &[T], y: &[T]) -> Result<(), SplineError> {
        let n = x.len();
        if n != y.len() {
            return Err(SplineError::LengthMismatch {
                knots: n,
                values: y.len(),
            });
        }
        if n == 0 {
            return Err(SplineError::Empty);
        }
        if n > self.capacity {
            return Err(SplineError::TooManyKnots {
                knots: n,
                capacity: self.capacity,
            });
        }
        for i in 0..n {
            if !x[i].is_finite() {
                return Err(SplineError::NonFiniteKnot { index: i });
            }
            if !y[i].is_finite() {
                return Err(SplineError::NonFiniteValue { index: i });
            }
            if i > 0 {
                if x[i].value() <= x[i - 1].value() {
                    return Err(SplineError::NotIncreasing { index: i });
                }
                let h = x[i] - x[i - 1];
                let m = (y[i] - y[i - 1]) / h;
                if !(h.is_finite() && m.is_finite()) {
                    return Err(SplineError::Overflow);
                }
                self.spacing[i - 1] = h;
                self.secant[i - 1] = m;
            }
        }
        Ok(())
    }

    /// n = 3, 4 not-a-knot: the single polynomial through all points, from divided
    /// differences (see `PiecewiseCubic`).
    fn single_polynomial(&mut self, n: usize, y: &[T]) {
        let k = &self.knots;
        let h = &self.spacing;
        let m = &self.secant;
        let zero = T::constant(0.0);
        let f012 = (m[1] - m[0]) / (k[2] - k[0]);
        let (f123, a) = if n == 4 {
            let f123 = (m[2] - m[1]) / (k[3] - k[1]);
            (f123, (f123 - f012) / (k[3] - k[0]))
        } else {
            (zero, zero)
        };
        let pieces = [
            (f012, k[2] - k[0]),
            (f012, k[0] - k[1]),
            (f123, k[1] - k[2]),
        ];
        for (i, &(g, e)) in pieces.iter().enumerate().take(n - 1) {
            self.coeffs[i] = [y[i], m[i] - g * h[i] + a * h[i] * e, g - a * (h[i] + e), a];
        }
    }

    fn solve_not_a_knot(&mut self, n: usize) {
        let h = &self.spacing;
        let m = &self.secant;
        let d = self.knots[2] - self.knots[0];
        let first = (
            h[1],
            d,
            ((h[0] + d * 2.0) * h[1] * m[0] + h[0] * h[0] * m[1]) / d,
        );
        let d = self.knots[n - 1] - self.knots[n - 3];
        let (hl, hp) = (h[n - 2], h[n - 3]);
        let last = (
            d,
            hp,
            (hl * hl * m[n - 3] + (d * 2.0 + hl) * hp * m[n - 2]) / d,
        );
        self.thomas(n, first, last);
    }

    fn solve_natural(&mut self, n: usize, y: &[T]) {
        let (h0, hl) = (self.spacing[0], self.spacing[n - 2]);
        let first = (h0 * 2.0, h0, (y[1] - y[0]) * 3.0);
        let last = (hl, hl * 2.0, (y[n - 1] - y[n - 2]) * 3.0);
        self.thomas(n, first, last);
    }

    fn thomas(&mut self, n: usize, first: (T, T, T), last: (T, T, T)) {
        let h = &self.spacing[..n - 1];
        let m = &self.secant[..n - 1];
        let c = &mut self.sweep[..n];
        let d = &mut self.slopes[..n];
        c[0] = first.1 / first.0;
        d[0] = first.2 / first.0;
        for i in 1..n - 1 {
            let (sub, sup) = (h[i], h[i - 1]);
            let diag = (h[i - 1] + h[i]) * 2.0;
            let rhs = (h[i] * m[i - 1] + h[i - 1] * m[i]) * 3.0;
            let w = diag - sub * c[i - 1];
            c[i] = sup / w;
            d[i] = (rhs - sub * d[i - 1]) / w;
        }
        let (sub, diag, rhs) = last;
        d[n - 1] = (rhs - sub * d[n - 2]) / (diag - sub * c[n - 2]);
        for i in (0..n - 1).rev() {
            let step = c[i] * d[i + 1];
            d[i] -= step;
        }
    }

    fn hermite(&mut self, n: usize, y: &[T]) {
        let s = &self.slopes[..n];
        for i in 0..n - 1 {
            let (h, m) = (self.spacing[i], self.secant[i]);
            let tau = (s[i] + s[i + 1] - m * 2.0) / h;
            self.coeffs[i] = [y[i], s[i], (m - s[i]) / h - tau, tau / h];
        }
    }

    /// Number of knots of the current fit (0 when unfitted).
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the spline is unfitted.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The knots of the current fit.
    pub fn knots(&self) -> &[T] {
        &self.knots[..self.n]
    }

    /// The pieces' coefficients `[c0, c1, c2, c3]` of t = x − x_i (none when unfitted).
    pub fn pieces(&self) -> &[[T; 4]] {
        let count = if self.n == 0 { 0 } else { self.pieces };
        &self.coeffs[..count]
    }

    /// The cumulative integrals I_k = ∫_{x_0}^{x_k} at the knots.
    pub fn cumulative_integrals(&self) -> &[T] {
        &self.cumulative[..self.n]
    }

    /// The piece that evaluates x (by the knots' values), searching from `hint`: the
    /// same index as [`PiecewiseCubic::locate`](crate::spline::PiecewiseCubic::locate)
    /// (0 for NaN).
    #[inline]
    pub fn locate_from(&self, x: f64, hint: usize) -> usize {
        if x.is_nan() {
            return 0;
        }
        let last = self.pieces - 1;
        let k = &self.knots;
        let mut i = hint.min(last);
        while i < last && x >= k[i + 1].value() {
            i += 1;
        }
        while i > 0 && x < k[i].value() {
            i -= 1;
        }
        i
    }

    /// Antiderivative, value, slope and second derivative at x, with a piece hint that is
    /// updated to x's piece (sorted queries cost O(1) each). Unfitted: NaN.
    #[inline]
    pub fn jet(&self, x: f64, hint: &mut usize) -> GenericJet<T> {
        let zero = T::constant(0.0);
        if self.n == 0 {
            let nan = T::constant(f64::NAN);
            return GenericJet {
                integral: nan,
                value: nan,
                slope: nan,
                curvature: nan,
            };
        }
        if self.extrapolation == Extrapolation::Constant {
            let (first, last) = (self.knots[0], self.knots[self.n - 1]);
            if x < first.value() {
                let y = self.coeffs[0][0];
                return GenericJet {
                    integral: y * (T::constant(x) - first),
                    value: y,
                    slope: zero,
                    curvature: zero,
                };
            }
            if x > last.value() {
                let y = self.y_last;
                return GenericJet {
                    integral: self.cumulative[self.n - 1] + y * (T::constant(x) - last),
                    value: y,
                    slope: zero,
                    curvature: zero,
                };
            }
        }
        *hint = self.locate_from(x, *hint);
        let i = *hint;
        let [c0, c1, c2, c3] = self.coeffs[i];
        let p = self.primitives[i];
        let t = T::constant(x) - self.knots[i];
        GenericJet {
            integral: p[0] + t * (p[1] + t * (p[2] + t * (p[3] + t * p[4]))),
            value: c0 + t * (c1 + t * (c2 + t * c3)),
            slope: c1 + t * (c2 * 2.0 + t * (c3 * 3.0)),
            curvature: c2 * 2.0 + t * (c3 * 6.0),
        }
    }

    /// [`jet`](Self::jet) at every x of `xs` into `out` (up to the shorter length); returns
    /// how many were written.
    pub fn jet_many(&self, xs: &[f64], out: &mut [GenericJet<T>]) -> usize {
        let mut hint = 0;
        let count = xs.len().min(out.len());
        for (x, o) in xs.iter().zip(out.iter_mut()) {
            *o = self.jet(*x, &mut hint);
        }
        count
    }
}

/// P(t) = t·(c0 + t·(c1/2 + t·(c2/3 + t·c3/4))) from [I_i, c0, c1/2, c2/3, c3/4].
#[inline]
fn primitive<T: Real>(p: &[T; 5], t: T) -> T {
    t * (p[1] + t * (p[2] + t * (p[3] + t * p[4])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual::Dual;
    use crate::spline::PiecewiseCubic;

    const KINDS: [SplineKind; 3] = [
        SplineKind::NotAKnot,
        SplineKind::Natural,
        SplineKind::Linear,
    ];
    const EXTRAPOLATIONS: [Extrapolation; 2] = [Extrapolation::Extend, Extrapolation::Constant];

    /// Unevenly spaced knots and wiggly values, n = 1…7.
    fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..n)
            .map(|i| 1.5 + 3.0 * i as f64 + 0.7 * (i as f64 * 1.3).sin())
            .collect();
        let y: Vec<f64> = (0..n).map(|i| (0.9 * i as f64).cos() - 0.2).collect();
        (x, y)
    }

    fn queries(x: &[f64]) -> Vec<f64> {
        let (a, b) = (x[0] - 2.0, x[x.len() - 1] + 2.0);
        let mut q: Vec<f64> = (0..=97).map(|i| a + (b - a) * i as f64 / 97.0).collect();
        q.extend_from_slice(x);
        q.sort_by(f64::total_cmp);
        q
    }

    /// Hermite pieces with jumps in value and slope at the knots: the same coefficients
    /// and integrals as `PiecewiseCubic::fit_hermite`, bit for bit, and the errors too.
    #[test]
    fn hermite_fits_match_piecewise_cubic_bit_for_bit() {
        for n in 2..=7 {
            let (x, y) = data(n);
            let ends: Vec<[f64; 4]> = (0..n - 1)
                .map(|i| [y[i], y[i + 1] + 0.1, 0.3 - 0.1 * i as f64, -0.2 * i as f64])
                .collect();
            let mut reference = PiecewiseCubic::with_capacity(n);
            reference
                .fit_hermite(Extrapolation::Extend, &x, &ends)
                .expect("fit");
            let mut generic = GenericCubic::<f64>::with_capacity(n);
            generic
                .fit_hermite(Extrapolation::Extend, &x, &ends)
                .expect("fit");
            assert_eq!(generic.pieces(), reference.pieces(), "{n}");
            assert_eq!(
                generic.cumulative_integrals(),
                reference.cumulative_integrals()
            );
            assert_eq!(generic.len(), n);
        }
        let mut g = GenericCubic::<f64>::with_capacity(3);
        assert_eq!(
            g.fit_hermite(Extrapolation::Extend, &[0.0], &[]),
            Err(SplineError::Empty)
        );
        assert!(matches!(
            g.fit_hermite(Extrapolation::Extend, &[0.0, 1.0], &[]),
            Err(SplineError::LengthMismatch { .. })
        ));
        assert!(matches!(
            g.fit_hermite(Extrapolation::Extend, &[1.0, 0.0], &[[0.0; 4]]),
            Err(SplineError::NotIncreasing { index: 1 })
        ));
        assert!(matches!(
            g.fit_hermite(
                Extrapolation::Extend,
                &[0.0, 1.0],
                &[[f64::NAN, 0.0, 0.0, 0.0]]
            ),
            Err(SplineError::NonFiniteValue { index: 0 })
        ));
        assert!(g.is_empty());
    }

    #[test]
    fn f64_fits_match_piecewise_cubic_bit_for_bit() {
        for kind in KINDS {
            for ext in EXTRAPOLATIONS {
                for n in 1..=7 {
                    let (x, y) = data(n);
                    let mut reference = PiecewiseCubic::with_capacity(n);
                    reference.fit(kind, ext, &x, &y).expect("fit");
                    let mut generic = GenericCubic::<f64>::with_capacity(n);
                    generic.fit(kind, ext, &x, &y).expect("fit");
                    assert_eq!(generic.pieces(), reference.pieces(), "{kind:?} {ext:?} {n}");
                    assert_eq!(
                        generic.cumulative_integrals(),
                        reference.cumulative_integrals()
                    );
                    let q = queries(&x);
                    let mut jets = vec![crate::spline::Jet::default(); q.len()];
                    reference.jet_many(&q, &mut jets);
                    let mut ours = vec![
                        GenericJet {
                            integral: 0.0,
                            value: 0.0,
                            slope: 0.0,
                            curvature: 0.0
                        };
                        q.len()
                    ];
                    generic.jet_many(&q, &mut ours);
                    for ((j, o), xq) in jets.iter().zip(&ours).zip(&q) {
                        let same = [
                            (j.integral, o.integral),
                            (j.value, o.value),
                            (j.slope, o.slope),
                            (j.curvature, o.curvature),
                        ];
                        for (a, b) in same {
                            assert_eq!(a.to_bits(), b.to_bits(), "{kind:?} {ext:?} n={n} x={xq}");
                        }
                    }
                }
            }
        }
    }

    /// Dual derivatives with respect to every knot and value against central differences
    /// of the f64 spline.
    #[test]
    fn dual_derivatives_match_finite_differences() {
        type D = Dual<14>;
        for kind in KINDS {
            for ext in EXTRAPOLATIONS {
                for n in 1..=7 {
                    let (x, y) = data(n);
                    let xd: Vec<D> = (0..n).map(|i| D::variable(x[i], i)).collect();
                    let yd: Vec<D> = (0..n).map(|i| D::variable(y[i], 7 + i)).collect();
                    let mut generic = GenericCubic::<D>::with_capacity(n);
                    generic.fit(kind, ext, &xd, &yd).expect("fit");
                    let f = |x: &[f64], y: &[f64], q: f64| {
                        let mut s = PiecewiseCubic::with_capacity(n);
                        s.fit(kind, ext, x, y).expect("fit");
                        [s.antiderivative(q), s.eval(q), s.derivative(q)]
                    };
                    // Away from the knots (and the held boundaries), where every
                    // component is smooth in the knots.
                    let q: Vec<f64> = queries(&x)
                        .into_iter()
                        .filter(|q| x.iter().all(|k| (q - k).abs() > 1e-3))
                        .collect();
                    let mut hint = 0;
                    for &xq in &q {
                        let jet = generic.jet(xq, &mut hint);
                        let got = [jet.integral, jet.value, jet.slope];
                        for lane in 0..2 * n {
                            let e = 1e-6;
                            let (mut xp, mut yp) = (x.clone(), y.clone());
                            let (mut xm, mut ym) = (x.clone(), y.clone());
                            if lane < n {
                                xp[lane] += e;
                                xm[lane] -= e;
                            } else {
                                yp[lane - n] += e;
                                ym[lane - n] -= e;
                            }
                            let (fp, fm) = (f(&xp, &yp, xq), f(&xm, &ym, xq));
                            let slot = if lane < n { lane } else { 7 + lane - n };
                            for c in 0..3 {
                                let fd = (fp[c] - fm[c]) / (2.0 * e);
                                let ad = got[c].grad[slot];
                                assert!(
                                    (fd - ad).abs() <= 1e-6 * fd.abs().max(1.0),
                                    "{kind:?} {ext:?} n={n} x={xq} lane {lane} comp {c}: {ad} vs {fd}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn bad_input_is_refused_and_leaves_it_unfitted() {
        let mut s = GenericCubic::<f64>::with_capacity(3);
        assert_eq!(
            s.fit(
                SplineKind::NotAKnot,
                Extrapolation::Extend,
                &[0.0, 1.0],
                &[1.0]
            ),
            Err(SplineError::LengthMismatch {
                knots: 2,
                values: 1
            })
        );
        assert_eq!(
            s.fit(SplineKind::NotAKnot, Extrapolation::Extend, &[], &[]),
            Err(SplineError::Empty)
        );
        assert_eq!(
            s.fit(
                SplineKind::NotAKnot,
                Extrapolation::Extend,
                &[0.0, 1.0, 1.0],
                &[1.0, 2.0, 3.0]
            ),
            Err(SplineError::NotIncreasing { index: 2 })
        );
        assert!(s.is_empty());
        assert!(s.jet(0.5, &mut 0).value.is_nan());
        assert!(
            s.fit(
                SplineKind::Linear,
                Extrapolation::Constant,
                &[0.0, 2.0],
                &[1.0, 3.0]
            )
            .is_ok()
        );
        assert_eq!(s.len(), 2);
        assert_eq!(s.knots(), &[0.0, 2.0]);
        assert_eq!(s.jet(1.0, &mut 0).value, 2.0);
    }
}
