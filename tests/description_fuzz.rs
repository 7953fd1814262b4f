//! The YAML description reader under arbitrary input (a property-based stand-in for a
//! cargo-fuzz target, which would need a nightly toolchain): arbitrary bytes and mutated
//! shipped descriptions go through `bragg_model::load`, which must return a model or
//! `Diagnostics` — never panic — and every diagnostic it places must point inside the file.
//! Case counts are bounded so that the whole file runs in seconds in a debug build.

use std::panic::{AssertUnwindSafe, catch_unwind};

use bragg::desc::{Diagnostics, MAX_FILE_BYTES, MAX_NESTING_DEPTH};
use proptest::prelude::*;

const SENSORS: [&str; 7] = [
    include_str!("../sensors/reference-cdm.yaml"),
    include_str!("../sensors/reference-cdm-design.yaml"),
    include_str!("../sensors/three-fiber-120.yaml"),
    include_str!("../sensors/two-fiber-five-node.yaml"),
    include_str!("../sensors/needle-three-fiber.yaml"),
    include_str!("../sensors/mcf-4core-catheter.yaml"),
    include_str!("../sensors/mcf-7core-helical.yaml"),
];

/// Load without panicking, and check every placed diagnostic against the bytes: the
/// line exists, the column is on it (or just past its end), the byte index is the start
/// of that line plus the column's characters.
fn load_and_check(bytes: &[u8]) -> Result<(), String> {
    let result = catch_unwind(AssertUnwindSafe(|| bragg_model::load(bytes)))
        .map_err(|_| "load panicked".to_owned())?;
    let diagnostics: Vec<bragg_model::Diagnostic> = match result {
        Ok(v) => v.warnings,
        Err(d) => {
            check_rendering(&d)?;
            d.into_vec()
        }
    };
    for d in &diagnostics {
        if d.message.is_empty() {
            return Err(format!("empty message: {d:?}"));
        }
        let Some(loc) = d.location else { continue };
        if loc.line == 0 || loc.column == 0 || loc.index > bytes.len() {
            return Err(format!(
                "location outside the file ({} bytes): {d}",
                bytes.len()
            ));
        }
        let line_start = bytes
            .split(|&b| b == b'\n')
            .take(loc.line - 1)
            .map(|l| l.len() + 1)
            .sum::<usize>();
        let Some(line) = bytes
            .get(line_start..)
            .and_then(|rest| rest.split(|&b| b == b'\n').next())
        else {
            return Err(format!("line {} does not exist: {d}", loc.line));
        };
        if loc.line > 1 && line_start > bytes.len() {
            return Err(format!("line {} does not exist: {d}", loc.line));
        }
        // Columns count characters where the line is text, bytes where it is not.
        let chars = std::str::from_utf8(line).map_or(line.len(), |l| l.chars().count());
        if loc.column > chars + 1 {
            return Err(format!(
                "column {} is past the end of line {} ({chars} characters): {d}",
                loc.column, loc.line
            ));
        }
        if loc.index < line_start || loc.index > line_start + line.len() {
            return Err(format!(
                "byte index {} is not on line {} (bytes {line_start}..={}): {d}",
                loc.index,
                loc.line,
                line_start + line.len()
            ));
        }
    }
    Ok(())
}

/// The rendered report and the source lines never panic and name every located line.
fn check_rendering(d: &Diagnostics) -> Result<(), String> {
    let text = d.render("f.yaml");
    for item in d.iter() {
        if let Some(loc) = item.location
            && !text.contains(&format!("f.yaml:{}:{}:", loc.line, loc.column))
        {
            return Err(format!("the report does not place {item}:\n{text}"));
        }
        if item.location.is_some() && d.source_text().is_some() && d.source_line(item).is_none() {
            return Err(format!("no source line for {item}"));
        }
    }
    Ok(())
}

