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
    Reconstruct {
        /// Sensor description (YAML).
        sensor: PathBuf,
        /// Frames CSV; `-` or absent reads stdin.
        frames: Option<PathBuf>,
        /// Reference wavelengths CSV (same columns): the mean of its rows replaces the
        /// description's reference wavelengths.
        #[arg(long)]
        reference: Option<PathBuf>,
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
    },
    /// Simulate frames of wavelengths for a named family of manipulator shapes (the
    /// forward model), in the input format of `bragg reconstruct`.
    ///
    /// Exit status: 0 written; 1 unusable input, a shape the sensor cannot follow or an
    /// output that is an input; 2 usage; 4 an output could not be written.
    Simulate {
        /// Sensor description (YAML): its gratings name the columns.
        sensor: PathBuf,
        /// Shape family: a planar one, or (for a spatial manipulator only) one of the
        /// spatial families bend-direction, bend-twisting, helix, s-curve-3d,
        /// random-smooth-3d.
        #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(bragg_sim::ALL_SHAPES))]
        shape: String,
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
        /// Frames CSV (from `bragg simulate`).
        frames: PathBuf,
        /// Truth JSON (from `bragg simulate --truth`).
        #[arg(long)]
        truth: PathBuf,
        /// Reference wavelengths CSV: the mean of its rows replaces the description's.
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
    /// Time the compiled pipeline in memory on synthetic frames (no file I/O).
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
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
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

/// Output format of `bragg reconstruct`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// One JSON object per frame (JSON Lines).
    Jsonl,
    /// A long table `frame,s_mm,x_mm,y_mm[,z_mm]`.
    Csv,
}

/// `--samples`: an integer ≥ 2 (both ends of the centreline).
fn parse_samples(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 2 => Ok(n),
        Ok(n) => Err(format!(
            "at least 2 output samples are needed (both ends), got {n}"
        )),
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

/// `--steps`: an integer ≥ 1.
fn parse_steps(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err("at least one frame is needed".to_owned()),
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
    /// columns, optionally `frame` and `time_s`): the mean of its rows; default the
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
