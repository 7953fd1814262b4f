//! Interpolation of scattered samples by a piecewise cubic, allocation-free after
//! construction.
//!
//! Given strictly increasing knots x_0 < x_1 < … < x_{n−1} (n ≥ 1) and values y_i, a
//! [`PiecewiseCubic`] holds one cubic per interval [x_i, x_{i+1}], written in the local
//! coordinate t = x − x_i:
//!
//! ```text
//! p_i(t) = c0 + c1·t + c2·t² + c3·t³,     p_i(0) = y_i,  p_i(h_i) = y_{i+1},  h_i = x_{i+1} − x_i.
//! ```
//!
//! The coefficients are those of MATLAB `spline` and SciPy `CubicSpline` (same equations,
//! same end rows, same coefficient formulas, so the results agree to rounding):
//!
//! * [`SplineKind::NotAKnot`] — SciPy `bc_type="not-a-knot"`, MATLAB `spline`: C² cubic with
//!   p‴ also continuous at x_1 and x_{n−2}; n = 4 gives the single cubic through the four
//!   points, n = 3 the interpolating parabola, n = 2 the line, n = 1 the constant (for
//!   n = 3, 4 the polynomial is built from divided differences instead of the slope system,
//!   which is the same interpolant, exact to rounding even for badly spaced knots).
//! * [`SplineKind::Natural`] — SciPy `bc_type="natural"`: C² cubic with p″ = 0 at both ends.
//! * [`SplineKind::Linear`] — the broken line through the points (c2 = c3 = 0).
//!
//! For the cubic kinds the slopes s_i = p′(x_i) solve a tridiagonal system (m_i = (y_{i+1} −
//! y_i)/h_i are the secant slopes); interior rows i = 1…n−2 express C² continuity,
//!
//! ```text
//! h_i·s_{i−1} + 2(h_{i−1} + h_i)·s_i + h_{i−1}·s_{i+1} = 3(h_i·m_{i−1} + h_{i−1}·m_i),
//! ```
//!
//! and the end rows carry the boundary condition (see [`SplineKind`]). The system is solved
//! by the Thomas algorithm into scratch allocated once, then each piece gets
//!
//! ```text
//! c0 = y_i,  c1 = s_i,  c2 = (m_i − s_i)/h_i − τ_i,  c3 = τ_i/h_i,   τ_i = (s_i + s_{i+1} − 2m_i)/h_i.
//! ```
//!
//! Cumulative integrals I_k = ∫_{x_0}^{x_k} p are kept at the knots, so
//! [`PiecewiseCubic::antiderivative`] and [`PiecewiseCubic::integral`] are exact integrals of
//! the piecewise polynomial (to rounding), O(1) after locating the pieces.
//!
//! Evaluation finds the piece by binary search, or — for the per-frame walk over sorted
//! grid points — from a hint ([`PiecewiseCubic::locate_from`] and the `*_hinted` methods,
//! one or two comparisons when the hint is the previous point's piece), or fastest, for a
//! whole slice of points at once ([`PiecewiseCubic::eval_many`],
//! [`PiecewiseCubic::antiderivative_many`]: a tight loop per piece).

use std::fmt;

/// Which interpolant [`PiecewiseCubic::fit`] builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SplineKind {
    /// Not-a-knot cubic spline (MATLAB `spline`, SciPy `CubicSpline(bc_type="not-a-knot")`).
    ///
    /// For n ≥ 5 the end rows of the slope system are SciPy's, with d = x_2 − x_0 and
    /// d′ = x_{n−1} − x_{n−3}:
    ///
    /// ```text
    /// h_1·s_0 + d·s_1 = ((h_0 + 2d)·h_1·m_0 + h_0²·m_1) / d
    /// d′·s_{n−2} + h_{n−3}·s_{n−1} = (h_{n−2}²·m_{n−3} + (2d′ + h_{n−2})·h_{n−3}·m_{n−2}) / d′
    /// ```
    ///
    /// which make p‴ continuous at x_1 and x_{n−2}. For n = 4 these conditions leave no knot
    /// at all: the result is the cubic through the four points, computed from divided
    /// differences (the slope system would cancel in its last pivot when the middle
    /// interval is short). n = 3 gives the parabola through the three points (SciPy's
    /// special case), n = 2 the line, n = 1 the constant.
    #[default]
    NotAKnot,
    /// Natural cubic spline, p″(x_0) = p″(x_{n−1}) = 0 (SciPy `bc_type="natural"`):
    ///
    /// ```text
    /// 2h_0·s_0 + h_0·s_1 = 3(y_1 − y_0)
    /// h_{n−2}·s_{n−2} + 2h_{n−2}·s_{n−1} = 3(y_{n−1} − y_{n−2})
    /// ```
    ///
    /// n = 2 gives the line, n = 1 the constant.
    Natural,
    /// Piecewise linear interpolation: c0 = y_i, c1 = m_i, c2 = c3 = 0.
    Linear,
}

/// What the interpolant does outside [x_0, x_{n−1}].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Extrapolation {
    /// Continue the end pieces' polynomials (SciPy `extrapolate=True`).
    #[default]
    Extend,
    /// Hold y_0 left of x_0 and y_{n−1} right of x_{n−1}: the derivatives are zero there and
    /// the integrals grow by y_0·(x_0 − x) and y_{n−1}·(x − x_{n−1}).
    Constant,
}

