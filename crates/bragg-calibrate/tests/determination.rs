//! A calibration refuses to be written as calibrated when the jig determined nothing, or
//! when its groove signs look flipped (unless that is allowed).

mod common;

use bragg_calibrate::{Allow, Groove, Refusal, gains, geometry};
use common::*;

/// Straight grooves carry no information on the lever arms (Λ = K ℓ·κ… with κ = 0): the
/// geometry fit determines nothing at any node, rank 0 of 4, and is refused — also when
/// sign flips are allowed, which is another matter.
#[test]
fn geometry_from_straight_grooves_only_is_refused() {
    let start = sensor(DESIGN, |_| {});
    let zc = start.section().properties.centroid.y;
    let straight: Vec<Groove> = (0..5)
        .map(|k| Groove::new(0.0, ARC_MM).with_direction(f64::from(k) * 30.0))
        .collect();
    let rows = wavelength_rows(&start, &table_ii_arms(zc), &straight, &alone(0.0), 0.0, 0);
    let cal = geometry(&start, &jig(&start, rows), None).expect("the fit runs");
    let refusals = cal.refusals();
    assert_eq!(refusals.len(), start.nodes().len(), "{refusals:?}");
    for (r, node) in refusals.iter().zip(start.nodes()) {
        assert_eq!(
            *r,
            Refusal::NothingDetermined {
                node: node.id().to_owned(),
                rank: 0,
                parameters: 4
            }
        );
        assert!(!r.can_be_allowed());
        assert!(r.to_string().contains("rank 0 of 4"), "{r}");
    }
    assert!(cal.determination(Allow::default()).is_err());
    assert!(cal.determination(Allow { sign_flip: true }).is_err());
}

/// The paper's in-plane jig fixes 2 of the 4 parameters per node: reported, not refused.
#[test]
fn geometry_from_in_plane_grooves_is_partial_and_written() {
    let start = sensor(DESIGN, |_| {});
    let zc = start.section().properties.centroid.y;
    let rows = wavelength_rows(
        &start,
        &table_ii_arms(zc),
        &fit_grooves(0.0),
        &alone(0.0),
        0.0,
        0,
    );
    let cal = geometry(&start, &jig(&start, rows), None).expect("calibrates");
    assert_eq!(cal.refusals(), vec![]);
    assert_eq!(cal.determination(Allow::default()), Ok(()));
}

/// Gains from a jig whose `groove_deg` signs are all flipped: the gratings read every
/// groove with the other sign, at every node (18 of 18 curved grooves) — refused unless
/// allowed. The same jig with its true signs is accepted.
#[test]
fn gains_from_a_sign_flipped_jig_are_refused_unless_allowed() {
    let start = sensor(DESIGN, |_| {});
    let zc = start.section().properties.centroid.y;
    let rows = wavelength_rows(
        &start,
        &design_arms(zc),
        &fit_grooves(0.0),
        &in_manipulator(TABLE_III.to_vec()),
        0.0,
        0,
    );
    let good = gains(&start, &jig(&start, rows.clone()), None).expect("calibrates");
    assert_eq!(good.determination(Allow::default()), Ok(()));

    let flipped: Vec<(Groove, Vec<f64>)> = rows
        .into_iter()
        .map(|(g, row)| (Groove::new(-g.groove_deg, g.arc_length_mm), row))
        .collect();
    let cal = gains(&start, &jig(&start, flipped), None).expect("the fit runs");
    let refusals = cal.refusals();
    assert_eq!(refusals.len(), start.nodes().len(), "{refusals:?}");
    for (r, node) in refusals.iter().zip(start.nodes()) {
        assert_eq!(
            *r,
            Refusal::SignFlipped {
                node: node.id().to_owned(),
                mismatched: 18,
                grooves: 18
            }
        );
        assert!(r.can_be_allowed());
    }
    let refused = cal
        .determination(Allow::default())
        .expect_err("refused by default");
    assert_eq!(refused.0.len(), 3);
    assert_eq!(cal.determination(Allow { sign_flip: true }), Ok(()));
}
