use super::*;
use proptest::prelude::*;

mod reference_values;
use reference_values::REFERENCES;

const KINDS: [SplineKind; 3] = [
    SplineKind::NotAKnot,
    SplineKind::Natural,
    SplineKind::Linear,
];
const EXTRAPOLATIONS: [Extrapolation; 2] = [Extrapolation::Extend, Extrapolation::Constant];

fn fitted(kind: SplineKind, extrapolation: Extrapolation, x: &[f64], y: &[f64]) -> PiecewiseCubic {
    let mut spline = PiecewiseCubic::with_capacity(x.len());
    spline.fit(kind, extrapolation, x, y).expect("valid input");
    spline
}

/// |got − want| ≤ tol · max(1, scale).
#[track_caller]
fn assert_close(got: f64, want: f64, tol: f64, scale: f64, what: &str) {
    let bound = tol * scale.abs().max(1.0);
    assert!(
        (got - want).abs() <= bound,
        "{what}: got {got:e}, want {want:e}, |Δ| = {:e} > {bound:e}",
        (got - want).abs()
    );
}

/// Five-point Gauss–Legendre on [a, b]: exact for polynomials of degree ≤ 9.
fn gauss_legendre(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    // Nodes ±√(5 ∓ 2√(10/7))/3 and weights (322 ± 13√70)/900, 128/225.
    let r = (10.0_f64 / 7.0).sqrt();
    let (n1, n2) = ((5.0 - 2.0 * r).sqrt() / 3.0, (5.0 + 2.0 * r).sqrt() / 3.0);
    let s70 = 70.0_f64.sqrt();
    let (w1, w2) = ((322.0 + 13.0 * s70) / 900.0, (322.0 - 13.0 * s70) / 900.0);
    let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
    let g = |u: f64| f(mid + half * u);
    half * (128.0 / 225.0 * g(0.0) + w1 * (g(n1) + g(-n1)) + w2 * (g(n2) + g(-n2)))
}

/// ∫_a^b of the spline by Gauss–Legendre on the pieces between the breakpoints (knots and
/// a, b), using only `eval`: exact for a piecewise cubic up to rounding.
fn quadrature(spline: &PiecewiseCubic, a: f64, b: f64) -> f64 {
    let (lo, hi, sign) = if a <= b { (a, b, 1.0) } else { (b, a, -1.0) };
    let mut breaks = vec![lo];
    breaks.extend(spline.knots().iter().copied().filter(|&k| lo < k && k < hi));
    breaks.push(hi);
    let total: f64 = breaks
        .windows(2)
        .map(|w| gauss_legendre(|x| spline.eval(x), w[0], w[1]))
        .sum();
    sign * total
}

// ---------------------------------------------------------------- polynomial reproduction

/// Uneven knots, spacing ratios up to ~20.
const UNEVEN: [f64; 9] = [-1.3, -0.2, 0.05, 1.1, 2.9, 3.0, 4.7, 7.2, 7.9];

fn cubic(x: f64) -> [f64; 4] {
    // p = 1.5 − 2x + 0.75x² − 0.3x³: value, p′, p″, and ∫_0^x p.
    [
        1.5 - 2.0 * x + 0.75 * x * x - 0.3 * x * x * x,
        -2.0 + 1.5 * x - 0.9 * x * x,
        1.5 - 1.8 * x,
        1.5 * x - x * x + 0.25 * x * x * x - 0.075 * x * x * x * x,
    ]
}

fn parabola(x: f64) -> [f64; 4] {
    // p = −0.4 + 1.7x − 0.6x².
    [
        -0.4 + 1.7 * x - 0.6 * x * x,
        1.7 - 1.2 * x,
        -1.2,
        -0.4 * x + 0.85 * x * x - 0.2 * x * x * x,
    ]
}

fn line(x: f64) -> [f64; 4] {
    // p = 0.8 − 2.3x.
    [0.8 - 2.3 * x, -2.3, 0.0, 0.8 * x - 1.15 * x * x]
}

/// Fit `kind` on `x` through `p`'s values and check value, derivatives and integrals of
/// `p` at the knots, between them and beyond both ends (Extend).
fn check_reproduces(kind: SplineKind, x: &[f64], p: fn(f64) -> [f64; 4], second: bool) {
    let y: Vec<f64> = x.iter().map(|&v| p(v)[0]).collect();
    let spline = fitted(kind, Extrapolation::Extend, x, &y);
    let (lo, hi) = (x[0], x[x.len() - 1]);
    let mut queries: Vec<f64> = x.to_vec();
    queries.extend(
        x.windows(2)
            .flat_map(|w| [0.3 * w[0] + 0.7 * w[1], (w[0] + w[1]) / 2.0]),
    );
    queries.extend([lo - 1.0, lo - 0.01, hi + 0.01, hi + 1.5]);
    let tol = 1e-12;
    for &q in &queries {
        let want = p(q);
        let what = format!("{kind:?}, n = {}, x = {q}", x.len());
        assert_close(spline.eval(q), want[0], tol, 20.0, &what);
        assert_close(spline.derivative(q), want[1], tol, 20.0, &what);
        if second {
            assert_close(spline.second_derivative(q), want[2], 1e-11, 20.0, &what);
        }
        let want_int = want[3] - p(lo)[3];
        assert_close(spline.antiderivative(q), want_int, tol, 100.0, &what);
        assert_close(spline.integral(lo, q), want_int, tol, 100.0, &what);
    }
}

