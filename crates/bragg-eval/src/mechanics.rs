//! The mechanics reconstruction beside today's interpolation: shape families made by the
//! simulator's own rod (`bragg_sim::kirchhoff`, written apart from the engine's fit) and
//! the classic families, through one layout's forward model and two engines — the
//! layout as described (its interpolation, `not_a_knot` for the shipped sensors) and the
//! same layout with `manipulator.mechanics` and `interpolation: mechanics` — noise-free
//! and with seeded wavelength noise.
//!
//! Noise: trial t of frame i of case c draws from stream
//! [`NOISE_STREAM_BASE`] + 64·c + t of the seed, the same draws for both methods.

use std::time::{Duration, Instant};

use bragg_compile::compile;
use bragg_engine::{Engine, MechanicsStatus};
use bragg_model::Sensor;
use bragg_sim::{ForwardOptions, Noise, Profile};
use serde::Serialize;

/// The first noise stream of this protocol (apart from `compare`'s).
pub const NOISE_STREAM_BASE: u64 = 0x4000;

/// The families whose mechanics the fit does not assume (other load placements and
/// types, stiffness not as described, friction not as modelled), in report order.
pub const UNASSUMED: [&str; 5] = bragg_sim::MECHANICS_SHAPES;

/// The classic families and the contact rods, in report order.
pub const CLASSIC: [&str; 9] = [
    "constant",
    "linear",
    "s-curve",
    "obstacle-proximal",
    "obstacle-middle",
    "obstacle-distal",
    "contact-proximal",
    "contact-middle",
    "contact-distal",
];

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// Case names: [`UNASSUMED`] and [`CLASSIC`] names.
    pub cases: Vec<String>,
    /// Frames per case.
    pub steps: usize,
    /// Wavelength noise levels, pm (0: noise-free, one trial).
    pub noise_pm: Vec<f64>,
    /// Trials per frame at a noise level above 0.
    pub trials: usize,
    /// Seed of the noise.
    pub seed: u64,
}

/// Errors of one method on one case at one noise level.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Figures {
    /// Mean tip error, mm.
    pub tip_mean_mm: f64,
    /// Largest tip error, mm.
    pub tip_max_mm: f64,
    /// Mean of the frames' mean shape errors, mm.
    pub shape_mean_mm: f64,
    /// Largest shape error, mm.
    pub shape_max_mm: f64,
    /// Reconstructions (frames × trials) the engine rejected.
    pub rejected: usize,
    /// Reconstructions where the mechanics fit fell back to the interpolation.
    pub fell_back: usize,
}

/// One row: a case at a noise level, both methods.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Case name.
    pub case: String,
    /// Noise σ, pm.
    pub noise_pm: f64,
    /// Frames × trials reconstructed per method.
    pub reconstructions: usize,
    /// The layout as described.
    pub baseline: Figures,
    /// The mechanics reconstruction.
    pub mechanics: Figures,
}

/// The report of one layout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Layout name.
    pub layout: String,
    /// Rows in suite order (cases, then noise levels).
    pub rows: Vec<Row>,
    /// Mean time per mechanics reconstruction, µs (debug builds are slow).
    pub mechanics_mean_us: f64,
}

/// Why a case could not be run.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A case name is neither a mechanics nor a classic family, or a family failed.
    Case(String),
    /// A noise level is not a finite σ ≥ 0.
    Noise(f64),
    /// A frame could not be placed on the sensor.
    Forward(String),
    /// The mechanics sensor does not reconstruct with its mechanics.
    NotMechanics,
    /// A [`crate::bound::BoundSuite`] or layout the linear bound cannot take.
    Bound(String),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Case(e) => write!(f, "case: {e}"),
            Error::Noise(s) => write!(f, "noise σ {s} pm is not finite and ≥ 0"),
            Error::Forward(e) => write!(f, "forward model: {e}"),
            Error::NotMechanics => {
                f.write_str("the mechanics sensor's interpolation is not `mechanics`")
            }
            Error::Bound(e) => write!(f, "linear bound: {e}"),
        }
    }
}

impl std::error::Error for Error {}

pub(crate) fn profiles(
    case: &str,
    steps: usize,
    length: f64,
    seed: u64,
) -> Result<Vec<Profile>, Error> {
    if UNASSUMED.contains(&case) {
        bragg_sim::mechanics_family(case, steps, length).map_err(|e| Error::Case(e.to_string()))
    } else {
        bragg_sim::family(case, steps, length, seed).map_err(|e| Error::Case(e.to_string()))
    }
}

#[derive(Default)]
struct Accumulator {
    figures: Figures,
    tip_sum: f64,
    shape_sum: f64,
    count: usize,
}

