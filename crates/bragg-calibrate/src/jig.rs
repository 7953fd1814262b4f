//! Jig observations: grooves of known bend angle and the strain ratios they produce.

use bragg_model::Sensor;
use bragg_model::math::wrap_angle;
use std::f64::consts::PI;

use crate::error::CalibrationError;

/// How close (degrees) a groove's direction must be to 0° or 180° to count as in-plane.
const IN_PLANE_TOLERANCE_DEG: f64 = 1e-9;

/// One groove of the calibration jig.
///
/// `groove_deg` is the groove's whole bend angle over `arc_length_mm`, signed (+ bends
/// toward positive deflection, φ = 0); `direction_deg` rotates the bending direction in
/// the sensor frame (0 = the in-plane positive direction, 90 = toward +φ out of plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Groove {
    /// Whole bend angle of the groove, degrees, signed.
    pub groove_deg: f64,
    /// Arc length over which the groove bends, mm (35 mm in the paper).
    pub arc_length_mm: f64,
    /// Bending direction in the sensor frame, degrees (default 0).
    pub direction_deg: f64,
}

/// A curvature and bending direction that a groove imposes: the ground truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Curvature κ ≥ 0, 1/mm.
    pub curvature_per_mm: f64,
    /// Bending direction φ, rad, in (−π, π] (0 for a straight groove).
    pub direction_rad: f64,
}

impl Truth {
    /// The bending components (κ·sin φ, κ·cos φ): the first two unknowns B of eq. (8).
    pub fn bending(&self) -> [f64; 2] {
        let (s, c) = self.direction_rad.sin_cos();
        [self.curvature_per_mm * s, self.curvature_per_mm * c]
    }
}

impl Groove {
    /// An in-plane groove (direction 0°).
    pub fn new(groove_deg: f64, arc_length_mm: f64) -> Groove {
        Groove {
            groove_deg,
            arc_length_mm,
            direction_deg: 0.0,
        }
    }

    /// The same groove with its bending direction rotated to `direction_deg`.
    #[must_use]
    pub fn with_direction(self, direction_deg: f64) -> Groove {
        Groove {
            direction_deg,
            ..self
        }
    }

    /// The groove's signed curvature g/a, rad/mm (1/mm).
    pub fn curvature_per_mm(&self) -> f64 {
        self.groove_deg.to_radians() / self.arc_length_mm
    }

    /// Does the groove bend in the plane of the manipulator (direction 0° or 180°)?
    pub fn is_in_plane(&self) -> bool {
        let d = self.direction_deg.rem_euclid(180.0);
        d < IN_PLANE_TOLERANCE_DEG || 180.0 - d < IN_PLANE_TOLERANCE_DEG
    }

    /// The signed in-plane curvature: g/a, negated for direction 180°. `None` for a groove
    /// out of the plane.
    pub fn in_plane_curvature_per_mm(&self) -> Option<f64> {
        if !self.is_in_plane() {
            return None;
        }
        let sign = if self.direction_deg.to_radians().cos() >= 0.0 {
            1.0
        } else {
            -1.0
        };
        Some(sign * self.curvature_per_mm())
    }

    /// Ground truth when the sensing unit lies in the groove alone: κ = |g|/a and
    /// φ = direction (+180° for a negative groove).
    pub fn sensor_truth(&self) -> Truth {
        let c = self.curvature_per_mm();
        let flip = if c < 0.0 { PI } else { 0.0 };
        Truth {
            curvature_per_mm: c.abs(),
            direction_rad: if c == 0.0 {
                0.0
            } else {
                wrap_angle(self.direction_deg.to_radians() + flip)
            },
        }
    }

    /// Ground truth when the manipulator with the sensor in its channel (offset d) lies in
    /// an in-plane groove: its centreline has κ_g = g/a (signed), the sensor
    /// k = κ_g/(1 − d·κ_g); κ = |k|, φ = 0 for k ≥ 0 and π otherwise. `Ok(None)` for a
    /// groove out of the plane.
    pub fn manipulator_truth(
        &self,
        channel_offset_mm: f64,
    ) -> Result<Option<Truth>, CalibrationError> {
        let Some(kg) = self.in_plane_curvature_per_mm() else {
            return Ok(None);
        };
        let denominator = 1.0 - channel_offset_mm * kg;
        if !(denominator > 0.0) {
            return Err(CalibrationError::CrossesCentreline {
                groove_deg: self.groove_deg,
                arc_length_mm: self.arc_length_mm,
                channel_offset_mm,
            });
        }
        let k = kg / denominator;
        Ok(Some(Truth {
            curvature_per_mm: k.abs(),
            direction_rad: if k < 0.0 { PI } else { 0.0 },
        }))
    }