#[test]
fn not_a_knot_reproduces_cubics_parabolas_and_lines() {
    for n in 4..=UNEVEN.len() {
        check_reproduces(SplineKind::NotAKnot, &UNEVEN[..n], cubic, true);
        check_reproduces(
            SplineKind::NotAKnot,
            &UNEVEN[UNEVEN.len() - n..],
            cubic,
            true,
        );
    }
    check_reproduces(SplineKind::NotAKnot, &UNEVEN[..3], parabola, true);
    check_reproduces(SplineKind::NotAKnot, &[0.2, 0.25, 3.0], parabola, true);
    check_reproduces(SplineKind::NotAKnot, &UNEVEN[2..4], line, true);
    // Evenly spaced too.
    let even: Vec<f64> = (0..7).map(|k| f64::from(k) * 0.5).collect();
    check_reproduces(SplineKind::NotAKnot, &even, cubic, true);
}

#[test]
fn natural_and_linear_reproduce_lines() {
    for n in 2..=UNEVEN.len() {
        check_reproduces(SplineKind::Natural, &UNEVEN[..n], line, true);
        check_reproduces(SplineKind::Linear, &UNEVEN[..n], line, true);
    }
}

#[test]
fn one_knot_is_a_constant() {
    for kind in KINDS {
        for extrapolation in EXTRAPOLATIONS {
            let spline = fitted(kind, extrapolation, &[2.0], &[-1.5]);
            assert_eq!(spline.knots().len(), 1);
            assert_eq!(spline.pieces().len(), 1);
            for x in [-10.0, 1.9, 2.0, 2.1, 50.0] {
                assert_close(spline.eval(x), -1.5, 0.0, 1.0, "value");
                assert_close(spline.derivative(x), 0.0, 0.0, 1.0, "derivative");
                assert_close(
                    spline.antiderivative(x),
                    -1.5 * (x - 2.0),
                    1e-15,
                    100.0,
                    "A",
                );
            }
            assert_close(spline.integral(-1.0, 4.0), -7.5, 1e-15, 10.0, "integral");
        }
    }
}

#[test]
fn not_a_knot_with_four_knots_is_the_interpolating_cubic() {
    // Lagrange cubic through (0, 1), (1, 2), (3, 0), (4, 5), in closed form:
    // p(x) = 1 + x·(44 − 40x + 8x²)/12  (p(1) = 1 + 12/12 = 2, p(3) = 1 − 12/12 = 0,
    // p(4) = 1 + 48/12 = 5).
    let p = |x: f64| 1.0 + x * (44.0 - 40.0 * x + 8.0 * x * x) / 12.0;
    let spline = fitted(
        SplineKind::NotAKnot,
        Extrapolation::Extend,
        &[0.0, 1.0, 3.0, 4.0],
        &[1.0, 2.0, 0.0, 5.0],
    );
    for x in [-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 3.5, 4.0, 6.0] {
        assert_close(spline.eval(x), p(x), 1e-13, 30.0, "cubic");
    }
    // All three pieces are the same cubic: c3 = 8/12 everywhere.
    for c in spline.pieces() {
        assert_close(c[3], 8.0 / 12.0, 1e-14, 1.0, "c3");
    }
}

// ---------------------------------------------------------------- SciPy reference values

#[test]
fn matches_scipy_values_derivatives_and_integrals() {
    for r in REFERENCES {
        let spline = fitted(r.kind, Extrapolation::Extend, r.x, r.y);
        // Relative to the largest reference magnitude of each column (the badly spaced sets
        // have values up to ~5e3 where the data are O(1)). Those sets amplify rounding by
        // their spacing ratio (≈1e4; SciPy is off by ~1e-11 there too), hence 1e-11.
        let tol = if r.source == "SciPy" { 1e-12 } else { 1e-11 };
        let scale = |col: usize| r.points.iter().map(|p| p[col].abs()).fold(1.0, f64::max);
        let (s0, s1, s2) = (scale(1), scale(2), scale(3));
        let mut hint = 0;
        for &[x, value, slope, curvature] in r.points {
            let what = format!("{} at x = {x}", r.name);
            assert_close(spline.eval(x), value, tol, s0, &what);
            assert_close(spline.eval_hinted(x, &mut hint), value, tol, s0, &what);
            assert_close(spline.derivative(x), slope, tol, s1, &what);
            assert_close(spline.second_derivative(x), curvature, tol, s2, &what);
        }
        let int_scale = r.integrals.iter().map(|i| i[2].abs()).fold(1.0, f64::max);
        for &[a, b, integral] in r.integrals {
            let what = format!("{} ∫ from {a} to {b}", r.name);
            assert_close(spline.integral(a, b), integral, tol, int_scale, &what);
            let difference = spline.antiderivative(b) - spline.antiderivative(a);
            assert_close(difference, integral, tol, int_scale, &what);
        }
    }
}

#[test]
fn scipy_reference_covers_the_required_cases() {
    for n in [3, 4, 6] {
        for kind in [SplineKind::NotAKnot, SplineKind::Natural] {
            let scipy = |r: &&_| {
                matches!(
                    r,
                    reference_values::Reference {
                        source: "SciPy",
                        ..
                    }
                )
            };
            assert!(
                REFERENCES
                    .iter()
                    .filter(scipy)
                    .any(|r| r.x.len() == n && r.kind == kind)
            );
        }
    }
    for r in REFERENCES {
        let (lo, hi) = (r.x[0], r.x[r.x.len() - 1]);
        assert!(r.points.iter().any(|p| p[0] < lo) && r.points.iter().any(|p| p[0] > hi));
    }
}

// ---------------------------------------------------------------- integrals