/// Why [`PiecewiseCubic::fit`] refused its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SplineError {
    /// The knot and value slices have different lengths.
    LengthMismatch {
        /// Number of knots given.
        knots: usize,
        /// Number of values given.
        values: usize,
    },
    /// No knots at all.
    Empty,
    /// More knots than the capacity given to [`PiecewiseCubic::with_capacity`].
    TooManyKnots {
        /// Number of knots given.
        knots: usize,
        /// The spline's capacity.
        capacity: usize,
    },
    /// A knot is NaN or infinite.
    NonFiniteKnot {
        /// Index of the first such knot.
        index: usize,
    },
    /// A knot is not greater than its predecessor: x\[index\] ≤ x\[index − 1\].
    NotIncreasing {
        /// Index of the first knot out of order.
        index: usize,
    },
    /// A value is NaN or infinite.
    NonFiniteValue {
        /// Index of the first such value.
        index: usize,
    },
    /// The input is finite but the interpolant is not representable in f64 (a knot spacing,
    /// a secant slope, a coefficient or an integral overflows).
    Overflow,
}

impl fmt::Display for SplineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::LengthMismatch { knots, values } => {
                write!(f, "{knots} knots but {values} values")
            }
            Self::Empty => f.write_str("no knots to interpolate"),
            Self::TooManyKnots { knots, capacity } => {
                write!(
                    f,
                    "{knots} knots exceed the spline's capacity of {capacity}"
                )
            }
            Self::NonFiniteKnot { index } => write!(f, "knot {index} is not a finite number"),
            Self::NotIncreasing { index } => write!(
                f,
                "knot {index} is not greater than knot {}: knots must be strictly increasing",
                index.saturating_sub(1)
            ),
            Self::NonFiniteValue { index } => write!(f, "value {index} is not a finite number"),
            Self::Overflow => f.write_str(
                "the interpolant overflows f64 (knot spacing, slope or coefficient out of range)",
            ),
        }
    }
}

impl std::error::Error for SplineError {}

/// A piecewise cubic interpolant with preallocated storage; refit it every frame.
///
/// Holds, for n knots (n ≤ capacity): the knots, max(n − 1, 1) pieces of coefficients
/// `[c0, c1, c2, c3]` of t = x − x_i (one constant piece when n = 1), the cumulative
/// integrals at the knots, and scratch for the slope solve. All of it is allocated by
/// [`with_capacity`](Self::with_capacity); [`fit`](Self::fit) and every evaluation only
/// write into or read from it.
///
/// Before the first successful fit (and after an [`SplineError::Overflow`]) the spline is
/// unfitted: it has no knots and every evaluation returns NaN.
///
/// Piece i covers [x_i, x_{i+1}); the first piece also covers everything left of x_0 and
/// the last everything from x_{n−2} on, so a query is always evaluated by a single piece
/// (and held constant outside [x_0, x_{n−1}] with [`Extrapolation::Constant`]).
#[derive(Debug, Clone)]
pub struct PiecewiseCubic {
    capacity: usize,
    /// Number of knots of the current fit (0 when unfitted).
    n: usize,
    /// Number of pieces used by evaluation: max(n − 1, 1), also 1 when unfitted.
    pieces: usize,
    kind: SplineKind,
    extrapolation: Extrapolation,
    /// x_0, x_{n−1}, y_0, y_{n−1} and I_{n−1}; NaN when unfitted.
    x_first: f64,
    x_last: f64,
    y_first: f64,
    y_last: f64,
    integral_last: f64,
    /// Knots; length max(capacity, 1). Slot 0 is NaN when unfitted.
    knots: Vec<f64>,
    /// Piece coefficients; length max(capacity − 1, 1). Slot 0 is NaN when unfitted.
    coeffs: Vec<[f64; 4]>,
    /// I_k = ∫_{x_0}^{x_k}; length max(capacity, 1).
    cumulative: Vec<f64>,
    /// Per piece [I_i, c0, c1/2, c2/3, c3/4], for the antiderivative without divisions;
    /// length max(capacity − 1, 1). Slot 0 is NaN when unfitted.
    primitives: Vec<[f64; 5]>,
    /// Scratch: h_i, length max(capacity − 1, 1).
    spacing: Vec<f64>,
    /// Scratch: m_i, length max(capacity − 1, 1).
    secant: Vec<f64>,
    /// Scratch: the Thomas algorithm's modified super-diagonal, length max(capacity, 1).
    sweep: Vec<f64>,
    /// Scratch: modified right-hand side, then the slopes s_i; length max(capacity, 1).
    slopes: Vec<f64>,
}

impl PiecewiseCubic {
    /// An unfitted spline that can take up to `max_knots` knots. The only allocation.
    pub fn with_capacity(max_knots: usize) -> Self {
        let knots = max_knots.max(1);
        let pieces = max_knots.saturating_sub(1).max(1);
        Self {
            capacity: max_knots,
            n: 0,
            pieces: 1,
            kind: SplineKind::default(),
            extrapolation: Extrapolation::default(),
            x_first: f64::NAN,
            x_last: f64::NAN,
            y_first: f64::NAN,
            y_last: f64::NAN,
            integral_last: f64::NAN,
            knots: vec![f64::NAN; knots],
            coeffs: vec![[f64::NAN; 4]; pieces],
            cumulative: vec![f64::NAN; knots],
            primitives: vec![[f64::NAN; 5]; pieces],
            spacing: vec![0.0; pieces],
            secant: vec![0.0; pieces],
            sweep: vec![0.0; knots],
            slopes: vec![0.0; knots],
        }
    }

