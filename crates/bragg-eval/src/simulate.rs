//! `bragg simulate`'s protocol: a named family of manipulator shapes through the forward
//! model of a *truth* sensor, with seeded interrogator noise, as frames of wavelengths in
//! the sensor's column order and the ground truth of each frame.
//!
//! The choices are the command's: the family spans tip angles up to 90° or the truth
//! sensor's strain bound, whichever is smaller ([`bragg_sim::strain_bound`], or
//! [`bragg_sim::strain_bound_any_direction`] for the spatial families); frame noise comes
//! from stream [`bragg_sim::FRAME_STREAM`] of `seed`, applied frame after frame; the
//! straight reference has its own stream ([`bragg_sim::REFERENCE_STREAM`]). The same
//! settings give the same numbers on every platform.

use std::fmt;

use bragg_model::{ManipulatorKind, Sensor};
use bragg_sim::{ForwardError, ForwardOptions, Noise, Shape, Temperature, Truth};

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Shape family, one of [`bragg_sim::ALL_SHAPES`] (the spatial ones need spatial
    /// sensors).
    pub shape: String,
    /// Frames.
    pub steps: usize,
    /// Interrogator noise σ, pm (0 for none).
    pub noise_pm: f64,
    /// Uniform temperature change of every grating, K.
    pub temperature_k: f64,
    /// Average the strain over each grating's length.
    pub grating_average: bool,
    /// The fiber's twist rate, rad/mm (spatial families only; 0 for none).
    pub twist_rate_rad_per_mm: f64,
    /// Seed of the noise and of the random shapes.
    pub seed: u64,
}

/// One simulated frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// What the frame's sweep value is (spatial families), e.g. `ψ = 90.0°`.
    pub label: Option<String>,
    /// Wavelengths with noise, nm, in [`Simulation::columns`] order.
    pub wavelengths_nm: Vec<f64>,
    /// What the reconstruction should find.
    pub truth: Truth,
}

/// The frames of one simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The grating columns `<fiber id>.<node id>`, in the engine's order.
    pub columns: Vec<String>,
    /// The frames, in family order.
    pub frames: Vec<Frame>,
    /// The straight truth sensor at the reference temperature with its own noise, nm:
    /// the reference a user records before bending.
    pub reference_nm: Vec<f64>,
    /// Is the truth sensor's manipulator spatial (points have a meaningful z)?
    pub spatial: bool,
}

/// Why nothing could be simulated.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimulateError {
    /// The truth sensor's gratings are not the sensor's.
    Columns {
        /// The truth sensor's columns.
        truth: Vec<String>,
        /// The sensor's columns.
        sensor: Vec<String>,
    },
    /// A setting that must be a finite number is not (`noise_pm`, `temperature_k`).
    NotFinite {
        /// The setting's name.
        setting: &'static str,
        /// Its value.
        value: f64,
    },
    /// A spatial family asked of a planar sensor.
    NeedsSpatial {
        /// The family.
        shape: String,
        /// `sensor` or `truth sensor`.
        which: &'static str,
        /// That sensor's name.
        name: String,
    },
    /// The family could not be made (unknown name, a contact rod that does not solve, a
    /// negative noise σ), in words.
    Family(String),
    /// A frame of the family cannot be simulated.
    Frame {
        /// The family.
        shape: String,
        /// The frame's index.
        index: usize,
        /// Why.
        error: ForwardError,
    },
}

impl fmt::Display for SimulateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulateError::Columns { truth, sensor } => write!(
                f,
                "the truth sensor's gratings [{}] are not the sensor's [{}]",
                truth.join(", "),
                sensor.join(", ")
            ),
            SimulateError::NotFinite { setting, value } => {
                write!(f, "{setting} {value}: not a finite number")
            }
            SimulateError::NeedsSpatial { shape, which, name } => write!(
                f,
                "shape `{shape}` bends out of the plane and needs a spatial manipulator, but the {which} `{name}` is planar (manipulator kind: planar); use a planar shape ({}) or a sensor with `kind: spatial`",
                bragg_sim::SHAPES.join(", ")
            ),
            SimulateError::Family(text) => f.write_str(text),
            SimulateError::Frame {
                shape,
                index,
                error,
            } => write!(f, "shape `{shape}`, frame {index}: {error}"),
        }
    }
}