#[test]
fn integral_is_the_antiderivative_difference_and_the_quadrature() {
    let x = [0.0, 0.3, 1.0, 1.2, 2.5, 4.0];
    let y = [0.0, 0.8, -0.3, 0.45, 1.9, -1.0];
    let bounds = [
        (0.0, 4.0),
        (-1.5, 5.5),
        (0.31, 0.99),
        (1.1, 1.15),
        (3.9, 0.2),
        (-2.0, -0.5),
        (4.5, 6.0),
        (2.5, 2.5),
        (0.3, 2.5),
    ];
    for kind in KINDS {
        for extrapolation in EXTRAPOLATIONS {
            let spline = fitted(kind, extrapolation, &x, &y);
            for &(a, b) in &bounds {
                let what = format!("{kind:?} {extrapolation:?} ∫ from {a} to {b}");
                let integral = spline.integral(a, b);
                let difference = spline.antiderivative(b) - spline.antiderivative(a);
                assert_close(integral, difference, 1e-13, 10.0, &what);
                assert_close(integral, quadrature(&spline, a, b), 1e-13, 10.0, &what);
                assert_close(spline.integral(b, a), -integral, 0.0, 1.0, &what);
            }
            // The cumulative integrals are the integrals from x_0.
            for (k, &ik) in spline.cumulative_integrals().iter().enumerate() {
                assert_close(ik, quadrature(&spline, x[0], x[k]), 1e-13, 10.0, "I_k");
            }
        }
    }
}

#[test]
fn constant_extrapolation_holds_the_end_values() {
    let x = [-1.0, -0.2, 0.5, 3.0];
    let y = [2.0, -0.5, 1.25, 0.1];
    for kind in KINDS {
        let held = fitted(kind, Extrapolation::Constant, &x, &y);
        let extended = fitted(kind, Extrapolation::Extend, &x, &y);
        for q in [-5.0, -1.0 - 1e-9, -1.5] {
            assert_close(held.eval(q), 2.0, 0.0, 1.0, "left value");
            assert_close(held.derivative(q), 0.0, 0.0, 1.0, "left slope");
            assert_close(held.second_derivative(q), 0.0, 0.0, 1.0, "left curvature");
            assert_close(
                held.antiderivative(q),
                2.0 * (q + 1.0),
                1e-15,
                10.0,
                "left A",
            );
        }
        for q in [3.0 + 1e-9, 3.7, 40.0] {
            assert_close(held.eval(q), 0.1, 0.0, 1.0, "right value");
            assert_close(held.derivative(q), 0.0, 0.0, 1.0, "right slope");
        }
        // Inside (ends included) it is the same interpolant.
        for q in [-1.0, -0.6, 0.0, 2.0, 3.0] {
            assert_close(held.eval(q), extended.eval(q), 0.0, 1.0, "inside");
            assert_close(
                held.antiderivative(q),
                extended.antiderivative(q),
                0.0,
                1.0,
                "A",
            );
        }
        // ∫ over [x_0 − 2, x_{n−1} + 3] = 2·y_0 + ∫_{x_0}^{x_{n−1}} + 3·y_{n−1}.
        let inner = extended.integral(-1.0, 3.0);
        assert_close(
            held.integral(-3.0, 6.0),
            2.0 * 2.0 + inner + 3.0 * 0.1,
            1e-14,
            10.0,
            "∫",
        );
        assert_close(
            held.antiderivative(6.0),
            inner + 0.3,
            1e-14,
            10.0,
            "A right",
        );
        assert_close(held.integral(-3.0, -2.0), 2.0, 1e-15, 1.0, "∫ left only");
        assert_close(held.integral(4.0, 10.0), 0.6, 1e-15, 1.0, "∫ right only");
        assert_close(
            held.integral(10.0, -3.0),
            -held.integral(-3.0, 10.0),
            0.0,
            1.0,
            "swap",
        );
        let partial = held.integral(-2.0, 0.0);
        assert_close(
            partial,
            2.0 + extended.integral(-1.0, 0.0),
            1e-14,
            10.0,
            "∫ across x_0",
        );
    }
}

#[test]
fn short_integrals_far_from_the_first_knot_keep_their_accuracy() {
    // A(b) − A(a) cancels the large I_k; the piecewise sum does not.
    let x: Vec<f64> = (0..50).map(|k| f64::from(k) * 10.0).collect();
    let y: Vec<f64> = x.iter().map(|&v| 100.0 + (v / 37.0).sin()).collect();
    let spline = fitted(SplineKind::NotAKnot, Extrapolation::Extend, &x, &y);
    let (a, b) = (455.0, 455.0 + 1e-6);
    let want = gauss_legendre(|t| spline.eval(t), a, b);
    assert_close(spline.integral(a, b), want, 1e-13, want, "short ∫");
}

// ---------------------------------------------------------------- evaluation details

#[test]
fn locate_and_hints_agree() {
    let x = [0.0, 1.0, 1.5, 4.0, 4.1, 9.0];
    let spline = fitted(SplineKind::NotAKnot, Extrapolation::Extend, &x, &[0.0; 6]);
    let expect = [
        (-3.0, 0),
        (0.0, 0),
        (0.99, 0),
        (1.0, 1),
        (1.5, 2),
        (4.05, 3),
        (4.1, 4),
        (9.0, 4),
        (100.0, 4),
        (f64::NAN, 0),
    ];
    for (q, piece) in expect {
        assert_eq!(spline.locate(q), piece, "x = {q}");
        for hint in 0..8 {
            assert_eq!(spline.locate_from(q, hint), piece, "x = {q}, hint {hint}");
        }
    }
}

