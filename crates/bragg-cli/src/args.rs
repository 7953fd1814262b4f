//! Command-line arguments (clap derive). The CLI maps these onto library types; no
//! library crate sees clap.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// Bragg: fiber Bragg grating shape sensing, from a YAML sensor description.
#[derive(Debug, Parser)]
#[command(
    name = "bragg",
    version,
    about = "Bragg: fiber Bragg grating shape sensing from a YAML sensor description",
    long_about = None,
    after_help = "Exit status (every command): 0 success; 1 unusable input, or an output that is one of the inputs; 2 usage; 3 some frames rejected, the rest written (reconstruct, evaluate); 4 the output could not be written (disk full); 141 standard output closed by its reader (| head), quietly."
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate sensor descriptions and print what the engine derives from them.
    Check {
        /// Sensor description files (YAML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Print the compiled reconstruction plan of a sensor (what every frame will run).
    Compile {
        /// Sensor description (YAML).
        sensor: PathBuf,
        /// Override the description's output sample count (at least 2).
        #[arg(long, value_parser = parse_samples)]
        samples: Option<usize>,
    },
    /// Reconstruct shapes from frames of wavelengths (CSV: one column per grating,
    /// `<fiber id>.<node id>`, in nm; optional `frame` and `time_s`).
    ///
    /// Exit status: 0 every frame good; 3 some frames rejected (each reported as an error
    /// record and on stderr, the rest written); 1 unusable input; 2 usage; 4 the output
    /// could not be written; 141 stdout closed by its reader. Lines are at most 1 MiB; a
    /// quote never spans lines; a last line without its newline is an error record.
    ///
    /// Environment: `BRAGG_SIMD=avx512|avx2|baseline` picks the build of the planar walk
    /// (default: the fastest the processor has); every build gives the same bits.
    Reconstruct {
        /// Sensor description (YAML).
        sensor: PathBuf,
        /// Frames CSV; `-` or absent reads stdin; or an interrogator:
        /// `sm130://HOST[:PORT][?mode=unbuffered|buffered|streaming]` (port 1852; polls
        /// the latest acquisition, the instrument's buffer, or reads its stream),
        /// `hyperion://HOST[:PORT]
        /// [?stream_port=N]` (port 51971, the peak stream on the next port). An
        /// interrogator needs the sensor's `acquisition` section; Ctrl-C ends its run
        /// cleanly (outputs complete, exit 0 or 3), a second Ctrl-C at once (exit 130).
        frames: Option<PathBuf>,
        /// Reference wavelengths CSV (same columns): the mean of its rows replaces the
        /// description's reference wavelengths; or an interrogator URL: the mean of 200
        /// frames, captured (and refused when the sensor moved) as `bragg reference` does.
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Interrogator: stop after N frames (good or rejected).
        #[arg(long = "frames", id = "frame_count", value_name = "N")]
        frame_count: Option<u64>,
        /// Interrogator: stop after T seconds.
        #[arg(long, value_name = "T")]
        duration_s: Option<f64>,
        /// Interrogator: no frame for T seconds is reported and the connection reopened
        /// [default: 2].
        #[arg(long, value_name = "T")]
        timeout_s: Option<f64>,
        /// Interrogator: write every raw frame, assigned to its columns, with the
        /// interrogator's fields, as a frames CSV (replaying it reproduces the output).
        #[arg(long, value_name = "RAW.csv")]
        record: Option<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = OutputFormat::Jsonl)]
        format: OutputFormat,
        /// Override the description's output sample count (at least 2).
        #[arg(long, value_parser = parse_samples)]
        samples: Option<usize>,
        /// Output file; stdout if absent.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Add each frame's linearised spread under wavelength noise (independent, σ per
        /// grating; reference noise not included): JSON gets `tip_std_mm` and
        /// `point_std_mm` (one per centreline point), CSV a `std_mm` column, in mm.
        #[arg(long)]
        uncertainty: bool,
        /// Interrogator noise σ per wavelength for `--uncertainty`, pm [default: 1].
        #[arg(long, value_parser = parse_noise, requires = "uncertainty")]
        noise_pm: Option<f64>,
        /// Live OpenIGTLink output.
        #[command(flatten)]
        igtl: crate::igtl::IgtlArgs,
    },
    /// Simulate frames of wavelengths for a named family of manipulator shapes (the
    /// forward model), in the input format of `bragg reconstruct` — or, with `--jig`, a
    /// calibration jig's recordings in the input format of `bragg calibrate`.
    ///
    /// Exit status: 0 written; 1 unusable input, a shape the sensor cannot follow or an
    /// output that is an input; 2 usage; 4 an output could not be written.
    Simulate {
        /// Sensor description (YAML): its gratings name the columns.
        sensor: PathBuf,
        /// Shape family: a planar one, or (for a spatial manipulator only) one of the
        /// spatial families bend-direction, bend-twisting, helix, s-curve-3d,
        /// random-smooth-3d.
        #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(bragg_sim::ALL_SHAPES),
              required_unless_present = "jig", conflicts_with = "jig")]
        shape: Option<String>,
        /// Record a calibration jig instead of shapes: every groove of `--grooves` (bent
        /// over `--arc-length-mm`) in every direction of `--directions`, `--trials` times,
        /// as `groove_deg,arc_length_mm,direction_deg,trial,<gratings>` for `bragg
        /// calibrate`. The manipulator lies in the grooves with the sensor in its channel
        /// (the jig of `calibrate gains`), or with `--alone` the sensor by itself (the jig
        /// of `calibrate geometry | matrix | twist`).
        #[arg(long, conflicts_with_all = ["truth", "grating_average", "twist_rate_rad_per_mm"])]
        jig: bool,
        /// Jig grooves: `FROM:TO:STEP` in degrees (ends included) or a list `-30,0,30`.
        #[arg(long, default_value = "-90:90:10", allow_hyphen_values = true, requires = "jig", value_parser = parse_grooves)]
        grooves: Grooves,
        /// Jig bending directions in the sensor frame, degrees (0 in-plane, 90 toward +z).
        #[arg(long, value_delimiter = ',', default_value = "0", allow_negative_numbers = true, requires = "jig", value_parser = parse_finite)]
        directions: Vec<f64>,
        /// Recordings per jig groove.
        #[arg(long, default_value_t = 1, requires = "jig", value_parser = parse_steps)]
        trials: usize,
        /// The sensor alone in the jig's grooves (no channel offset, no friction).
        #[arg(long, requires = "jig")]
        alone: bool,
        /// The arc length each jig groove bends, mm [default: the flexible length].
        #[arg(long, requires = "jig", value_parser = parse_finite)]
        arc_length_mm: Option<f64>,
        /// Frames (the family's sweep is spread over them, ends included).
        #[arg(long, default_value_t = 19, value_parser = parse_steps)]
        steps: usize,
        /// Gaussian interrogator noise σ added to every wavelength, pm.
        #[arg(long, default_value_t = 0.0, value_parser = parse_noise)]
        noise_pm: f64,
        /// Temperature change of every grating against the reference, K.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_finite)]
        temperature_k: f64,
        /// Average each grating's strain over its length (default: the value at its centre).
        #[arg(long)]
        grating_average: bool,
        /// The fiber twists at this constant rate, rad per mm (spatial families on a
        /// spatial sensor): every core turns with the section, and helically wound cores
        /// wind tighter (positive: with a right-handed helix) and stretch.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_finite)]
        twist_rate_rad_per_mm: f64,
        /// The sensor that makes the wavelengths (miscalibrated geometry, gains, twist);
        /// default: SENSOR itself.
        #[arg(long)]
        truth_sensor: Option<PathBuf>,
        /// Seed of the noise and of `random-smooth` shapes.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Frames CSV to write.
        #[arg(short, long)]
        output: PathBuf,
        /// Truth JSON to write (centrelines, tips, node values) for `bragg evaluate`.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Straight-reference CSV to write: one row, with noise if any.
        #[arg(long)]
        reference_out: Option<PathBuf>,
    },
    /// Reconstruct simulated frames and report shape and tip errors against the truth
    /// (the paper's Tables IV–V).
    ///
    /// Exit status: 0 every frame evaluated; 3 some frames rejected by the engine; 1
    /// unusable input; 2 usage.
    Evaluate {
        /// Sensor description (YAML) to reconstruct with.
        sensor: PathBuf,
        /// Frames CSV (from `bragg simulate`), `-` for stdin, or an interrogator URL (as
        /// for `reconstruct`; `bragg serve` serving the simulated frames): as many frames
        /// as the truth has, matched to it by their index.
        frames: PathBuf,
        /// Truth JSON (from `bragg simulate --truth`).
        #[arg(long)]
        truth: PathBuf,
        /// Reference wavelengths CSV: the mean of its rows replaces the description's; or
        /// an interrogator URL (the mean of 200 frames, as `bragg reference` captures).
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Report format.
        #[arg(long, value_enum, default_value_t = ReportFormat::Md)]
        format: ReportFormat,
    },
    /// Put candidate layouts side by side on the same case suite: shape and tip errors
    /// under noise, temperature leakage, noise sensitivity, strain-limit curvature, node
    /// condition, time per frame — or why a layout cannot carry a case.
    ///
    /// Each layout reconstructs its own forward model's frames; cases are made for each
    /// layout's flexible length. Exit status: 0 compared; 1 an invalid description or
    /// unwritable plot; 2 usage.
    Compare {
        /// Sensor descriptions (YAML), one per layout.
        #[arg(required = true)]
        sensors: Vec<PathBuf>,
        /// Cases (shape families), comma-separated; default: constant, s-curve,
        /// obstacle-proximal, -middle, -distal, contact-proximal, -middle, -distal,
        /// random-smooth, and when a layout is spatial also bend-direction, bend-twisting,
        /// helix, s-curve-3d, random-smooth-3d (a planar layout cannot carry those).
        #[arg(long, value_delimiter = ',',
              value_parser = clap::builder::PossibleValuesParser::new(bragg_sim::ALL_SHAPES))]
        cases: Vec<String>,
        /// Frames per case (the family's sweep, ends included).
        #[arg(long, default_value_t = 7, value_parser = parse_steps)]
        steps: usize,
        /// Interrogator noise levels σ, pm, comma-separated; the first is the noise of
        /// the case errors, every level > 0 gets a noise-sensitivity figure.
        #[arg(long, value_delimiter = ',', default_value = "1", value_parser = parse_noise)]
        noise_pm: Vec<f64>,
        /// Temperature changes of the leakage test on a straight sensor, K, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "10", allow_negative_numbers = true,
              value_parser = parse_temperature_change)]
        temperature_k: Vec<f64>,
        /// Noisy trials per frame (σ > 0).
        #[arg(long, default_value_t = 20, value_parser = parse_steps)]
        trials: usize,
        /// Seed of the noise and of `random-smooth` shapes.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Report format.
        #[arg(long, value_enum, default_value_t = CompareFormat::Md)]
        format: CompareFormat,
        /// Also write an SVG bar chart of the mean tip error per case, by layout.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Calibrate a sensor from jig data (paper §IV-C) and write the calibrated
    /// description (validated; a provenance note appended). The report goes to stdout.
    ///
    /// Exit status: 0 written; 1 unusable input, a calibration that cannot be done, or one
    /// refused (the jig determined nothing, or its groove signs look flipped and
    /// `--allow-sign-flip` was not given; nothing is written); 2 usage; 4 the description
    /// or the report could not be written.
    #[command(subcommand)]
    Calibrate(CalibrateCommand),
    /// Run the paper's experiments on the embedded reference sensor, simulated: the
    /// calibration protocol, free bending and straightening under noise, obstacles and
    /// contacts — printed as analogues of Tables II–V beside the paper's figures.
    Demo {
        /// Interrogator noise levels, pm (free bending runs at each).
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 1.0, 5.0])]
        noise_pm: Vec<f64>,
        /// Noisy trials per shape (the paper sampled five times per step).
        #[arg(long, default_value_t = 5)]
        trials: usize,
        /// Seed of the noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// SVG of reconstructed against true centrelines.
        #[arg(long, default_value = "bragg-demo.svg")]
        svg: PathBuf,
        /// Do not write the SVG.
        #[arg(long)]
        no_svg: bool,
    },
    /// Show the shape live in a browser: serve a page on 127.0.0.1 that draws the
    /// centreline, the tip trace, node curvatures against the strain limit, rejected
    /// frames and the frame rate. The first stdout line is `listening on
    /// http://HOST:PORT/`. Runs until interrupted.
    View {
        /// Sensor description (YAML).
        sensor: PathBuf,
        /// Frames CSV, replayed at its recorded rate (`time_s`; 100 frames/s without
        /// it), `-` for stdin as it comes, or an interrogator (`sm130://HOST[:PORT]`,
        /// `hyperion://HOST[:PORT]`, as for `reconstruct`).
        source: PathBuf,
        /// Port on 127.0.0.1 (0 picks a free one).
        #[arg(long, default_value_t = 0)]
        port: u16,
    },
    /// Capture a straight reference: the per-grating mean of N frames of the sensor held
    /// straight and still, in the format `--reference` reads, and their spread (the
    /// standard deviation per grating, on stderr and in `--report`).
    ///
    /// The capture is refused (exit 1, nothing written) when any grating's spread
    /// exceeds 5 × the interrogator's noise σ (`--noise-pm`): the sensor moved or the
    /// temperature drifted; when a frame is rejected; or when fewer frames than asked
    /// arrived. Exit status: 0 written; 1 refused or unusable input; 2 usage; 4 the
    /// output could not be written.
    Reference {
        /// Sensor description (YAML).
        sensor: PathBuf,
        /// Frames CSV, `-` for stdin, or an interrogator (`sm130://HOST[:PORT]`,
        /// `hyperion://HOST[:PORT]`, as for `reconstruct`).
        source: PathBuf,
        /// Frames to average [default: 200 from an interrogator; every row of a file].
        #[arg(long = "frames", id = "frame_count", value_name = "N", value_parser = parse_reference_frames)]
        frame_count: Option<u64>,
        /// Interrogator: stop after T seconds (fewer frames than asked is a refusal).
        #[arg(long, value_name = "T")]
        duration_s: Option<f64>,
        /// Interrogator: no frame for T seconds is reported and the connection reopened
        /// [default: 2].
        #[arg(long, value_name = "T")]
        timeout_s: Option<f64>,
        /// The interrogator's wavelength noise σ, pm: a spread above 5 σ refuses.
        #[arg(long, default_value_t = bragg_acq::reference::DEFAULT_NOISE_PM, value_parser = parse_noise)]
        noise_pm: f64,
        /// The reference wavelengths CSV to write (one row: the means); stdout if absent.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Also write the capture's statistics as JSON (written when refused too).
        #[arg(long, value_name = "REPORT.json")]
        report: Option<PathBuf>,
    },
    /// Write one self-contained HTML page of a recording: shape snapshots, the tip
    /// trajectory, curvature per node over time, and error statistics against a truth.
    Report {
        /// JSON Lines from `bragg reconstruct`.
        recording: PathBuf,
        /// Truth JSON from `bragg simulate --truth`.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// The HTML file to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Time the compiled pipeline in memory on synthetic frames (no file I/O).
    ///
    /// Environment: `BRAGG_SIMD=avx512|avx2|baseline` picks the build of the planar walk
    /// (default: the fastest the processor has; the report names the one that ran); every
    /// build gives the same bits.
    Bench {
        /// Sensor description (YAML).
        sensor: PathBuf,
        /// Frames per run.
        #[arg(long, default_value_t = 10_000)]
        frames: usize,
        /// Override the description's output sample count (at least 2).
        #[arg(long, value_parser = parse_samples)]
        samples: Option<usize>,
        /// Timed runs (the median is reported).
        #[arg(long, default_value_t = 7)]
        runs: usize,
        /// Output format.
        #[arg(long, value_enum, default_value_t = BenchFormat::Text)]
        format: BenchFormat,
    },
    /// Serve the wavelengths of a frames file as an interrogator does, on loopback by
    /// default (for tests, demos and benches). The first line on stdout is `listening on
    /// HOST:PORT` (Hyperion: `listening on HOST:PORT (commands), HOST:PORT (peaks)`).
    ///
    /// Exit status: 1 unusable input or address; 2 usage. It serves until killed.
    Serve {
        /// The instrument to act as.
        #[arg(value_enum)]
        protocol: ServeProtocol,
        /// Sensor description (YAML) with an `acquisition` section.
        sensor: PathBuf,
        /// Frames CSV (for example from `bragg simulate`).
        frames: PathBuf,
        /// Address to listen on (port 0: a free port).
        #[arg(long, default_value = "127.0.0.1:0")]
        bind: std::net::SocketAddr,
        /// Release rows at R Hz, as acquisitions: `#GET_UNBUFFERED_DATA` (and
        /// `#GetPeaks`) gets the latest, sm130 `#GET_DATA` the oldest not yet served (of
        /// the last 4096), a stream every one in order. Without it each poll or streamed
        /// frame is the next row.
        #[arg(long, value_name = "R")]
        rate_hz: Option<f64>,
        /// Start again at the first row after the last.
        #[arg(long = "loop")]
        looping: bool,
        /// Fault injection: drop a peak in every K-th frame.
        #[arg(long, value_name = "K")]
        drop_every: Option<u64>,
        /// Fault injection: add a ghost peak outside every window in every K-th frame.
        #[arg(long, value_name = "K")]
        ghost_every: Option<u64>,
        /// Fault injection: close each connection after N frames.
        #[arg(long, value_name = "N")]
        disconnect_after: Option<u64>,
        /// Fault injection: stop answering after N frames.
        #[arg(long, value_name = "N")]
        stall_after: Option<u64>,
        /// sm130 counts per nm [default: 1000000].
        #[arg(long)]
        granularity: Option<u32>,
    },
    /// Write the JSON schema of the description language.
    Schema {
        /// Directory to write `sensor.schema.json` into; stdout if absent.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

/// Report format of `bragg check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable text.
    Text,
    /// One JSON object per file (JSON Lines for several files).
    Json,
}

/// Report format of `bragg bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchFormat {
    /// Human-readable text.
    Text,
    /// One JSON object.
    Json,
}

