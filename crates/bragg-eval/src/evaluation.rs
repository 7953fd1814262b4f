//! `bragg evaluate`'s protocol: frames reconstructed and scored against the truth
//! `bragg simulate` wrote, as in the paper's Tables IV–V.
//!
//! An [`Evaluation`] is a state machine fed one frame row at a time:
//!
//! 1. [`Evaluation::new`] checks the truth against the plan: a truth file that names its
//!    sensor's gratings must name exactly the plan's (in any order), else it is another
//!    sensor's truth and is refused ([`GratingMismatch`]). An older truth file without
//!    `columns` is taken as it is.
//! 2. [`Evaluation::frames_to_read`]: a live source (an interrogator, say the simulator
//!    serving the simulated frames) is read for as many frames as the truth has, numbered
//!    from 0 as `bragg simulate` numbers them; a file or standard input to its end.
//! 3. [`Evaluation::frame`], per row in order: the row is matched to the truth by its
//!    frame id (an id that is not in the truth is fatal, [`NotInTruth`]); a row the
//!    source rejected keeps the source's reason; a good row without an id is rejected
//!    ([`NO_FRAME_ID`]); otherwise it is reconstructed, and a frame the engine rejects is
//!    recorded with [`describe_frame_error`](crate::describe_frame_error)'s reason; a
//!    reconstructed one is scored with [`bragg_sim::frame_metrics`] (every true
//!    centreline point's distance to the reconstructed centreline, and the tips').
//! 4. [`Evaluation::finish`]: there must be as many rows as the truth has frames (else
//!    they are frames of another run, [`CountMismatch`]); the overall figures are
//!    [`bragg_sim::overall`] over the scored frames (none when no frame was scored).
//!
//! Events of a source (connections, timeouts) are not rows; the caller reports them.
//! Rendering (JSON, markdown, messages with file names, the exit status) is the CLI's.

use std::fmt;

use bragg_compile::Plan;
use bragg_engine::{Engine, FrameError};
use bragg_io::FrameId;
use bragg_sim::{FrameMetrics, Overall};

use crate::truth_file::Truth;

/// The reason a good row without a frame id is rejected: it cannot be matched.
pub const NO_FRAME_ID: &str = "the row has no frame id to match the truth";

/// A truth whose gratings are not the plan's: another sensor's truth.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GratingMismatch {
    /// The truth sensor's name, when the file gives it.
    pub truth_sensor: Option<String>,
    /// The truth's grating columns, as the file lists them.
    pub truth_columns: Vec<String>,
    /// The plan's sensor name.
    pub sensor: String,
    /// The plan's grating columns, in its order.
    pub columns: Vec<String>,
}

impl fmt::Display for GratingMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the truth is of a sensor{} with the gratings [{}], but `{}` has [{}]; evaluate frames against the truth simulated with them",
            self.truth_sensor
                .as_ref()
                .map(|s| format!(" `{s}`"))
                .unwrap_or_default(),
            self.truth_columns.join(", "),
            self.sensor,
            self.columns.join(", ")
        )
    }
}

impl std::error::Error for GratingMismatch {}

/// A row whose frame id is not in the truth (fatal: the frames are not the truth's).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NotInTruth {
    /// The row's line (its item number, live).
    pub line: u64,
    /// Its id.
    pub id: FrameId,
}

impl fmt::Display for NotInTruth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {}: frame {} is not in the truth",
            self.line,
            bragg_io::excerpt(self.id.to_string().as_bytes())
        )
    }
}

impl std::error::Error for NotInTruth {}

/// Fewer or more rows than the truth has frames: they are not from the same run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CountMismatch {
    /// Rows read (scored and rejected).
    pub rows: usize,
    /// Frames in the truth.
    pub truth: usize,
}

impl fmt::Display for CountMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} frames but the truth has {}: they are not from the same run",
            self.rows, self.truth
        )
    }
}

impl std::error::Error for CountMismatch {}