    fn check(&self) -> Result<(), String> {
        if !self.groove_deg.is_finite() {
            return Err(format!(
                "groove_deg must be a finite number, got {}",
                self.groove_deg
            ));
        }
        if !(self.arc_length_mm > 0.0 && self.arc_length_mm.is_finite()) {
            return Err(format!(
                "arc_length_mm must be a finite number greater than zero, got {}",
                self.arc_length_mm
            ));
        }
        if !self.direction_deg.is_finite() {
            return Err(format!(
                "direction_deg must be a finite number, got {}",
                self.direction_deg
            ));
        }
        Ok(())
    }

    /// The identity of a groove for averaging trials: its three numbers, exactly.
    fn key(&self) -> [u64; 3] {
        // `+ 0.0` makes −0 and +0 the same groove.
        [
            (self.groove_deg + 0.0).to_bits(),
            (self.arc_length_mm + 0.0).to_bits(),
            (self.direction_deg + 0.0).to_bits(),
        ]
    }
}

/// One grating column of a jig: which node and which of its cores.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Index into the sensor's nodes.
    pub node: usize,
    /// Index into that node's cores (its matrix rows).
    pub core: usize,
    /// `<fiber id>.<node id>`, as in frame and jig files.
    pub name: String,
}

/// One groove of a jig with its strain ratios, trials averaged.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The groove.
    pub groove: Groove,
    /// Relative wavelength shifts Λ = (λ − λ₀)/λ₀, one per grating, in [`Jig::columns`]
    /// order (node by node, cores in fiber order).
    pub strain: Vec<f64>,
    /// How many trials were averaged.
    pub trials: usize,
}

/// The observations of a calibration jig for one sensor: one per distinct groove.
#[derive(Debug, Clone, PartialEq)]
pub struct Jig {
    observations: Vec<Observation>,
    /// Start of each node's block of columns, plus the total at the end.
    offsets: Vec<usize>,
}

impl Jig {
    /// The grating columns of `sensor`, in the order observations carry them: node by
    /// node, and within a node the cores in fiber order (the rows of A_j).
    pub fn columns(sensor: &Sensor) -> Vec<Column> {
        sensor
            .nodes()
            .iter()
            .enumerate()
            .flat_map(|(j, node)| {
                node.cores()
                    .iter()
                    .enumerate()
                    .map(move |(k, core)| Column {
                        node: j,
                        core: k,
                        name: format!("{}.{}", sensor.fibers()[core.fiber()].id(), node.id()),
                    })
            })
            .collect()
    }

    /// The description's reference wavelengths λ₀, nm, in [`Jig::columns`] order.
    pub fn reference_wavelengths(sensor: &Sensor) -> Vec<f64> {
        sensor
            .nodes()
            .iter()
            .flat_map(|n| n.cores().iter().map(|c| c.reference_wavelength_nm()))
            .collect()
    }

    /// A jig from strain ratios Λ, one row per trial in [`Jig::columns`] order. Trials at
    /// the same groove (same angle, arc length and direction) are averaged; grooves keep
    /// the order of their first trial.
    pub fn from_strain(
        sensor: &Sensor,
        rows: impl IntoIterator<Item = (Groove, Vec<f64>)>,
    ) -> Result<Jig, CalibrationError> {
        let expected = Jig::columns(sensor).len();
        let mut observations: Vec<Observation> = Vec::new();
        let mut keys: Vec<[u64; 3]> = Vec::new();
        for (index, (groove, strain)) in rows.into_iter().enumerate() {
            if strain.len() != expected {
                return Err(CalibrationError::Columns {
                    index,
                    expected,
                    found: strain.len(),
                });
            }
            groove
                .check()
                .map_err(|message| CalibrationError::BadValue { index, message })?;
            if let Some(c) = strain.iter().position(|v| !v.is_finite()) {
                return Err(CalibrationError::BadValue {
                    index,
                    message: format!("strain value {} is not a finite number", c + 1),
                });
            }
            let key = groove.key();
            match keys.iter().position(|k| *k == key) {
                Some(i) => {
                    let o = &mut observations[i];
                    for (sum, v) in o.strain.iter_mut().zip(&strain) {
                        *sum += v;
                    }
                    o.trials += 1;
                }
                None => {
                    keys.push(key);
                    observations.push(Observation {
                        groove,
                        strain,
                        trials: 1,
                    });
                }
            }
        }
        if observations.is_empty() {
            return Err(CalibrationError::Empty);
        }
        for o in &mut observations {
            let n = o.trials as f64;
            for v in &mut o.strain {
                *v /= n;
            }
        }
        Ok(Jig {
            observations,
            offsets: offsets(sensor),
        })
    }

