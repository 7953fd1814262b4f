//! The frame reader on the inputs that used to lose data: a stray quote, an over-long
//! line, a last line cut short, mixed ids, odd `time_s` values, a live source.

use std::cell::RefCell;
use std::io::{self, BufRead, BufReader, Read};
use std::rc::Rc;

use bragg_io::{FrameId, FrameReader, Row};

fn wanted() -> Vec<String> {
    vec!["f1.a".to_owned(), "f2.a".to_owned()]
}

fn rows(input: &[u8]) -> Vec<(Row, [f64; 2])> {
    rows_limit(input, bragg_io::MAX_LINE_BYTES)
}

fn rows_limit(input: &[u8], limit: usize) -> Vec<(Row, [f64; 2])> {
    let mut reader = FrameReader::with_limit(input, &wanted(), limit).expect("a good header");
    let mut out = Vec::new();
    let mut values = [0.0; 2];
    while let Some(row) = reader.next_row(&mut values) {
        out.push((row, values));
    }
    out
}

fn message(row: &Row) -> &str {
    &row.outcome.as_ref().expect_err("an error row").0
}

#[test]
fn a_stray_quote_costs_exactly_its_line() {
    let mut text = String::from("frame,f1.a,f2.a\n");
    for i in 0..2000 {
        if i == 700 {
            text.push_str(&format!("{i},\"1535.5,1540\n"));
        } else {
            text.push_str(&format!("{i},{}.25,1540\n", 1535 + i % 3));
        }
    }
    let rows = rows(text.as_bytes());
    assert_eq!(rows.len(), 2000);
    let bad: Vec<&Row> = rows
        .iter()
        .map(|(r, _)| r)
        .filter(|r| r.outcome.is_err())
        .collect();
    assert_eq!(bad.len(), 1);
    // Header = line 1, frame i on line i + 2.
    assert_eq!(bad[0].line, 702);
    assert_eq!(bad[0].id, FrameId::None, "its fields could not be read");
    assert!(message(bad[0]).contains("quote"), "{}", message(bad[0]));
    for (row, values) in rows.iter().filter(|(r, _)| r.outcome.is_ok()) {
        let FrameId::Integer(i) = row.id else {
            panic!("integer ids: {:?}", row.id)
        };
        assert_eq!(row.line, i as u64 + 2);
        assert_eq!(*values, [1535.0 + (i % 3) as f64 + 0.25, 1540.0]);
    }
}

#[test]
fn an_over_long_line_is_one_error_record() {
    let long = "9".repeat(100);
    let text = format!("f1.a,f2.a\n1535,1540\n1535,{long}\n1535,1541\n");
    let rows = rows_limit(text.as_bytes(), 64);
    assert_eq!(rows.len(), 3);
    assert!(rows[0].0.outcome.is_ok());
    assert_eq!(rows[1].0.line, 3);
    assert!(
        message(&rows[1].0).contains("105 bytes long"),
        "{}",
        message(&rows[1].0)
    );
    // Without a frame column the id is the data-row index, for bad rows too.
    assert_eq!(rows[1].0.id, FrameId::Index(1));
    assert_eq!(rows[2].1, [1535.0, 1541.0]);
}

#[test]
fn a_last_line_without_its_newline_is_truncated_not_a_frame() {
    let rows = rows(b"frame,f1.a,f2.a\n1,1535,1540\n2,1535,154");
    assert_eq!(rows.len(), 2);
    assert!(rows[0].0.outcome.is_ok());
    assert_eq!(rows[1].0.line, 3);
    assert_eq!(rows[1].0.id, FrameId::Integer(2), "its own id");
    assert!(
        message(&rows[1].0).contains("cut short"),
        "{}",
        message(&rows[1].0)
    );
}