/// What became of one row.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameResult {
    /// Reconstructed and scored.
    Evaluated {
        /// Its frame id.
        frame: FrameId,
        /// Its line (item number, live).
        line: u64,
        /// The truth's tip angle, degrees.
        tip_angle_deg: f64,
        /// Its errors against the truth, mm.
        metrics: FrameMetrics,
    },
    /// Not scored: rejected by the source or the engine, or without an id.
    Rejected {
        /// Its frame id ([`FrameId::None`] when it has none).
        frame: FrameId,
        /// Its line (item number, live).
        line: u64,
        /// Why, in words.
        reason: String,
    },
}

impl FrameResult {
    /// The row's frame id.
    pub fn frame(&self) -> &FrameId {
        match self {
            FrameResult::Evaluated { frame, .. } | FrameResult::Rejected { frame, .. } => frame,
        }
    }

    /// The row's line (item number, live).
    pub fn line(&self) -> u64 {
        match self {
            FrameResult::Evaluated { line, .. } | FrameResult::Rejected { line, .. } => *line,
        }
    }
}

/// The outcome of an evaluation: every row in order and the overall figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Every row, in the order read.
    pub frames: Vec<FrameResult>,
    /// [`bragg_sim::overall`] over the scored frames; `None` when none was scored.
    pub overall: Option<Overall>,
}

impl Report {
    /// The metrics of the scored frames, in order.
    pub fn evaluated(&self) -> impl Iterator<Item = &FrameMetrics> {
        self.frames.iter().filter_map(|f| match f {
            FrameResult::Evaluated { metrics, .. } => Some(metrics),
            FrameResult::Rejected { .. } => None,
        })
    }

    /// Rows not scored.
    pub fn rejected(&self) -> usize {
        self.frames
            .iter()
            .filter(|f| matches!(f, FrameResult::Rejected { .. }))
            .count()
    }
}

/// `bragg evaluate` under way: the engine, the truth and the rows so far (see the
/// [module](self) for the protocol).
#[derive(Debug)]
pub struct Evaluation {
    engine: Engine,
    truth: Truth,
    frames: Vec<FrameResult>,
}

impl Evaluation {
    /// Evaluate frames for `plan` against `truth`.
    ///
    /// # Errors
    /// [`GratingMismatch`]: the truth names gratings (in any order) other than the plan's.
    pub fn new(plan: Plan, truth: Truth) -> Result<Evaluation, GratingMismatch> {
        if let Some(columns) = truth.columns() {
            let mut theirs = columns.to_vec();
            let mut ours = plan.columns().to_vec();
            theirs.sort();
            ours.sort();
            if theirs != ours {
                return Err(GratingMismatch {
                    truth_sensor: truth.sensor().map(str::to_owned),
                    truth_columns: columns.to_vec(),
                    sensor: plan.name().to_owned(),
                    columns: plan.columns().to_vec(),
                });
            }
        }
        Ok(Evaluation {
            engine: Engine::new(plan),
            truth,
            frames: Vec::new(),
        })
    }

    /// Reconstruct against these reference wavelengths (nm, in the plan's column order)
    /// instead of the description's ([`Engine::set_reference`]).
    ///
    /// # Errors
    /// The engine's, for a reference of the wrong length or with an unusable value.
    pub fn set_reference(&mut self, reference_nm: &[f64]) -> Result<(), FrameError> {
        self.engine.set_reference(reference_nm)
    }

    /// The plan frames are reconstructed with.
    pub fn plan(&self) -> &Plan {
        self.engine.plan()
    }

    /// The truth frames are scored against.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// How many frames to read from the source: as many as the truth has from a live
    /// source (which does not end by itself), `None` (to its end) from a file or standard
    /// input.
    pub fn frames_to_read(&self, live: bool) -> Option<u64> {
        live.then_some(self.truth.len() as u64)
    }

