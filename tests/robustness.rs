//! `bragg_model::load` never panics: whatever the bytes, it returns a model or
//! diagnostics, and for hostile inputs the diagnostic says what is wrong.

use std::panic::{AssertUnwindSafe, catch_unwind};

use bragg_model::{Diagnostic, Location};

const REFERENCE: &str = include_str!("../sensors/reference-cdm.yaml");
const BASE: &str = include_str!("fixtures/valid/two-core-rod.yaml");

/// Load `bytes`, turning a panic into a test failure that names the input.
fn load(name: &str, bytes: &[u8]) -> Result<bragg_model::Validated, Vec<Diagnostic>> {
    match catch_unwind(AssertUnwindSafe(|| bragg_model::load(bytes))) {
        Ok(result) => result.map_err(Vec::from),
        Err(_) => panic!("bragg_model::load panicked on input `{name}`"),
    }
}

/// Load `bytes`, which must fail; return the single diagnostic (parse errors stop at one).
fn only_error(name: &str, bytes: &[u8]) -> Diagnostic {
    match load(name, bytes) {
        Ok(_) => panic!("input `{name}` loaded as valid"),
        Err(mut diagnostics) => {
            assert_eq!(
                diagnostics.len(),
                1,
                "input `{name}`: expected one diagnostic, got {diagnostics:#?}"
            );
            let d = diagnostics.remove(0);
            assert!(d.is_error(), "input `{name}`: {d}");
            assert!(!d.message.is_empty(), "input `{name}`: empty message");
            d
        }
    }
}

fn assert_contains(name: &str, d: &Diagnostic, needle: &str) {
    assert!(
        d.message.contains(needle),
        "input `{name}`: expected a message containing {needle:?}, got: {d}"
    );
}

#[test]
fn empty_and_blank_inputs_say_the_file_is_empty() {
    for (name, bytes) in [
        ("empty", &b""[..]),
        ("spaces", b"   "),
        ("newlines and tabs", b"\n\n\t\r\n  \n"),
    ] {
        let d = only_error(name, bytes);
        assert_eq!(d.message, "the file is empty", "input `{name}`");
        assert_eq!(d.path, "");
        assert!(d.location.is_none());
        assert!(d.hint.as_deref().is_some_and(|h| h.contains("name")));
    }
    let d = only_error("comments only", b"# a\n  # b\n\n");
    assert_eq!(d.message, "the file has only comments");
}

#[test]
fn invalid_utf8_is_reported_at_the_first_bad_byte() {
    // Line 3, column 7 (bytes 0..=5 of that line are `name: `).
    let bytes = b"# x\n\nname: \xff\xfe rest\n";
    let d = only_error("invalid UTF-8", bytes);
    assert_contains("invalid UTF-8", &d, "not UTF-8");
    assert_eq!(
        d.location,
        Some(Location {
            line: 3,
            column: 7,
            index: 11
        })
    );
    // In the middle of an otherwise valid file.
    let mut spliced = REFERENCE.as_bytes().to_vec();
    let at = REFERENCE.find("sensor_length_mm").expect("key present");
    spliced.insert(at, 0xC0);
    let d = only_error("reference with a stray 0xC0", &spliced);
    assert_contains("stray 0xC0", &d, "not UTF-8");
    let expected_line = REFERENCE[..at].matches('\n').count() + 1;
    assert_eq!(d.location.map(|l| l.line), Some(expected_line));
    // A lone continuation byte, a truncated sequence, an overlong encoding, UTF-16.
    for (name, bytes) in [
        ("continuation byte", &b"\x80"[..]),
        ("truncated sequence", b"name: \xe2\x82"),
        ("overlong encoding", b"\xc0\xaf"),
        ("UTF-16 LE with BOM", b"\xff\xfen\x00a\x00m\x00e\x00"),
    ] {
        let d = only_error(name, bytes);
        assert_contains(name, &d, "not UTF-8");
    }
}

