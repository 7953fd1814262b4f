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
    long_about = None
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
    /// record and on stderr, the rest written); 1 unusable input; 2 usage.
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