    /// The next row: its line (item number, live), its frame id, and its wavelengths (nm,
    /// in the plan's column order) or the source's reason for rejecting it. Returns what
    /// became of it (also kept for [`finish`](Self::finish)).
    ///
    /// # Errors
    /// [`NotInTruth`]: the row has an id the truth does not have (whether or not the
    /// source rejected it). Nothing is recorded then; the evaluation should end.
    pub fn frame(
        &mut self,
        line: u64,
        id: FrameId,
        wavelengths_nm: Result<&[f64], String>,
    ) -> Result<&FrameResult, NotInTruth> {
        let expected = match &id {
            FrameId::None => None,
            id => match self.truth.frame(&id.to_string()) {
                Some(expected) => Some(expected),
                None => {
                    return Err(NotInTruth {
                        line,
                        id: id.clone(),
                    });
                }
            },
        };
        let rejected = |reason: String| FrameResult::Rejected {
            frame: id.clone(),
            line,
            reason,
        };
        let result = match (wavelengths_nm, expected) {
            (Err(reason), _) => rejected(reason),
            (Ok(_), None) => rejected(NO_FRAME_ID.to_owned()),
            (Ok(wavelengths), Some(expected)) => match self.engine.reconstruct(wavelengths) {
                Ok(frame) => FrameResult::Evaluated {
                    frame: id.clone(),
                    line,
                    tip_angle_deg: expected.tip_angle_deg,
                    metrics: bragg_sim::frame_metrics(
                        &expected.centerline,
                        expected.tip,
                        &frame.centerline,
                        frame.tip,
                    ),
                },
                Err(e) => rejected(crate::describe_frame_error(&e, self.engine.plan())),
            },
        };
        let index = self.frames.len();
        self.frames.push(result);
        Ok(&self.frames[index])
    }

    /// Rows so far.
    pub fn rows(&self) -> usize {
        self.frames.len()
    }

    /// The report, once the source has ended.
    ///
    /// # Errors
    /// [`CountMismatch`]: the rows are not as many as the truth's frames.
    pub fn finish(self) -> Result<Report, CountMismatch> {
        if self.frames.len() != self.truth.len() {
            return Err(CountMismatch {
                rows: self.frames.len(),
                truth: self.truth.len(),
            });
        }
        let mut report = Report {
            frames: self.frames,
            overall: None,
        };
        let good: Vec<FrameMetrics> = report.evaluated().copied().collect();
        report.overall = (!good.is_empty()).then(|| bragg_sim::overall(&good));
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::truth_file::parse_truth;
    use bragg_model::Sensor;

    fn sensor() -> Sensor {
        let desc = bragg_desc::parse(crate::REFERENCE_SENSOR.as_bytes()).expect("parses");
        bragg_model::validate(&desc).expect("valid").sensor
    }

    /// Three frames of the `linear` family without noise, and their truth file (ids 0,
    /// 1, 2) naming `columns` (or none).
    fn simulated(sensor: &Sensor, columns: Option<&[String]>) -> (Vec<Vec<f64>>, Truth) {
        let settings = crate::simulate::Settings {
            shape: "linear".to_owned(),
            steps: 3,
            noise_pm: 0.0,
            temperature_k: 0.0,
            grating_average: false,
            twist_rate_rad_per_mm: 0.0,
            seed: 1,
        };
        let sim = crate::simulate::run(sensor, sensor, &settings).expect("simulates");
        let frames: Vec<serde_json::Value> = sim
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| {
                serde_json::json!({
                    "frame": i,
                    "centerline_mm": f.truth.centerline,
                    "tip_mm": f.truth.tip,
                    "tip_angle_deg": f.truth.tip_angle_rad.to_degrees(),
                })
            })
            .collect();
        let mut json = serde_json::json!({ "sensor": "truth-sensor", "frames": frames });
        if let Some(columns) = columns {
            json["columns"] = serde_json::json!(columns);
        }
        let truth = parse_truth(json.to_string().as_bytes()).expect("a truth");
        let wavelengths = sim.frames.into_iter().map(|f| f.wavelengths_nm).collect();
        (wavelengths, truth)
    }

    fn setup() -> (Vec<Vec<f64>>, Evaluation) {
        let sensor = sensor();
        let plan = bragg_compile::compile(&sensor);
        let (frames, truth) = simulated(&sensor, Some(plan.columns()));
        (
            frames,
            Evaluation::new(plan, truth).expect("the same gratings"),
        )
    }