    /// Fit the interpolant of `kind` through (x_i, y_i), with `extrapolation` outside the
    /// knots. Never allocates.
    ///
    /// Errors, in this order of precedence: [`SplineError::LengthMismatch`],
    /// [`SplineError::Empty`], [`SplineError::TooManyKnots`], then the first bad index in a
    /// single pass (a non-finite knot or value, a knot not above its predecessor, or a
    /// spacing or secant slope that overflows — [`SplineError::Overflow`]). These leave the
    /// previous fit untouched. Only an overflow in the computed coefficients or integrals
    /// (possible for finite but extreme input) is found after the old fit was overwritten;
    /// the spline is then left unfitted.
    pub fn fit(
        &mut self,
        kind: SplineKind,
        extrapolation: Extrapolation,
        x: &[f64],
        y: &[f64],
    ) -> Result<(), SplineError> {
        self.check(x, y)?;
        let n = x.len();
        self.n = n;
        self.pieces = n.saturating_sub(1).max(1);
        self.kind = kind;
        self.extrapolation = extrapolation;
        self.knots[..n].copy_from_slice(x);
        self.x_first = x[0];
        self.x_last = x[n - 1];
        self.y_first = y[0];
        self.y_last = y[n - 1];

        match (kind, n) {
            (_, 1) => self.coeffs[0] = [y[0], 0.0, 0.0, 0.0],
            (SplineKind::Linear, _) | (_, 2) => {
                for (i, c) in self.coeffs[..n - 1].iter_mut().enumerate() {
                    *c = [y[i], self.secant[i], 0.0, 0.0];
                }
            }
            (SplineKind::NotAKnot, 3 | 4) => self.single_polynomial(n, y),
            (SplineKind::NotAKnot, _) => {
                self.solve_not_a_knot(n);
                self.hermite(y);
            }
            (SplineKind::Natural, _) => {
                self.solve_natural(n, y);
                self.hermite(y);
            }
        }

        self.finish()
    }

    /// Cumulative integrals and primitives of the pieces in `coeffs`, with the overflow
    /// check of everything evaluation reads (the spline is left unfitted on overflow).
    fn finish(&mut self) -> Result<(), SplineError> {
        let n = self.n;
        // Cumulative integrals, and the overflow check of everything evaluation reads.
        let mut total = 0.0;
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
        finite &= total.is_finite();
        self.integral_last = total;
        if finite {
            Ok(())
        } else {
            self.unfit();
            Err(SplineError::Overflow)
        }
    }

