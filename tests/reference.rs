//! The model against independent derivations: the paper's eq. (2) and Table II, and
//! closed-form section mechanics written out here. No expected number in this file is
//! taken from the program's output.
//!
//! Paper values used (§II-B, §III-A, Tables II and III): tube OD D_t = 0.5 mm, E_t = 2.6 GPa;
//! three lumens D_l = 0.15 mm; coated fibers D_f = 0.12 mm, E_f = 70 GPa; NiTi rod
//! D_nw = 0.125 mm, E_nw = 75 GPa; p_ε = 0.22 (K_ε = 0.78); 1.5 % strain limit.
//!
//! ## Why deviation D1 exists
//!
//! §II-B puts the lumen centres on a circle of "100 µm diameter". Taken literally (radius
//! r = 0.050 mm), three Ø0.150 mm lumens 120° apart have centres r·√3 = 86.6 µm apart: they
//! overlap, which no tube can have, and eq. (2) then gives z_c ≈ 0.048 mm, not the printed
//! 0.095 mm. With r = 0.100 mm the lumens are 173 µm apart and eq. (2) gives
//! z_c = 0.095525 mm, the printed value rounded. So the printed "diameter" is a radius:
//! `sensors/reference-cdm.yaml` uses r = 0.100 mm and the validator rejects the literal
//! reading (`tests/fixtures/invalid/d1-lumen-circle-diameter.yaml`).

use std::f64::consts::PI;

use bragg_model::math::{DMat, Vec2};
use bragg_model::section::{self, ElementRole, SectionElement};
use bragg_model::{Sensor, Validated};

const REFERENCE: &str = include_str!("../sensors/reference-cdm.yaml");

// Paper values, mm and GPa.
const D_T: f64 = 0.5;
const D_L: f64 = 0.15;
const D_F: f64 = 0.12;
const D_NW: f64 = 0.125;
const E_T: f64 = 2.6;
const E_F: f64 = 70.0;
const E_NW: f64 = 75.0;
const K_EPS: f64 = 0.78;
const STRAIN_LIMIT: f64 = 0.015;
/// The lumen-circle radius Bragg reads §II-B as (D1).
const R_LUMEN: f64 = 0.100;

use bragg::eval::paper::{TABLE_II, TABLE_II_SIGNS as SIGMA};

/// Table II: r_kj (mm) for fiber k = 1, 2 at nodes j = 1..3, and θ_j (degrees, the same
/// for both fibers), from the paper's data (`bragg::eval::paper`).
fn table_ii_r(k: usize, j: usize) -> f64 {
    TABLE_II[j].radius_mm[k]
}
fn table_ii_theta_deg(j: usize) -> f64 {
    TABLE_II[j].theta_deg
}
/// Table III friction gains C_p, C_n per node.
fn table_iii(j: usize) -> (f64, f64) {
    let r = bragg::eval::paper::TABLE_III[j];
    (r.positive, r.negative)
}

/// Eq. (2) of the paper, written out exactly as printed (moduli in any common unit).
fn eq2(r: f64) -> f64 {
    let tube = E_T * (D_T * D_T - 3.0 * D_L * D_L);
    (3.0 * E_F * D_F * D_F + tube) * r / (E_NW * D_NW * D_NW + 2.0 * E_F * D_F * D_F + tube)
}

fn load(text: &str) -> Validated {
    bragg_model::load(text.as_bytes()).unwrap_or_else(|d| panic!("does not load: {d:#?}"))
}

fn reference() -> Sensor {
    let v = load(REFERENCE);
    // Three warnings, the reference model's known limits: nodes at 5, 15, 25 mm leave the
    // proximal 35 − 25 = 10 mm (29 % > 25 %) to extrapolation; each fiber's nominal
    // gratings, 10 nm apart, leave peak windows narrower than the strain limit's shift.
    let paths: Vec<&str> = v.warnings.iter().map(|w| w.path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "nodes[2].arc_position_mm",
            "acquisition.channels[0]",
            "acquisition.channels[1]"
        ],
        "{:#?}",
        v.warnings
    );
    assert!(
        v.warnings[0]
            .message
            .contains("the proximal 10 mm of the 35 mm flexible length (29 %)"),
        "{:#?}",
        v.warnings
    );
    v.sensor
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol,
        "{what}: {a} vs {b} (|Δ| = {:e} > {tol:e})",
        (a - b).abs()
    );
}

