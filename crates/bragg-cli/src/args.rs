//! Command-line arguments (clap derive). The CLI maps these onto library types; no
//! library crate sees clap.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// Bragg: fiber Bragg grating shape sensing, from a YAML sensor description.
#[derive(Debug, Parser)]
#[command(name = "bragg", version, about, long_about = None)]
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