    /// Validate the input, filling the spacing and secant scratch on the way.
    fn check(&mut self, x: &[f64], y: &[f64]) -> Result<(), SplineError> {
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
                if x[i] <= x[i - 1] {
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

    /// Back to the unfitted state (every evaluation NaN).
    fn unfit(&mut self) {
        self.n = 0;
        self.pieces = 1;
        self.knots[0] = f64::NAN;
        self.coeffs[0] = [f64::NAN; 4];
        self.cumulative[0] = f64::NAN;
        self.primitives[0] = [f64::NAN; 5];
        self.x_first = f64::NAN;
        self.x_last = f64::NAN;
        self.y_first = f64::NAN;
        self.y_last = f64::NAN;
        self.integral_last = f64::NAN;
    }

    /// n = 3 and n = 4 not-a-knot: the single polynomial through all points (p‴ continuous
    /// at every interior knot, so there are no knots left), built from divided differences
    /// rather than the slope system, which for n = 4 is ill-conditioned when the middle
    /// interval is short (the last Thomas pivot would cancel).
    ///
    /// With g_i = f[x_i, x_{i+1}, x_j] for the neighbour node x_j (x_2 for piece 0, x_0 for
    /// piece 1, x_1 for piece 2), e_i = x_j − x_i, the leading divided difference
    /// a = f[x_0, …, x_3] (0 for n = 3) and t = x − x_i, Newton's form
    /// y_i + m_i·t + g_i·t(t − h_i) + a·t(t − h_i)(t − e_i) expands to
    ///
    /// ```text
    /// c0 = y_i,  c1 = m_i − g_i·h_i + a·h_i·e_i,  c2 = g_i − a·(h_i + e_i),  c3 = a.
    /// ```
    fn single_polynomial(&mut self, n: usize, y: &[f64]) {
        let k = &self.knots;
        let h = &self.spacing;
        let m = &self.secant;
        let f012 = (m[1] - m[0]) / (k[2] - k[0]);
        let (f123, a) = if n == 4 {
            let f123 = (m[2] - m[1]) / (k[3] - k[1]);
            (f123, (f123 - f012) / (k[3] - k[0]))
        } else {
            (0.0, 0.0)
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

    /// Slopes of the not-a-knot spline, n ≥ 5, into `self.slopes[..n]`.
    fn solve_not_a_knot(&mut self, n: usize) {
        let h = &self.spacing;
        let m = &self.secant;
        let d = self.knots[2] - self.knots[0];
        let first = (
            h[1],
            d,
            ((h[0] + 2.0 * d) * h[1] * m[0] + h[0] * h[0] * m[1]) / d,
        );
        let d = self.knots[n - 1] - self.knots[n - 3];
        let (hl, hp) = (h[n - 2], h[n - 3]);
        let last = (
            d,
            hp,
            (hl * hl * m[n - 3] + (2.0 * d + hl) * hp * m[n - 2]) / d,
        );
        self.thomas(n, first, last);
    }

    /// Slopes of the natural spline, n ≥ 3, into `self.slopes[..n]`.
    fn solve_natural(&mut self, n: usize, y: &[f64]) {
        let (h0, hl) = (self.spacing[0], self.spacing[n - 2]);
        let first = (2.0 * h0, h0, 3.0 * (y[1] - y[0]));
        let last = (hl, 2.0 * hl, 3.0 * (y[n - 1] - y[n - 2]));
        self.thomas(n, first, last);
    }

    /// Thomas algorithm for the slope system, n ≥ 3: `first` = (diagonal, super-diagonal,
    /// right-hand side) of row 0, `last` = (sub-diagonal, diagonal, right-hand side) of row
    /// n − 1, interior rows as in the module documentation.
    ///
    /// No pivoting is needed: the interior rows are strictly diagonally dominant, the
    /// natural end rows too, and eliminating the not-a-knot first row into the second
    /// leaves the pivot 2(h_0 + h_1) − d = h_0 + h_1 > h_0, so every later multiplier is
    /// below 1/2 and, for n ≥ 5, the last pivot stays above h_{n−3}/3 (for n = 4 it can
    /// cancel, hence [`single_polynomial`](Self::single_polynomial)).
    fn thomas(&mut self, n: usize, first: (f64, f64, f64), last: (f64, f64, f64)) {
        let h = &self.spacing[..n - 1];
        let m = &self.secant[..n - 1];
        let c = &mut self.sweep[..n];
        let d = &mut self.slopes[..n];
        c[0] = first.1 / first.0;
        d[0] = first.2 / first.0;
        for i in 1..n - 1 {
            let (sub, sup) = (h[i], h[i - 1]);
            let diag = 2.0 * (h[i - 1] + h[i]);
            let rhs = 3.0 * (h[i] * m[i - 1] + h[i - 1] * m[i]);
            let w = diag - sub * c[i - 1];
            c[i] = sup / w;
            d[i] = (rhs - sub * d[i - 1]) / w;
        }
        let (sub, diag, rhs) = last;
        d[n - 1] = (rhs - sub * d[n - 2]) / (diag - sub * c[n - 2]);
        for i in (0..n - 1).rev() {
            d[i] -= c[i] * d[i + 1];
        }
    }

    /// Cubic Hermite coefficients from the slopes in `self.slopes`.
    fn hermite(&mut self, y: &[f64]) {
        let n = self.n;
        let s = &self.slopes[..n];
        for i in 0..n - 1 {
            let (h, m) = (self.spacing[i], self.secant[i]);
            let tau = (s[i] + s[i + 1] - 2.0 * m) / h;
            self.coeffs[i] = [y[i], s[i], (m - s[i]) / h - tau, tau / h];
        }
    }

    /// Maximum number of knots [`fit`](Self::fit) accepts.
    #[inline]
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of knots of the current fit (0 when unfitted).
    #[inline]
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the spline is unfitted (no knots).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The kind of the current fit.
    #[inline]
    pub fn kind(&self) -> SplineKind {
        self.kind
    }

    /// The extrapolation of the current fit.
    #[inline]
    pub fn extrapolation(&self) -> Extrapolation {
        self.extrapolation
    }

    /// The knots x_0 … x_{n−1} of the current fit (empty when unfitted).
    #[inline]
    pub fn knots(&self) -> &[f64] {
        &self.knots[..self.n]
    }

    /// The pieces' coefficients `[c0, c1, c2, c3]` of t = x − x_i: n − 1 pieces for n ≥ 2,
    /// one constant piece for n = 1, none when unfitted.
    #[inline]
    pub fn pieces(&self) -> &[[f64; 4]] {
        let count = if self.n == 0 { 0 } else { self.pieces };
        &self.coeffs[..count]
    }

    /// The cumulative integrals I_k = ∫_{x_0}^{x_k} at the knots (empty when unfitted).
    #[inline]
    pub fn cumulative_integrals(&self) -> &[f64] {
        &self.cumulative[..self.n]
    }

    /// The piece that evaluates x: the i with x_i ≤ x < x_{i+1}, clamped to the first piece
    /// left of x_1 and the last piece from x_{n−2} on (0 for NaN). Binary search,
    /// O(log n).
    #[inline]
    pub fn locate(&self, x: f64) -> usize {
        // Piece index = number of interior knots x_1 … x_{pieces−1} at or below x.
        self.knots[1..self.pieces].partition_point(|&k| k <= x)
    }

    /// [`locate`](Self::locate), starting from a guess: O(1) when x lies in piece `hint` or
    /// the next two (the case of sorted query points at least as dense as the knots), a
    /// binary search over the remaining side otherwise. Any `hint` gives the same answer
    /// as [`locate`](Self::locate); out-of-range hints are clamped.
    #[inline]
    pub fn locate_from(&self, x: f64, hint: usize) -> usize {
        let last = self.pieces - 1;
        let k = &self.knots;
        let i = hint.min(last);
        if x.is_nan() {
            return 0; // as `locate` (every comparison with NaN is false)
        }
        if i == 0 || x >= k[i] {
            if i == last || x < k[i + 1] {
                return i;
            }
            if i + 1 == last || x < k[i + 2] {
                return i + 1;
            }
            // x ≥ x_{i+2}: count the interior knots above it that are still ≤ x.
            let j = i + 2;
            j + k[j + 1..=last].partition_point(|&v| v <= x)
        } else {
            // x < x_i, i ≥ 1.
            let j = i - 1;
            if j == 0 || x >= k[j] {
                return j;
            }
            k[1..j].partition_point(|&v| v <= x)
        }
    }

    /// p(x), the interpolant's value (NaN for NaN or when unfitted).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.eval_in(self.locate(x), x)
    }

    /// p′(x).
    #[inline]
    pub fn derivative(&self, x: f64) -> f64 {
        self.derivative_in(self.locate(x), x)
    }

    /// p″(x). At an interior knot, the piece starting there (for a C² spline both sides
    /// agree).
    #[inline]
    pub fn second_derivative(&self, x: f64) -> f64 {
        self.second_derivative_in(self.locate(x), x)
    }

    /// The antiderivative A(x) = ∫_{x_0}^{x} p, negative left of x_0; with
    /// [`Extrapolation::Constant`], A(x) = y_0·(x − x_0) left of x_0 and
    /// I_{n−1} + y_{n−1}·(x − x_{n−1}) right of x_{n−1}.
    #[inline]
    pub fn antiderivative(&self, x: f64) -> f64 {
        self.antiderivative_in(self.locate(x), x)
    }

    /// p(x) with a piece hint: `*hint` is updated to x's piece, so walking sorted points
    /// with one `hint` costs O(1) per point.
    #[inline]
    pub fn eval_hinted(&self, x: f64, hint: &mut usize) -> f64 {
        *hint = self.locate_from(x, *hint);
        self.eval_in(*hint, x)
    }

    /// p′(x) with a piece hint (see [`eval_hinted`](Self::eval_hinted)).
    #[inline]
    pub fn derivative_hinted(&self, x: f64, hint: &mut usize) -> f64 {
        *hint = self.locate_from(x, *hint);
        self.derivative_in(*hint, x)
    }

    /// A(x) with a piece hint (see [`eval_hinted`](Self::eval_hinted)).
    #[inline]
    pub fn antiderivative_hinted(&self, x: f64, hint: &mut usize) -> f64 {
        *hint = self.locate_from(x, *hint);
        self.antiderivative_in(*hint, x)
    }

    /// p(x) by piece `piece` (as returned by [`locate`](Self::locate)): t = x − x_i and
    /// Horner's rule, c0 + t·(c1 + t·(c2 + t·c3)). The extrapolation rule still applies. A
    /// piece other than x's own gives that piece's polynomial continued to x; an out-of-range
    /// index is clamped to the last piece.
    #[inline]
    pub fn eval_in(&self, piece: usize, x: f64) -> f64 {
        match self.held(x) {
            Some(Held::Below) => return self.y_first,
            Some(Held::Above) => return self.y_last,
            None => {}
        }
        let i = piece.min(self.pieces - 1);
        let [c0, c1, c2, c3] = self.coeffs[i];
        let t = x - self.knots[i];
        c0 + t * (c1 + t * (c2 + t * c3))
    }

    /// p′(x) by piece `piece`: c1 + t·(2c2 + 3c3·t) (0 where the extrapolation holds a
    /// constant). See [`eval_in`](Self::eval_in).
    #[inline]
    pub fn derivative_in(&self, piece: usize, x: f64) -> f64 {
        if self.held(x).is_some() {
            return 0.0;
        }
        let i = piece.min(self.pieces - 1);
        let [_, c1, c2, c3] = self.coeffs[i];
        let t = x - self.knots[i];
        c1 + t * (2.0 * c2 + 3.0 * c3 * t)
    }

    /// p″(x) by piece `piece`: 2c2 + 6c3·t. See [`eval_in`](Self::eval_in).
    #[inline]
    pub fn second_derivative_in(&self, piece: usize, x: f64) -> f64 {
        if self.held(x).is_some() {
            return 0.0;
        }
        let i = piece.min(self.pieces - 1);
        let [_, _, c2, c3] = self.coeffs[i];
        let t = x - self.knots[i];
        2.0 * c2 + 6.0 * c3 * t
    }

    /// The Taylor coefficients at x of the polynomial that evaluates near x, piece `piece`
    /// (as [`eval_in`](Self::eval_in)): [p(x), p′(x), p″(x)/2, p‴(x)/6], so that the
    /// piece is exactly Σ c_j·(y − x)^j; [y₀, 0, 0, 0] or [y_{n−1}, 0, 0, 0] where the
    /// extrapolation holds a constant.
    #[inline]
    pub fn taylor_in(&self, piece: usize, x: f64) -> [f64; 4] {
        match self.held(x) {
            Some(Held::Below) => return [self.y_first, 0.0, 0.0, 0.0],
            Some(Held::Above) => return [self.y_last, 0.0, 0.0, 0.0],
            None => {}
        }
        let i = piece.min(self.pieces - 1);
        let [c0, c1, c2, c3] = self.coeffs[i];
        let t = x - self.knots[i];
        [
            c0 + t * (c1 + t * (c2 + t * c3)),
            c1 + t * (2.0 * c2 + 3.0 * c3 * t),
            c2 + 3.0 * c3 * t,
            c3,
        ]
    }

    /// The places where the evaluated polynomial changes, ascending: the interior knots
    /// x_1 … x_{n−2}, and with [`Extrapolation::Constant`] also x_0 and x_{n−1} (where the
    /// held values begin). Between two consecutive breaks, and beyond the outer ones, the
    /// interpolant is one polynomial of degree ≤ 3 (see [`taylor_in`](Self::taylor_in)).
    pub fn breaks(&self) -> impl Iterator<Item = f64> + '_ {
        let held = self.n >= 1 && self.extrapolation == Extrapolation::Constant;
        let first = held.then_some(self.x_first);
        let last = (held && self.n >= 2).then_some(self.x_last);
        let interior = if self.n >= 3 {
            &self.knots[1..self.n - 1]
        } else {
            &[]
        };
        first
            .into_iter()
            .chain(interior.iter().copied())
            .chain(last)
    }

    /// A(x) by piece `piece`: I_i + t·(c0 + t·(c1/2 + t·(c2/3 + t·c3/4))), with those
    /// coefficients precomputed by [`fit`](Self::fit). See
    /// [`eval_in`](Self::eval_in) and [`antiderivative`](Self::antiderivative).
    #[inline]
    pub fn antiderivative_in(&self, piece: usize, x: f64) -> f64 {
        match self.held(x) {
            Some(Held::Below) => return self.y_first * (x - self.x_first),
            Some(Held::Above) => return self.integral_last + self.y_last * (x - self.x_last),
            None => {}
        }
        let i = piece.min(self.pieces - 1);
        let p = &self.primitives[i];
        p[0] + primitive(p, x - self.knots[i])
    }

    /// Whether x lies where [`Extrapolation::Constant`] holds an end value.
    #[inline]
    fn held(&self, x: f64) -> Option<Held> {
        match self.extrapolation {
            Extrapolation::Extend => None,
            Extrapolation::Constant if x < self.x_first => Some(Held::Below),
            Extrapolation::Constant if x > self.x_last => Some(Held::Above),
            Extrapolation::Constant => None,
        }
    }

    /// ∫_a^b p, exact for the piecewise polynomial including its extrapolated parts;
    /// −∫_b^a when a > b; NaN if a or b is NaN.
    ///
    /// Summed piece by piece rather than as A(b) − A(a), so a short interval far from x_0
    /// keeps its relative accuracy: ∫_a^b = (∫_a^{x_{i+1}} p_i) + (I_j − I_{i+1}) +
    /// (∫_{x_j}^b p_j) for a in piece i < j ∋ b, or P_i(b − x_i) − P_i(a − x_i) within one
    /// piece, where P_i(t) = ∫_0^t p_i.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        if a.is_nan() || b.is_nan() {
            return f64::NAN;
        }
        if a > b {
            return -self.integral(b, a);
        }
        match self.extrapolation {
            Extrapolation::Extend => self.integral_polynomial(a, b),
            Extrapolation::Constant => {
                let (x0, xl) = (self.x_first, self.x_last);
                let mut total = 0.0;
                if a < x0 {
                    total += self.y_first * (b.min(x0) - a);
                }
                if b > xl {
                    total += self.y_last * (b - a.max(xl));
                }
                let (lo, hi) = (a.max(x0), b.min(xl));
                if lo < hi {
                    total += self.integral_polynomial(lo, hi);
                }
                if self.n == 0 { f64::NAN } else { total }
            }
        }
    }