    #[test]
    fn a_truth_of_other_gratings_is_refused() {
        let sensor = sensor();
        let plan = bragg_compile::compile(&sensor);
        let mut theirs = plan.columns().to_vec();
        theirs[0] = "f9.aa9".to_owned();
        let (_, truth) = simulated(&sensor, Some(&theirs));
        let e = Evaluation::new(plan.clone(), truth).expect_err("other gratings");
        assert_eq!(e.truth_sensor.as_deref(), Some("truth-sensor"));
        assert_eq!(e.truth_columns, theirs);
        assert_eq!(e.sensor, plan.name());
        assert_eq!(e.columns, plan.columns());
        assert_eq!(
            e.to_string(),
            format!(
                "the truth is of a sensor `truth-sensor` with the gratings [{}], but `{}` has [{}]; evaluate frames against the truth simulated with them",
                theirs.join(", "),
                plan.name(),
                plan.columns().join(", ")
            )
        );
        // One grating fewer is another sensor too.
        let (_, truth) = simulated(&sensor, Some(&plan.columns()[1..]));
        assert!(Evaluation::new(plan, truth).is_err());
    }

    #[test]
    fn the_same_gratings_in_another_order_or_none_named_are_accepted() {
        let sensor = sensor();
        let plan = bragg_compile::compile(&sensor);
        let mut reversed = plan.columns().to_vec();
        reversed.reverse();
        assert_ne!(reversed, plan.columns());
        let (_, truth) = simulated(&sensor, Some(&reversed));
        assert!(Evaluation::new(plan.clone(), truth).is_ok());
        let (_, truth) = simulated(&sensor, None);
        assert!(Evaluation::new(plan, truth).is_ok());
    }

    #[test]
    fn a_live_source_is_read_for_the_truth_frames() {
        let (_, evaluation) = setup();
        assert_eq!(evaluation.frames_to_read(true), Some(3));
        assert_eq!(evaluation.frames_to_read(false), None);
    }

    #[test]
    fn a_good_frame_is_scored_by_the_simulators_metrics() {
        let (frames, mut evaluation) = setup();
        let mut engine = Engine::new(evaluation.plan().clone());
        let mut direct = Vec::new();
        for (i, w) in frames.iter().enumerate() {
            let expected = evaluation
                .truth()
                .frame(&i.to_string())
                .expect("in the truth");
            let reconstructed = engine.reconstruct(w).expect("reconstructs");
            let want = bragg_sim::frame_metrics(
                &expected.centerline,
                expected.tip,
                &reconstructed.centerline,
                reconstructed.tip,
            );
            let tip_angle = expected.tip_angle_deg;
            let line = i as u64 + 2;
            let got = evaluation
                .frame(line, FrameId::Integer(i as i64), Ok(w))
                .expect("in the truth");
            assert_eq!(
                got,
                &FrameResult::Evaluated {
                    frame: FrameId::Integer(i as i64),
                    line,
                    tip_angle_deg: tip_angle,
                    metrics: want,
                }
            );
            direct.push(want);
        }
        // Noise-free frames of the engine's own model: the errors are tiny.
        assert!(direct.iter().all(|m| m.shape_max_mm < 0.05), "{direct:?}");
        let report = evaluation.finish().expect("as many rows as the truth");
        assert_eq!(report.rejected(), 0);
        assert_eq!(report.evaluated().copied().collect::<Vec<_>>(), direct);
        assert_eq!(report.overall, Some(bragg_sim::overall(&direct)));
    }

    #[test]
    fn a_row_index_id_matches_the_truth_as_spelled() {
        // A file without a `frame` column: ids are the data-row indices.
        let (frames, mut evaluation) = setup();
        let got = evaluation
            .frame(2, FrameId::Index(1), Ok(&frames[1]))
            .expect("in the truth");
        assert!(matches!(got, FrameResult::Evaluated { .. }), "{got:?}");
    }

