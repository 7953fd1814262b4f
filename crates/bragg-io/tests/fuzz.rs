//! Fuzzing the readers, as property tests (cargo-fuzz needs a nightly compiler, which the
//! project does not use): arbitrary bytes and mutations of valid files through the frame
//! reader, `mean_rows` and `read_table`. Each must return rows or typed errors, never
//! panic, and the frame reader must cost a bad line exactly that line: one row (good or
//! an error record) per non-blank line after the header. Bounded: inputs of at most a
//! few KiB, 256 cases each, well under a second in debug.

use bragg_io::{FrameReader, read_table};
use proptest::prelude::*;

fn wanted() -> Vec<String> {
    vec!["f1.a".to_owned(), "f2.a".to_owned()]
}

/// A valid frame file: header with optional `frame`/`time_s`, then `rows` rows.
fn valid(rows: usize, frame: bool, time: bool) -> Vec<u8> {
    let mut text = String::new();
    if frame {
        text.push_str("frame,");
    }
    if time {
        text.push_str("time_s,");
    }
    text.push_str("f2.a,f1.a\n");
    for i in 0..rows {
        if frame {
            text.push_str(&format!("{i},"));
        }
        if time {
            text.push_str(&format!("{}.5,", i));
        }
        text.push_str(&format!("{}.125,{}\n", 1540 + i, 1535 - i as i64));
    }
    text.into_bytes()
}

/// One edit of a byte string.
#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, u8),
    Delete(usize, usize),
    Replace(usize, u8),
    Truncate(usize),
    DuplicateLine(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let special = prop_oneof![
        Just(b'"'),
        Just(b','),
        Just(b'\n'),
        Just(b'\r'),
        Just(b'e'),
        Just(b'-'),
        Just(0xff),
        any::<u8>()
    ];
    prop_oneof![
        (any::<usize>(), special.clone()).prop_map(|(p, b)| Edit::Insert(p, b)),
        (any::<usize>(), 1usize..8).prop_map(|(p, n)| Edit::Delete(p, n)),
        (any::<usize>(), special).prop_map(|(p, b)| Edit::Replace(p, b)),
        any::<usize>().prop_map(Edit::Truncate),
        any::<usize>().prop_map(Edit::DuplicateLine),
    ]
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let n = bytes.len();
        match *e {
            Edit::Insert(p, b) => bytes.insert(p % (n + 1), b),
            Edit::Delete(p, k) if n > 0 => {
                let at = p % n;
                bytes.drain(at..(at + k).min(n));
            }
            Edit::Replace(p, b) if n > 0 => bytes[p % n] = b,
            Edit::Truncate(p) => bytes.truncate(p % (n + 1)),
            Edit::DuplicateLine(p) => {
                let lines: Vec<&[u8]> = bytes.split_inclusive(|&b| b == b'\n').collect();
                if !lines.is_empty() {
                    let line = lines[p % lines.len()].to_vec();
                    let at: usize = lines[..p % lines.len()].iter().map(|l| l.len()).sum();
                    bytes.splice(at..at, line);
                }
            }
            _ => {}
        }
    }
    bytes
}

/// Non-blank lines after the first non-blank one (the header): what the reader must
/// return one row each for.
fn data_lines(input: &[u8]) -> usize {
    let mut pieces: Vec<&[u8]> = input.split(|&b| b == b'\n').collect();
    if input.ends_with(b"\n") || input.is_empty() {
        pieces.pop();
    }
    let non_blank = pieces
        .iter()
        .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
        .filter(|l| !l.is_empty())
        .count();
    non_blank.saturating_sub(1)
}

