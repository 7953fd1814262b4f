//! Outputs that never clobber inputs, and files that appear only when complete.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use same_file::Handle;

/// An output that would overwrite something the command reads, or another output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Clash(pub String);

impl std::fmt::Display for Clash {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Clash {}

/// The files a command reads, by identity (device and inode on Unix, volume and file
/// index on Windows — through symbolic and hard links alike).
#[derive(Debug, Default)]
pub struct Inputs {
    files: Vec<(String, Handle)>,
}

/// The identity of `path` if it is an existing regular file (only those can be
/// clobbered; a FIFO is never opened, so this never blocks).
fn regular(path: &Path) -> Option<Handle> {
    let meta = fs::metadata(path).ok()?;
    if !meta.is_file() {
        return None;
    }
    Handle::from_path(path).ok()
}

fn is_regular(handle: &Handle) -> bool {
    handle.as_file().metadata().is_ok_and(|m| m.is_file())
}

impl Inputs {
    /// No inputs yet.
    pub fn new() -> Inputs {
        Inputs::default()
    }

    /// Add an input file, `what` naming it in messages (`the sensor`, `the frames`, …).
    /// A file that does not exist or is not a regular file is left out: it cannot be
    /// overwritten by an output (its own error comes when it is read).
    pub fn add(&mut self, what: &str, path: &Path) -> &mut Inputs {
        if let Some(h) = regular(path) {
            self.files.push((format!("{what} {}", path.display()), h));
        }
        self
    }

    /// Add standard input, when it is a regular file (`< file`).
    pub fn add_stdin(&mut self) -> &mut Inputs {
        if let Ok(h) = Handle::stdin()
            && is_regular(&h)
        {
            self.files.push(("standard input".to_owned(), h));
        }
        self
    }

    fn clash(&self, handle: &Handle) -> Option<&str> {
        self.files
            .iter()
            .find(|(_, h)| h == handle)
            .map(|(name, _)| name.as_str())
    }

    /// Refuse an output file that is one of the inputs.
    ///
    /// # Errors
    /// The clash, naming both.
    pub fn check_output(&self, what: &str, path: &Path) -> Result<(), Clash> {
        match regular(path).as_ref().and_then(|h| self.clash(h)) {
            Some(input) => Err(Clash(format!(
                "{what} {} is {input} (the same file): writing it would destroy the input; choose another output",
                path.display()
            ))),
            None => Ok(()),
        }
    }