    /// ∫_a^b of the (extended) pieces, a ≤ b.
    fn integral_polynomial(&self, a: f64, b: f64) -> f64 {
        let i = self.locate(a);
        let j = self.locate_from(b, i);
        let k = &self.knots;
        let pi = &self.primitives[i];
        if i == j {
            primitive(pi, b - k[i]) - primitive(pi, a - k[i])
        } else {
            let head = primitive(pi, k[i + 1] - k[i]) - primitive(pi, a - k[i]);
            let middle = self.cumulative[j] - self.cumulative[i + 1];
            let tail = primitive(&self.primitives[j], b - k[j]);
            head + middle + tail
        }
    }

    /// Evaluate p at every x of `xs` into `out`; stops at the shorter slice and returns how
    /// many were written. Results are identical to [`eval`](Self::eval) point by point.
    ///
    /// The fast path for the per-frame grid: the current piece's coefficients and bounds
    /// stay in registers and the piece is re-located (from the previous one, see
    /// [`locate_from`](Self::locate_from)) only when x leaves it, so sorted `xs` cost one
    /// Horner evaluation and two comparisons per point. Any order is correct.
    pub fn eval_many(&self, xs: &[f64], out: &mut [f64]) -> usize {
        self.walk::<false>(xs, out)
    }