#[test]
fn eq2_gives_the_printed_neutral_axis_with_a_100_um_radius() {
    // By hand: numerator (3·70·0.0144 + 2.6·(0.25 − 0.0675))·0.1 = 0.34985,
    // denominator 75·0.015625 + 2·70·0.0144 + 2.6·0.1825 = 3.662375.
    close(eq2(R_LUMEN), 0.34985 / 3.662375, 1e-15, "eq. (2) by hand");
    close(
        eq2(R_LUMEN),
        0.095525,
        1e-6,
        "eq. (2) vs the printed 0.095 (rounded)",
    );
}

#[test]
fn d1_the_literal_100_um_diameter_gives_half_the_printed_neutral_axis() {
    // r = 0.050 mm: eq. (2) is linear in r, so z_c halves to ≈ 0.0478 mm, far from the
    // printed 0.095 mm.
    let literal = eq2(0.050);
    close(literal, 0.048, 5e-4, "eq. (2) with r = 0.050");
    close(literal, eq2(R_LUMEN) / 2.0, 1e-15, "linear in r");
    assert!(
        (literal - 0.095).abs() > 0.04,
        "the literal reading cannot match 0.095"
    );
    // And the lumens would overlap: centres r·√3 apart, Ø0.15 mm lumens need 0.15 mm.
    let spacing = 0.050 * 3f64.sqrt();
    close(spacing, 0.0866, 1e-4, "86.6 µm");
    assert!(spacing < D_L);
    // With r = 0.100 mm they clear each other: 173 µm > 150 µm.
    assert!(R_LUMEN * 3f64.sqrt() > D_L);
}

#[test]
fn d1_model_centroid_equals_eq2_for_both_readings() {
    // The file (r = 0.100 mm) through the whole validator.
    let s = reference();
    let c = s.section().properties.centroid;
    close(c.y, eq2(R_LUMEN), 1e-12, "model z_c vs eq. (2), r = 0.100");
    close(c.x, 0.0, 1e-15, "x_c by symmetry");
    // The literal reading (r = 0.050 mm): the validator rejects it, so build its elements
    // directly and apply the same general centroid formula.
    let literal = paper_section(0.050);
    let p = section::properties(&literal).expect("material");
    close(
        p.centroid.y,
        eq2(0.050),
        1e-12,
        "general centroid vs eq. (2), r = 0.050",
    );
    // The same construction at r = 0.100 is the file's section.
    let p = section::properties(&paper_section(R_LUMEN)).expect("material");
    close(p.centroid.y, c.y, 1e-15, "hand-built section vs file");
}

#[test]
fn d1_the_literal_reading_is_rejected_with_the_radius_hint() {
    let text = include_str!("fixtures/invalid/d1-lumen-circle-diameter.yaml");
    let errors = bragg_model::load(text.as_bytes()).expect_err("overlapping lumens");
    assert_eq!(errors.len(), 3, "three lumen pairs overlap: {errors:#?}");
    let spacing = format!("{:.6}", 0.050 * 3f64.sqrt());
    for e in &errors {
        assert!(e.message.contains("overlaps"), "{e}");
        assert!(
            e.message.contains(&format!("centres {spacing} mm apart")),
            "{e}"
        );
        assert!(e.message.contains("at least 0.150000 mm needed"), "{e}");
        let hint = e.hint.as_deref().unwrap_or_default();
        assert!(
            hint.contains("radius") && hint.contains("diameter") && hint.contains("D1"),
            "{e}"
        );
    }
}

