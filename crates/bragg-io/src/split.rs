//! Splitting one CSV line into fields (RFC 4180 within a line: a quote never spans lines).

use std::ops::Range;

/// Why a line could not be split.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SplitError {
    /// A quoted field is not closed before the end of its line.
    UnclosedQuote {
        /// 1-based field number.
        field: usize,
    },
    /// Text follows the closing quote of a field before the next comma.
    AfterQuote {
        /// 1-based field number.
        field: usize,
    },
}

impl std::fmt::Display for SplitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SplitError::UnclosedQuote { field } => write!(
                f,
                "field {field}: a quote is not closed on its line (a quoted value never spans lines)"
            ),
            SplitError::AfterQuote { field } => {
                write!(f, "field {field}: text after the closing quote")
            }
        }
    }
}

/// The fields of one line, in reusable buffers: after warm-up, splitting allocates
/// nothing.
#[derive(Debug, Default)]
pub struct Fields {
    data: Vec<u8>,
    spans: Vec<Range<usize>>,
}

fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t'
}

impl Fields {
    /// Empty buffers.
    pub fn new() -> Fields {
        Fields::default()
    }

    /// The number of fields of the last line split.
    pub fn len(&self) -> usize {
        self.spans.len()
    }

    /// No fields (nothing split yet, or a failed split)?
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }

    /// Field `i` (0-based), unquoted, with the blanks around an unquoted value removed.
    pub fn get(&self, i: usize) -> Option<&[u8]> {
        self.spans.get(i).map(|r| &self.data[r.clone()])
    }

    /// All fields.
    pub fn iter(&self) -> impl Iterator<Item = &[u8]> {
        self.spans.iter().map(|r| &self.data[r.clone()])
    }

    /// Split `line` (without its line end) at commas. A field that starts with `"`
    /// (after blanks) is quoted: it ends at the next lone `"`, `""` inside it is one
    /// quote, and only blanks may follow before the comma. An unquoted field is taken as
    /// it is, blanks around it removed.
    ///
    /// # Errors
    /// An unclosed quote or text after a closing quote; the fields are then cleared.
    pub fn split(&mut self, line: &[u8]) -> Result<(), SplitError> {
        self.data.clear();
        self.spans.clear();
        let mut i = 0;
        loop {
            let field = self.spans.len() + 1;
            while i < line.len() && is_space(line[i]) {
                i += 1;
            }
            let start = self.data.len();
            if i < line.len() && line[i] == b'"' {
                i += 1;
                loop {
                    match line.get(i) {
                        None => {
                            self.spans.clear();
                            return Err(SplitError::UnclosedQuote { field });
                        }
                        Some(b'"') if line.get(i + 1) == Some(&b'"') => {
                            self.data.push(b'"');
                            i += 2;
                        }
                        Some(b'"') => {
                            i += 1;
                            break;
                        }
                        Some(&b) => {
                            self.data.push(b);
                            i += 1;
                        }
                    }
                }
                while i < line.len() && is_space(line[i]) {
                    i += 1;
                }
                if i < line.len() && line[i] != b',' {
                    self.spans.clear();
                    return Err(SplitError::AfterQuote { field });
                }
            } else {
                let end = line[i..]
                    .iter()
                    .position(|&b| b == b',')
                    .map_or(line.len(), |p| i + p);
                let mut value = &line[i..end];
                while let [rest @ .., last] = value {
                    if is_space(*last) {
                        value = rest;
                    } else {
                        break;
                    }
                }
                self.data.extend_from_slice(value);
                i = end;
            }
            self.spans.push(start..self.data.len());
            if i >= line.len() {
                return Ok(());
            }
            // line[i] is the comma.
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(line: &str) -> Result<Vec<String>, SplitError> {
        let mut fields = Fields::new();
        fields.split(line.as_bytes())?;
        Ok(fields
            .iter()
            .map(|f| String::from_utf8(f.to_vec()).expect("UTF-8"))
            .collect())
    }

    #[test]
    fn plain_quoted_and_empty_fields() {
        assert_eq!(split("a, b ,c").expect("ok"), ["a", "b", "c"]);
        assert_eq!(split("").expect("ok"), [""]);
        assert_eq!(split("a,,").expect("ok"), ["a", "", ""]);
        assert_eq!(
            split(r#""a,b", "say ""hi""" ,x"#).expect("ok"),
            ["a,b", r#"say "hi""#, "x"]
        );
        // A quote inside an unquoted value is taken literally (as the csv crate does).
        assert_eq!(split(r#"15"40,1"#).expect("ok"), [r#"15"40"#, "1"]);
    }

    #[test]
    fn an_unclosed_quote_is_an_error_of_its_line() {
        assert_eq!(
            split(r#"1,"1535,1540"#),
            Err(SplitError::UnclosedQuote { field: 2 })
        );
        assert_eq!(split(r#""a"b,c"#), Err(SplitError::AfterQuote { field: 1 }));
    }
}