    /// Evaluate A at every x of `xs` into `out`, like [`eval_many`](Self::eval_many);
    /// identical to [`antiderivative`](Self::antiderivative) point by point.
    pub fn antiderivative_many(&self, xs: &[f64], out: &mut [f64]) -> usize {
        self.walk::<true>(xs, out)
    }

    /// Evaluate the antiderivative, value, slope and second derivative at every x of `xs`
    /// into `out` in one walk (see [`eval_many`](Self::eval_many)); returns how many were
    /// written. Each component equals the corresponding single-point method.
    ///
    /// For the per-frame quadrature, which needs θ = A, κ = p, κ' and κ'' on one grid.
    pub fn jet_many(&self, xs: &[f64], out: &mut [Jet]) -> usize {
        let count = xs.len().min(out.len());
        let (xs, out) = (&xs[..count], &mut out[..count]);
        let (outer_left, outer_right) = match self.extrapolation {
            Extrapolation::Extend => (f64::NEG_INFINITY, f64::INFINITY),
            Extrapolation::Constant => (self.x_first, self.x_last.next_up()),
        };
        let last = self.pieces - 1;
        let mut piece = 0;
        let mut j = 0;
        while j < count {
            let x = xs[j];
            match self.held(x) {
                Some(Held::Below) => {
                    out[j] = Jet {
                        integral: self.y_first * (x - self.x_first),
                        value: self.y_first,
                        slope: 0.0,
                        curvature: 0.0,
                    };
                    j += 1;
                    continue;
                }
                Some(Held::Above) => {
                    out[j] = Jet {
                        integral: self.integral_last + self.y_last * (x - self.x_last),
                        value: self.y_last,
                        slope: 0.0,
                        curvature: 0.0,
                    };
                    j += 1;
                    continue;
                }
                None => {}
            }
            piece = self.locate_from(x, piece);
            let left = if piece == 0 {
                outer_left
            } else {
                self.knots[piece]
            };
            let right = if piece == last {
                outer_right
            } else {
                self.knots[piece + 1]
            };
            let base = self.knots[piece];
            let [c0, c1, c2, c3] = self.coeffs[piece];
            let p = self.primitives[piece];
            let jet = |x: f64| {
                let t = x - base;
                Jet {
                    integral: p[0] + t * (p[1] + t * (p[2] + t * (p[3] + t * p[4]))),
                    value: c0 + t * (c1 + t * (c2 + t * c3)),
                    slope: c1 + t * (2.0 * c2 + t * (3.0 * c3)),
                    curvature: 2.0 * c2 + t * (6.0 * c3),
                }
            };
            out[j] = jet(x);
            j += 1;
            while j < count {
                let x = xs[j];
                if !(x >= left && x < right) {
                    break;
                }
                out[j] = jet(x);
                j += 1;
            }
        }
        count
    }

