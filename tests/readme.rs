//! Every `sh` block of README.md runs as written (issue 14): the blocks are extracted from
//! the file itself, so an example cannot drift from the program. Each runs with `bash -e
//! -o pipefail` in a fresh folder holding copies of `sensors/` and `examples/`, with the
//! `bragg` under test first on `PATH`, in the order of the README (a block may use what an
//! earlier one wrote); each must exit 0, or the status its first line names as
//! `# exits N`. Afterwards nothing but `scratch/` may have been written: the README's
//! examples keep their outputs out of the user's clone.
//!
//! `console` blocks are shown, not run: the build and test commands themselves, servers
//! and live sessions that run until stopped (`bragg serve`, `bragg view`, `--igtl`), and runs
//! too long for a debug build (the whole comparison suite).

use std::path::{Path, PathBuf};
use std::process::Command;

const README: &str = include_str!("../README.md");

/// The `sh` blocks: (line of the opening fence, text).
fn sh_blocks(text: &str) -> Vec<(usize, String)> {
    let mut blocks = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match &mut current {
            None if line.trim_end() == "```sh" => current = Some((i + 1, String::new())),
            None => {}
            Some(_) if line.starts_with("```") => blocks.extend(current.take()),
            Some((_, body)) => {
                body.push_str(line);
                body.push('\n');
            }
        }
    }
    assert!(current.is_none(), "README.md: an sh block is not closed");
    blocks
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("create");
    for entry in std::fs::read_dir(from).expect("read dir") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).expect("copy");
        }
    }
}

fn fresh_folder() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("readme");
    let _ = std::fs::remove_dir_all(&dir);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for sub in ["sensors", "examples"] {
        copy_dir(&root.join(sub), &dir.join(sub));
    }
    dir
}

#[test]
fn the_extractor_finds_sh_blocks_only() {
    let text =
        "a\n```sh\necho one\n```\n```console\ncargo test\n```\n```sh\necho two\necho three\n```\n";
    let blocks = sh_blocks(text);
    assert_eq!(
        blocks,
        vec![
            (2, "echo one\n".to_owned()),
            (8, "echo two\necho three\n".to_owned())
        ]
    );
}

#[test]
fn every_sh_block_of_the_readme_runs_as_written() {
    let blocks = sh_blocks(README);
    assert!(
        blocks.len() >= 4,
        "README.md has {} sh blocks",
        blocks.len()
    );
    let dir = fresh_folder();
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_bragg"))
        .parent()
        .expect("the binary's folder")
        .to_path_buf();
    let path = std::env::join_paths(std::iter::once(bin_dir).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .expect("PATH");
    let mut failures = Vec::new();
    for (line, body) in &blocks {
        let expected: i32 = body
            .lines()
            .next()
            .and_then(|l| l.trim().strip_prefix("# exits "))
            .map_or(0, |n| n.trim().parse().expect("# exits N"));
        let out = Command::new("bash")
            .args(["-e", "-o", "pipefail", "-c", body])
            .current_dir(&dir)
            .env("PATH", &path)
            .output()
            .expect("bash runs");
        let code = out.status.code().unwrap_or(-1);
        if code != expected {
            failures.push(format!(
                "README.md:{line}: exit {code}, expected {expected}\n{body}--- stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // Only scratch/ is new.
    let mut top: Vec<String> = std::fs::read_dir(&dir)
        .expect("read")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    top.sort();
    assert_eq!(
        top,
        ["examples", "scratch", "sensors"],
        "written outside scratch/"
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for sub in ["sensors", "examples"] {
        let n = |d: &Path| std::fs::read_dir(d).expect("read").count();
        assert_eq!(
            n(&dir.join(sub)),
            n(&root.join(sub)),
            "a README example wrote into {sub}/"
        );
    }
}
