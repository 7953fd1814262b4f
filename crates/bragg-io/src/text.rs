//! Quoting input in messages: bounded excerpts and short numbers.

/// The most characters of an input value a message quotes.
pub const EXCERPT_CHARS: usize = 64;

/// `bytes` as text for a message: invalid UTF-8 replaced, control characters escaped,
/// and at most [`EXCERPT_CHARS`] characters, followed by `… (N bytes)` when cut.
pub fn excerpt(bytes: &[u8]) -> String {
    // Never decode more than a bounded prefix (4 bytes per character at most).
    let head = &bytes[..bytes.len().min(EXCERPT_CHARS * 4)];
    let text = String::from_utf8_lossy(head);
    let mut out = String::new();
    let mut cut = head.len() < bytes.len();
    for (chars, c) in text.chars().enumerate() {
        if chars == EXCERPT_CHARS {
            cut = true;
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    if cut {
        out.push_str(&format!("… ({} bytes)", bytes.len()));
    }
    out
}

/// A number for a message: Rust's shortest round-trip form, or scientific notation when
/// that would be long (1e308 is `1e308`, not 309 digits).
pub fn number(value: f64) -> String {
    let plain = value.to_string();
    if plain.len() > 24 {
        format!("{value:e}")
    } else {
        plain
    }
}

/// Is `text` a number in JSON's grammar (`-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?`)?
pub fn is_json_number(text: &str) -> bool {
    let b = text.as_bytes();
    let mut i = 0;
    let digits = |i: &mut usize| {
        let start = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i - start
    };
    if b.get(i) == Some(&b'-') {
        i += 1;
    }
    match b.get(i) {
        Some(b'0') => i += 1,
        Some(b'1'..=b'9') => {
            digits(&mut i);
        }
        _ => return false,
    }
    if b.get(i) == Some(&b'.') {
        i += 1;
        if digits(&mut i) == 0 {
            return false;
        }
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        if digits(&mut i) == 0 {
            return false;
        }
    }
    i == b.len()
}

/// `text` as an `i64` if it is exactly how that integer prints (`42`, `-7`; not `007`,
/// `+5`, `-0` or `1e3`).
pub fn canonical_integer(text: &str) -> Option<i64> {
    text.parse::<i64>().ok().filter(|n| n.to_string() == text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut_to_64_characters() {
        let long = vec![b'9'; 10_000_000];
        let text = excerpt(&long);
        assert_eq!(text, format!("{}… (10000000 bytes)", "9".repeat(64)));
        assert_eq!(excerpt(b"1535.5"), "1535.5");
        assert_eq!(excerpt(b"a\nb\xff"), "a\\nb\u{fffd}");
        // Exactly 64 characters are not cut; multi-byte characters count once.
        let e = "é".repeat(64);
        assert_eq!(excerpt(e.as_bytes()), e);
    }

    #[test]
    fn huge_numbers_are_short() {
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(1535.25), "1535.25");
        assert_eq!(number(-0.5), "-0.5");
    }

    #[test]
    fn the_json_number_grammar() {
        for ok in ["0", "-0", "12.5", "1e3", "1E+3", "-3.25e-7", "1535"] {
            assert!(is_json_number(ok), "{ok}");
        }
        for bad in [
            "", "+1", ".5", "5.", "01", "1e", "inf", "NaN", "0x10", "1 ", "--1",
        ] {
            assert!(!is_json_number(bad), "{bad}");
        }
    }

    #[test]
    fn canonical_integers() {
        assert_eq!(canonical_integer("42"), Some(42));
        assert_eq!(canonical_integer("-7"), Some(-7));
        for text in ["007", "+5", "-0", "1e3", "4.0", "99999999999999999999", ""] {
            assert_eq!(canonical_integer(text), None, "{text}");
        }
    }
}