/// The reference section (§II-B) with lumen-circle radius `r`, in the frame of the
/// reference model: origin at the NiTi rod centre, tube centre at (0, r), fiber lumens at
/// (±r·sin 120°, r − r·cos 120°).
fn paper_section(r: f64) -> Vec<SectionElement> {
    let gpa = 1000.0; // N/mm² per GPa
    let angle = 120f64.to_radians();
    let (fx, fz) = (r * angle.sin(), r - r * angle.cos());
    let e = |id: &str, role, x, z, d, modulus, host| SectionElement {
        id: id.to_owned(),
        role,
        center: Vec2::new(x, z),
        diameter_mm: d,
        modulus_n_per_mm2: modulus * gpa,
        host,
    };
    vec![
        e("tube", ElementRole::Solid, 0.0, r, D_T, E_T, None),
        e("lumen-rod", ElementRole::Hole, 0.0, 0.0, D_L, E_T, Some(0)),
        e("lumen-1", ElementRole::Hole, fx, fz, D_L, E_T, Some(0)),
        e("lumen-2", ElementRole::Hole, -fx, fz, D_L, E_T, Some(0)),
        e("rod", ElementRole::Solid, 0.0, 0.0, D_NW, E_NW, Some(1)),
        e("core-1", ElementRole::Core, fx, fz, D_F, E_F, Some(2)),
        e("core-2", ElementRole::Core, -fx, fz, D_F, E_F, Some(3)),
    ]
}

#[test]
fn in_plane_bending_stiffness_matches_the_parallel_axis_sum() {
    // EI about the neutral axis for in-plane bending (about z; strain ∝ x): every element
    // contributes E·(I + A·x²) with x its centre's distance from x_c = 0; holes subtract
    // the tube's. I = πD⁴/64, A = πD²/4, E in N/mm² = 1000·GPa.
    let i = |d: f64| PI * d.powi(4) / 64.0;
    let a = |d: f64| PI * d * d / 4.0;
    let x_f = R_LUMEN * 120f64.to_radians().sin(); // fiber lumens' |x|
    let tube = E_T * (i(D_T) - 3.0 * i(D_L) - 2.0 * a(D_L) * x_f * x_f);
    let rod = E_NW * i(D_NW);
    let fibers = 2.0 * E_F * (i(D_F) + a(D_F) * x_f * x_f);
    let ei_z = 1000.0 * (tube + rod + fibers);

    let b = reference().section().properties.bending;
    close(b.about_z, ei_z, 1e-9, "EI in-plane (about z)");
    close(b.in_direction(0.0), ei_z, 1e-9, "EI at φ = 0");
    close(b.in_direction(PI), ei_z, 1e-9, "EI at φ = π");

    // Out of plane (about x; strain ∝ z − z_c): the same sum with z distances.
    let zc = eq2(R_LUMEN);
    let z_f = R_LUMEN - R_LUMEN * 120f64.to_radians().cos();
    let tube = E_T
        * (i(D_T) + a(D_T) * (R_LUMEN - zc).powi(2)
            - 3.0 * i(D_L)
            - a(D_L) * zc * zc
            - 2.0 * a(D_L) * (z_f - zc).powi(2));
    let rod = E_NW * (i(D_NW) + a(D_NW) * zc * zc);
    let fibers = 2.0 * E_F * (i(D_F) + a(D_F) * (z_f - zc).powi(2));
    let ei_x = 1000.0 * (tube + rod + fibers);
    close(b.about_x, ei_x, 1e-9, "EI out of plane (about x)");
    close(b.in_direction(PI / 2.0), ei_x, 1e-9, "EI at φ = π/2");
    // Mirror symmetry in x: no product term.
    close(b.product, 0.0, 1e-15, "product term");
}

/// A_j of Table II, row k = [−K_ε·(z_c + r_kj·cos θ_j), σ_k·K_ε·r_kj·sin θ_j, 1].
fn table_ii_matrix(j: usize) -> [[f64; 3]; 2] {
    let zc = eq2(R_LUMEN);
    let t = table_ii_theta_deg(j).to_radians();
    let row = |k: usize| {
        let r = table_ii_r(k, j);
        [
            -K_EPS * (zc + r * t.cos()),
            SIGMA[k] * K_EPS * r * t.sin(),
            1.0,
        ]
    };
    [row(0), row(1)]
}