impl Accumulator {
    fn add(&mut self, tip: f64, shape_mean: f64, shape_max: f64) {
        self.tip_sum += tip;
        self.shape_sum += shape_mean;
        self.count += 1;
        self.figures.tip_max_mm = self.figures.tip_max_mm.max(tip);
        self.figures.shape_max_mm = self.figures.shape_max_mm.max(shape_max);
    }

    fn finish(mut self) -> Figures {
        let n = self.count.max(1) as f64;
        self.figures.tip_mean_mm = self.tip_sum / n;
        self.figures.shape_mean_mm = self.shape_sum / n;
        self.figures
    }
}

/// Run `suite` on `baseline` (the layout as described) and `mechanics` (the same layout
/// reconstructing with its mechanics); the truth is `baseline`'s forward model.
pub fn evaluate(baseline: &Sensor, mechanics: &Sensor, suite: &Suite) -> Result<Report, Error> {
    let mut plain = Engine::new(compile(baseline));
    let mech_plan = compile(mechanics);
    if mech_plan.mechanics().is_none() {
        return Err(Error::NotMechanics);
    }
    let length = baseline.manipulator().flexible_length_mm;
    let mut rows = Vec::new();
    let mut time = Duration::ZERO;
    let mut timed = 0u32;
    for (c, case) in suite.cases.iter().enumerate() {
        let shapes = profiles(case, suite.steps, length, suite.seed)?;
        let truths = shapes
            .iter()
            .map(|p| bragg_sim::simulate(baseline, p, &ForwardOptions::default()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| Error::Forward(e.to_string()))?;
        for &sigma in &suite.noise_pm {
            if !(sigma >= 0.0 && sigma.is_finite()) {
                return Err(Error::Noise(sigma));
            }
            let trials = if sigma > 0.0 { suite.trials.max(1) } else { 1 };
            // A fresh mechanics engine per case and level: each sweep is warm-started from
            // its own first frame only.
            let mut mech = Engine::new(mech_plan.clone());
            let (mut a, mut b) = (Accumulator::default(), Accumulator::default());
            let mut reconstructions = 0;
            for t in 0..trials {
                let stream = NOISE_STREAM_BASE + 64 * c as u64 + t as u64;
                let mut noise =
                    Noise::new(sigma, suite.seed, stream).map_err(|_| Error::Noise(sigma))?;
                for sim in &truths {
                    let mut w = sim.wavelengths_nm.clone();
                    noise.apply(&mut w);
                    reconstructions += 1;
                    let truth = &sim.truth;
                    match plain.reconstruct(&w) {
                        Ok(frame) => {
                            let m = bragg_sim::frame_metrics(
                                &truth.centerline,
                                truth.tip,
                                &frame.centerline,
                                frame.tip,
                            );
                            a.add(m.tip_mm, m.shape_mean_mm, m.shape_max_mm);
                        }
                        Err(_) => a.figures.rejected += 1,
                    }
                    let start = Instant::now();
                    let result = mech.reconstruct(&w);
                    time += start.elapsed();
                    timed += 1;
                    match result {
                        Ok(frame) => {
                            if frame.mechanics.status != MechanicsStatus::Fitted {
                                b.figures.fell_back += 1;
                            }
                            let m = bragg_sim::frame_metrics(
                                &truth.centerline,
                                truth.tip,
                                &frame.centerline,
                                frame.tip,
                            );
                            b.add(m.tip_mm, m.shape_mean_mm, m.shape_max_mm);
                        }
                        Err(_) => b.figures.rejected += 1,
                    }
                }
            }
            rows.push(Row {
                case: case.clone(),
                noise_pm: sigma,
                reconstructions,
                baseline: a.finish(),
                mechanics: b.finish(),
            });
        }
    }
    Ok(Report {
        layout: baseline.name().to_owned(),
        rows,
        mechanics_mean_us: time.as_secs_f64() * 1e6 / f64::from(timed.max(1)),
    })
}

/// The targets on one report at one noise level: the mean tip error summed over
/// the [`UNASSUMED`] families (mechanics, baseline), the worst ratio of any such family,
/// and the worst ratio over the [`CLASSIC`] families.
pub fn targets(report: &Report, noise_pm: f64) -> Targets {
    let mut t = Targets::default();
    for row in report.rows.iter().filter(|r| r.noise_pm == noise_pm) {
        let ratio = row.mechanics.tip_mean_mm / row.baseline.tip_mean_mm.max(1e-12);
        if UNASSUMED.contains(&row.case.as_str()) {
            t.unassumed_mechanics_mm += row.mechanics.tip_mean_mm;
            t.unassumed_baseline_mm += row.baseline.tip_mean_mm;
            t.unassumed_worst_ratio = t.unassumed_worst_ratio.max(ratio);
        } else {
            t.classic_worst_ratio = t.classic_worst_ratio.max(ratio);
        }
    }
    t
}

/// See [`targets`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Targets {
    /// Σ mean tip error over the unassumed families, mechanics, mm.
    pub unassumed_mechanics_mm: f64,
    /// The same for the baseline, mm.
    pub unassumed_baseline_mm: f64,
    /// Largest mechanics/baseline ratio of mean tip error over the unassumed families.
    pub unassumed_worst_ratio: f64,
    /// Largest ratio over the classic families.
    pub classic_worst_ratio: f64,
}

