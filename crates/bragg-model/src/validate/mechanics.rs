//! Validation of `manipulator.mechanics` and of `reconstruction.interpolation: mechanics`.

use bragg_desc as desc;

use super::Validator;
use crate::mechanics::{
    ContactPrior, DistributedPrior, MAX_CONTACTS, MAX_DISTRIBUTED, MAX_STIFFNESS_PIECES, Mechanics,
    StiffnessPiece,
};
use crate::section::SectionProperties;
use crate::sensor::{Interpolation, Manipulator, ManipulatorKind, Reconstruction};

const PATH: &str = "manipulator.mechanics";

impl Validator {
    /// The mechanics section, checked against the validated manipulator (its length) and
    /// section (`from_section`); and the interpolation that needs it.
    pub(super) fn mechanics(
        &mut self,
        d: &desc::SensorDescription,
        manipulator: Option<&Manipulator>,
        section: Option<&SectionProperties>,
        reconstruction: Option<&Reconstruction>,
    ) -> Option<Option<Mechanics>> {
        let (described, planar) = match &d.manipulator {
            desc::Manipulator::Planar { mechanics, .. } => (mechanics.as_ref(), true),
            desc::Manipulator::Spatial { mechanics, .. } => (mechanics.as_ref(), false),
        };
        let wants = reconstruction.is_some_and(|r| r.interpolation == Interpolation::Mechanics);
        if wants && described.is_none() {
            self.error(
                "reconstruction.interpolation",
                "`mechanics` interpolation needs the manipulator's mechanics, and `manipulator.mechanics` is missing",
                "describe the stiffness, actuation and load priors under manipulator.mechanics, or choose not_a_knot",
            );
        }
        let Some(m) = described else {
            return Some(None);
        };
        if !planar {
            self.error(
                PATH,
                "the mechanics reconstruction is for planar manipulators only",
                "remove the section, or describe the manipulator as planar",
            );
            return None;
        }
        let length = manipulator.map(|m| {
            debug_assert_eq!(m.kind, ManipulatorKind::Planar);
            m.flexible_length_mm
        });
        let stiffness = self.stiffness(&m.stiffness, length, section);
        let offset = self.positive(
            &format!("{PATH}.actuation.cable_offset_mm"),
            "the cable offset",
            m.actuation.cable_offset_mm,
        );
        let decay = match m.actuation.friction {
            desc::CableFriction::None => Some(0.0),
            desc::CableFriction::Exponential { decay_per_mm } => {
                let path = format!("{PATH}.actuation.friction.decay_per_mm");
                let bound = length.map_or(f64::INFINITY, |l| 20.0 / l);
                if decay_per_mm >= 0.0 && decay_per_mm <= bound {
                    Some(decay_per_mm)
                } else {
                    self.error(
                        path,
                        format!("the friction decay must lie in [0, 20/L] 1/mm, got {decay_per_mm}"),
                        "the cable moment is m(s') = M·exp(−c(L − s')); c·L = 1 loses 63 % of it over the segment",
                    );
                    None
                }
            }
        };
        let tip = match m.loads.tip_force {
            None => Some(None),
            Some(p) => self
                .positive(
                    &format!("{PATH}.loads.tip_force.sigma_n"),
                    "the tip force's σ",
                    p.sigma_n,
                )
                .map(Some),
        };
        let contacts = self.contacts(&m.loads.point_contacts, length);
        let distributed = self.distributed(&m.loads.distributed, length);
        let noise = self.positive(
            &format!("{PATH}.measurement_noise_pm"),
            "the measurement noise",
            m.measurement_noise_pm,
        );
        let model_error = m.model_error_per_mm;
        let model_error = if model_error >= 0.0 && model_error.is_finite() {
            Some(model_error)
        } else {
            self.error(
                format!("{PATH}.model_error_per_mm"),
                format!("the model error must be a finite number ≥ 0, got {model_error}"),
                "it is the curvature the rod may miss at a node, in 1/mm (default 2e-4)",
            );
            None
        };
        Some(Some(Mechanics {
            stiffness: stiffness?,
            cable_offset_mm: offset?,
            cable_decay_per_mm: decay?,
            tip_force_sigma_n: tip?,
            point_contacts: contacts?,
            distributed: distributed?,
            measurement_noise_pm: noise?,
            model_error_per_mm: model_error?,
        }))
    }