#[test]
fn ids_keep_the_type_of_the_first_one() {
    let rows = rows(
        b"frame,f1.a,f2.a\n7,1535,1540\n,1535,1540\na-1,1535,1540\n007,1535,1540\n9,1535,1540\n",
    );
    let ids: Vec<&FrameId> = rows.iter().map(|(r, _)| &r.id).collect();
    assert_eq!(
        ids,
        [
            &FrameId::Integer(7),
            &FrameId::None,
            &FrameId::None,
            &FrameId::None,
            &FrameId::Integer(9)
        ]
    );
    assert!(
        rows[1].0.outcome.is_ok(),
        "an empty id is no id, not an error"
    );
    assert!(message(&rows[2].0).contains("`a-1` is not an integer"));
    assert!(message(&rows[3].0).contains("`007`"));
    // A first id that is text makes every id text, digits included.
    let rows = rows_of_ids(&["a-1", "42", "007", "-7"]);
    assert_eq!(
        rows,
        ["a-1", "42", "007", "-7"].map(|t| FrameId::Text(t.to_owned()))
    );
}

fn rows_of_ids(ids: &[&str]) -> Vec<FrameId> {
    let mut text = String::from("frame,f1.a,f2.a\n");
    for id in ids {
        text.push_str(&format!("{id},1535,1540\n"));
    }
    rows(text.as_bytes())
        .into_iter()
        .map(|(r, _)| r.id)
        .collect()
}

#[test]
fn time_passes_through_as_written_or_the_row_is_an_error() {
    let text = "time_s,f1.a,f2.a\n12.5,1535,1540\n1e3,1535,1540\n0.1000000000000000055511151231257827,1535,1540\n+1,1535,1540\n.5,1535,1540\nsoon,1535,1540\n1e999,1535,1540\n,1535,1540\n";
    let rows = rows(text.as_bytes());
    let times: Vec<Option<String>> = rows
        .iter()
        .map(|(r, _)| r.time.as_ref().map(|t| t.as_str().to_owned()))
        .collect();
    let some = |s: &str| Some(s.to_owned());
    assert_eq!(
        times,
        [
            some("12.5"),
            some("1e3"),
            some("0.1000000000000000055511151231257827"),
            // Not JSON numbers: their value, shortest form.
            some("1.0"),
            some("0.5"),
            None,
            None,
            None
        ]
    );
    assert!(message(&rows[5].0).contains("`soon` is not a finite number"));
    assert!(message(&rows[6].0).contains("`1e999`"));
    assert!(rows[7].0.outcome.is_ok(), "an empty time is no time");
}

#[test]
fn long_values_are_quoted_in_excerpts() {
    let huge = "x".repeat(200_000);
    let text = format!("f1.a,f2.a\n1535,{huge}\n");
    let rows = rows(text.as_bytes());
    let m = message(&rows[0].0);
    assert!(m.len() < 200, "{} bytes", m.len());
    assert!(m.contains("… (200000 bytes)"), "{m}");
}

#[test]
fn blank_and_crlf_lines_keep_true_line_numbers() {
    let rows = rows(b"\r\nf1.a,f2.a\r\n\r\n1535,1540\r\n\r\n1535,x\r\n");
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0].0.line, rows[0].0.index), (4, 0));
    assert_eq!((rows[1].0.line, rows[1].0.index), (6, 1));
    assert_eq!(rows[1].0.id, FrameId::Index(1));
}

/// A source that has only what was fed so far: reading past it is an error, so a reader
/// that waits for more (or for the end) fails the test.
#[derive(Clone, Default)]
struct Feed(Rc<RefCell<Vec<u8>>>);

impl Read for Feed {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let mut fed = self.0.borrow_mut();
        if fed.is_empty() {
            return Err(io::Error::new(io::ErrorKind::WouldBlock, "nothing fed yet"));
        }
        let n = out.len().min(fed.len());
        out[..n].copy_from_slice(&fed[..n]);
        fed.drain(..n);
        Ok(n)
    }
}

