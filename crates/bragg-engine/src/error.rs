//! Why a frame could not be reconstructed.

use std::fmt;

/// A frame the engine rejects. The engine stays usable: the next frame runs normally.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FrameError {
    /// The frame has the wrong number of wavelengths.
    WrongLength {
        /// Columns the plan expects.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A wavelength is NaN or infinite.
    NonFinite {
        /// Column index.
        column: usize,
        /// The value.
        value: f64,
    },
    /// A wavelength lies outside the grating's plausible window (a lost peak is often
    /// reported as 0 nm).
    Implausible {
        /// Column index.
        column: usize,
        /// The value, nm.
        value_nm: f64,
        /// Lowest plausible value, nm.
        low_nm: f64,
        /// Highest plausible value, nm.
        high_nm: f64,
    },
    /// A reference wavelength is not a finite positive number.
    BadReference {
        /// Column index.
        column: usize,
        /// The value, nm.
        value_nm: f64,
    },
    /// The sensor's curvature radius at a node is not larger than the channel offset
    /// (1 + d·k ≤ 0): the offset curve cannot be mapped to the manipulator.
    OffsetExceeded {
        /// Node index.
        node: usize,
        /// The node's signed curvature along the channel direction, 1/mm.
        curvature_per_mm: f64,
        /// Channel offset d, mm.
        offset_mm: f64,
    },
    /// The nodes' arc positions on the manipulator are not strictly ordered: the
    /// curvature between them is beyond what the offset mapping can follow.
    ArcOrder {
        /// Node index whose arc position collides with the previous one's.
        node: usize,
    },
    /// A noise level for [`Engine::uncertainty`](crate::Engine::uncertainty) that is not
    /// a finite non-negative number.
    BadNoise {
        /// The value given, pm.
        sigma_pm: f64,
    },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FrameError::WrongLength { expected, got } => {
                write!(f, "expected {expected} wavelengths, got {got}")
            }
            FrameError::NonFinite { column, value } => {
                write!(
                    f,
                    "column {column}: wavelength {value} is not a finite number"
                )
            }
            FrameError::Implausible {
                column,
                value_nm,
                low_nm,
                high_nm,
            } => write!(
                f,
                "column {column}: wavelength {value_nm} nm is outside the grating's plausible window [{low_nm:.3}, {high_nm:.3}] nm (a lost peak?)"
            ),
            FrameError::BadReference { column, value_nm } => write!(
                f,
                "column {column}: reference wavelength {value_nm} nm is not a finite positive number"
            ),
            FrameError::OffsetExceeded {
                node,
                curvature_per_mm,
                offset_mm,
            } => write!(
                f,
                "node {node}: curvature {curvature_per_mm:.6} 1/mm gives a bend radius {:.4} mm not larger than the channel offset {offset_mm} mm (1 + d·k ≤ 0)",
                (1.0 / curvature_per_mm).abs()
            ),
            FrameError::ArcOrder { node } => write!(
                f,
                "node {node}: its arc position on the manipulator does not come after the previous node's"
            ),
            FrameError::BadNoise { sigma_pm } => write!(
                f,
                "wavelength noise σ = {sigma_pm} pm is not a finite non-negative number"
            ),
        }
    }
}

impl std::error::Error for FrameError {}