/// Output format of `bragg reconstruct`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// One JSON object per frame (JSON Lines).
    Jsonl,
    /// A long table `frame,s_mm,x_mm,y_mm[,z_mm]`.
    Csv,
}

/// `--samples`: a whole number from 2 (both ends of the centreline) to
/// [`bragg_model::MAX_SAMPLES`], by the model's own rule.
fn parse_samples(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) => bragg_model::Samples::new(n)
            .map(bragg_model::Samples::get)
            .map_err(|e| e.to_string()),
        Err(e) => Err(format!("not a whole number: {e}")),
    }
}

/// Report format of `bragg evaluate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// Markdown tables, laid out like the paper's Tables IV–V.
    Md,
    /// One JSON object `{"frames": [...], "overall": {...}}`.
    Json,
}

/// `--grooves`: a range or a list of groove angles, degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct Grooves(pub Vec<f64>);

fn parse_grooves(text: &str) -> Result<Grooves, String> {
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() == 3 {
        let v: Vec<f64> = parts
            .iter()
            .map(|p| parse_finite(p.trim()))
            .collect::<Result<_, _>>()?;
        return bragg_eval::jig::groove_range(v[0], v[1], v[2])
            .map(Grooves)
            .ok_or_else(|| {
                format!(
                    "FROM:TO:STEP needs FROM ≤ TO and a positive STEP, with at most {} grooves",
                    bragg_eval::jig::MAX_ROWS
                )
            });
    }
    if parts.len() != 1 {
        return Err("a range FROM:TO:STEP or a list of angles such as -30,0,30".to_owned());
    }
    text.split(',')
        .map(|p| parse_finite(p.trim()))
        .collect::<Result<Vec<_>, _>>()
        .map(Grooves)
}

