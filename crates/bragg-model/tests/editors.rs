//! The editors of a validated sensor apply the validator's rules: an edit gives exactly
//! the sensor that validating the same change made in the description gives, and is
//! refused exactly when that description is (with errors the description gets too).
//! The expected sensor comes from the description route, a second way to the model.

use bragg_desc as desc;
use bragg_model::math::Vec2;
use bragg_model::{FrictionGains, LeverArmForm, Sensor};
use proptest::prelude::*;

const SENSORS: [&str; 7] = [
    include_str!("../../../sensors/reference-cdm.yaml"),
    include_str!("../../../sensors/reference-cdm-design.yaml"),
    include_str!("../../../sensors/two-fiber-five-node.yaml"),
    include_str!("../../../sensors/three-fiber-120.yaml"),
    include_str!("../../../sensors/needle-three-fiber.yaml"),
    include_str!("../../../sensors/mcf-4core-catheter.yaml"),
    include_str!("../../../sensors/mcf-7core-helical.yaml"),
];

fn description(i: usize) -> desc::SensorDescription {
    desc::parse_located(SENSORS[i].as_bytes())
        .expect("a shipped sensor parses")
        .description
}

fn sensor(i: usize) -> Sensor {
    bragg_model::load(SENSORS[i].as_bytes())
        .expect("a shipped sensor is valid")
        .sensor
}

/// The description route: validate `d`, keeping the errors' (path, message).
fn validated(d: &desc::SensorDescription) -> Result<Sensor, Vec<(String, String)>> {
    bragg_model::validate(d)
        .map(|v| v.sensor)
        .map_err(|e| errors(&e))
}

fn errors(items: &[bragg_model::Diagnostic]) -> Vec<(String, String)> {
    items
        .iter()
        .filter(|d| d.is_error())
        .map(|d| (d.path.clone(), d.message.clone()))
        .collect()
}

/// The two routes agree: the same sensor, or both refused with every error of the edit
/// also an error of the description.
fn agree(
    edited: Result<Sensor, bragg_model::Diagnostics>,
    expected: Result<Sensor, Vec<(String, String)>>,
) -> Result<(), TestCaseError> {
    match (edited, expected) {
        (Ok(a), Ok(b)) => prop_assert!(a == b, "the edit and the description differ"),
        (Err(a), Err(b)) => {
            let a = errors(&a);
            prop_assert!(!a.is_empty());
            for e in &a {
                prop_assert!(
                    b.contains(e),
                    "edit error {e:?} not among the description's {b:?}"
                );
            }
        }
        (Ok(_), Err(b)) => {
            prop_assert!(false, "the edit passed, the description is refused: {b:?}")
        }
        (Err(a), Ok(_)) => prop_assert!(
            false,
            "the edit was refused, the description is valid: {:?}",
            errors(&a)
        ),
    }
    Ok(())
}

/// The description edit that gives node `node` of `s` the Cartesian lever arms `arms`
/// (one per core, in the node's core order).
fn set_cartesian(d: &mut desc::SensorDescription, s: &Sensor, node: usize, arms: &[Vec2]) {
    d.nodes[node].lever_arms = desc::LeverArms::Cartesian {
        cores: s.nodes()[node]
            .cores()
            .iter()
            .zip(arms)
            .map(|(c, a)| desc::CartesianArm {
                fiber: s.fibers()[c.fiber()].id().to_owned(),
                lever_x_mm: a.x,
                lever_z_mm: a.y,
            })
            .collect(),
    };
}

/// Values an edit may set: ordinary, zero, negative, tiny, huge, non-finite.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -0.5f64..0.5,
        1 => prop_oneof![Just(0.0), Just(-1.0), Just(1.0), Just(1e-300), Just(1e300),
                         Just(-1e300), Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ]
}

