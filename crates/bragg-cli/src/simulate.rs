//! `bragg simulate`: frames of wavelengths from a named family of manipulator shapes,
//! through the forward model of `bragg-sim`.
//!
//! The frames file is exactly the input of `bragg reconstruct`: a header
//! `frame,<fiber id>.<node id>,…` in the engine's column order, then one row per frame.
//! The wavelengths come from the *truth* sensor (`--truth-sensor`, else the sensor
//! itself), whose gratings must be the sensor's; shapes use the truth sensor's flexible
//! length and output samples. The spatial families ([`bragg_sim::SPATIAL_SHAPES`]) bend
//! out of any one plane and need a spatial manipulator in both sensors. Noise (`--noise-pm`) is seeded (`--seed`): the same command
//! writes the same files on every platform.

use std::io::Write;
use std::path::{Path, PathBuf};

use bragg_io::AtomicFile;

use bragg_model::Sensor;
use serde::Serialize;

use crate::Failure;
use crate::reconstruct::Fatal;

/// What `bragg simulate` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// The sensor description (its columns name the output).
    pub sensor: PathBuf,
    /// Shapes or a jig.
    pub what: What,
    /// Frames.
    pub steps: usize,
    /// Interrogator noise σ, pm.
    pub noise_pm: f64,
    /// Uniform temperature change of every grating, K.
    pub temperature_k: f64,
    /// Average the strain over each grating's length.
    pub grating_average: bool,
    /// Twist rate of the fiber, rad/mm (spatial shapes only).
    pub twist_rate_rad_per_mm: f64,
    /// The sensor that makes the wavelengths, if not `sensor`.
    pub truth_sensor: Option<PathBuf>,
    /// Seed of the noise and the random shapes.
    pub seed: u64,
    /// Frames CSV to write.
    pub output: PathBuf,
    /// Truth JSON to write.
    pub truth: Option<PathBuf>,
    /// Straight-reference CSV to write.
    pub reference_out: Option<PathBuf>,
}

/// The truth file (`--truth`), read back by `bragg evaluate`. Its shape:
///
/// ```json
/// {
///   "sensor": "reference-cdm",         // the truth sensor's name
///   "columns": ["f1.aa1", …],          // its grating columns (`bragg evaluate`
///                                      // refuses a truth of other gratings)
///   "shape": "constant", "steps": 19, "seed": 0, "noise_pm": 0.0,
///   "temperature_k": 0.0, "grating_average": false, "twist_rate_rad_per_mm": 0.0,
///   "length_mm": 35.0, "samples": 351,
///   "frames": [
///     {
///       "frame": 0,                    // the `frame` column of the frames CSV
///       "centerline_mm": [[0.0, 0.0], [x, y], …],   // [x, y, z] if spatial
///       "tip_mm": [x, y],
///       "label": "ψ = 90.0°",          // spatial families only: the swept value
///       "tip_angle_deg": -90.0,        // signed, in the bending plane (spatial
///                                      // families: the angle between tip and base tangents)
///       "nodes": [
///         { "id": "aa1", "sensor_arc_mm": 5.0, "cdm_arc_mm": 29.44,
///           "cdm_curvature_per_mm": -0.0449, "sensor_curvature_per_mm": -0.0405,
///           "temperature_k": 0.0 },     // spatial sensors add the vectors
///                                      // "cdm_curvature_vector_per_mm": [κ₁, κ₂] and
///                                      // "sensor_curvature_vector_per_mm": [k₁, k₂]
///         …
///       ]
///     },
///     …
///   ]
/// }
/// ```
///
/// Centreline points are at s' = i·L/(samples − 1) in the manipulator frame {cm_p}, mm.
#[derive(Debug, Serialize)]
pub struct TruthFile {
    /// Name of the truth sensor.
    pub sensor: String,
    /// The grating columns of the frames file, in its order.
    pub columns: Vec<String>,
    /// Shape family.
    pub shape: String,
    /// Frames.
    pub steps: usize,
    /// Seed.
    pub seed: u64,
    /// Noise σ, pm.
    pub noise_pm: f64,
    /// Temperature change, K.
    pub temperature_k: f64,
    /// Strain averaged over the gratings?
    pub grating_average: bool,
    /// The fiber's twist rate, rad/mm.
    pub twist_rate_rad_per_mm: f64,
    /// Flexible length L, mm.
    pub length_mm: f64,
    /// Centreline points per frame.
    pub samples: usize,
    /// One entry per frame, in frame order.
    pub frames: Vec<TruthFrame>,
}

/// One frame of the truth file.
#[derive(Debug, Serialize)]
pub struct TruthFrame {
    /// Frame id (the frames CSV's `frame` column).
    pub frame: usize,
    /// What the frame's sweep value is (spatial families).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Centreline, mm: [x, y] (planar) or [x, y, z] (spatial).
    pub centerline_mm: Vec<Vec<f64>>,
    /// Tip, mm.
    pub tip_mm: Vec<f64>,
    /// Signed tip angle in the bending plane, degrees (spatial families: the angle
    /// between the tip and base tangents).
    pub tip_angle_deg: f64,
    /// Per node.
    pub nodes: Vec<TruthNode>,
}

