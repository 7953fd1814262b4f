//! Cross-section mechanics of a composite beam of circular elements.
//!
//! Under pure bending the axial stress is σ = E·(strain), and force balance (eq. 1,
//! Σ∫σ dA = 0) puts the neutral axis through the modulus-weighted centroid
//! c = Σ Eᵢ Aᵢ pᵢ / Σ Eᵢ Aᵢ. A hole counts with its host's modulus and a negative area.
//! Eq. (2) of the paper is this formula written out for the reference section; the
//! general form is what the model uses (see `tests/` for the comparison, deviation D1).

use crate::math::Vec2;
use std::f64::consts::PI;

/// What an element contributes to the section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementRole {
    /// Solid material.
    Solid,
    /// Material removed from the host.
    Hole,
    /// A fiber: solid material whose centre is an optical core.
    Core,
}

/// A validated circular element.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionElement {
    /// Element id from the description.
    pub id: String,
    /// Solid, hole or core.
    pub role: ElementRole,
    /// Centre in the section frame, mm.
    pub center: Vec2,
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// Young's modulus of the element's own material, N/mm² (for a hole: the host's).
    pub modulus_n_per_mm2: f64,
    /// Index of the host element, if any.
    pub host: Option<usize>,
}

impl SectionElement {
    /// Area in mm².
    pub fn area_mm2(&self) -> f64 {
        PI * self.diameter_mm * self.diameter_mm / 4.0
    }

    /// Second moment of area about any axis through the element's centre, mm⁴.
    pub fn second_moment_mm4(&self) -> f64 {
        PI * self.diameter_mm.powi(4) / 64.0
    }

    /// +1 for material, −1 for a hole.
    pub fn sign(&self) -> f64 {
        match self.role {
            ElementRole::Hole => -1.0,
            ElementRole::Solid | ElementRole::Core => 1.0,
        }
    }
}

/// Bending stiffness tensor about the neutral axis, N·mm².
///
/// `about_z` resists curvature that strains the section along x (the reference sensor's
/// in-plane bending, φ = 0); `about_x` resists curvature that strains it along z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendingStiffness {
    /// Σ E (I + A (z − z_c)²).
    pub about_x: f64,
    /// Σ E (I + A (x − x_c)²).
    pub about_z: f64,
    /// Σ E A (x − x_c)(z − z_c).
    pub product: f64,
}

impl BendingStiffness {
    /// The stiffness for bending direction φ (rad, the convention of eq. 8: strain of a
    /// point at lever arm ℓ is κ·(ℓx cos φ − ℓz sin φ)).
    pub fn in_direction(&self, phi: f64) -> f64 {
        let (ux, uz) = (phi.cos(), -phi.sin());
        ux * ux * self.about_z + uz * uz * self.about_x + 2.0 * ux * uz * self.product
    }
}

/// Derived properties of a cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionProperties {
    /// Axial stiffness Σ E A, N.
    pub axial_stiffness_n: f64,
    /// Modulus-weighted centroid: the neutral axis under pure bending, mm.
    pub centroid: Vec2,
    /// Bending stiffness about the neutral axis.
    pub bending: BendingStiffness,
}

/// Properties of a set of elements; `None` if the net axial stiffness is not positive
/// (then there is no neutral axis).
pub fn properties(elements: &[SectionElement]) -> Option<SectionProperties> {
    let mut ea = 0.0;
    let mut first = Vec2::zeros();
    for e in elements {
        let w = e.sign() * e.modulus_n_per_mm2 * e.area_mm2();
        ea += w;
        first += w * e.center;
    }
    if !crate::math::is_positive(ea) {
        return None;
    }
    let centroid = first / ea;
    let mut bending = BendingStiffness {
        about_x: 0.0,
        about_z: 0.0,
        product: 0.0,
    };
    for e in elements {
        let ew = e.sign() * e.modulus_n_per_mm2;
        let (i, a) = (e.second_moment_mm4(), e.area_mm2());
        let d = e.center - centroid;
        bending.about_x += ew * (i + a * d.y * d.y);
        bending.about_z += ew * (i + a * d.x * d.x);
        bending.product += ew * a * d.x * d.y;
    }
    Some(SectionProperties {
        axial_stiffness_n: ea,
        centroid,
        bending,
    })
}