/// One edit of a text: bytes replaced, inserted or removed, lines repeated or dropped.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, Vec<u8>),
    Remove(usize, usize),
    RepeatLine(usize),
    DropLine(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let piece = prop::sample::select(vec![
        &b":"[..],
        b" ",
        b"\n",
        b"\t",
        b"-",
        b"[",
        b"]",
        b"{",
        b"}",
        b",",
        b"#",
        b"&a ",
        b"*a",
        b"!!str ",
        b"\"",
        b"'",
        b"1e400",
        b"-0",
        b".nan",
        b"~",
        b"kind: ",
        b"\xff",
        b"\0",
        b"---\n",
    ]);
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
        (any::<usize>(), piece).prop_map(|(i, p)| Edit::Insert(i, p.to_vec())),
        (any::<usize>(), 1usize..40).prop_map(|(i, n)| Edit::Remove(i, n)),
        any::<usize>().prop_map(Edit::RepeatLine),
        any::<usize>().prop_map(Edit::DropLine),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for e in edits {
        let n = bytes.len().max(1);
        match e {
            Edit::Replace(i, b) => {
                if !bytes.is_empty() {
                    bytes[i % n] = *b;
                }
            }
            Edit::Insert(i, piece) => {
                let at = i % (bytes.len() + 1);
                bytes.splice(at..at, piece.iter().copied());
            }
            Edit::Remove(i, len) => {
                let at = i % n;
                let end = (at + len).min(bytes.len());
                bytes.drain(at.min(end)..end);
            }
            Edit::RepeatLine(i) | Edit::DropLine(i) => {
                let mut lines: Vec<Vec<u8>> =
                    bytes.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
                let k = i % lines.len();
                if matches!(e, Edit::RepeatLine(_)) {
                    let line = lines[k].clone();
                    lines.insert(k, line);
                } else {
                    lines.remove(k);
                }
                bytes = lines.join(&b'\n');
            }
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_load_or_give_placed_diagnostics(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        load_and_check(&bytes).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn yaml_like_noise_loads_or_gives_placed_diagnostics(
        pieces in prop::collection::vec(prop::sample::select(vec![
            "a", "b: ", "- ", "\n", "  ", "[", "]", "{", "}", ", ", "&x ", "*x", "? ", "| ",
            "> ", "'q'", "\"q\"", "1", "-2.5", "#c", "kind: ", "name: ", "nodes: ", "é",
        ]), 0..120)
    ) {
        load_and_check(pieces.concat().as_bytes()).map_err(TestCaseError::fail)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_shipped_descriptions_load_or_give_placed_diagnostics(
        which in 0..SENSORS.len(),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let bytes = apply(SENSORS[which], &edits);
        load_and_check(&bytes).map_err(TestCaseError::fail)?;
    }
}

// Regressions: the inputs issue 10 found, each now an error before its cost.

#[test]
fn a_hundred_thousand_nesting_levels_stop_at_the_depth_limit() {
    for text in [
        "[".repeat(100_000),
        format!("{}{}", "[".repeat(100_000), "]".repeat(100_000)),
        "{a: ".repeat(100_000),
        format!("name: x\nprovenance:\n{}x\n", "- ".repeat(100_000)),
    ] {
        let d = bragg_model::load(text.as_bytes()).expect_err("too deep");
        assert_eq!(d.len(), 1, "{d}");
        assert!(
            d[0].message
                .contains(&format!("nests more than {MAX_NESTING_DEPTH} levels")),
            "{d}"
        );
        assert!(d[0].location.is_some(), "{d}");
    }
}

#[test]
fn a_description_larger_than_the_limit_is_refused_before_reading() {
    let len = usize::try_from(MAX_FILE_BYTES).expect("fits") + 1;
    let d = bragg_model::load(&vec![b' '; len]).expect_err("too large");
    assert!(d[0].message.contains("at most 16777216 bytes"), "{d}");
    // From a file: refused on its size, before it is read.
    let dir = std::env::temp_dir().join(format!("bragg-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("huge.yaml");
    let file = std::fs::File::create(&path).expect("create");
    file.set_len(MAX_FILE_BYTES + 1).expect("sparse file");
    let d = bragg::desc::read_file(&path).expect_err("too large");
    assert!(d[0].message.contains("at most"), "{d}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn duplicate_keys_are_all_reported_at_the_duplicate_with_the_first() {
    let text = SENSORS[0]
        .replacen("name: ", "description: twice\nname: ", 1)
        .replacen(
            "sensor_length_mm:",
            "sensor_length_mm: 1\nsensor_length_mm:",
            1,
        );
    let d = bragg_model::load(text.as_bytes()).expect_err("duplicates");
    let duplicates: Vec<_> = d
        .iter()
        .filter(|x| x.message.starts_with("duplicate key"))
        .collect();
    assert_eq!(duplicates.len(), 2, "{d}");
    for x in duplicates {
        let line = d.source_line(x).expect("a source line");
        let key = x.message.split('`').nth(1).expect("a quoted key");
        assert!(line.starts_with(key), "{x} points at {line:?}");
    }
}