/// One node of a truth frame.
#[derive(Debug, Serialize)]
pub struct TruthNode {
    /// Node id.
    pub id: String,
    /// s_j from the sensor tip, mm.
    pub sensor_arc_mm: f64,
    /// s'_j on the manipulator from its proximal end, mm.
    pub cdm_arc_mm: f64,
    /// κ_cm(s'_j), 1/mm.
    pub cdm_curvature_per_mm: f64,
    /// k_j = κ_cm/(1 − d·κ_cm), 1/mm (spatial families: the magnitudes |κ| and |k|).
    pub sensor_curvature_per_mm: f64,
    /// Spatial sensors: the manipulator's curvature vector (κ₁, κ₂) in the Bishop frame
    /// (+x, +z at the base), 1/mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cdm_curvature_vector_per_mm: Option<[f64; 2]>,
    /// Spatial sensors: the sensor's curvature vector, 1/mm (the engine's
    /// `curvature_vector`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_curvature_vector_per_mm: Option<[f64; 2]>,
    /// ΔT, K.
    pub temperature_k: f64,
}

/// Load and validate a sensor description, rendering its diagnostics when it is invalid.
fn load_sensor(path: &Path) -> Result<Sensor, Fatal> {
    let checked = crate::check::check_file(path);
    let color = std::io::IsTerminal::is_terminal(&std::io::stderr());
    match checked.result {
        Ok(validated) => Ok(validated.sensor),
        Err(_) => Err(Fatal(checked.text(color))),
    }
}

/// Create an output's temporary file (an unwritable place is unusable: exit 1).
fn create(path: &Path) -> Result<AtomicFile, Fatal> {
    AtomicFile::create(path).map_err(|e| Fatal(format!("cannot write {}: {e}", path.display())))
}

/// A CSV row of wavelengths, shortest round-trip formatting.
fn row(out: &mut impl Write, id: Option<usize>, values: &[f64]) -> std::io::Result<()> {
    let mut line = String::new();
    if let Some(id) = id {
        line.push_str(&id.to_string());
    }
    for (i, v) in values.iter().enumerate() {
        if i > 0 || id.is_some() {
            line.push(',');
        }
        line.push_str(&v.to_string());
    }
    line.push('\n');
    out.write_all(line.as_bytes())
}

/// What to simulate.
#[derive(Debug, Clone)]
pub enum What {
    /// A shape family, one of [`bragg_sim::ALL_SHAPES`] (the spatial ones need spatial
    /// sensors).
    Shapes(String),
    /// A calibration jig.
    Jig(bragg_eval::jig::JigSpec),
}