    /// Refuse a standard output redirected onto one of the inputs (`>> input`).
    ///
    /// # Errors
    /// The clash, naming the input.
    pub fn check_stdout(&self) -> Result<(), Clash> {
        let Ok(handle) = Handle::stdout() else {
            return Ok(());
        };
        if !is_regular(&handle) {
            return Ok(());
        }
        match self.clash(&handle) {
            Some(input) => Err(Clash(format!(
                "standard output is {input} (the same file): writing it would destroy the input; redirect it elsewhere"
            ))),
            None => Ok(()),
        }
    }
}

/// Where a path will land: the file a symbolic link points to, else the path with its
/// directory made absolute (so `a/../x` and `x` compare equal).
fn destination(path: &Path) -> PathBuf {
    if let Ok(p) = fs::canonicalize(path) {
        return p;
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (fs::canonicalize(parent), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => path.to_path_buf(),
    }
}

/// Refuse two outputs that are the same file (existing: by identity; new: by where
/// they would be created).
///
/// # Errors
/// The first clash, naming both.
pub fn distinct_outputs(outputs: &[(&str, &Path)]) -> Result<(), Clash> {
    for (i, (a_what, a)) in outputs.iter().enumerate() {
        for (b_what, b) in &outputs[..i] {
            let same = match (regular(a), regular(b)) {
                (Some(x), Some(y)) => x == y,
                _ => destination(a) == destination(b),
            };
            if same {
                return Err(Clash(format!(
                    "{a_what} {} and {b_what} {} are the same file: one would overwrite the other",
                    a.display(),
                    b.display()
                )));
            }
        }
    }
    Ok(())
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// An output file written under a temporary name in its own directory and renamed into
/// place by [`AtomicFile::commit`]. Dropped without a commit (an error, a panic, an
/// early return), the temporary file is removed and the final name is untouched. The
/// temporary file is created like [`File::create`] (mode 0666 less the umask on Unix);
/// an existing file's permissions carry over. A path that exists and is not a regular
/// file (`/dev/null`, a FIFO) is written directly. A symbolic link is followed: the file
/// it points to is replaced.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: Option<PathBuf>,
    file: BufWriter<File>,
}

impl AtomicFile {
    /// Create the temporary file for `path`.
    ///
    /// # Errors
    /// The directory is missing or not writable, and so on.
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        let existing = fs::metadata(path).ok();
        if let Some(meta) = &existing
            && !meta.is_file()
        {
            if meta.is_dir() {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    "is a directory",
                ));
            }
            let file = OpenOptions::new().write(true).truncate(true).open(path)?;
            return Ok(AtomicFile {
                target: path.to_path_buf(),
                temp: None,
                file: BufWriter::new(file),
            });
        }
        let target = if fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        } else {
            path.to_path_buf()
        };
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file name"))?;
        let mut attempt = 0;
        loop {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}-{n}.bragg-tmp", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(file) => {
                    if let Some(meta) = &existing {
                        // Best effort: the replaced file's mode carries over.
                        let _ = fs::set_permissions(&temp, meta.permissions());
                    }
                    return Ok(AtomicFile {
                        target,
                        temp: Some(temp),
                        file: BufWriter::new(file),
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && attempt < 100 => {
                    attempt += 1;
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The temporary file's path while uncommitted (`None` for a file written directly).
    pub fn temp_path(&self) -> Option<&Path> {
        self.temp.as_deref()
    }

    /// Flush, sync and rename into place.
    ///
    /// # Errors
    /// A failed write, sync or rename (the temporary file is then removed).
    pub fn commit(mut self) -> io::Result<()> {
        self.file.flush()?;
        let Some(temp) = self.temp.take() else {
            return Ok(());
        };
        let result = self
            .file
            .get_ref()
            .sync_all()
            .and_then(|()| fs::rename(&temp, &self.target));
        if result.is_err() {
            let _ = fs::remove_file(&temp);
        }
        result
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file.write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(temp) = self.temp.take() {
            let _ = fs::remove_file(temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("bragg-io-{}", std::process::id()));
        fs::create_dir_all(&dir).expect("scratch dir");
        let path = dir.join(name);
        let _ = fs::remove_file(&path);
        path
    }

    fn entries(dir: &Path, stem: &str) -> Vec<String> {
        fs::read_dir(dir)
            .expect("list")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(stem))
            .collect()
    }

    #[test]
    fn a_writer_dropped_before_commit_leaves_nothing() {
        let path = scratch("dropped.csv");
        {
            let mut out = AtomicFile::create(&path).expect("create");
            out.write_all(b"half a fr").expect("write");
            out.flush().expect("flush");
            assert!(out.temp_path().is_some_and(Path::exists));
            assert!(!path.exists(), "nothing under the final name while writing");
        }
        assert!(!path.exists());
        let dir = path.parent().expect("dir");
        assert!(
            entries(dir, "dropped.csv").is_empty(),
            "{:?}",
            entries(dir, "dropped.csv")
        );
    }

    #[test]
    fn a_dropped_writer_keeps_the_old_file_and_a_commit_replaces_it() {
        let path = scratch("replaced.csv");
        fs::write(&path, "old").expect("write");
        {
            let mut out = AtomicFile::create(&path).expect("create");
            out.write_all(b"new but unfinished").expect("write");
        }
        assert_eq!(fs::read_to_string(&path).expect("read"), "old");
        let mut out = AtomicFile::create(&path).expect("create");
        out.write_all(b"new").expect("write");
        out.commit().expect("commit");
        assert_eq!(fs::read_to_string(&path).expect("read"), "new");
        let dir = path.parent().expect("dir");
        assert_eq!(entries(dir, "replaced.csv"), ["replaced.csv"]);
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_through_links() {
        let input = scratch("input.csv");
        fs::write(&input, "frame\n").expect("write");
        let mut inputs = Inputs::new();
        inputs.add("the frames", &input);
        let err = inputs
            .check_output("output", &input)
            .expect_err("same path");
        assert!(err.0.contains("the frames"), "{err}");
        // A path spelled differently, a hard link and a symbolic link.
        let dotted = input.parent().expect("dir").join(".").join("input.csv");
        assert!(inputs.check_output("output", &dotted).is_err());
        let hard = scratch("hard-link.csv");
        fs::hard_link(&input, &hard).expect("hard link");
        assert!(inputs.check_output("output", &hard).is_err());
        #[cfg(unix)]
        {
            let soft = scratch("soft-link.csv");
            std::os::unix::fs::symlink(&input, &soft).expect("symlink");
            assert!(inputs.check_output("output", &soft).is_err());
        }
        // Another file, and a file that does not exist yet, are fine.
        let other = scratch("other.csv");
        assert!(inputs.check_output("output", &other).is_ok());
        fs::write(&other, "x").expect("write");
        assert!(inputs.check_output("output", &other).is_ok());
        assert_eq!(fs::read_to_string(&input).expect("read"), "frame\n");
    }

    #[test]
    fn two_outputs_naming_one_file_are_refused() {
        let a = scratch("a.csv");
        let dotted = a.parent().expect("dir").join(".").join("a.csv");
        let b = scratch("b.json");
        assert!(distinct_outputs(&[("-o", &a), ("--truth", &dotted)]).is_err());
        assert!(distinct_outputs(&[("-o", &a), ("--truth", &b)]).is_ok());
        fs::write(&a, "x").expect("write");
        assert!(distinct_outputs(&[("-o", &a), ("--truth", &a)]).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_output_replaces_its_target() {
        let target = scratch("link-target.csv");
        fs::write(&target, "old").expect("write");
        let link = scratch("the-link.csv");
        std::os::unix::fs::symlink(&target, &link).expect("symlink");
        let mut out = AtomicFile::create(&link).expect("create");
        out.write_all(b"new").expect("write");
        out.commit().expect("commit");
        assert!(
            fs::symlink_metadata(&link)
                .expect("link")
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read_to_string(&target).expect("read"), "new");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_device_is_written_directly_and_a_full_one_fails() {
        let mut out = AtomicFile::create(Path::new("/dev/full")).expect("open");
        assert!(out.temp_path().is_none());
        let result = out.write_all(&[b'x'; 10_000]).and_then(|()| out.commit());
        assert!(result.is_err());
    }
}