impl Targets {
    /// Summed error at most half the baseline's, no unassumed family worse by more than
    /// 10 %, no classic family worse by more than 10 %.
    pub fn met(&self) -> [bool; 3] {
        [
            self.unassumed_mechanics_mm <= 0.5 * self.unassumed_baseline_mm,
            self.unassumed_worst_ratio <= 1.1,
            self.classic_worst_ratio <= 1.1,
        ]
    }
}

/// `layout` (a planar description) with `manipulator.mechanics` set to `mechanics` and
/// `reconstruction.interpolation: mechanics`, validated.
pub fn with_mechanics(
    layout: &bragg_desc::SensorDescription,
    mechanics: &bragg_desc::Mechanics,
) -> Result<Sensor, Vec<bragg_model::Diagnostic>> {
    let mut d = layout.clone();
    match &mut d.manipulator {
        bragg_desc::Manipulator::Planar { mechanics: m, .. }
        | bragg_desc::Manipulator::Spatial { mechanics: m, .. } => *m = Some(mechanics.clone()),
    }
    d.reconstruction.interpolation = bragg_desc::Interpolation::Mechanics;
    bragg_model::validate(&d).map(|v| v.sensor)
}

/// The mechanics section of the shipped `reference-cdm-mechanics.yaml` (always `Some`:
/// the shipped file is tested to validate with it).
pub fn reference_mechanics() -> Option<bragg_desc::Mechanics> {
    let parsed = bragg_desc::parse(crate::MECHANICS_SENSOR.as_bytes());
    match parsed.ok()?.manipulator {
        bragg_desc::Manipulator::Planar { mechanics, .. } => mechanics,
        bragg_desc::Manipulator::Spatial { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensors() -> (Sensor, Sensor) {
        let desc = bragg_desc::parse(crate::REFERENCE_SENSOR.as_bytes()).expect("parses");
        let base = bragg_model::validate(&desc).expect("valid").sensor;
        let m = reference_mechanics().expect("the shipped mechanics section");
        let mech = with_mechanics(&desc, &m).expect("valid with mechanics");
        (base, mech)
    }

    #[test]
    fn both_methods_run_on_the_same_frames() {
        let (base, mech) = sensors();
        let suite = Suite {
            cases: vec!["rod-tip-force".to_owned(), "constant".to_owned()],
            steps: 3,
            noise_pm: vec![0.0, 1.0],
            trials: 2,
            seed: 7,
        };
        let report = evaluate(&base, &mech, &suite).expect("runs");
        assert_eq!(report.rows.len(), 4);
        for row in &report.rows {
            let expected = if row.noise_pm > 0.0 { 6 } else { 3 };
            assert_eq!(row.reconstructions, expected, "{row:?}");
            for f in [row.baseline, row.mechanics] {
                assert_eq!(f.rejected, 0, "{row:?}");
                assert!(f.tip_mean_mm.is_finite() && f.tip_mean_mm < 0.5, "{row:?}");
                assert!(f.tip_max_mm >= f.tip_mean_mm && f.shape_max_mm >= f.shape_mean_mm);
            }
            assert_eq!(row.mechanics.fell_back, 0, "{row:?}");
            assert_eq!(row.baseline.fell_back, 0);
        }
        // Constant curvature is a pure cable moment: the fit needs no load, and the
        // noise-free reconstruction is as close as not-a-knot's (both ≲ 10⁻² mm).
        let constant = &report.rows[2];
        assert!(constant.mechanics.tip_max_mm < 0.02, "{constant:?}");
        let t = targets(&report, 0.0);
        assert!(t.unassumed_baseline_mm > 0.0 && t.unassumed_mechanics_mm > 0.0);
    }

    #[test]
    fn a_sensor_without_mechanics_and_a_bad_noise_are_refused() {
        let (base, mech) = sensors();
        let suite = Suite {
            cases: vec!["constant".to_owned()],
            steps: 1,
            noise_pm: vec![0.0],
            trials: 1,
            seed: 1,
        };
        assert_eq!(evaluate(&base, &base, &suite), Err(Error::NotMechanics));
        let bad = Suite {
            noise_pm: vec![-1.0],
            ..suite.clone()
        };
        assert_eq!(evaluate(&base, &mech, &bad), Err(Error::Noise(-1.0)));
        let unknown = Suite {
            cases: vec!["nope".to_owned()],
            ..suite
        };
        assert!(matches!(
            evaluate(&base, &mech, &unknown),
            Err(Error::Case(_))
        ));
    }
}