#[test]
fn node_matrices_match_table_ii() {
    let s = reference();
    close(s.optics().strain_coefficient, K_EPS, 1e-15, "K_ε = 1 − p_ε");
    close(s.optics().strain_limit, STRAIN_LIMIT, 1e-15, "1.5 %");
    assert_eq!(s.nodes().len(), 3);
    for (j, node) in s.nodes().iter().enumerate() {
        let expected = table_ii_matrix(j);
        let a = node.matrix();
        assert_eq!(a.shape(), (2, 3), "node {j}");
        for (k, row) in expected.iter().enumerate() {
            for (c, &value) in row.iter().enumerate() {
                close(a[(k, c)], value, 1e-12, &format!("A_{}[{k}][{c}]", j + 1));
            }
        }
        assert_eq!(node.system().rank, 2, "node {j}");
        let (cp, cn) = table_iii(j);
        close(node.friction().positive, cp, 0.0, "C_p (Table III)");
        close(node.friction().negative, cn, 0.0, "C_n (Table III)");
    }
}

/// AAᵀ of a 2×3 matrix, and A⁺ = Aᵀ(AAᵀ)⁻¹ (full row rank) with the 2×2 inverse written out.
fn right_inverse(a: &[[f64; 3]; 2]) -> ([[f64; 2]; 2], [[f64; 2]; 3]) {
    let dot = |u: &[f64; 3], v: &[f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let g = [
        [dot(&a[0], &a[0]), dot(&a[0], &a[1])],
        [dot(&a[1], &a[0]), dot(&a[1], &a[1])],
    ];
    let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    let inv = [
        [g[1][1] / det, -g[0][1] / det],
        [-g[1][0] / det, g[0][0] / det],
    ];
    let mut p = [[0.0; 2]; 3];
    for (i, row) in p.iter_mut().enumerate() {
        for (j, value) in row.iter_mut().enumerate() {
            *value = a[0][i] * inv[0][j] + a[1][i] * inv[1][j];
        }
    }
    (g, p)
}

#[test]
fn pseudo_inverses_are_minimum_norm_right_inverses() {
    let s = reference();
    for (j, node) in s.nodes().iter().enumerate() {
        let a = node.matrix();
        let pinv = &node.system().pseudo_inverse;
        assert_eq!(pinv.shape(), (3, 2));
        // A A⁺ = I₂.
        let right = a * pinv;
        let identity = DMat::identity(2, 2);
        assert!(
            (&right - &identity).amax() < 1e-12,
            "A A⁺ at node {j}: {right}"
        );
        // A⁺A is an orthogonal projector: idempotent and symmetric, of rank (trace) 2.
        let p = pinv * a;
        assert!((&p * &p - &p).amax() < 1e-12, "(A⁺A)² = A⁺A at node {j}");
        assert!(
            (&p - p.transpose()).amax() < 1e-12,
            "A⁺A symmetric at node {j}"
        );
        close(p.trace(), 2.0, 1e-12, "trace of A⁺A");
        // And it is the minimum-norm one: Aᵀ(AAᵀ)⁻¹ from Table II, by hand.
        let (gram, expected) = right_inverse(&table_ii_matrix(j));
        for (r, row) in expected.iter().enumerate() {
            for (c, &value) in row.iter().enumerate() {
                close(
                    pinv[(r, c)],
                    value,
                    1e-9,
                    &format!("A⁺_{}[{r}][{c}]", j + 1),
                );
            }
        }
        // Singular values are the square roots of AAᵀ's eigenvalues.
        let (tr, det) = (
            gram[0][0] + gram[1][1],
            gram[0][0] * gram[1][1] - gram[0][1] * gram[1][0],
        );
        let disc = (tr * tr / 4.0 - det).sqrt();
        let (l1, l2) = (tr / 2.0 + disc, tr / 2.0 - disc);
        let sv = &node.system().singular_values;
        assert_eq!(sv.len(), 2);
        close(sv[0], l1.sqrt(), 1e-12, "σ₁");
        close(sv[1], l2.sqrt(), 1e-12, "σ₂");
        let cond = (l1 / l2).sqrt();
        close(
            node.system().condition_number / cond,
            1.0,
            1e-9,
            "condition number",
        );
    }
}

#[test]
fn strain_limit_curvature_per_node() {
    // Planar manipulator: a core's strain is κ·ℓx in the bending plane, ℓx = σ_k·r_kj·sin θ_j,
    // so the limit is reached at κ = 0.015 / max_k |ℓx_k|.
    for (j, node) in reference().nodes().iter().enumerate() {
        let t = table_ii_theta_deg(j).to_radians();
        let reach = table_ii_r(0, j).max(table_ii_r(1, j)) * t.sin();
        close(
            node.max_curvature_per_mm(),
            STRAIN_LIMIT / reach,
            1e-12,
            "κ at the strain limit",
        );
    }
}

/// A hand-made section with different moduli everywhere: a polymer tube (E 2 GPa) with
/// three unequal lumens, a steel rod (E 200 GPa) in one, and two fibers (E 70 GPa) smaller
/// than their lumens, one off its lumen's centre. Node n1 uses design lever arms.
const HAND_MADE: &str = "
name: hand-made
sensor_length_mm: 20
optics:
  strain_response: { kind: strain_coefficient, strain_coefficient: 0.8 }
  temperature_coefficient_per_k: 0
  temperature_compensation: none
cross_section:
  elements:
    - { kind: solid, id: tube, diameter_mm: 1.0, center: { x_mm: 0, z_mm: 0 }, youngs_modulus_gpa: 2 }
    - { kind: hole, id: lumen-a, diameter_mm: 0.3, center: { x_mm: 0.2, z_mm: 0.1 }, host: tube }
    - { kind: hole, id: lumen-b, diameter_mm: 0.2, center: { x_mm: -0.25, z_mm: 0.05 }, host: tube }
    - { kind: hole, id: lumen-c, diameter_mm: 0.25, center: { x_mm: 0, z_mm: -0.25 }, host: tube }
    - { kind: solid, id: rod, diameter_mm: 0.2, center: { x_mm: 0, z_mm: -0.25 }, youngs_modulus_gpa: 200, host: lumen-c }
    - { kind: core, id: core-a, diameter_mm: 0.125, center: { x_mm: 0.22, z_mm: 0.12 }, youngs_modulus_gpa: 70, host: lumen-a }
    - { kind: core, id: core-b, diameter_mm: 0.125, center: { x_mm: -0.25, z_mm: 0.05 }, youngs_modulus_gpa: 70, host: lumen-b }
fibers:
  - { id: fa, core: core-a, gratings: [{ node: n1, reference_wavelength_nm: 1550, length_mm: 2 }] }
  - { id: fb, core: core-b, gratings: [{ node: n1, reference_wavelength_nm: 1555, length_mm: 2 }] }
nodes:
  - id: n1
    arc_position_mm: 5
    lever_arms: { kind: cross_section }
    compensation: { friction: { kind: none }, twist_offset_deg: 0 }
manipulator: { kind: spatial, flexible_length_mm: 20, channel_offset_mm: 0.5, channel_direction_deg: 0, mount: bonded }
";

#[test]
fn design_lever_arms_are_core_centre_minus_modulus_weighted_centroid() {
    // (E, D, x, z, sign) per element; a hole removes its host's (the tube's) modulus.
    let elements: [(f64, f64, f64, f64, f64); 7] = [
        (2.0, 1.0, 0.0, 0.0, 1.0),
        (2.0, 0.3, 0.2, 0.1, -1.0),
        (2.0, 0.2, -0.25, 0.05, -1.0),
        (2.0, 0.25, 0.0, -0.25, -1.0),
        (200.0, 0.2, 0.0, -0.25, 1.0),
        (70.0, 0.125, 0.22, 0.12, 1.0),
        (70.0, 0.125, -0.25, 0.05, 1.0),
    ];
    // c = Σ s·E·A·p / Σ s·E·A with A = πD²/4.
    let (mut ea, mut eax, mut eaz) = (0.0, 0.0, 0.0);
    for &(e, d, x, z, sign) in &elements {
        let w = sign * e * PI * d * d / 4.0;
        ea += w;
        eax += w * x;
        eaz += w * z;
    }
    let (xc, zc) = (eax / ea, eaz / ea);

    let s = load(HAND_MADE).sensor;
    let c = s.section().properties.centroid;
    close(c.x, xc, 1e-12, "x_c");
    close(c.y, zc, 1e-12, "z_c");
    close(
        s.section().properties.axial_stiffness_n,
        1000.0 * ea,
        1e-9,
        "Σ E·A in N",
    );

    let node = &s.nodes()[0];
    let cores = [(0.22, 0.12), (-0.25, 0.05)];
    for (k, &(x, z)) in cores.iter().enumerate() {
        let (lx, lz) = (x - xc, z - zc);
        let arm = node.cores()[k].lever_arm();
        close(arm.x, lx, 1e-12, "ℓx");
        close(arm.y, lz, 1e-12, "ℓz");
        close(node.matrix()[(k, 0)], -0.8 * lz, 1e-12, "−K_ε·ℓz");
        close(node.matrix()[(k, 1)], 0.8 * lx, 1e-12, "K_ε·ℓx");
    }
    assert_eq!(node.matrix().shape(), (2, 2), "no temperature column");
    // Spatial manipulator: the limit is reached in the worst direction, ε/max|ℓ|.
    let reach = cores
        .iter()
        .map(|&(x, z)| (x - xc).hypot(z - zc))
        .fold(0.0, f64::max);
    close(
        node.max_curvature_per_mm(),
        STRAIN_LIMIT / reach,
        1e-12,
        "κ at the strain limit",
    );

    // Bending stiffness tensor by the parallel-axis theorem, I = πD⁴/64 about every axis.
    let (mut about_x, mut about_z, mut product) = (0.0, 0.0, 0.0);
    for &(e, d, x, z, sign) in &elements {
        let (i, a) = (PI * d.powi(4) / 64.0, PI * d * d / 4.0);
        let w = 1000.0 * sign * e;
        about_x += w * (i + a * (z - zc).powi(2));
        about_z += w * (i + a * (x - xc).powi(2));
        product += w * a * (x - xc) * (z - zc);
    }
    let b = s.section().properties.bending;
    close(b.about_x, about_x, 1e-10, "EI about x");
    close(b.about_z, about_z, 1e-10, "EI about z");
    close(b.product, product, 1e-10, "EI product");
    assert!(
        product.abs() > 1e-3,
        "the section is asymmetric, so the product term is not 0"
    );
}

#[test]
fn two_core_rod_fixture_matches_its_hand_derivation() {
    // tests/fixtures/valid/two-core-rod.yaml: one modulus throughout, so the centroid is
    // area-weighted: each lumen loses (0.2² − 0.125²) = 0.024375 (in units of π/4·mm²) of a
    // total 1 − 2·0.024375 = 0.95125, so x_c = z_c = −0.024375·0.3/0.95125.
    let s = load(include_str!("fixtures/valid/two-core-rod.yaml")).sensor;
    let c = -0.024375 * 0.3 / 0.95125;
    close(s.section().properties.centroid.x, c, 1e-14, "x_c");
    close(s.section().properties.centroid.y, c, 1e-14, "z_c");
    // ℓ₁ = (0.3 − c, −c), ℓ₂ = (−c, 0.3 − c): A = K·[[c, 0.3 − c], [c − 0.3, −c]].
    let a = s.nodes()[0].matrix();
    close(a[(0, 0)], 0.78 * c, 1e-14, "A[0][0]");
    close(a[(0, 1)], 0.78 * (0.3 - c), 1e-14, "A[0][1]");
    close(a[(1, 0)], -0.78 * (0.3 - c), 1e-14, "A[1][0]");
    close(a[(1, 1)], -0.78 * c, 1e-14, "A[1][1]");
    // Planar: κ_lim = 0.015 / max|ℓx| = 0.015 / (0.3 − c).
    close(
        s.nodes()[0].max_curvature_per_mm(),
        0.015 / (0.3 - c),
        1e-14,
        "κ_lim",
    );
}

#[test]
fn ill_conditioned_fixture_has_the_condition_number_of_its_header() {
    // Orthogonal columns K·0.0001·(−1, −1) and K·0.101·(1, −1): cond = 0.101/0.0001.
    let v = load(include_str!("fixtures/warnings/ill-conditioned.yaml"));
    let cond = v.sensor.nodes()[0].system().condition_number;
    close(cond / (0.101 / 0.0001), 1.0, 1e-9, "condition number");
    assert!(cond > bragg_model::math::ILL_CONDITIONED);
    assert_eq!(v.warnings.len(), 1);
    assert!(
        v.warnings[0].message.contains(&format!("{cond:.4e}")),
        "{}",
        v.warnings[0]
    );
    // The second node (design lever arms, symmetric about the diagonal) is well conditioned.
    assert!(v.sensor.nodes()[1].system().condition_number < 2.0);
}