#[test]
fn eval_many_walks_sorted_points() {
    let x = [0.0, 0.3, 1.0, 1.2, 2.5, 4.0];
    let y = [0.0, 0.8, -0.3, 0.45, 1.9, -1.0];
    let spline = fitted(SplineKind::NotAKnot, Extrapolation::Constant, &x, &y);
    let grid: Vec<f64> = (0..701)
        .map(|k| -0.5 + f64::from(k) * 5.0 / 700.0)
        .collect();
    let mut values = vec![0.0; grid.len()];
    let mut integrals = vec![0.0; grid.len()];
    assert_eq!(spline.eval_many(&grid, &mut values), grid.len());
    assert_eq!(
        spline.antiderivative_many(&grid, &mut integrals),
        grid.len()
    );
    for (k, &g) in grid.iter().enumerate() {
        assert_eq!(values[k].to_bits(), spline.eval(g).to_bits());
        assert_eq!(integrals[k].to_bits(), spline.antiderivative(g).to_bits());
    }
    assert_eq!(spline.eval_many(&grid, &mut values[..3]), 3);
}

#[test]
fn nan_queries_give_nan_and_unfitted_splines_give_nan() {
    for extrapolation in EXTRAPOLATIONS {
        let spline = fitted(
            SplineKind::Natural,
            extrapolation,
            &[0.0, 1.0, 2.0],
            &[1.0, 0.0, 1.0],
        );
        assert!(spline.eval(f64::NAN).is_nan());
        assert!(spline.derivative(f64::NAN).is_nan());
        assert!(spline.antiderivative(f64::NAN).is_nan());
        assert!(spline.integral(f64::NAN, 1.0).is_nan());
        assert!(spline.integral(0.0, f64::NAN).is_nan());
    }
    let unfitted = PiecewiseCubic::with_capacity(4);
    assert!(unfitted.is_empty());
    assert!(unfitted.knots().is_empty() && unfitted.pieces().is_empty());
    for x in [0.0, -1.0, 1e300] {
        assert!(unfitted.eval(x).is_nan());
        assert!(unfitted.derivative(x).is_nan());
        assert!(unfitted.antiderivative(x).is_nan());
        assert!(unfitted.integral(0.0, x).is_nan());
    }
}

#[test]
fn pieces_hold_the_documented_coefficients() {
    // Linear: [y_i, m_i, 0, 0].
    let spline = fitted(
        SplineKind::Linear,
        Extrapolation::Extend,
        &[0.0, 2.0, 3.0],
        &[1.0, 5.0, 2.0],
    );
    assert_eq!(
        spline.pieces(),
        &[[1.0, 2.0, 0.0, 0.0], [5.0, -3.0, 0.0, 0.0]]
    );
    assert_eq!(spline.knots(), &[0.0, 2.0, 3.0]);
    assert_eq!(spline.cumulative_integrals(), &[0.0, 6.0, 9.5]);
    assert_eq!(
        (spline.kind(), spline.extrapolation()),
        (SplineKind::Linear, Extrapolation::Extend)
    );
    // Natural through (0,0), (1,1), (2,0): by symmetry s_1 = 0; 2s_0 + s_1 = 3 gives
    // s_0 = 3/2, s_2 = −3/2, and p_0 = 1.5t − 0.5t³, p_1 = 1 − 1.5t² + 0.5t³.
    let spline = fitted(
        SplineKind::Natural,
        Extrapolation::Extend,
        &[0.0, 1.0, 2.0],
        &[0.0, 1.0, 0.0],
    );
    let want = [[0.0, 1.5, 0.0, -0.5], [1.0, 0.0, -1.5, 0.5]];
    for (got, want) in spline.pieces().iter().zip(want) {
        for (g, w) in got.iter().zip(want) {
            assert_close(*g, w, 1e-15, 1.0, "natural coefficient");
        }
    }
}

// ---------------------------------------------------------------- errors

#[test]
fn bad_input_is_an_error_and_keeps_the_previous_fit() {
    let mut spline = PiecewiseCubic::with_capacity(4);
    spline
        .fit(
            SplineKind::NotAKnot,
            Extrapolation::Extend,
            &[0.0, 1.0, 2.0, 3.0],
            &[1.0, 2.0, 0.0, 1.0],
        )
        .expect("valid");
    let before = spline.eval(1.7);
    let nan = f64::NAN;
    let cases: [(&[f64], &[f64], SplineError); 10] = [
        (
            &[0.0, 1.0],
            &[0.0],
            SplineError::LengthMismatch {
                knots: 2,
                values: 1,
            },
        ),
        (&[], &[], SplineError::Empty),
        (
            &[0.0; 5],
            &[0.0; 5],
            SplineError::TooManyKnots {
                knots: 5,
                capacity: 4,
            },
        ),
        (
            &[0.0, nan, 2.0],
            &[0.0; 3],
            SplineError::NonFiniteKnot { index: 1 },
        ),
        (
            &[0.0, 1.0, f64::INFINITY],
            &[0.0; 3],
            SplineError::NonFiniteKnot { index: 2 },
        ),
        (
            &[0.0, 1.0, 1.0],
            &[0.0; 3],
            SplineError::NotIncreasing { index: 2 },
        ),
        (
            &[0.0, -1.0],
            &[0.0; 2],
            SplineError::NotIncreasing { index: 1 },
        ),
        (
            &[0.0, 1.0],
            &[0.0, nan],
            SplineError::NonFiniteValue { index: 1 },
        ),
        (&[-1e308, 1e308], &[0.0, 1.0], SplineError::Overflow),
        (&[0.0, 1e-300], &[-1e300, 1e300], SplineError::Overflow),
    ];
    for (x, y, want) in cases {
        for kind in KINDS {
            let got = spline.fit(kind, Extrapolation::Constant, x, y);
            assert_eq!(got, Err(want), "x = {x:?}, y = {y:?}");
            assert!(!want.to_string().is_empty());
            assert_eq!(
                spline.eval(1.7).to_bits(),
                before.to_bits(),
                "previous fit kept"
            );
            assert_eq!(spline.extrapolation(), Extrapolation::Extend);
        }
    }
    // A coefficient overflow found after the fact leaves the spline unfitted.
    // (Here the integral, 1e300 · 1e300, overflows.)
    let got = spline.fit(
        SplineKind::Linear,
        Extrapolation::Extend,
        &[0.0, 1e300],
        &[1e300; 2],
    );
    assert_eq!(got, Err(SplineError::Overflow));
    assert!(spline.is_empty() && spline.eval(0.5).is_nan());
    // … and a valid fit afterwards works again.
    spline
        .fit(
            SplineKind::Linear,
            Extrapolation::Extend,
            &[0.0, 1.0],
            &[0.0, 1.0],
        )
        .expect("valid");
    assert_close(spline.eval(0.25), 0.25, 0.0, 1.0, "refit");
}