/// `--steps` (and `--trials`): a whole number from 1 to [`bragg_sim::MAX_STEPS`].
fn parse_steps(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if (1..=bragg_sim::MAX_STEPS).contains(&n) => Ok(n),
        Ok(0) => Err("at least one frame is needed".to_owned()),
        Ok(n) => Err(format!(
            "at most {} are allowed, got {n}",
            bragg_sim::MAX_STEPS
        )),
        Err(e) => Err(format!("not a whole number: {e}")),
    }
}

/// A finite number.
fn parse_finite(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("a finite number is needed, got {v}")),
        Err(e) => Err(format!("not a number: {e}")),
    }
}

/// `--noise-pm`: a finite number ≥ 0.
fn parse_noise(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v >= 0.0 && v.is_finite() => Ok(v),
        Ok(v) => Err(format!(
            "a standard deviation is finite and non-negative, got {v}"
        )),
        Err(e) => Err(format!("not a number: {e}")),
    }
}

/// What `bragg calibrate` fits.
#[derive(Debug, Subcommand)]
pub enum CalibrateCommand {
    /// Polar lever arms r, α per core (eq. 21, Levenberg–Marquardt), the sensor alone in
    /// the grooves; reports residuals, standard errors and identifiability.
    Geometry(CalibrateArgs),
    /// The node matrices' bending columns (linear least squares), the sensor alone in
    /// grooves of at least two bending directions; writes Cartesian lever arms.
    Matrix(CalibrateArgs),
    /// Friction gains C_p, C_n (eq. 22), the manipulator with the sensor in its channel
    /// in in-plane grooves.
    Gains(CalibrateArgs),
    /// Twist offsets (circular mean of φ' − φ_gt), the sensor alone in in-plane grooves.
    Twist(CalibrateArgs),
}

