//! Whether a calibration determined what it would write: the decision to refuse a result.
//!
//! A fit always returns numbers, but not every set of numbers was measured. Two cases are
//! refused before anything is written as "calibrated":
//!
//! - [`Refusal::NothingDetermined`]: a node whose geometry the grooves fix in no
//!   combination at all (Jacobian rank 0 of 2 per core, for example a jig of straight
//!   grooves only). Its "fitted" lever arms are the starting ones. A partly identifiable
//!   node (in-plane grooves fix 2 of 4) is not refused: the fixed and free combinations
//!   are reported, as the paper's jig gives.
//! - [`Refusal::SignFlipped`]: a node at which most grooves used for the gains are read
//!   with the opposite deflection sign to the groove's — the groove signs, the jig's
//!   orientation or the sensor's are flipped, and the gains would be fitted against the
//!   other side's truth. Allowed on request ([`Allow::sign_flip`]): step 6 of the
//!   reference model takes the gain by the model's sign, so the fit is still defined.

use crate::{Calibration, Fitted};

/// What the caller accepts that is refused by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Allow {
    /// Accept gains fitted from a jig most of whose grooves read with the other sign.
    pub sign_flip: bool,
}

/// Why a calibration's result must not be written as calibrated.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Refusal {
    /// The grooves fix no combination of a node's lever arms.
    NothingDetermined {
        /// Node id.
        node: String,
        /// Combinations the grooves fix (the structural rank): 0.
        rank: usize,
        /// Lever-arm parameters of the node (2 per core).
        parameters: usize,
    },
    /// Most of a node's grooves read with the opposite deflection sign to the groove's.
    SignFlipped {
        /// Node id.
        node: String,
        /// Grooves read with the other sign.
        mismatched: usize,
        /// Grooves used for the gains.
        grooves: usize,
    },
}

impl Refusal {
    /// Can the caller accept it anyway ([`Allow`])?
    pub fn can_be_allowed(&self) -> bool {
        matches!(self, Refusal::SignFlipped { .. })
    }

    /// What to change.
    pub fn hint(&self) -> &'static str {
        match self {
            Refusal::NothingDetermined { .. } => {
                "the lever arms are only measured by curved grooves: use a jig with non-zero groove angles (the paper's: −90° to 90° every 10° over 35 mm), in two directions to fix all four parameters"
            }
            Refusal::SignFlipped { .. } => {
                "check the sign of `groove_deg` (+ bends toward positive deflection) and how the sensor lay in the jig; if the flip is intended, pass --allow-sign-flip"
            }
        }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::NothingDetermined {
                node,
                rank,
                parameters,
            } => write!(
                f,
                "node `{node}`: the grooves determine nothing (Jacobian rank {rank} of {parameters}); its lever arms would be the starting ones, written as calibrated"
            ),
            Refusal::SignFlipped {
                node,
                mismatched,
                grooves,
            } => write!(
                f,
                "node `{node}`: {mismatched} of {grooves} grooves read with the opposite deflection sign to the groove's: the jig's signs look flipped"
            ),
        }
    }
}

/// A calibration refused, with every reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refused(pub Vec<Refusal>);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, r) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{r}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Refused {}

impl Calibration {
    /// Every reason not to write this calibration as calibrated, whatever is allowed.
    pub fn refusals(&self) -> Vec<Refusal> {
        let mut out = Vec::new();
        for node in &self.nodes {
            match &node.fitted {
                Fitted::Geometry(g) => {
                    let id = &g.identifiability;
                    if id.structural_rank == 0 {
                        out.push(Refusal::NothingDetermined {
                            node: node.id.clone(),
                            rank: id.structural_rank,
                            parameters: id.parameters,
                        });
                    }
                }
                Fitted::Gains(g) => {
                    let grooves =
                        g.positive.map_or(0, |f| f.grooves) + g.negative.map_or(0, |f| f.grooves);
                    if grooves > 0 && 2 * g.sign_mismatches > grooves {
                        out.push(Refusal::SignFlipped {
                            node: node.id.clone(),
                            mismatched: g.sign_mismatches,
                            grooves,
                        });
                    }
                }
                Fitted::Matrix(_) | Fitted::Twist(_) => {}
            }
        }
        out
    }

    /// May this calibration be written as calibrated, given what the caller allows?
    ///
    /// # Errors
    /// [`Refused`] with the refusals not allowed.
    pub fn determination(&self, allow: Allow) -> Result<(), Refused> {
        let refused: Vec<Refusal> = self
            .refusals()
            .into_iter()
            .filter(|r| !(allow.sign_flip && matches!(r, Refusal::SignFlipped { .. })))
            .collect();
        if refused.is_empty() {
            Ok(())
        } else {
            Err(Refused(refused))
        }
    }
}