    /// [`jet_many`](Self::jet_many) on an ascending grid, into four columns (structure
    /// of arrays): the same values, bit for bit, laid out so that a caller can load
    /// consecutive points as one vector. Evaluates `min(xs.len(), column lengths)` points
    /// and returns that count.
    ///
    /// Because the points ascend, each run of points in one piece (or in a held end) is
    /// found by binary search and then evaluated in a loop without branches, which the
    /// compiler vectorises; `#[inline(always)]` lets a caller compiled for wider vectors
    /// (a `#[target_feature]` function) get them here too.
    #[inline(always)]
    pub fn jet_columns(&self, xs: &Ascending, out: JetColumns<'_>) -> usize {
        let JetColumns {
            integral,
            value,
            slope,
            curvature,
        } = out;
        self.jet_derived(false, xs, integral, [value, slope, curvature], |v, s, c| {
            [v, s, c]
        })
    }

    /// A(x) into `integral` and `derive(p(x), p'(x), p''(x))` into `columns`, on an
    /// ascending grid, as [`jet_columns`](Self::jet_columns). For a caller that needs only
    /// functions of the jet: it is computed where the jet is, in the same vectorised loop,
    /// and fewer columns are written. `fused`: each Horner step a fused multiply-add
    /// (`mul_add`, one rounding), within a few units in the last place of the plain
    /// evaluation and half the operations where the processor has FMA (in software
    /// elsewhere: much slower). Evaluates `min(xs.len(), column lengths)` points and
    /// returns that count.
    #[inline(always)]
    pub fn jet_derived<const K: usize>(
        &self,
        fused: bool,
        xs: &Ascending,
        integral: &mut [f64],
        columns: [&mut [f64]; K],
        derive: impl Fn(f64, f64, f64) -> [f64; K],
    ) -> usize {
        let count = columns
            .iter()
            .fold(xs.len().min(integral.len()), |n, c| n.min(c.len()));
        let xs = &xs.as_slice()[..count];
        let integral = &mut integral[..count];
        let mut columns = columns.map(|c| &mut c[..count]);
        if self.n == 0 {
            integral.fill(f64::NAN);
            for c in &mut columns {
                c.fill(f64::NAN);
            }
            return count;
        }
        let mut put = |i: usize, a: f64, d: [f64; K]| {
            integral[i] = a;
            for (c, d) in columns.iter_mut().zip(d) {
                c[i] = d;
            }
        };
        let constant = self.extrapolation == Extrapolation::Constant;
        let last = self.pieces - 1;
        let mut j = 0;
        // Held below x_0.
        if constant {
            let end = xs.partition_point(|&x| x < self.x_first);
            let d = derive(self.y_first, 0.0, 0.0);
            for (i, &x) in xs[..end].iter().enumerate() {
                put(i, self.y_first * (x - self.x_first), d);
            }
            j = end;
        }
        // The pieces, each up to its right end (the last one up to x_{n−1} inclusive when
        // holding, to +∞ when extending).
        let mut piece = if j < count { self.locate(xs[j]) } else { 0 };
        while j < count {
            let end = if piece == last {
                if constant {
                    j + xs[j..].partition_point(|&x| x <= self.x_last)
                } else {
                    count
                }
            } else {
                let right = self.knots[piece + 1];
                j + xs[j..].partition_point(|&x| x < right)
            };
            let base = self.knots[piece];
            let [c0, c1, c2, c3] = self.coeffs[piece];
            let p = self.primitives[piece];
            let (d2, d3, e3) = (2.0 * c2, 3.0 * c3, 6.0 * c3);
            for (i, &x) in xs.iter().enumerate().take(end).skip(j) {
                let t = x - base;
                let (a, v, s, c) = if fused {
                    (
                        t.mul_add(
                            t.mul_add(t.mul_add(t.mul_add(p[4], p[3]), p[2]), p[1]),
                            p[0],
                        ),
                        t.mul_add(t.mul_add(t.mul_add(c3, c2), c1), c0),
                        t.mul_add(t.mul_add(d3, d2), c1),
                        t.mul_add(e3, d2),
                    )
                } else {
                    (
                        p[0] + t * (p[1] + t * (p[2] + t * (p[3] + t * p[4]))),
                        c0 + t * (c1 + t * (c2 + t * c3)),
                        c1 + t * (d2 + t * d3),
                        d2 + t * e3,
                    )
                };
                put(i, a, derive(v, s, c));
            }
            j = end;
            if piece == last {
                break;
            }
            piece += 1;
        }
        // Held above x_{n−1}.
        let d = derive(self.y_last, 0.0, 0.0);
        for (i, &x) in xs.iter().enumerate().skip(j) {
            put(i, self.integral_last + self.y_last * (x - self.x_last), d);
        }
        count
    }