#[test]
fn error_messages_name_the_problem() {
    let msg = SplineError::NotIncreasing { index: 3 }.to_string();
    assert!(msg.contains("knot 3") && msg.contains("knot 2") && msg.contains("increasing"));
    let msg = SplineError::TooManyKnots {
        knots: 9,
        capacity: 8,
    }
    .to_string();
    assert!(msg.contains('9') && msg.contains('8'));
    let err: Box<dyn std::error::Error> = Box::new(SplineError::Empty);
    assert!(err.source().is_none());
}

#[test]
fn zero_capacity_refuses_every_fit() {
    let mut spline = PiecewiseCubic::with_capacity(0);
    assert_eq!(
        spline.fit(SplineKind::Linear, Extrapolation::Extend, &[1.0], &[1.0]),
        Err(SplineError::TooManyKnots {
            knots: 1,
            capacity: 0
        })
    );
    assert!(spline.eval(1.0).is_nan());
}

// ---------------------------------------------------------------- allocation

/// Addresses and capacities of every buffer.
fn buffers(s: &PiecewiseCubic) -> Vec<(usize, usize)> {
    vec![
        (s.knots.as_ptr() as usize, s.knots.capacity()),
        (s.coeffs.as_ptr() as usize, s.coeffs.capacity()),
        (s.cumulative.as_ptr() as usize, s.cumulative.capacity()),
        (s.primitives.as_ptr() as usize, s.primitives.capacity()),
        (s.spacing.as_ptr() as usize, s.spacing.capacity()),
        (s.secant.as_ptr() as usize, s.secant.capacity()),
        (s.sweep.as_ptr() as usize, s.sweep.capacity()),
        (s.slopes.as_ptr() as usize, s.slopes.capacity()),
    ]
}

#[test]
fn fitting_never_reallocates() {
    let capacity = 32;
    let mut spline = PiecewiseCubic::with_capacity(capacity);
    let before = buffers(&spline);
    let x: Vec<f64> = (0..capacity)
        .map(|k| f64::from(k as u32).powf(1.3))
        .collect();
    let y: Vec<f64> = x.iter().map(|v| (0.7 * v).sin()).collect();
    let mut grid = [0.0; 64];
    let mut out = [0.0; 64];
    for round in 0..3000 {
        let n = 1 + round % capacity;
        let kind = KINDS[round % 3];
        let extrapolation = EXTRAPOLATIONS[round % 2];
        spline
            .fit(kind, extrapolation, &x[..n], &y[..n])
            .expect("valid");
        for (k, g) in grid.iter_mut().enumerate() {
            *g = -1.0 + (x[n - 1] + 2.0) * k as f64 / 63.0;
        }
        spline.eval_many(&grid, &mut out);
        spline.antiderivative_many(&grid, &mut out);
        // Failing fits neither.
        let _ = spline.fit(kind, extrapolation, &x[..n], &y[..n.saturating_sub(1)]);
        let _ = spline.fit(kind, extrapolation, &[0.0; 40], &[0.0; 40]);
        assert_eq!(buffers(&spline), before, "round {round}");
    }
    assert_eq!(spline.capacity(), capacity);
}

// ---------------------------------------------------------------- properties

/// Strictly increasing knots with spacings in [1e-3, 10] and values in [−100, 100].
fn data() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (1usize..=12).prop_flat_map(|n| {
        (
            -50.0..50.0_f64,
            prop::collection::vec(1e-3..10.0_f64, n - 1),
            prop::collection::vec(-100.0..100.0_f64, n),
        )
            .prop_map(|(x0, steps, y)| {
                let mut x = vec![x0];
                for h in steps {
                    let next = x[x.len() - 1] + h;
                    x.push(next);
                }
                (x, y)
            })
    })
}

fn kind() -> impl Strategy<Value = SplineKind> {
    prop::sample::select(KINDS.to_vec())
}

fn extrapolation() -> impl Strategy<Value = Extrapolation> {
    prop::sample::select(EXTRAPOLATIONS.to_vec())
}