#[test]
fn binary_garbage_and_nul_bytes_are_rejected() {
    let png = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x01";
    assert_contains("PNG header", &only_error("PNG header", png), "not UTF-8");
    let d = only_error("NUL bytes", b"\0\0\0\0");
    assert!(d.location.is_some(), "NUL bytes: located, got {d}");
    let d = only_error("NUL in a value", b"name: a\0b\nsensor_length_mm: 1\n");
    assert_eq!(d.location.map(|l| l.line), Some(1), "{d}");
    // Deterministic pseudo-random bytes (xorshift64*), as binary and as ASCII noise.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 56) as u8
    };
    for round in 0..200 {
        let len = 1 + usize::from(next()) * 8;
        let bytes: Vec<u8> = (0..len).map(|_| next()).collect();
        assert!(load(&format!("random bytes #{round}"), &bytes).is_err());
        let ascii: Vec<u8> = bytes
            .iter()
            .map(|b| b"{}[]:,-&*!|>'\"#%@ \na1."[usize::from(*b) % 22])
            .collect();
        assert!(load(&format!("random YAML punctuation #{round}"), &ascii).is_err());
    }
}

#[test]
fn top_level_non_mappings_are_rejected_with_a_mapping_hint() {
    for (name, text) in [
        ("scalar", "reference-cdm"),
        ("number", "42"),
        ("boolean", "true"),
        ("null", "~"),
        ("list", "- name: x\n- sensor_length_mm: 1\n"),
        ("flow list", "[1, 2, 3]"),
    ] {
        let d = only_error(name, text.as_bytes());
        assert_contains(name, &d, "expected struct SensorDescription");
        assert_eq!(d.path, "", "input `{name}`");
        assert_eq!(d.location.map(|l| (l.line, l.column)), Some((1, 1)));
        assert!(
            d.hint.as_deref().is_some_and(|h| h.contains("mapping")),
            "input `{name}`: hint should say a description is a mapping: {d}"
        );
    }
}

/// The classic "billion laughs": nine levels of nine aliases, 9⁹ ≈ 3.9·10⁸ leaves.
fn laughs(indent: &str) -> String {
    let mut s = format!("{indent}a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n");
    let names = ["a", "b", "c", "d", "e", "f", "g", "h", "i"];
    for w in names.windows(2) {
        let refs = vec![format!("*{}", w[0]); 9].join(", ");
        s.push_str(&format!("{indent}{}: &{} [{refs}]\n", w[1], w[1]));
    }
    s
}

#[test]
fn alias_bombs_are_cut_short() {
    // At the top level: the located tree counts each node's expanded size as it is
    // built and stops at the first that passes the bound, before anything is expanded.
    let d = only_error("billion laughs", laughs("").as_bytes());
    assert_contains("billion laughs", &d, "expand to more than 1000000 nodes");
    assert_eq!(d.location.map(|l| l.line), Some(7), "{d}"); // `g:` (9⁷ > 10⁶)
    // Inside a `kind`-tagged element, under a known field whose value is read as a whole
    // before its type is checked: the same bound stops the expansion of `*i`.
    let mut text =
        String::from("name: x\ncross_section:\n  elements:\n    - kind: solid\n      center:\n");
    text.push_str(&laughs("        "));
    text.push_str("      host: *i\n");
    let started = std::time::Instant::now();
    let d = only_error("bomb inside an element", text.as_bytes());
    assert!(
        started.elapsed().as_secs() < 30,
        "alias expansion is not bounded: {:?}",
        started.elapsed()
    );
    assert_contains("bomb inside an element", &d, "expand to more than");
    assert!(
        d.hint.as_deref().is_some_and(|h| h.contains("aliases")),
        "{d}"
    );
}

#[test]
fn repeated_aliases_inside_an_element_hit_the_repetition_limit() {
    // 2¹⁸ leaves through 18 doubling aliases, all inside one element mapping.
    // They sit in the value of a known field (`center`), which is read whole.
    let mut s = String::from(
        "name: x\nsensor_length_mm: 1\ncross_section:\n  elements:\n    - kind: solid\n      center:\n        l0: &l0 [x, x]\n",
    );
    for i in 1..18 {
        s.push_str(&format!("        l{i}: &l{i} [*l{}, *l{}]\n", i - 1, i - 1));
    }
    let d = &load("doubling aliases", s.as_bytes()).expect_err("invalid")[0];
    assert!(
        d.message.contains("expand to more than 1000000 nodes"),
        "{d}"
    );
}