fn gain() -> impl Strategy<Value = f64> {
    prop_oneof![3 => 0.2f64..3.0, 1 => value()]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn lever_arms_edit_as_the_description_does(
        i in 0..SENSORS.len(),
        node in 0usize..8,
        arms in prop::collection::vec((value(), value()), 0..9),
        scale in prop_oneof![Just(None), (0.5f64..2.0).prop_map(Some)],
    ) {
        let s = sensor(i);
        let Some(n) = s.nodes().get(node) else {
            prop_assert!(s.with_lever_arms(node, &[], LeverArmForm::Cartesian).is_err());
            return Ok(());
        };
        // Either the node's own arms scaled (mostly valid) or arbitrary ones (any count).
        let arms: Vec<Vec2> = match scale {
            Some(f) => n.cores().iter().map(|c| c.lever_arm() * f).collect(),
            None => arms.iter().map(|&(x, z)| Vec2::new(x, z)).collect(),
        };
        let mut d = description(i);
        if arms.len() != n.cores().len() {
            // Not expressible as a description edit: refused.
            prop_assert!(s.with_lever_arms(node, &arms, LeverArmForm::Cartesian).is_err());
            return Ok(());
        }
        set_cartesian(&mut d, &s, node, &arms);
        agree(s.clone().with_lever_arms(node, &arms, LeverArmForm::Cartesian), validated(&d))?;
    }

    #[test]
    fn friction_twist_and_offset_edit_as_the_description_does(
        i in 0..SENSORS.len(),
        node in 0usize..6,
        positive in gain(),
        negative in gain(),
        twist_deg in prop_oneof![3 => -180.0f64..180.0, 1 => value()],
        offset in prop_oneof![3 => 0.0f64..3.0, 1 => value()],
    ) {
        let s = sensor(i);
        if node >= s.nodes().len() {
            let gains = FrictionGains { positive, negative };
            prop_assert!(s.clone().with_friction(node, gains).is_err());
            prop_assert!(s.with_twist_offset_rad(node, 0.0).is_err());
            return Ok(());
        }
        let mut d = description(i);
        d.nodes[node].compensation.friction = desc::Friction::PerSign { positive, negative };
        agree(s.clone().with_friction(node, FrictionGains { positive, negative }), validated(&d))?;

        let mut d = description(i);
        d.nodes[node].compensation.twist_offset_deg = twist_deg;
        agree(s.clone().with_twist_offset_rad(node, twist_deg.to_radians()), validated(&d))?;

        let mut d = description(i);
        match &mut d.manipulator {
            desc::Manipulator::Planar { channel_offset_mm, .. }
            | desc::Manipulator::Spatial { channel_offset_mm, .. } => *channel_offset_mm = offset,
        }
        agree(s.with_channel_offset_mm(offset), validated(&d))?;
    }
}

#[test]
fn refusals_name_the_field_and_the_rule() {
    let s = sensor(0);
    let first = |r: Result<Sensor, bragg_model::Diagnostics>| {
        let d = r.expect_err("refused");
        let e = d.errors().next().expect("an error").clone();
        (e.path, e.message)
    };
    let (path, message) = first(s.clone().with_friction(
        1,
        FrictionGains {
            positive: 0.0,
            negative: 1.0,
        },
    ));
    assert_eq!(path, "nodes[1].compensation.friction.positive");
    assert!(message.contains("greater than zero, got 0"), "{message}");
    let (path, _) = first(s.clone().with_twist_offset_rad(0, f64::NAN));
    assert_eq!(path, "nodes[0].compensation.twist_offset_deg");
    let (path, message) = first(s.clone().with_friction(
        3,
        FrictionGains {
            positive: 1.0,
            negative: 1.0,
        },
    ));
    assert_eq!(path, "nodes");
    assert!(message.contains("no nodes[3]"), "{message}");
    // Two parallel lever arms: curvature and direction cannot both be read.
    let cores = s.nodes()[0].cores().len();
    let parallel = vec![Vec2::new(0.1, 0.0); cores];
    let (path, message) = first(
        s.clone()
            .with_lever_arms(0, &parallel, LeverArmForm::Cartesian),
    );
    assert_eq!(path, "nodes[0].lever_arms");
    assert!(message.contains("bending rank"), "{message}");
    let (_, message) = first(
        s.clone()
            .with_lever_arms(0, &parallel[1..], LeverArmForm::Cartesian),
    );
    assert!(message.contains("lever arms"), "{message}");
    let own: Vec<Vec2> = s.nodes()[0].cores().iter().map(|c| c.lever_arm()).collect();
    let (_, message) = first(
        s.clone()
            .with_lever_arms(0, &own, LeverArmForm::CrossSection),
    );
    assert!(message.contains("cross-section"), "{message}");
    let (path, _) = first(s.clone().with_channel_offset_mm(-1.0));
    assert_eq!(path, "manipulator.channel_offset_mm");
    // An edit that changes nothing gives the same sensor.
    assert_eq!(
        s.clone()
            .with_lever_arms(0, &own, LeverArmForm::Polar)
            .map(|e| e.nodes()[0].cores().to_vec()),
        Ok(s.nodes()[0].cores().to_vec())
    );
}

/// A lever arm so large that the node matrix cannot be analysed (found by the property
/// above): both routes refuse it, with the same error at the node's lever arms.
#[test]
fn an_overflowing_lever_arm_is_refused_by_both_routes_with_an_error() {
    let s = sensor(0);
    let n = &s.nodes()[0];
    let arms = [Vec2::new(-0.2236873564088556, 0.0), Vec2::new(1e300, 0.0)];
    assert_eq!(n.cores().len(), arms.len());
    let mut d = description(0);
    set_cartesian(&mut d, &s, 0, &arms);
    let described = validated(&d).expect_err("the description is refused");
    assert!(
        described
            .iter()
            .any(|(path, message)| path == "nodes[0].lever_arms"
                && message.contains("could not be analysed")),
        "{described:?}"
    );
    let edited = errors(
        &s.clone()
            .with_lever_arms(0, &arms, LeverArmForm::Cartesian)
            .expect_err("the edit is refused"),
    );
    assert!(!edited.is_empty());
    for e in &edited {
        assert!(described.contains(e), "{e:?} not in {described:?}");
    }
}
