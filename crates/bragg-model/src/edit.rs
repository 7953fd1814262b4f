//! The editors of a validated [`Sensor`]: each changes one input of the model and re-runs
//! the validator's rules on everything that input feeds (a node's matrix, its solve
//! maps, strain and noise limits; for the channel offset every node, whose twist
//! estimate depends on it), through the same code the validator runs
//! ([`Validator::node`]). An edit that a description could not make valid is refused
//! with the diagnostics that description would get, at the same field paths; the
//! sensor it was called on is then dropped (clone it first to keep it).
//!
//! Warnings (which never refuse a sensor) are not returned: `bragg check` of the
//! written-back description reports them.

use bragg_desc::{Diagnostic, Diagnostics};

use crate::math::Vec2;
use crate::sensor::{FrictionGains, LeverArmForm, Node, Sensor};
use crate::validate::{NodeContext, NodeInput, Validator};

/// The inputs of a node that an edit replaces (`None`: keep the node's own).
#[derive(Default)]
struct NodeEdit {
    arms: Option<(Vec<Vec2>, LeverArmForm)>,
    friction: Option<FrictionGains>,
    twist_offset_rad: Option<f64>,
}

impl Sensor {
    /// The same sensor with the lever arms of node `node` replaced by `arms` (mm about
    /// the neutral axis, one per core with a grating there, in fiber order), given in
    /// `form` (kept for reports and write-back: [`LeverArmForm::Cartesian`] or
    /// [`LeverArmForm::Polar`]; cross-section arms come from the cross-section and cannot
    /// be set). The node's matrix, solve maps (per-core K_ε and K_T, temperature-reference
    /// cores, the twist column, reference gratings), strain limit and noise gain are
    /// rebuilt by the validator's rules; a node they refuse (non-finite arms, a zero
    /// polar radius, bending rank below 2, an unobservable spatial node, a twist that
    /// `reconstruction.twist: estimate` cannot estimate …) is an error.
    pub fn with_lever_arms(
        self,
        node: usize,
        arms: &[Vec2],
        form: LeverArmForm,
    ) -> Result<Sensor, Diagnostics> {
        let mut v = Validator::default();
        let Some(n) = self.node_at(&mut v, node) else {
            return Err(refused(v));
        };
        let path = format!("nodes[{node}].lever_arms");
        if form == LeverArmForm::CrossSection {
            v.error(
                path.as_str(),
                format!("the lever arms of node `{}` cannot be set in the cross-section form: those come from the cross-section", n.id),
                "give the arms as `cartesian` or `polar`",
            );
        }
        if arms.len() != n.cores.len() {
            v.error(
                format!("{path}.cores"),
                format!(
                    "node `{}` has {} cores with a grating, got {} lever arms",
                    n.id,
                    n.cores.len(),
                    arms.len()
                ),
                "list every core with a grating at this node, in fiber order",
            );
        }
        let zc = self.section.properties.centroid.y;
        for (i, a) in arms.iter().enumerate() {
            let p = format!("{path}.cores[{i}]");
            let x = v.finite(&format!("{p}.lever_x_mm"), "the lever arm", a.x);
            let z = v.finite(&format!("{p}.lever_z_mm"), "the lever arm", a.y);
            if let (Some(x), Some(z), LeverArmForm::Polar) = (x, z, form) {
                v.positive(&format!("{p}.radius_mm"), "the radius", x.hypot(z - zc));
            }
        }
        if v.has_errors() {
            return Err(refused(v));
        }
        let edit = NodeEdit {
            arms: Some((arms.to_vec(), form)),
            ..NodeEdit::default()
        };
        self.edit_nodes(v, &[(node, edit)])
    }

    /// The same sensor with the friction gains of node `node` replaced (eq. 12): both
    /// finite and greater than zero, as in a description.
    pub fn with_friction(self, node: usize, gains: FrictionGains) -> Result<Sensor, Diagnostics> {
        let mut v = Validator::default();
        if self.node_at(&mut v, node).is_none() {
            return Err(refused(v));
        }
        let base = format!("nodes[{node}].compensation.friction");
        let p = v.gain(&format!("{base}.positive"), gains.positive);
        let q = v.gain(&format!("{base}.negative"), gains.negative);
        if p.is_none() || q.is_none() {
            return Err(refused(v));
        }
        let edit = NodeEdit {
            friction: Some(gains),
            ..NodeEdit::default()
        };
        self.edit_nodes(v, &[(node, edit)])
    }

    /// The same sensor with every node's friction gains replaced by `gains` (see
    /// [`Sensor::with_friction`]).
    pub fn with_friction_everywhere(self, gains: FrictionGains) -> Result<Sensor, Diagnostics> {
        (0..self.nodes.len()).try_fold(self, |s, j| s.with_friction(j, gains))
    }