impl std::error::Error for SimulateError {}

fn is_spatial(s: &Sensor) -> bool {
    matches!(s.manipulator().kind, ManipulatorKind::Spatial { .. })
}

/// Simulate `settings.shape` on `truth_sensor` (the sensor that makes the wavelengths),
/// in the columns of `sensor` (which must be the same gratings). Shapes use the truth
/// sensor's flexible length and output samples.
///
/// # Errors
/// See [`SimulateError`]; nothing is returned unless every frame could be simulated.
pub fn run(
    sensor: &Sensor,
    truth_sensor: &Sensor,
    settings: &Settings,
) -> Result<Simulation, SimulateError> {
    let columns = bragg_sim::columns(sensor);
    let truth_columns = bragg_sim::columns(truth_sensor);
    if columns != truth_columns {
        return Err(SimulateError::Columns {
            truth: truth_columns,
            sensor: columns,
        });
    }
    for (setting, value) in [
        ("noise_pm", settings.noise_pm),
        ("temperature_k", settings.temperature_k),
    ] {
        if !value.is_finite() {
            return Err(SimulateError::NotFinite { setting, value });
        }
    }
    let shape = &settings.shape;
    let length = truth_sensor.manipulator().flexible_length_mm;
    let family = |e: &dyn fmt::Display| SimulateError::Family(e.to_string());
    let shapes: Vec<(Option<String>, Shape)> = if bragg_sim::is_spatial_shape(shape) {
        for (which, s) in [("sensor", sensor), ("truth sensor", truth_sensor)] {
            if !is_spatial(s) {
                return Err(SimulateError::NeedsSpatial {
                    shape: shape.clone(),
                    which,
                    name: s.name().to_owned(),
                });
            }
        }
        let bound = (std::f64::consts::FRAC_PI_2 / length)
            .min(bragg_sim::strain_bound_any_direction(truth_sensor));
        bragg_sim::spatial_family_with(shape, settings.steps, length, settings.seed, bound)
            .map_err(|e| family(&e))?
            .into_iter()
            .map(|f| (Some(f.label), Shape::Spatial(f.profile)))
            .collect()
    } else {
        let bound =
            (std::f64::consts::FRAC_PI_2 / length).min(bragg_sim::strain_bound(truth_sensor));
        bragg_sim::family_with(shape, settings.steps, length, settings.seed, bound)
            .map_err(|e| family(&e))?
            .into_iter()
            .map(|p| (None, Shape::Planar(p)))
            .collect()
    };
    let options = ForwardOptions {
        temperature: Temperature::Uniform(settings.temperature_k),
        grating_average: settings.grating_average,
        twist_rate_rad_per_mm: settings.twist_rate_rad_per_mm,
    };
    let mut noise = Noise::new(settings.noise_pm, settings.seed, bragg_sim::FRAME_STREAM)
        .map_err(|e| family(&e))?;
    let frames = shapes
        .into_iter()
        .enumerate()
        .map(|(index, (label, s))| {
            let mut sim =
                bragg_sim::simulate_shape(truth_sensor, &s, &options).map_err(|error| {
                    SimulateError::Frame {
                        shape: shape.clone(),
                        index,
                        error,
                    }
                })?;
            noise.apply(&mut sim.wavelengths_nm);
            Ok(Frame {
                label,
                wavelengths_nm: sim.wavelengths_nm,
                truth: sim.truth,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The straight sensor at the reference temperature, with its own noise stream.
    let mut reference_nm = bragg_sim::straight_reference(truth_sensor);
    Noise::new(
        settings.noise_pm,
        settings.seed,
        bragg_sim::REFERENCE_STREAM,
    )
    .map_err(|e| family(&e))?
    .apply(&mut reference_nm);
    Ok(Simulation {
        columns,
        frames,
        reference_nm,
        spatial: is_spatial(truth_sensor),
    })
}
