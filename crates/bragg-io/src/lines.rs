//! Lines with a bounded length, one at a time, as they arrive.

use std::io::{self, BufRead};

/// The longest line the readers hold, bytes (without its line end): 1 MiB. A frame of
/// 10 000 gratings at 25 characters each is a quarter of it. A longer line is reported
/// as [`Line::TooLong`] and skipped up to its newline without being held in memory.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// One line of input.
#[derive(Debug, PartialEq, Eq)]
pub enum Line<'a> {
    /// A line ended by `\n` (a `\r` before it is removed), or the last line of the input
    /// ended by `\r` alone: a CRLF writer stopped between the two has written the whole
    /// line (so a lone `\r` at the end is a blank line, not a cut one).
    Complete(&'a [u8]),
    /// The last line of the input, without its line end: a writer stopped mid-line.
    Truncated(&'a [u8]),
    /// A line longer than the limit; its bytes were counted and dropped.
    TooLong {
        /// Its length in bytes (without the line end).
        bytes: u64,
    },
}

/// Reads lines of at most `limit` bytes from a [`BufRead`], each as soon as its newline
/// has arrived (no read to the end of the input: it works live on a pipe). Line numbers
/// are 1-based and count every line, blank ones included.
#[derive(Debug)]
pub struct LineReader<R> {
    inner: R,
    buffer: Vec<u8>,
    number: u64,
    limit: usize,
}

impl<R: BufRead> LineReader<R> {
    /// Lines of at most [`MAX_LINE_BYTES`].
    pub fn new(inner: R) -> LineReader<R> {
        LineReader::with_limit(inner, MAX_LINE_BYTES)
    }

    /// Lines of at most `limit` bytes.
    pub fn with_limit(inner: R, limit: usize) -> LineReader<R> {
        LineReader {
            inner,
            buffer: Vec::new(),
            number: 0,
            limit,
        }
    }

    /// The number of the last line returned (0 before the first).
    pub fn line_number(&self) -> u64 {
        self.number
    }

    /// The next line and its number, or `None` at the end of the input.
    ///
    /// # Errors
    /// A read error of the underlying reader (`Interrupted` is retried).
    pub fn next_line(&mut self) -> io::Result<Option<(u64, Line<'_>)>> {
        self.buffer.clear();
        let mut length: u64 = 0;
        let mut started = false;
        loop {
            let available = match self.inner.fill_buf() {
                Ok(bytes) => bytes,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if available.is_empty() {
                if !started {
                    return Ok(None);
                }
                self.number += 1;
                let line = if length > self.limit as u64 {
                    Line::TooLong { bytes: length }
                } else if self.buffer.last() == Some(&b'\r') {
                    self.buffer.pop();
                    Line::Complete(&self.buffer)
                } else {
                    Line::Truncated(&self.buffer)
                };
                return Ok(Some((self.number, line)));
            }
            started = true;
            let newline = available.iter().position(|&b| b == b'\n');
            let take = newline.unwrap_or(available.len());
            length += take as u64;
            if length <= self.limit as u64 {
                self.buffer.extend_from_slice(&available[..take]);
            } else if !self.buffer.is_empty() {
                // Over the limit: drop what was kept, count the rest.
                self.buffer = Vec::new();
            }
            let consumed = newline.map_or(take, |i| i + 1);
            self.inner.consume(consumed);
            if newline.is_some() {
                self.number += 1;
                if length > self.limit as u64 {
                    return Ok(Some((self.number, Line::TooLong { bytes: length })));
                }
                if self.buffer.last() == Some(&b'\r') {
                    self.buffer.pop();
                }
                return Ok(Some((self.number, Line::Complete(&self.buffer))));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(input: &[u8], limit: usize) -> Vec<(u64, String)> {
        let mut reader = LineReader::with_limit(input, limit);
        let mut out = Vec::new();
        while let Some((n, line)) = reader.next_line().expect("in memory") {
            let text = match line {
                Line::Complete(b) => format!("ok {}", String::from_utf8_lossy(b)),
                Line::Truncated(b) => format!("cut {}", String::from_utf8_lossy(b)),
                Line::TooLong { bytes } => format!("long {bytes}"),
            };
            out.push((n, text));
        }
        out
    }

    /// A CRLF writer stopped after the `\r` wrote the whole line: only the `\n` is missing.
    #[test]
    fn a_last_line_ended_by_a_carriage_return_is_complete() {
        assert_eq!(
            lines(b"a\r\nb\r", 10),
            [(1, "ok a".into()), (2, "ok b".into())]
        );
        assert_eq!(lines(b"a\n\r", 10), [(1, "ok a".into()), (2, "ok ".into())]);
        assert_eq!(
            lines(b"a\nb", 10),
            [(1, "ok a".into()), (2, "cut b".into())]
        );
    }

    #[test]
    fn lines_are_numbered_with_blank_lines_and_crlf() {
        assert_eq!(
            lines(b"a\r\n\nb\n", 10),
            [(1, "ok a".into()), (2, "ok ".into()), (3, "ok b".into())]
        );
    }

    #[test]
    fn a_last_line_without_newline_is_truncated() {
        assert_eq!(
            lines(b"a\n1,15", 10),
            [(1, "ok a".into()), (2, "cut 1,15".into())]
        );
        assert!(lines(b"", 10).is_empty());
    }

    #[test]
    fn a_long_line_is_one_record_and_the_next_line_is_read() {
        // 12 bytes against a limit of 5; the limit itself is allowed.
        assert_eq!(
            lines(b"abcdefghijkl\nabcde\nxyz", 5),
            [
                (1, "long 12".into()),
                (2, "ok abcde".into()),
                (3, "cut xyz".into())
            ]
        );
        assert_eq!(lines(b"abcdefgh", 5), [(1, "long 8".into())]);
    }

    #[test]
    fn a_long_line_is_not_held_in_memory() {
        // A reader that hands out 4 bytes at a time: the kept buffer never exceeds the
        // limit, whatever the line's length.
        let line = vec![b'x'; 10_000];
        let mut input = line.clone();
        input.push(b'\n');
        let mut reader =
            LineReader::with_limit(std::io::BufReader::with_capacity(4, &input[..]), 16);
        let (n, got) = reader.next_line().expect("read").expect("a line");
        assert_eq!((n, got), (1, Line::TooLong { bytes: 10_000 }));
        assert!(
            reader.buffer.capacity() <= 16 * 2,
            "{}",
            reader.buffer.capacity()
        );
    }
}