    #[test]
    fn an_id_not_in_the_truth_is_fatal_even_on_a_rejected_row() {
        let (frames, mut evaluation) = setup();
        let e = evaluation
            .frame(5, FrameId::Integer(7), Ok(&frames[0]))
            .expect_err("not in the truth");
        assert_eq!(
            e,
            NotInTruth {
                line: 5,
                id: FrameId::Integer(7)
            }
        );
        assert_eq!(e.to_string(), "line 5: frame 7 is not in the truth");
        let e = evaluation
            .frame(6, FrameId::Text("x".to_owned()), Err("bad row".to_owned()))
            .expect_err("not in the truth");
        assert_eq!(e.id, FrameId::Text("x".to_owned()));
        assert_eq!(evaluation.rows(), 0);
    }

    #[test]
    fn a_row_without_an_id_is_rejected_unless_the_source_already_was() {
        let (frames, mut evaluation) = setup();
        let got = evaluation
            .frame(3, FrameId::None, Ok(&frames[0]))
            .expect("recorded")
            .clone();
        assert_eq!(
            got,
            FrameResult::Rejected {
                frame: FrameId::None,
                line: 3,
                reason: NO_FRAME_ID.to_owned(),
            }
        );
        assert_eq!(NO_FRAME_ID, "the row has no frame id to match the truth");
        // The source's own reason comes first.
        let got = evaluation
            .frame(
                4,
                FrameId::None,
                Err("value `x` is not a number".to_owned()),
            )
            .expect("recorded");
        assert_eq!(
            got,
            &FrameResult::Rejected {
                frame: FrameId::None,
                line: 4,
                reason: "value `x` is not a number".to_owned(),
            }
        );
        // A rejected row with an id in the truth keeps the source's reason.
        let got = evaluation
            .frame(5, FrameId::Integer(2), Err("a missing peak".to_owned()))
            .expect("recorded");
        assert_eq!(got.frame(), &FrameId::Integer(2));
        assert_eq!(got.line(), 5);
        assert!(matches!(got, FrameResult::Rejected { reason, .. } if reason == "a missing peak"));
        let report = evaluation.finish().expect("three rows, three frames");
        assert_eq!(report.rejected(), 3);
        assert_eq!(report.evaluated().count(), 0);
        assert_eq!(report.overall, None);
    }

    #[test]
    fn a_frame_the_engine_rejects_is_described_in_words() {
        let (frames, mut evaluation) = setup();
        let mut bad = frames[0].clone();
        bad[1] = f64::NAN;
        let mut engine = Engine::new(evaluation.plan().clone());
        let want = crate::describe_frame_error(
            &engine.reconstruct(&bad).expect_err("not finite"),
            engine.plan(),
        );
        let got = evaluation
            .frame(2, FrameId::Integer(0), Ok(&bad))
            .expect("recorded");
        assert!(matches!(got, FrameResult::Rejected { reason, .. } if *reason == want));
        assert!(want.contains("is not a finite number"), "{want}");
    }

    #[test]
    fn the_rows_must_be_as_many_as_the_truth_frames() {
        let (frames, mut evaluation) = setup();
        for (i, w) in frames.iter().take(2).enumerate() {
            evaluation
                .frame(i as u64 + 2, FrameId::Integer(i as i64), Ok(w))
                .expect("in the truth");
        }
        let e = evaluation.finish().expect_err("two rows, three frames");
        assert_eq!(e, CountMismatch { rows: 2, truth: 3 });
        assert_eq!(
            e.to_string(),
            "2 frames but the truth has 3: they are not from the same run"
        );
        // One row too many (an id twice) is a mismatch too.
        let (frames, mut evaluation) = setup();
        for i in [0, 1, 2, 2] {
            evaluation
                .frame(i + 2, FrameId::Integer(i as i64), Ok(&frames[i as usize]))
                .expect("in the truth");
        }
        assert_eq!(
            evaluation.finish().expect_err("four rows"),
            CountMismatch { rows: 4, truth: 3 }
        );
    }
}