    /// A jig from wavelengths in nm, one row per trial in [`Jig::columns`] order, against
    /// `reference_nm` (the straight sensor; for example the mean of a reference recording,
    /// or [`Jig::reference_wavelengths`]).
    pub fn from_wavelengths(
        sensor: &Sensor,
        rows: impl IntoIterator<Item = (Groove, Vec<f64>)>,
        reference_nm: &[f64],
    ) -> Result<Jig, CalibrationError> {
        let expected = Jig::columns(sensor).len();
        if reference_nm.len() != expected {
            return Err(CalibrationError::BadValue {
                index: 0,
                message: format!(
                    "{} reference wavelengths for {expected} gratings",
                    reference_nm.len()
                ),
            });
        }
        if let Some(c) = reference_nm
            .iter()
            .position(|&v| !(v > 0.0 && v.is_finite()))
        {
            return Err(CalibrationError::BadValue {
                index: 0,
                message: format!(
                    "reference wavelength {} is {} nm, not a finite positive number",
                    c + 1,
                    reference_nm[c]
                ),
            });
        }
        let rows: Vec<(Groove, Vec<f64>)> = rows
            .into_iter()
            .map(|(groove, wavelengths)| {
                let strain = if wavelengths.len() == expected {
                    wavelengths
                        .iter()
                        .zip(reference_nm)
                        .map(|(l, l0)| (l - l0) / l0)
                        .collect()
                } else {
                    wavelengths // the length error is reported by from_strain
                };
                (groove, strain)
            })
            .collect();
        Jig::from_strain(sensor, rows)
    }

    /// The observations, one per distinct groove.
    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// The strain ratios of node `node` in observation `o` (one per core).
    pub fn node_strain<'a>(&self, o: &'a Observation, node: usize) -> &'a [f64] {
        &o.strain[self.offsets[node]..self.offsets[node + 1]]
    }

    /// Is this jig laid out for `sensor` (same number of gratings per node)?
    pub(crate) fn check_columns(&self, sensor: &Sensor) -> Result<(), CalibrationError> {
        let expected = offsets(sensor);
        if expected == self.offsets {
            Ok(())
        } else {
            Err(CalibrationError::Columns {
                index: 0,
                expected: expected.last().copied().unwrap_or(0),
                found: self.offsets.last().copied().unwrap_or(0),
            })
        }
    }
}

fn offsets(sensor: &Sensor) -> Vec<usize> {
    let mut out = Vec::with_capacity(sensor.nodes().len() + 1);
    let mut at = 0;
    out.push(0);
    for n in sensor.nodes() {
        at += n.cores().len();
        out.push(at);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truths_follow_the_reference_model() {
        let g = Groove::new(-90.0, 35.0);
        let t = g.sensor_truth();
        assert!((t.curvature_per_mm - PI / 2.0 / 35.0).abs() < 1e-15);
        assert!((t.direction_rad - PI).abs() < 1e-15);
        let out = Groove::new(40.0, 35.0).with_direction(90.0);
        assert!(!out.is_in_plane());
        assert!((out.sensor_truth().direction_rad - PI / 2.0).abs() < 1e-15);
        assert!(out.manipulator_truth(2.45).expect("finite").is_none());
        // In the manipulator: k = κ_g / (1 − d κ_g), signed.
        let kg = 50f64.to_radians() / 35.0;
        let m = Groove::new(50.0, 35.0)
            .manipulator_truth(2.45)
            .expect("inside")
            .expect("in plane");
        assert!((m.curvature_per_mm - kg / (1.0 - 2.45 * kg)).abs() < 1e-15);
        let n = Groove::new(-50.0, 35.0)
            .manipulator_truth(2.45)
            .expect("inside")
            .expect("in plane");
        assert!((n.curvature_per_mm - kg / (1.0 + 2.45 * kg)).abs() < 1e-15);
        assert!((n.direction_rad - PI).abs() < 1e-15);
        // Direction 180 with a positive groove is the negative groove.
        let flipped = Groove::new(50.0, 35.0).with_direction(180.0);
        assert!((flipped.in_plane_curvature_per_mm().expect("in plane") + kg).abs() < 1e-15);
        assert!(Groove::new(1000.0, 10.0).manipulator_truth(2.45).is_err());
    }
}
