//! # bragg-io — files and streams that lose nothing
//!
//! The reading and writing the `bragg` command stands on, with typed results and no
//! printing of its own:
//!
//! - [`FrameReader`]: the frame CSV, one line at a time, each line at most
//!   [`MAX_LINE_BYTES`] and split on its own, so a bad line (an unclosed quote, an
//!   over-long line, a last line cut short) costs exactly that line and a live stream
//!   goes on at the next one. Frame ids and `time_s` pass through as they came in.
//! - [`read_table`]: a small table (a calibration jig) read whole with the same
//!   line-bounded reader and header check, the first bad line its error.
//! - [`Inputs`], [`distinct_outputs`]: an output that is one of the command's inputs
//!   (the same file through any link) or another output is refused before anything is
//!   written.
//! - [`AtomicFile`]: an output file appears under its name only when complete.
//! - [`excerpt`], [`number`]: input quoted in messages is bounded.
//! - [`coarse_grid`]: whether an output sample count is coarse for the sensor.

mod frames;
mod grid;
mod lines;
mod output;
mod record;
mod split;
mod table;
mod text;

pub use frames::{
    Columns, FrameId, FrameReader, HeaderError, Row, RowError, STAMP_COLUMNS, Stamp, TimeS,
    mean_rows,
};
pub use grid::{COARSE_TURN_RAD, CoarseGrid, coarse_grid};
pub use lines::{Line, LineReader, MAX_LINE_BYTES};
pub use output::{AtomicFile, Clash, Inputs, distinct_outputs};
pub use record::{record_header, record_row};
pub use split::{Fields, SplitError};
pub use table::{MAX_TABLE_ROWS, Table, TableError, TableRow, read_table};
pub use text::{EXCERPT_CHARS, canonical_integer, excerpt, is_json_number, number};