/// The jig CSV: `groove_deg,arc_length_mm,direction_deg,trial` and the gratings.
fn write_jig(out: &mut impl Write, table: &bragg_eval::jig::JigTable) -> std::io::Result<()> {
    out.write_all(
        format!(
            "groove_deg,arc_length_mm,direction_deg,trial,{}\n",
            table.columns.join(",")
        )
        .as_bytes(),
    )?;
    for r in &table.rows {
        let mut line = format!(
            "{},{},{},{}",
            r.groove_deg, r.arc_length_mm, r.direction_deg, r.trial
        );
        for v in &r.wavelengths_nm {
            line.push(',');
            line.push_str(&v.to_string());
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Run the command; returns the exit status.
pub fn run(request: &Request) -> Result<u8, Failure> {
    // Outputs that are inputs, or each other, are refused before anything is written.
    let mut inputs = bragg_io::Inputs::new();
    inputs.add("the sensor", &request.sensor);
    if let Some(path) = &request.truth_sensor {
        inputs.add("the truth sensor", path);
    }
    let mut outputs: Vec<(&str, &Path)> = vec![("the frames output", &request.output)];
    if let Some(path) = &request.truth {
        outputs.push(("the truth output", path));
    }
    if let Some(path) = &request.reference_out {
        outputs.push(("the reference output", path));
    }
    for (what, path) in &outputs {
        inputs.check_output(what, path)?;
    }
    bragg_io::distinct_outputs(&outputs)?;
    let sensor = load_sensor(&request.sensor)?;
    let truth_sensor = match &request.truth_sensor {
        Some(path) => load_sensor(path)?,
        None => sensor.clone(),
    };
    for (what, value) in [
        ("--noise-pm", request.noise_pm),
        ("--temperature-k", request.temperature_k),
    ] {
        if !value.is_finite() {
            return Err(Fatal(format!("{what} {value}: not a finite number")).into());
        }
    }
    let family = match &request.what {
        What::Shapes(family) => family,
        What::Jig(spec) => {
            let table = bragg_eval::jig::record(&truth_sensor, spec)
                .map_err(|e| Fatal(format!("the jig: {e}")))?;
            let mut out = create(&request.output)?;
            let werr = Failure::write(request.output.display());
            write_jig(&mut out, &table).map_err(&werr)?;
            let mut reference_out = request.reference_out.as_deref().map(create).transpose()?;
            if let (Some(path), Some(out)) = (&request.reference_out, reference_out.as_mut()) {
                let mut reference = bragg_sim::straight_reference(&truth_sensor);
                let mut noise = bragg_sim::Noise::new(
                    request.noise_pm,
                    request.seed,
                    bragg_sim::REFERENCE_STREAM,
                )
                .map_err(|e| Fatal(e.to_string()))?;
                noise.apply(&mut reference);
                let werr = Failure::write(path.display());
                out.write_all(format!("{}\n", table.columns.join(",")).as_bytes())
                    .map_err(&werr)?;
                row(out, None, &reference).map_err(&werr)?;
            }
            out.commit().map_err(&werr)?;
            if let (Some(path), Some(out)) = (&request.reference_out, reference_out) {
                out.commit().map_err(Failure::write(path.display()))?;
            }
            return Ok(crate::EXIT_OK);
        }
    };
    let settings = bragg_eval::simulate::Settings {
        shape: family.clone(),
        steps: request.steps,
        noise_pm: request.noise_pm,
        temperature_k: request.temperature_k,
        grating_average: request.grating_average,
        twist_rate_rad_per_mm: request.twist_rate_rad_per_mm,
        seed: request.seed,
    };
    let simulation = bragg_eval::simulate::run(&sensor, &truth_sensor, &settings)
        .map_err(|e| Fatal(e.to_string()))?;
    let columns = simulation.columns;
    let length = truth_sensor.manipulator().flexible_length_mm;
    let spatial = simulation.spatial;
    let point = |p: [f64; 3]| -> Vec<f64> {
        if spatial {
            p.to_vec()
        } else {
            vec![p[0], p[1]]
        }
    };

    // Each output under a temporary name, renamed into place once all are complete.
    let mut frames_out = create(&request.output)?;
    let mut truth_out = request.truth.as_deref().map(create).transpose()?;
    let mut reference_out = request.reference_out.as_deref().map(create).transpose()?;
    let werr = Failure::write(request.output.display());
    frames_out
        .write_all(format!("frame,{}\n", columns.join(",")).as_bytes())
        .map_err(&werr)?;
    let mut truth_frames = Vec::with_capacity(simulation.frames.len());
    for (i, sim) in simulation.frames.into_iter().enumerate() {
        row(&mut frames_out, Some(i), &sim.wavelengths_nm).map_err(&werr)?;
        if request.truth.is_some() {
            let t = sim.truth;
            truth_frames.push(TruthFrame {
                frame: i,
                label: sim.label,
                centerline_mm: t.centerline.iter().map(|&p| point(p)).collect(),
                tip_mm: point(t.tip),
                tip_angle_deg: t.tip_angle_rad.to_degrees(),
                nodes: t
                    .nodes
                    .into_iter()
                    .map(|n| TruthNode {
                        id: n.id,
                        sensor_arc_mm: n.sensor_arc_mm,
                        cdm_arc_mm: n.cdm_arc_mm,
                        cdm_curvature_per_mm: n.cdm_curvature_per_mm,
                        sensor_curvature_per_mm: n.sensor_curvature_per_mm,
                        cdm_curvature_vector_per_mm: spatial.then_some(n.cdm_curvature_vector),
                        sensor_curvature_vector_per_mm: spatial
                            .then_some(n.sensor_curvature_vector),
                        temperature_k: n.temperature_k,
                    })
                    .collect(),
            });
        }
    }

    if let (Some(path), Some(out)) = (&request.truth, truth_out.as_mut()) {
        let file = TruthFile {
            sensor: truth_sensor.name().to_owned(),
            columns: columns.clone(),
            shape: family.clone(),
            steps: request.steps,
            seed: request.seed,
            noise_pm: request.noise_pm,
            temperature_k: request.temperature_k,
            grating_average: request.grating_average,
            twist_rate_rad_per_mm: request.twist_rate_rad_per_mm,
            length_mm: length,
            samples: truth_sensor.reconstruction().samples.get(),
            frames: truth_frames,
        };
        serde_json::to_writer(&mut *out, &file)
            .map_err(std::io::Error::from)
            .and_then(|()| out.write_all(b"\n"))
            .map_err(Failure::write(path.display()))?;
    }

    if let (Some(path), Some(out)) = (&request.reference_out, reference_out.as_mut()) {
        let reference = &simulation.reference_nm;
        let werr = Failure::write(path.display());
        out.write_all(format!("{}\n", columns.join(",")).as_bytes())
            .map_err(&werr)?;
        row(out, None, reference).map_err(&werr)?;
    }
    frames_out.commit().map_err(&werr)?;
    if let (Some(path), Some(out)) = (&request.truth, truth_out) {
        out.commit().map_err(Failure::write(path.display()))?;
    }
    if let (Some(path), Some(out)) = (&request.reference_out, reference_out) {
        out.commit().map_err(Failure::write(path.display()))?;
    }
    Ok(crate::EXIT_OK)
}