#[test]
fn deep_nesting_does_not_overflow_the_stack() {
    let deep = 10_000;
    for (name, text) in [
        ("10 000 `[`", "[".repeat(deep)),
        (
            "10 000 `[` closed",
            format!("{}{}", "[".repeat(deep), "]".repeat(deep)),
        ),
        ("10 000 `{a: `", "{a: ".repeat(deep)),
        (
            "nested under a key",
            format!("name: x\nprovenance: {}", "[".repeat(deep)),
        ),
        (
            "nested in an element",
            BASE.replace(
                "center: { x_mm: 0.0, z_mm: 0.0 }, youngs_modulus_gpa: 70.0 }",
                &format!(
                    "center: {}{}, youngs_modulus_gpa: 70.0 }}",
                    "[".repeat(deep),
                    "]".repeat(deep)
                ),
            ),
        ),
        (
            "nested block sequences",
            (0..1_000)
                .map(|i| format!("{}- \n", " ".repeat(i)))
                .collect(),
        ),
    ] {
        let result = load(name, text.as_bytes());
        let diagnostics = result.expect_err("deep nesting cannot be a sensor");
        assert!(diagnostics.iter().all(Diagnostic::is_error), "{name}");
        assert!(!diagnostics[0].message.is_empty(), "{name}");
    }
    // The element case is caught by the depth limit, located on the element's line.
    let text = BASE.replace(
        "center: { x_mm: 0.0, z_mm: 0.0 }, youngs_modulus_gpa: 70.0 }",
        &format!(
            "center: {}{}, youngs_modulus_gpa: 70.0 }}",
            "[".repeat(deep),
            "]".repeat(deep)
        ),
    );
    let d = only_error("nested in an element", text.as_bytes());
    assert_contains("nested in an element", &d, "nests more than 64 levels");
    let rod_line = BASE
        .lines()
        .position(|l| l.contains("id: rod,"))
        .expect("rod")
        + 1;
    assert_eq!(d.location.map(|l| l.line), Some(rod_line), "{d}");
}

#[test]
fn huge_numbers_are_errors_not_infinities() {
    for (name, value) in [
        ("1e400", "1e400".to_owned()),
        ("-1e400", "-1e400".to_owned()),
        ("400 digits", "9".repeat(400)),
    ] {
        let text = BASE.replace(
            "sensor_length_mm: 40.0",
            &format!("sensor_length_mm: {value}"),
        );
        let d = only_error(name, text.as_bytes());
        assert_eq!(d.path, "sensor_length_mm", "{d}");
        assert_contains(name, &d, "is out of range");
        // The message quotes at most 40 characters of the number.
        assert!(d.message.len() < 80, "{d}");
    }
    let d = only_error(
        "samples beyond u32",
        BASE.replace(
            "  mount: bonded\n",
            "  mount: bonded\nreconstruction: { samples: 99999999999999999999999 }\n",
        )
        .as_bytes(),
    );
    assert_eq!(d.path, "reconstruction.samples", "{d}");
    let d = only_error(
        "negative samples",
        BASE.replace(
            "  mount: bonded\n",
            "  mount: bonded\nreconstruction: { samples: -1 }\n",
        )
        .as_bytes(),
    );
    assert_eq!(d.path, "reconstruction.samples", "{d}");
    // `.inf` is a YAML float: it parses and the model rejects it with the field's path.
    let text = BASE.replace("sensor_length_mm: 40.0", "sensor_length_mm: .inf");
    let errors = load(".inf", text.as_bytes()).expect_err("invalid");
    assert_eq!(errors.len(), 1);
    assert_eq!(errors[0].path, "sensor_length_mm");
    assert!(errors[0].message.contains("finite"), "{}", errors[0]);
}