    /// The same sensor with the twist offset φ_t of node `node` replaced (eq. 13, rad): a
    /// finite angle, as in a description (where it is given in degrees).
    pub fn with_twist_offset_rad(
        self,
        node: usize,
        offset_rad: f64,
    ) -> Result<Sensor, Diagnostics> {
        let mut v = Validator::default();
        if self.node_at(&mut v, node).is_none() {
            return Err(refused(v));
        }
        let path = format!("nodes[{node}].compensation.twist_offset_deg");
        if v.finite(&path, "the twist offset", offset_rad.to_degrees())
            .is_none()
        {
            return Err(refused(v));
        }
        let edit = NodeEdit {
            twist_offset_rad: Some(offset_rad),
            ..NodeEdit::default()
        };
        self.edit_nodes(v, &[(node, edit)])
    }

    /// The same sensor with the channel offset d replaced (mm): finite, ≥ 0, and smaller
    /// than the bend radius at the manipulator's stated largest curvature, as in a
    /// description. Every node is rebuilt: whether a node estimates the twist rate
    /// depends on the offset (only a fiber on the manipulator's axis can).
    pub fn with_channel_offset_mm(mut self, offset_mm: f64) -> Result<Sensor, Diagnostics> {
        let mut v = Validator::default();
        let Some(d) = v.channel_offset(offset_mm) else {
            return Err(refused(v));
        };
        if let Some(k) = self.manipulator.max_curvature_per_mm {
            v.offset_within_bend(d, k);
        }
        if v.has_errors() {
            return Err(refused(v));
        }
        self.manipulator.channel_offset_mm = d;
        let all: Vec<(usize, NodeEdit)> = (0..self.nodes.len())
            .map(|j| (j, NodeEdit::default()))
            .collect();
        self.edit_nodes(v, &all)
    }

    /// Node `j`, or an error that there is none.
    fn node_at(&self, v: &mut Validator, j: usize) -> Option<&Node> {
        let node = self.nodes.get(j);
        if node.is_none() {
            v.error(
                "nodes",
                format!(
                    "there is no nodes[{j}]: the sensor has {} nodes",
                    self.nodes.len()
                ),
                "",
            );
        }
        node
    }

    /// Rebuild the nodes `edits` names with their inputs replaced, by the validator's
    /// rules; refused with every problem found if any node is not valid.
    fn edit_nodes(
        mut self,
        mut v: Validator,
        edits: &[(usize, NodeEdit)],
    ) -> Result<Sensor, Diagnostics> {
        let fibers: Vec<_> = self.fibers.iter().cloned().map(Some).collect();
        let context = NodeContext {
            fibers: &fibers,
            reference_gratings: Some(&self.reference_gratings),
            optics: Some(&self.optics),
            centroid: Some(self.section.properties.centroid),
            manipulator: Some(&self.manipulator),
            reconstruction: Some(&self.reconstruction),
        };
        let mut rebuilt = Vec::with_capacity(edits.len());
        for (j, edit) in edits {
            let Some(n) = self.nodes.get(*j) else {
                continue;
            };
            let rows: Vec<(usize, f64, f64)> = n
                .cores
                .iter()
                .map(|c| (c.fiber, c.reference_wavelength_nm, c.grating_length_mm))
                .collect();
            let arms = edit.arms.clone().unwrap_or_else(|| {
                (
                    n.cores.iter().map(|c| c.lever_arm).collect(),
                    n.lever_arm_form,
                )
            });
            let (node, _) = v.node(
                &format!("nodes[{j}]"),
                NodeInput {
                    id: &n.id,
                    arc_position_mm: n.arc_position_mm,
                    arc_ok: true,
                    rows: &rows,
                    arms: Some(arms),
                    friction: Some(edit.friction.unwrap_or(n.friction)),
                    twist_offset_rad: Some(edit.twist_offset_rad.unwrap_or(n.twist_offset_rad)),
                },
                &context,
            );
            match node {
                Some(node) => rebuilt.push((*j, node)),
                // Every refusal of `Validator::node` is an error recorded; this keeps an
                // SVD that did not converge from passing silently too.
                None if !v.has_errors() => v.error(
                    format!("nodes[{j}].lever_arms"),
                    format!(
                        "the matrix of node `{}` could not be analysed: an entry is not finite",
                        n.id
                    ),
                    "",
                ),
                None => {}
            }
        }
        if v.has_errors() {
            return Err(refused(v));
        }
        for (j, node) in rebuilt {
            self.nodes[j] = node;
        }
        Ok(self)
    }
}

/// The validator's diagnostics of a refused edit, errors first (as [`crate::validate`]).
fn refused(v: Validator) -> Diagnostics {
    let mut items: Vec<Diagnostic> = v.diagnostics;
    items.sort_by_key(|d| std::cmp::Reverse(d.severity));
    Diagnostics::new(items, None)
}