/// Is circle (c, d) inside circle (C, D), touching allowed?
pub fn contains(host_center: Vec2, host_diameter: f64, center: Vec2, diameter: f64) -> bool {
    (center - host_center).norm() + diameter / 2.0
        <= host_diameter / 2.0 + crate::math::GEOMETRY_TOLERANCE_MM
}

/// Do two circles overlap (touching allowed)?
pub fn overlap(c1: Vec2, d1: f64, c2: Vec2, d2: f64) -> bool {
    (c1 - c2).norm() < (d1 + d2) / 2.0 - crate::math::GEOMETRY_TOLERANCE_MM
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(role: ElementRole, x: f64, z: f64, d: f64, e: f64) -> SectionElement {
        SectionElement {
            id: String::new(),
            role,
            center: Vec2::new(x, z),
            diameter_mm: d,
            modulus_n_per_mm2: e,
            host: None,
        }
    }

    #[test]
    fn single_solid_has_its_centre_and_textbook_stiffness() {
        let e = [circle(ElementRole::Solid, 0.3, -0.2, 2.0, 10.0)];
        let p = properties(&e).expect("positive stiffness");
        assert!((p.centroid - Vec2::new(0.3, -0.2)).norm() < 1e-15);
        // EI = E π d⁴/64 = 10 π 16 / 64.
        let expected = 10.0 * PI * 16.0 / 64.0;
        assert!((p.bending.about_x - expected).abs() < 1e-12);
        assert!((p.bending.about_z - expected).abs() < 1e-12);
        assert!(p.bending.product.abs() < 1e-15);
    }

    #[test]
    fn annulus_matches_closed_form() {
        // A tube of OD 2, ID 1 as a solid with a concentric hole: EI = E π (D⁴ − d⁴)/64.
        let e = [
            circle(ElementRole::Solid, 0.0, 0.0, 2.0, 7.0),
            circle(ElementRole::Hole, 0.0, 0.0, 1.0, 7.0),
        ];
        let p = properties(&e).expect("positive stiffness");
        assert!((p.bending.about_z - 7.0 * PI * 15.0 / 64.0).abs() < 1e-12);
        assert!((p.axial_stiffness_n - 7.0 * PI * 3.0 / 4.0).abs() < 1e-12);
    }

    #[test]
    fn eccentric_hole_shifts_centroid_away() {
        // Disc of diameter 2 at origin with a hole of diameter 1 at x = 0.5:
        // x_c = −(A_h·0.5)/(A_d − A_h) = −(0.25·0.5)/(1 − 0.25) = −1/6.
        let e = [
            circle(ElementRole::Solid, 0.0, 0.0, 2.0, 1.0),
            circle(ElementRole::Hole, 0.5, 0.0, 1.0, 1.0),
        ];
        let p = properties(&e).expect("positive stiffness");
        assert!((p.centroid.x + 1.0 / 6.0).abs() < 1e-15);
        // Parallel axis, factoring π/4: I_z = π/4·[(1 + 4c²) − (1/16 + (0.5 + c)²)], c = 1/6.
        let c: f64 = 1.0 / 6.0;
        let expected = PI / 4.0 * ((1.0 + 4.0 * c * c) - (1.0 / 16.0 + (0.5 + c).powi(2)));
        assert!((p.bending.about_z - expected).abs() < 1e-14);
    }

    #[test]
    fn stiffness_in_direction_interpolates_the_tensor() {
        let b = BendingStiffness {
            about_x: 2.0,
            about_z: 5.0,
            product: 0.0,
        };
        assert!((b.in_direction(0.0) - 5.0).abs() < 1e-15);
        assert!((b.in_direction(PI / 2.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn no_neutral_axis_without_material() {
        let e = [circle(ElementRole::Hole, 0.0, 0.0, 1.0, 1.0)];
        assert!(properties(&e).is_none());
    }
}
