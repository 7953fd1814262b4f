//! The optional `acquisition` section: how the gratings reach an interrogator.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How the sensor is connected to an interrogator: which channel each fiber (each core
/// of a multicore fiber) is spliced to, and which wavelength window each grating's peak
/// is looked for in.
///
/// Default windows (a grating without an entry in `windows`) are λ₀ ± λ₀·K_ε·ε_max, the
/// shift of the strain limit, so that every shape within the strain limit keeps each
/// peak in its window; where two gratings of the same fiber or core are closer than that
/// allows, the boundary between them is the midpoint of their reference wavelengths
/// (`bragg check` then warns with the strain their windows admit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Acquisition {
    /// One entry per fiber (per core, for multicore fibers); every fiber with gratings
    /// needs one.
    pub channels: Vec<ChannelAssignment>,
}

/// One fiber's (or core's) interrogator channel and its explicit windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChannelAssignment {
    /// Id of the fiber.
    pub fiber: String,
    /// Multicore fibers: id of the core (as in the fiber's `cores`). Absent for a
    /// single-core fiber.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core: Option<String>,
    /// The interrogator channel, 1-based as on the instrument's front panel (1 to 16).
    pub channel: u32,
    /// Explicit windows, by grating; the other gratings get the default windows.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub windows: Vec<PeakWindow>,
}

/// The wavelength window a grating's peak is looked for in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PeakWindow {
    /// The grating: its node id (or the id of a reference grating).
    pub grating: String,
    /// Lower edge, nm (a peak at exactly this wavelength is inside).
    pub low_nm: f64,
    /// Upper edge, nm (a peak at exactly this wavelength is outside).
    pub high_nm: f64,
}
