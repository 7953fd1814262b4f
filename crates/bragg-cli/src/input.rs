//! Reference files: the mean of their rows ([`bragg_io::mean_rows`]), any bad row fatal.

use std::path::Path;

use crate::reconstruct::Fatal;

/// The mean of the rows of a reference file, in the order of `columns` (a plan's, or a
/// jig's). Any bad row makes the reference unusable (a fatal error naming the line).
pub fn mean_reference(path: &Path, columns: &[String]) -> Result<Vec<f64>, Fatal> {
    let where_ = path.display();
    let file =
        std::fs::File::open(path).map_err(|e| Fatal(format!("cannot read {where_}: {e}")))?;
    bragg_io::mean_rows(std::io::BufReader::new(file), columns)
        .map_err(|e| Fatal(format!("{where_}: {e}")))
}