#[test]
fn odd_but_legal_yaml_is_handled() {
    for (name, text) in [
        (
            "non-string key",
            BASE.replace("name: two-core-rod", "name: two-core-rod\n[1, 2]: x"),
        ),
        (
            "integer key",
            BASE.replace("name: two-core-rod", "name: two-core-rod\n7: x"),
        ),
        (
            "custom tag",
            BASE.replace("name: two-core-rod", "name: !custom two-core-rod"),
        ),
        (
            "tag on an element",
            BASE.replace(
                "- { kind: solid, id: rod",
                "- !solid { kind: solid, id: rod",
            ),
        ),
        (
            "merge key",
            BASE.replace("name: two-core-rod", "name: two-core-rod\n<<: {x: 1}"),
        ),
        (
            "undefined alias",
            BASE.replace("name: two-core-rod", "name: *nothing"),
        ),
        (
            "anchor on an element",
            BASE.replace("- { kind: solid, id: rod", "- &r { kind: solid, id: rod"),
        ),
        ("a 1 MB line", format!("name: {}\n", "a".repeat(1 << 20))),
        ("three documents", format!("{BASE}---\n{BASE}---\n{BASE}")),
        ("document end marker", format!("{BASE}...\n")),
        ("CRLF line ends", BASE.replace('\n', "\r\n")),
        ("byte-order mark", format!("\u{feff}{BASE}")),
    ] {
        // Valid or not, never a panic, and an invalid result has an explained error.
        if let Err(diagnostics) = load(name, text.as_bytes()) {
            assert!(diagnostics.iter().any(Diagnostic::is_error), "{name}");
            assert!(diagnostics.iter().all(|d| !d.message.is_empty()), "{name}");
        }
    }
    // These three are the same sensor, and valid.
    for (name, text) in [
        ("CRLF line ends", BASE.replace('\n', "\r\n")),
        ("byte-order mark", format!("\u{feff}{BASE}")),
        ("document end marker", format!("{BASE}...\n")),
    ] {
        assert!(load(name, text.as_bytes()).is_ok(), "{name} should load");
    }
}

#[test]
fn every_prefix_of_the_reference_sensor_is_handled() {
    let bytes = REFERENCE.as_bytes();
    let mut valid_prefixes = 0;
    for end in 0..bytes.len() {
        // Prefixes may cut a UTF-8 sequence in two: that is an input like any other.
        if load(&format!("prefix of {end} bytes"), &bytes[..end]).is_ok() {
            valid_prefixes += 1;
        }
    }
    // Only a prefix that has everything up to the last required line can be valid: the
    // optional `reconstruction` block and its trailing comments come last, so some short
    // cuts there still load (for example cutting the final newline).
    assert!(
        valid_prefixes < bytes.len() / 10,
        "{valid_prefixes} prefixes loaded"
    );
    assert!(load("whole file", bytes).is_ok());
}

#[test]
fn byte_mutations_of_the_reference_sensor_never_panic() {
    let mut state = 0x2545_F491_4F6C_DD1D_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let original = REFERENCE.as_bytes();
    let replacements = b"0123456789.-+eE: \n\t#{}[],&*!'\"~|>xnN\xff\x00";
    for round in 0..1_500 {
        let mut bytes = original.to_vec();
        for _ in 0..1 + next() % 4 {
            let at = (next() % bytes.len() as u64) as usize;
            match next() % 3 {
                0 => bytes[at] = replacements[(next() % replacements.len() as u64) as usize],
                1 => {
                    bytes.remove(at);
                }
                _ => bytes.insert(
                    at,
                    replacements[(next() % replacements.len() as u64) as usize],
                ),
            }
        }
        let _ = load(&format!("mutation #{round}"), &bytes);
    }
}

#[test]
fn every_error_found_in_a_mutated_file_has_a_message_and_plausible_location() {
    // Replace each number of the reference sensor in turn by a bad value: every result is
    // a model or errors whose location (if any) lies inside the file.
    let numbers: Vec<(usize, usize)> = {
        let b = REFERENCE.as_bytes();
        let mut spans = Vec::new();
        let mut i = 0;
        while i < b.len() {
            if b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
                let start = i;
                while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                    i += 1;
                }
                spans.push((start, i));
            }
            i += 1;
        }
        spans
    };
    assert!(numbers.len() > 50, "found {} numbers", numbers.len());
    for &(start, end) in &numbers {
        for bad in ["-1", "0", ".nan", "-.inf", "x", "[]", "{}", "~"] {
            let text = format!("{}{bad}{}", &REFERENCE[..start], &REFERENCE[end..]);
            if let Err(diagnostics) = load(&format!("{bad} at byte {start}"), text.as_bytes()) {
                for d in &diagnostics {
                    assert!(!d.message.is_empty());
                    if let Some(loc) = d.location {
                        assert!(loc.index <= text.len(), "{d}");
                        assert!(loc.line <= text.lines().count() + 1, "{d}");
                    }
                }
            }
        }
    }
}