proptest! {
    #[test]
    fn passes_through_its_knots((x, y) in data(), kind in kind(), ext in extrapolation()) {
        let spline = fitted(kind, ext, &x, &y);
        prop_assert_eq!(spline.knots(), &x[..]);
        let scale = y.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for (&xi, &yi) in x.iter().zip(&y) {
            let got = spline.eval(xi);
            prop_assert!((got - yi).abs() <= 1e-9 * scale, "p({}) = {} ≠ {}", xi, got, yi);
        }
    }

    #[test]
    fn integrals_add_up(
        (x, y) in data(), kind in kind(), ext in extrapolation(),
        u in prop::array::uniform3(-0.3..1.3_f64),
    ) {
        let spline = fitted(kind, ext, &x, &y);
        let (lo, hi) = (x[0], x[x.len() - 1]);
        let [a, b, c] = u.map(|t| lo - 1.0 + t * (hi - lo + 2.0));
        let (ab, bc, ac) = (spline.integral(a, b), spline.integral(b, c), spline.integral(a, c));
        let big = spline.cumulative_integrals().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let tol = 1e-10 * (1.0 + ab.abs() + bc.abs() + ac.abs() + big);
        prop_assert!((ab + bc - ac).abs() <= tol, "{} + {} ≠ {}", ab, bc, ac);
        let difference = spline.antiderivative(b) - spline.antiderivative(a);
        prop_assert!((ab - difference).abs() <= tol, "∫ {} ≠ A difference {}", ab, difference);
    }

    #[test]
    fn hints_never_change_the_answer(
        (x, y) in data(), kind in kind(), hint in 0usize..20, u in -0.5..1.5_f64,
    ) {
        let spline = fitted(kind, Extrapolation::Extend, &x, &y);
        let q = x[0] + u * (x[x.len() - 1] - x[0] + 1.0);
        prop_assert_eq!(spline.locate_from(q, hint), spline.locate(q));
        let mut h = hint;
        prop_assert_eq!(spline.eval_hinted(q, &mut h).to_bits(), spline.eval(q).to_bits());
        prop_assert_eq!(h, spline.locate(q));
    }

    #[test]
    fn many_equals_pointwise_in_any_order(
        (x, y) in data(), kind in kind(), ext in extrapolation(),
        u in prop::collection::vec(-0.5..1.5_f64, 0..40), sort in any::<bool>(), nan in any::<bool>(),
    ) {
        let spline = fitted(kind, ext, &x, &y);
        let (lo, hi) = (x[0], x[x.len() - 1]);
        let mut xs: Vec<f64> = u.iter().map(|t| lo + t * (hi - lo + 1.0)).collect();
        xs.extend([lo, hi, hi.next_up(), lo.next_down()]);
        xs.extend_from_slice(&x);
        if sort {
            xs.sort_by(f64::total_cmp);
        }
        if nan {
            xs.insert(xs.len() / 2, f64::NAN);
        }
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let mut out = vec![0.0; xs.len()];
        prop_assert_eq!(spline.eval_many(&xs, &mut out), xs.len());
        for (&q, &o) in xs.iter().zip(&out) {
            prop_assert!(same(o, spline.eval(q)), "p({}) = {} by eval_many, {} by eval", q, o, spline.eval(q));
        }
        prop_assert_eq!(spline.antiderivative_many(&xs, &mut out), xs.len());
        for (&q, &o) in xs.iter().zip(&out) {
            let a = spline.antiderivative(q);
            prop_assert!(same(o, a), "A({}) = {} by antiderivative_many, {} pointwise", q, o, a);
        }
    }

    #[test]
    fn arbitrary_input_errors_instead_of_panicking(
        x in prop::collection::vec(any::<f64>(), 0..10),
        y in prop::collection::vec(any::<f64>(), 0..10),
        capacity in 0usize..12,
        kind in kind(), ext in extrapolation(),
        queries in prop::collection::vec(any::<f64>(), 0..8),
    ) {
        let mut spline = PiecewiseCubic::with_capacity(capacity);
        let result = spline.fit(kind, ext, &x, &y);
        if result.is_ok() {
            prop_assert_eq!(spline.knots(), &x[..]);
        }
        for &q in &queries {
            let mut hint = q.abs() as usize;
            let _ = (spline.eval(q), spline.derivative(q), spline.second_derivative(q));
            let _ = (spline.antiderivative(q), spline.eval_hinted(q, &mut hint));
            let _ = (spline.integral(q, 0.0), spline.locate_from(q, hint));
        }
        let mut out = [0.0; 8];
        let _ = (spline.eval_many(&queries, &mut out), spline.antiderivative_many(&queries, &mut out));
    }

    #[test]
    fn finite_sorted_input_of_any_magnitude_never_panics(
        mut x in prop::collection::vec(-1e300..1e300_f64, 1..10),
        y in prop::collection::vec(-1e300..1e300_f64, 10),
        kind in kind(), ext in extrapolation(), q in -1e300..1e300_f64,
    ) {
        x.sort_by(f64::total_cmp);
        let n = x.len();
        let mut spline = PiecewiseCubic::with_capacity(n);
        match spline.fit(kind, ext, &x, &y[..n]) {
            Ok(()) => {
                // A successful fit has finite coefficients and integrals.
                prop_assert!(spline.pieces().iter().flatten().all(|c| c.is_finite()));
                prop_assert!(spline.cumulative_integrals().iter().all(|c| c.is_finite()));
            }
            Err(e) => {
                let expected = matches!(e, SplineError::NotIncreasing { .. } | SplineError::Overflow);
                prop_assert!(expected, "unexpected error {:?}", e);
            }
        }
        let _ = (spline.eval(q), spline.derivative(q), spline.integral(q, x[0]));
    }
}