#[test]
fn each_line_comes_out_as_soon_as_it_has_arrived() {
    let feed = Feed::default();
    feed.0
        .borrow_mut()
        .extend_from_slice(b"f1.a,f2.a\n1535,1540\n");
    let source: Box<dyn BufRead> = Box::new(BufReader::new(feed.clone()));
    let mut reader = FrameReader::new(source, &wanted()).expect("header");
    let mut values = [0.0; 2];
    let first = reader
        .next_row(&mut values)
        .expect("the first row, without more input");
    assert!(first.outcome.is_ok());
    assert_eq!(values, [1535.0, 1540.0]);
    feed.0.borrow_mut().extend_from_slice(b"1536,1541\n");
    let second = reader.next_row(&mut values).expect("the second row");
    assert_eq!((second.line, values), (3, [1536.0, 1541.0]));
}

#[test]
fn header_errors_say_why() {
    for (input, says) in [
        (&b""[..], "empty"),
        (b"\n\n", "empty"),
        (b"\"f1.a,f2.a\n1,2\n", "quote"),
        (b"f1.a\n", "missing grating column f2.a"),
        (b"f1.a,f2.a,f1.a\n", "twice"),
        (b"f1.a,f2.a,\xff\n", "UTF-8"),
    ] {
        let err = FrameReader::new(input, &wanted()).expect_err("unusable");
        assert!(err.0.contains(says), "{input:?}: {err}");
    }
    // A header alone, even without its newline, is a stream of zero frames.
    let mut reader = FrameReader::new(&b"f1.a,f2.a"[..], &wanted()).expect("header");
    assert!(reader.next_row(&mut [0.0; 2]).is_none());
}

#[test]
fn the_mean_of_a_reference_file() {
    let mean = bragg_io::mean_rows(&b"f2.a,f1.a\n1540,1535\n1542,1537\n"[..], &wanted());
    assert_eq!(mean, Ok(vec![1536.0, 1541.0]));
    let err = bragg_io::mean_rows(&b"f1.a,f2.a\n1535,1540\n1535,x\n"[..], &wanted());
    assert!(err.is_err_and(|e| e.starts_with("line 3:")));
    assert!(bragg_io::mean_rows(&b"f1.a,f2.a\n"[..], &wanted()).is_err());
}

/// A record written with `record_header`/`record_row` reads back, through the frame
/// reader, as what was written: every wavelength to the bit, the frame id, the time, the
/// stamp (a serial with a comma and a quote included), and a frame without values as an
/// error record.
#[test]
fn a_record_reads_back_as_it_was_written() {
    use bragg_io::{Stamp, TimeS, record_header, record_row};
    let columns = wanted();
    let mut text = record_header(&columns);
    let values = [1_535.000_000_000_1_f64, 0.1 + 0.2];
    let stamp = Stamp {
        timestamp_s: TimeS::from_seconds(12.5).expect("finite"),
        serial: "SN,\"7\"".to_owned(),
        counter: 42,
    };
    let time = TimeS::from_seconds(0.25).expect("finite");
    record_row(
        &mut text,
        &FrameId::Integer(7),
        Some(&time),
        Some(&stamp),
        Some(&values),
        2,
    );
    record_row(&mut text, &FrameId::Integer(8), None, None, None, 2);
    let mut reader = FrameReader::new(text.as_bytes(), &columns).expect("header");
    let mut out = [0.0; 2];
    let first = reader.next_row(&mut out).expect("a row");
    assert!(first.outcome.is_ok(), "{:?}", first.outcome);
    assert_eq!(out.map(f64::to_bits), values.map(f64::to_bits));
    assert_eq!(first.id, FrameId::Integer(7));
    assert_eq!(first.time.as_ref().map(TimeS::as_str), Some("0.25"));
    let back = first.stamp.expect("the stamp");
    assert_eq!((back.serial.as_str(), back.counter), ("SN,\"7\"", 42));
    assert_eq!(back.timestamp_s.as_str(), "12.5");
    let second = reader.next_row(&mut out).expect("a row");
    assert_eq!(second.id, FrameId::Integer(8));
    assert!(second.outcome.is_err());
}