/// Inputs and output of `bragg calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Sensor description (YAML) to start from.
    pub sensor: PathBuf,
    /// Jig CSV: `groove_deg` (signed), `arc_length_mm`, optional `direction_deg` (default 0)
    /// and `trial`, and one column per grating `<fiber id>.<node id>` (nm). Trials at one
    /// groove are averaged.
    pub jig: PathBuf,
    /// Reference wavelengths CSV (the straight sensor: a frame file with the same grating
    /// columns, optionally `frame` and `time_s`): the mean of its rows; or an interrogator
    /// URL: the mean of 200 frames captured as `bragg reference` does; default the
    /// description's reference wavelengths.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// A second jig CSV to validate the calibrated sensor on.
    #[arg(long)]
    pub validate: Option<PathBuf>,
    /// The calibrated description to write (YAML).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write gains fitted from a jig most of whose grooves read with the opposite
    /// deflection sign (refused by default: the jig's or the sensor's signs look flipped).
    #[arg(long)]
    pub allow_sign_flip: bool,
}

/// Report format of `bragg compare`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CompareFormat {
    /// Markdown tables: the layouts, then tip and shape errors per case.
    Md,
    /// One JSON object `{"settings": {...}, "layouts": [...]}`.
    Json,
    /// One row per layout × case.
    Csv,
}

/// `--temperature-k` of `bragg compare`: a finite number other than 0.
fn parse_temperature_change(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v != 0.0 => Ok(v),
        Ok(v) => Err(format!(
            "a finite temperature change other than 0 is needed, got {v}"
        )),
        Err(e) => Err(format!("not a number: {e}")),
    }
}

/// The instruments `bragg serve` acts as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ServeProtocol {
    /// Micron Optics / Luna x30 core (sm130), polled (latest or buffered) or streaming.
    Sm130,
    /// Luna Hyperion x55: commands and a peak stream.
    Hyperion,
}

/// `bragg reference --frames`: at least [`bragg_acq::reference::MIN_FRAMES`].
fn parse_reference_frames(text: &str) -> Result<u64, String> {
    let min = bragg_acq::reference::MIN_FRAMES;
    match text.parse::<u64>() {
        Ok(n) if n >= min => Ok(n),
        Ok(_) => Err(format!("a spread needs at least {min} frames")),
        Err(e) => Err(format!("not a whole number: {e}")),
    }
}