#[test]
fn jet_many_equals_the_single_point_methods() {
    let x = [0.0, 1.0, 2.5, 3.0, 4.5];
    let y = [0.3, -1.0, 0.7, 2.0, -0.4];
    let xs: Vec<f64> = (0..200).map(|i| -2.0 + 0.045 * i as f64).collect();
    for kind in [
        SplineKind::NotAKnot,
        SplineKind::Natural,
        SplineKind::Linear,
    ] {
        for extrapolation in [Extrapolation::Extend, Extrapolation::Constant] {
            let mut s = PiecewiseCubic::with_capacity(8);
            s.fit(kind, extrapolation, &x, &y).expect("fit");
            let mut jets = vec![Jet::default(); xs.len()];
            assert_eq!(s.jet_many(&xs, &mut jets), xs.len());
            for (&x, j) in xs.iter().zip(&jets) {
                assert_eq!(j.integral.to_bits(), s.antiderivative(x).to_bits(), "{x}");
                assert_eq!(j.value.to_bits(), s.eval(x).to_bits(), "{x}");
                assert!((j.slope - s.derivative(x)).abs() < 1e-12, "{x}");
                assert!((j.curvature - s.second_derivative(x)).abs() < 1e-12, "{x}");
            }
        }
    }
}

#[test]
fn jet_columns_equal_jet_many_bit_for_bit() {
    let x = [0.0, 1.0, 2.5, 3.0, 4.5];
    let y = [0.3, -1.0, 0.7, 2.0, -0.4];
    // Ascending, with repeats, points on the knots and far outside; several knots between
    // two points.
    let mut xs: Vec<f64> = (0..200).map(|i| -2.0 + 0.045 * i as f64).collect();
    xs.extend([
        1.0,
        2.5,
        2.5,
        -0.5,
        4.5,
        4.5f64.next_up(),
        7.0,
        0.0,
        0.0f64.next_down(),
    ]);
    xs.sort_by(f64::total_cmp);
    let sparse = vec![-1e300, 0.5, 4.0, 1e300];
    let single = vec![2.5];
    for xs in [xs, sparse, single, vec![]] {
        let grid = Ascending::new(xs.clone()).expect("ascending");
        for (knots, kind) in [
            (&x[..], SplineKind::NotAKnot),
            (&x[..], SplineKind::Natural),
            (&x[..], SplineKind::Linear),
            (&x[..2], SplineKind::NotAKnot),
            (&x[..1], SplineKind::Linear),
        ] {
            for extrapolation in [Extrapolation::Extend, Extrapolation::Constant] {
                let mut s = PiecewiseCubic::with_capacity(8);
                s.fit(kind, extrapolation, knots, &y[..knots.len()])
                    .expect("fit");
                let mut jets = vec![Jet::default(); xs.len()];
                s.jet_many(&xs, &mut jets);
                let n = xs.len();
                let (mut a, mut v) = (vec![0.0; n], vec![0.0; n]);
                let (mut d, mut c) = (vec![0.0; n], vec![0.0; n]);
                let columns = JetColumns {
                    integral: &mut a,
                    value: &mut v,
                    slope: &mut d,
                    curvature: &mut c,
                };
                assert_eq!(s.jet_columns(&grid, columns), n);
                for (i, j) in jets.iter().enumerate() {
                    let got = [a[i], v[i], d[i], c[i]].map(f64::to_bits);
                    let want = [j.integral, j.value, j.slope, j.curvature].map(f64::to_bits);
                    assert_eq!(
                        got,
                        want,
                        "{kind:?} {extrapolation:?} {} knots, x = {}",
                        knots.len(),
                        xs[i]
                    );
                }
            }
        }
    }
}

#[test]
fn jet_columns_count_is_bounded_by_the_shortest_column() {
    let mut s = PiecewiseCubic::with_capacity(4);
    s.fit(
        SplineKind::Natural,
        Extrapolation::Extend,
        &[0.0, 1.0, 2.0],
        &[1.0, 2.0, 0.0],
    )
    .expect("fit");
    let grid = Ascending::new(vec![0.0, 0.5, 1.0, 1.5, 2.0]).expect("ascending");
    let (mut a, mut v, mut c) = ([0.0; 5], [0.0; 5], [0.0; 5]);
    let mut short = [0.0; 3];
    let columns = JetColumns {
        integral: &mut a,
        value: &mut v,
        slope: &mut short,
        curvature: &mut c,
    };
    assert_eq!(s.jet_columns(&grid, columns), 3);
    assert_eq!(v[..3], [1.0, s.eval(0.5), 2.0]);
    assert_eq!(v[3..], [0.0, 0.0], "points past the count are untouched");
}

#[test]
fn ascending_grids_reject_disorder_and_nan() {
    assert!(Ascending::new(vec![0.0, 0.0, 1.0]).is_some());
    assert!(Ascending::new(vec![]).is_some());
    assert!(Ascending::new(vec![0.0, 1.0, 0.5]).is_none());
    assert!(Ascending::new(vec![0.0, f64::NAN, 1.0]).is_none());
    assert!(Ascending::new(vec![f64::NAN]).is_none());
}