    /// The loop of the `*_many` methods: p (or A when `ANTIDERIVATIVE`) at each x.
    ///
    /// Locates x's piece (or the held region), then runs a tight inner loop over the
    /// following points that stay in the same piece: two comparisons and one Horner
    /// evaluation each. With [`Extrapolation::Constant`] the end pieces are bounded by
    /// [x_0, x_{n−1}] so that held points leave the inner loop.
    #[inline]
    fn walk<const ANTIDERIVATIVE: bool>(&self, xs: &[f64], out: &mut [f64]) -> usize {
        let count = xs.len().min(out.len());
        let (xs, out) = (&xs[..count], &mut out[..count]);
        let (outer_left, outer_right) = match self.extrapolation {
            Extrapolation::Extend => (f64::NEG_INFINITY, f64::INFINITY),
            // x ≤ x_{n−1} ⟺ x < next_up(x_{n−1}) for finite x_{n−1}.
            Extrapolation::Constant => (self.x_first, self.x_last.next_up()),
        };
        let last = self.pieces - 1;
        let mut piece = 0;
        let mut j = 0;
        while j < count {
            let x = xs[j];
            match self.held(x) {
                Some(Held::Below) => {
                    out[j] = if ANTIDERIVATIVE {
                        self.y_first * (x - self.x_first)
                    } else {
                        self.y_first
                    };
                    j += 1;
                    continue;
                }
                Some(Held::Above) => {
                    out[j] = if ANTIDERIVATIVE {
                        self.integral_last + self.y_last * (x - self.x_last)
                    } else {
                        self.y_last
                    };
                    j += 1;
                    continue;
                }
                None => {}
            }
            piece = self.locate_from(x, piece);
            let left = if piece == 0 {
                outer_left
            } else {
                self.knots[piece]
            };
            let right = if piece == last {
                outer_right
            } else {
                self.knots[piece + 1]
            };
            let base = self.knots[piece];
            let c = if ANTIDERIVATIVE {
                self.primitives[piece]
            } else {
                let [c0, c1, c2, c3] = self.coeffs[piece];
                [0.0, c0, c1, c2, c3]
            };
            let poly = |x: f64| {
                let t = x - base;
                if ANTIDERIVATIVE {
                    c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * c[4])))
                } else {
                    c[1] + t * (c[2] + t * (c[3] + t * c[4]))
                }
            };
            // x itself may be NaN (then outside every piece): evaluate it here, once.
            out[j] = poly(x);
            j += 1;
            while j < count {
                let x = xs[j];
                if !(x >= left && x < right) {
                    break;
                }
                out[j] = poly(x);
                j += 1;
            }
        }
        count
    }
}

/// The antiderivative, value and first two derivatives of a spline at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    /// A(x) = ∫_{x_0}^{x} p.
    pub integral: f64,
    /// p(x).
    pub value: f64,
    /// p'(x).
    pub slope: f64,
    /// p''(x).
    pub curvature: f64,
}

/// Points in ascending order (non-decreasing, no NaN), checked once when made: what
/// [`PiecewiseCubic::jet_columns`] evaluates on.
#[derive(Debug, Clone, PartialEq)]
pub struct Ascending(Vec<f64>);

impl Ascending {
    /// `points` if they are non-decreasing and free of NaN; `None` otherwise.
    pub fn new(points: Vec<f64>) -> Option<Ascending> {
        let ordered = points.windows(2).all(|w| w[0] <= w[1]);
        (ordered && !points.iter().any(|x| x.is_nan())).then_some(Ascending(points))
    }

    /// The points.
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Four output columns for [`PiecewiseCubic::jet_columns`]: A(x), p(x), p'(x), p''(x).
#[derive(Debug)]
pub struct JetColumns<'a> {
    /// A(x) = ∫_{x_0}^{x} p.
    pub integral: &'a mut [f64],
    /// p(x).
    pub value: &'a mut [f64],
    /// p'(x).
    pub slope: &'a mut [f64],
    /// p''(x).
    pub curvature: &'a mut [f64],
}

/// Which end value [`Extrapolation::Constant`] holds.
#[derive(Clone, Copy)]
enum Held {
    /// x < x_0: y_0.
    Below,
    /// x > x_{n−1}: y_{n−1}.
    Above,
}

/// P(t) = ∫_0^t (c0 + c1 τ + c2 τ² + c3 τ³) dτ = t·(c0 + t·(c1/2 + t·(c2/3 + t·c3/4))),
/// from `p` = [I_i, c0, c1/2, c2/3, c3/4] (I_i unused).
#[inline]
fn primitive(p: &[f64; 5], t: f64) -> f64 {
    t * (p[1] + t * (p[2] + t * (p[3] + t * p[4])))
}

mod hermite;
pub(crate) use hermite::check_hermite;
mod range;

#[cfg(test)]
mod tests;