    fn stiffness(
        &mut self,
        s: &desc::Stiffness,
        length: Option<f64>,
        section: Option<&SectionProperties>,
    ) -> Option<Vec<StiffnessPiece>> {
        let path = format!("{PATH}.stiffness");
        match s {
            desc::Stiffness::Uniform {
                bending_stiffness_n_mm2,
            } => self
                .positive(
                    &format!("{path}.bending_stiffness_n_mm2"),
                    "the bending stiffness",
                    *bending_stiffness_n_mm2,
                )
                .map(|ei| {
                    vec![StiffnessPiece {
                        from_mm: 0.0,
                        bending_stiffness_n_mm2: ei,
                    }]
                }),
            desc::Stiffness::FromSection => {
                let ei = section?.bending.in_direction(0.0);
                if ei > 0.0 && ei.is_finite() {
                    Some(vec![StiffnessPiece {
                        from_mm: 0.0,
                        bending_stiffness_n_mm2: ei,
                    }])
                } else {
                    self.error(
                        path,
                        format!("the cross-section's in-plane bending stiffness is {ei} N·mm²"),
                        "from_section needs a section that resists in-plane bending",
                    );
                    None
                }
            }
            desc::Stiffness::Piecewise { pieces } => {
                if pieces.is_empty() || pieces.len() > MAX_STIFFNESS_PIECES {
                    self.error(
                        format!("{path}.pieces"),
                        format!(
                            "{} stiffness pieces: 1 to {MAX_STIFFNESS_PIECES} are allowed",
                            pieces.len()
                        ),
                        "list each piece with its start `from_mm` and `bending_stiffness_n_mm2`",
                    );
                    return None;
                }
                let mut ok = true;
                for (i, p) in pieces.iter().enumerate() {
                    let here = format!("{path}.pieces[{i}]");
                    ok &= self
                        .positive(
                            &format!("{here}.bending_stiffness_n_mm2"),
                            "the bending stiffness",
                            p.bending_stiffness_n_mm2,
                        )
                        .is_some();
                    let from = p.from_mm;
                    let first = i == 0;
                    let after = first || from > pieces[i - 1].from_mm;
                    let inside = length.is_none_or(|l| from < l);
                    if first && from != 0.0 {
                        self.error(
                            format!("{here}.from_mm"),
                            format!("the first piece must start at 0 mm, got {from}"),
                            "s' runs from the proximal end of the flexible segment",
                        );
                        ok = false;
                    } else if !(from.is_finite() && from >= 0.0 && after && inside) {
                        self.error(
                            format!("{here}.from_mm"),
                            format!(
                                "piece starts must increase strictly inside [0, L), got {from}"
                            ),
                            "each piece runs from its from_mm to the next piece's",
                        );
                        ok = false;
                    }
                }
                ok.then(|| {
                    pieces
                        .iter()
                        .map(|p| StiffnessPiece {
                            from_mm: p.from_mm,
                            bending_stiffness_n_mm2: p.bending_stiffness_n_mm2,
                        })
                        .collect()
                })
            }
        }
    }

    /// [from, to] inside [0, L] (strictly increasing when `strict`).
    fn span(&mut self, here: &str, from: f64, to: f64, length: Option<f64>, strict: bool) -> bool {
        let l = length.unwrap_or(f64::INFINITY);
        let ordered = if strict { to > from } else { to >= from };
        if from >= 0.0 && ordered && to <= l {
            true
        } else {
            self.error(
                format!("{here}.to_mm"),
                format!(
                    "the span [{from}, {to}] mm must lie in [0, L = {l}] with to {} from",
                    if strict { ">" } else { "≥" }
                ),
                "arcs s' are measured from the proximal end of the flexible segment",
            );
            false
        }
    }

    fn contacts(
        &mut self,
        c: &[desc::ContactPrior],
        length: Option<f64>,
    ) -> Option<Vec<ContactPrior>> {
        let path = format!("{PATH}.loads.point_contacts");
        if c.len() > MAX_CONTACTS {
            self.error(
                path,
                format!(
                    "{} point contacts: at most {MAX_CONTACTS} are allowed",
                    c.len()
                ),
                "one contact's arc range may be as wide as the segment",
            );
            return None;
        }
        let mut ok = true;
        for (i, p) in c.iter().enumerate() {
            let here = format!("{path}[{i}]");
            ok &= self.span(&here, p.from_mm, p.to_mm, length, false);
            ok &= self
                .positive(
                    &format!("{here}.sigma_n"),
                    "the contact force's σ",
                    p.sigma_n,
                )
                .is_some();
        }
        ok.then(|| {
            c.iter()
                .map(|p| ContactPrior {
                    from_mm: p.from_mm,
                    to_mm: p.to_mm,
                    sigma_n: p.sigma_n,
                })
                .collect()
        })
    }

    fn distributed(
        &mut self,
        c: &[desc::DistributedPrior],
        length: Option<f64>,
    ) -> Option<Vec<DistributedPrior>> {
        let path = format!("{PATH}.loads.distributed");
        if c.len() > MAX_DISTRIBUTED {
            self.error(
                path,
                format!(
                    "{} distributed loads: at most {MAX_DISTRIBUTED} are allowed",
                    c.len()
                ),
                "one span may cover the whole segment",
            );
            return None;
        }
        let mut ok = true;
        for (i, p) in c.iter().enumerate() {
            let here = format!("{path}[{i}]");
            ok &= self.span(&here, p.from_mm, p.to_mm, length, true);
            ok &= self
                .positive(
                    &format!("{here}.sigma_n_per_mm"),
                    "the distributed load's σ",
                    p.sigma_n_per_mm,
                )
                .is_some();
        }
        ok.then(|| {
            c.iter()
                .map(|p| DistributedPrior {
                    from_mm: p.from_mm,
                    to_mm: p.to_mm,
                    sigma_n_per_mm: p.sigma_n_per_mm,
                })
                .collect()
        })
    }
}