/// Read every row; check the invariants.
fn read_all(input: &[u8]) -> Result<usize, String> {
    let mut reader = FrameReader::new(input, &wanted()).map_err(|e| e.0)?;
    let mut values = [f64::NAN; 2];
    let mut rows = 0;
    let mut last_line = 0;
    while let Some(row) = reader.next_row(&mut values) {
        assert!(row.line > last_line, "line numbers increase");
        last_line = row.line;
        assert_eq!(row.index, rows, "data-row indices count the rows");
        if let Err(e) = &row.outcome {
            // Messages quote bounded excerpts.
            assert!(e.0.len() < 600, "{} bytes: {}", e.0.len(), e.0);
        } else {
            assert!(values.iter().all(|v| v.is_finite()));
        }
        rows += 1;
        assert!(rows <= input.len(), "terminates");
    }
    Ok(rows)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(input in proptest::collection::vec(any::<u8>(), 0..2048)) {
        if let Ok(rows) = read_all(&input) {
            prop_assert_eq!(rows, data_lines(&input));
        }
        let _ = bragg_io::mean_rows(&input[..], &wanted());
        let _ = read_table(&input[..], &wanted(), &["groove_deg", "trial"]);
    }

    #[test]
    fn mutated_frame_files_cost_only_their_bad_lines(
        rows in 0usize..40,
        frame in any::<bool>(),
        time in any::<bool>(),
        edits in proptest::collection::vec(edit(), 0..6),
    ) {
        let input = apply(valid(rows, frame, time), &edits);
        if let Ok(rows) = read_all(&input) {
            prop_assert_eq!(rows, data_lines(&input));
        }
        let _ = bragg_io::mean_rows(&input[..], &wanted());
        match read_table(&input[..], &wanted(), &["frame", "time_s"]) {
            Ok(table) => {
                prop_assert!(!table.rows.is_empty());
                prop_assert!(table.rows.iter().all(|r| r.values.iter().all(|v| v.is_finite())));
            }
            Err(e) => prop_assert!(e.message.len() < 600, "{}", e),
        }
    }
}

/// Unmutated, a valid file is every row good, and the table has them all.
#[test]
fn valid_files_read_whole() {
    let input = valid(5, true, true);
    assert_eq!(read_all(&input), Ok(5));
    let table = read_table(&input[..], &wanted(), &["frame", "time_s"]).expect("valid");
    assert_eq!(table.rows.len(), 5);
    assert_eq!(table.rows[1].values, vec![1534.0, 1541.125]);
    assert_eq!(
        table.rows[1].extras,
        vec![Some("1".to_owned()), Some("1.5".to_owned())]
    );
}

/// The crashes of issue 10 for tables: a stray quote is its line's error (not the rest
/// of the file swallowed), a cut last line is refused, an over-long line is refused
/// without being held.
#[test]
fn table_regressions() {
    let e = read_table(&b"f1.a,f2.a\n1,2\n\"3,4\n5,6\n"[..], &wanted(), &[]).expect_err("quote");
    assert_eq!(e.line, Some(3), "{e}");
    let e = read_table(&b"f1.a,f2.a\n1,2\n3,4"[..], &wanted(), &[]).expect_err("cut");
    assert_eq!(e.line, Some(3), "{e}");
    assert!(e.message.contains("cut short"), "{e}");
    let mut long = b"f1.a,f2.a\n".to_vec();
    long.extend(std::iter::repeat_n(b'1', bragg_io::MAX_LINE_BYTES + 10));
    long.push(b'\n');
    let e = read_table(&long[..], &wanted(), &[]).expect_err("long");
    assert!(e.message.contains("over the limit"), "{e}");
    let e = read_table(&b"f1.a,f2.a,x\n"[..], &wanted(), &["trial"]).expect_err("unknown");
    assert!(e.message.contains("unknown column `x`"), "{e}");
    assert!(e.message.contains("optionally `trial`"), "{e}");
    let e = read_table(&b""[..], &wanted(), &[]).expect_err("empty");
    assert!(e.message.contains("empty"), "{e}");
    let e = read_table(&b"f1.a,f2.a\n"[..], &wanted(), &[]).expect_err("no rows");
    assert!(e.message.contains("no data rows"), "{e}");
}