#[test]
fn fused_jet_columns_agree_with_the_plain_ones_to_rounding() {
    let x = [0.0, 1.0, 2.5, 3.0, 4.5];
    let y = [0.3, -1.0, 0.7, 2.0, -0.4];
    let xs: Vec<f64> = (0..300).map(|i| -2.0 + 0.03 * i as f64).collect();
    let grid = Ascending::new(xs.clone()).expect("ascending");
    for kind in [
        SplineKind::NotAKnot,
        SplineKind::Natural,
        SplineKind::Linear,
    ] {
        for extrapolation in [Extrapolation::Extend, Extrapolation::Constant] {
            let mut s = PiecewiseCubic::with_capacity(8);
            s.fit(kind, extrapolation, &x, &y).expect("fit");
            let n = xs.len();
            let mut plain = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            let mut fused = plain.clone();
            for (out, fused_too) in [(&mut plain, false), (&mut fused, true)] {
                let [a, v, d, c] = out;
                s.jet_derived(fused_too, &grid, a, [v, d, c], |v, d, c| [v, d, c]);
            }
            let scale = s
                .pieces()
                .iter()
                .flatten()
                .chain(s.cumulative_integrals())
                .fold(1.0_f64, |m, c| m.max(6.0 * c.abs()));
            for (p, f) in plain.iter().zip(&fused) {
                for i in 0..n {
                    // Horner's rounding: a few ulp of the terms' magnitude, which in
                    // the extrapolated ends exceeds the value's: Σ|c_k|·|t|^k ≤ C·(1 + |t|)⁴.
                    let t = (xs[i] - s.knots()[s.locate(xs[i])]).abs();
                    let tol = 16.0 * f64::EPSILON * scale * (1.0 + t).powi(4);
                    assert!(
                        (p[i] - f[i]).abs() <= tol,
                        "{kind:?} x = {}: {} vs {}",
                        xs[i],
                        p[i],
                        f[i]
                    );
                }
            }
        }
    }
}

#[test]
fn derived_columns_are_the_derivation_of_the_jet_columns() {
    let x = [0.0, 1.0, 2.5, 3.0, 4.5];
    let y = [0.3, -1.0, 0.7, 2.0, -0.4];
    let xs: Vec<f64> = (0..150).map(|i| -2.0 + 0.06 * i as f64).collect();
    let grid = Ascending::new(xs.clone()).expect("ascending");
    let derive = |v: f64, s: f64, c: f64| [v * s, c - v * v * v];
    for fused in [false, true] {
        for extrapolation in [Extrapolation::Extend, Extrapolation::Constant] {
            let mut s = PiecewiseCubic::with_capacity(8);
            s.fit(SplineKind::NotAKnot, extrapolation, &x, &y)
                .expect("fit");
            let n = xs.len();
            let [mut a, mut v, mut d, mut c] =
                [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            s.jet_derived(fused, &grid, &mut a, [&mut v, &mut d, &mut c], |v, d, c| {
                [v, d, c]
            });
            let (mut a2, mut u, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            assert_eq!(
                s.jet_derived(fused, &grid, &mut a2, [&mut u, &mut w], derive),
                n
            );
            for i in 0..n {
                let want = derive(v[i], d[i], c[i]);
                assert_eq!(a2[i].to_bits(), a[i].to_bits(), "x = {}", xs[i]);
                assert_eq!([u[i], w[i]].map(f64::to_bits), want.map(f64::to_bits));
            }
            // The count is bounded by the shortest column.
            let mut short = vec![7.0; 4];
            assert_eq!(
                s.jet_derived(fused, &grid, &mut a2, [&mut u, &mut short], derive),
                4
            );
        }
    }
}

/// `taylor_in` re-expands the evaluated polynomial about x: its value, slope and half the
/// second derivative are `eval`'s, `derivative`'s and `second_derivative`'s, and the
/// expansion reproduces `eval` across the whole region between two `breaks` (a cubic's
/// Taylor series is the cubic); `breaks` are the interior knots plus, where values are
/// held, the outer knots.
#[test]
fn taylor_coefficients_reexpand_the_piece_between_breaks() {
    let x = [-1.0, 0.5, 1.25, 3.0, 4.0, 6.5];
    let y = [0.3, -0.2, 0.9, 0.1, -0.7, 0.4];
    for kind in KINDS {
        for ext in EXTRAPOLATIONS {
            let s = fitted(kind, ext, &x, &y);
            let breaks: Vec<f64> = s.breaks().collect();
            let mut want = x[1..5].to_vec();
            if ext == Extrapolation::Constant {
                want.insert(0, x[0]);
                want.push(x[5]);
            }
            assert_eq!(breaks, want, "{kind:?} {ext:?}");
            // Regions between breaks (and beyond), each probed at its middle.
            let mut edges = vec![-4.0];
            edges.extend(&breaks);
            edges.push(9.0);
            for w in edges.windows(2) {
                let c = 0.5 * (w[0] + w[1]);
                let t = s.taylor_in(s.locate(c), c);
                assert_close(t[0], s.eval(c), 1e-14, 1.0, "value");
                assert_close(t[1], s.derivative(c), 1e-13, 1.0, "slope");
                assert_close(2.0 * t[2], s.second_derivative(c), 1e-12, 1.0, "curvature");
                for q in 0..=8 {
                    let at = w[0] + (w[1] - w[0]) * q as f64 / 8.0;
                    let d = at - c;
                    let series = t[0] + d * (t[1] + d * (t[2] + d * t[3]));
                    assert_close(series, s.eval(at), 1e-12, 1.0, "series");
                }
            }
        }
    }
    let mut one = PiecewiseCubic::with_capacity(2);
    one.fit(
        SplineKind::NotAKnot,
        Extrapolation::Constant,
        &[2.0],
        &[0.5],
    )
    .expect("fit");
    assert_eq!(one.breaks().collect::<Vec<_>>(), vec![2.0]);
    assert_eq!(one.taylor_in(0, 7.0), [0.5, 0.0, 0.0, 0.0]);
}
