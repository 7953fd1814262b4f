//! Calibration write-back: a calibrated model's fitted values put into the description it
//! came from, and the check that the written description gives that model back.

use std::fmt;

use bragg_calibrate::{Calibration, Fitted, Kind};
use bragg_desc as desc;
use bragg_model::Sensor;

/// Why a calibration cannot be written back.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum WriteBackError {
    /// A calibrated node is not at its index in the description (or has another id).
    MissingNode {
        /// The node's id.
        id: String,
    },
}

impl fmt::Display for WriteBackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WriteBackError::MissingNode { id } => {
                write!(f, "node `{id}` is not in the description")
            }
        }
    }
}

impl std::error::Error for WriteBackError {}

/// Put the fitted values of `cal` (made from `sensor`, the validated form of `d`) into the
/// description: node geometry as polar lever arms, a node matrix as Cartesian lever arms,
/// gains as `per_sign` friction, twist as the twist offset. Nothing else changes.
pub fn write_back(
    d: &mut desc::SensorDescription,
    sensor: &Sensor,
    cal: &Calibration,
) -> Result<(), WriteBackError> {
    let fiber = |k: usize| sensor.fibers()[k].id().to_owned();
    for node in &cal.nodes {
        let target = d
            .nodes
            .get_mut(node.node)
            .filter(|n| n.id == node.id)
            .ok_or_else(|| WriteBackError::MissingNode {
                id: node.id.clone(),
            })?;
        match &node.fitted {
            Fitted::Geometry(g) => {
                target.lever_arms = desc::LeverArms::Polar {
                    cores: g
                        .arms
                        .iter()
                        .map(|a| desc::PolarArm {
                            fiber: fiber(a.fiber),
                            radius_mm: a.radius_mm,
                            angle_deg: a.angle_deg(),
                        })
                        .collect(),
                };
            }
            Fitted::Matrix(m) => {
                target.lever_arms = desc::LeverArms::Cartesian {
                    cores: sensor.nodes()[node.node]
                        .cores()
                        .iter()
                        .zip(&m.lever_arms)
                        .map(|(c, a)| desc::CartesianArm {
                            fiber: fiber(c.fiber()),
                            lever_x_mm: a.x,
                            lever_z_mm: a.y,
                        })
                        .collect(),
                };
            }
            Fitted::Gains(g) => {
                target.compensation.friction = desc::Friction::PerSign {
                    positive: g.gains.positive,
                    negative: g.gains.negative,
                };
            }
            Fitted::Twist(t) => {
                target.compensation.twist_offset_deg = t.offset_rad.to_degrees();
            }
        }
    }
    Ok(())
}

/// What a calibration of `kind` fits, in words (for reports and provenance notes).
pub fn what(kind: Kind) -> &'static str {
    match kind {
        Kind::Geometry => "node geometry r, α (eq. 21)",
        Kind::Matrix => "node matrix bending columns (Cartesian lever arms)",
        Kind::Gains => "friction gains C_p, C_n (eq. 22)",
        Kind::Twist => "twist offsets",
    }
}

/// Does `written` (the written description, validated again) give the calibrated model
/// `expected` — node matrices to 1e-12 of their norm, gains and twists to 1e-12? Returns
/// the first node that differs.
pub fn first_differing_node<'a>(written: &'a Sensor, expected: &Sensor) -> Option<&'a str> {
    written
        .nodes()
        .iter()
        .zip(expected.nodes())
        .find(|(a, b)| {
            let scale = b.system().matrix.norm().max(1.0);
            let same = (a.system().matrix.clone() - &b.system().matrix).norm() <= 1e-12 * scale
                && (a.friction().positive - b.friction().positive).abs() <= 1e-12
                && (a.friction().negative - b.friction().negative).abs() <= 1e-12
                && (a.twist_offset_rad() - b.twist_offset_rad()).abs() <= 1e-12;
            !same
        })
        .map(|(a, _)| a.id())
        .or_else(|| {
            (written.nodes().len() != expected.nodes().len())
                .then(|| written.nodes().first().map_or("?", |n| n.id()))
        })
}
