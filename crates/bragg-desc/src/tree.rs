//! The located YAML tree: the file parsed once, every node with its position.
//!
//! saphyr-parser's pull parser gives events (scalar, start and end of a sequence or
//! mapping, alias) each with its span; this module folds them into an arena of nodes
//! without recursion, enforcing the limits before their cost is paid: nesting depth is
//! checked at each start event (so a file nested 100 000 levels deep stops after
//! [`MAX_NESTING_DEPTH`] events), the expanded size of aliases at each node's end. Duplicate
//! keys are found here, at the duplicate. Everything later — deserialization, the field
//! path → position look-up of the validator's diagnostics — walks this tree.

use std::collections::HashMap;

use saphyr_parser::{Event, Parser, ScalarStyle, ScanError, Span};

use crate::diagnostic::{Diagnostic, Location};

/// Deepest nesting of sequences and mappings accepted in a description. The shipped
/// sensors nest 7 levels; the limit stops a hostile file before any cost grows with depth.
pub const MAX_NESTING_DEPTH: usize = 64;

/// Most nodes a description may expand to once aliases are followed: a bound on the work
/// of an alias bomb (`a: &a [x, x]`, `b: &b [*a, *a]`, …), far above any sensor's few
/// thousand nodes.
pub const MAX_EXPANDED_NODES: usize = 1_000_000;

/// Largest description file accepted, in bytes (16 MiB: a 1000-node sensor is about 1 MB).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// A node's id in the arena.
pub(crate) type NodeId = usize;

/// One node of the tree.
#[derive(Debug)]
pub(crate) struct Node {
    /// Where the node starts (for a mapping or sequence in block style, its first key or
    /// item).
    pub start: Mark,
    pub kind: Kind,
}

/// A position as the parser gives it: character index, 1-based line, 0-based column (in
/// characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Mark {
    pub char_index: usize,
    pub line: usize,
    pub col: usize,
}

#[derive(Debug)]
pub(crate) enum Kind {
    /// A scalar: its text, whether it was plain (unquoted, so typed by its text), and its
    /// core-schema tag if it has one (`!!str` …, without the handle).
    Scalar {
        text: String,
        plain: bool,
        tag: Option<String>,
    },
    Seq(Vec<NodeId>),
    /// Entries in file order; the first occurrence of a duplicated key only.
    Map(Vec<(NodeId, NodeId)>),
    /// `*name`: the node it refers to.
    Alias(NodeId),
}

/// The tree of one document.
#[derive(Debug)]
pub(crate) struct Tree {
    pub nodes: Vec<Node>,
    pub root: NodeId,
}

impl Tree {
    /// Follow aliases to the node they name.
    pub fn resolve(&self, mut id: NodeId) -> NodeId {
        // Aliases name completed nodes only, so this ends (an alias of an alias at most
        // once per level).
        while let Kind::Alias(target) = self.nodes[id].kind {
            id = target;
        }
        id
    }

    /// Drop the entry whose key is `key` from its mapping; false if `key` is no key.
    pub fn remove_key(&mut self, key: NodeId) -> bool {
        for node in &mut self.nodes {
            if let Kind::Map(entries) = &mut node.kind
                && let Some(i) = entries.iter().position(|&(k, _)| k == key)
            {
                entries.remove(i);
                return true;
            }
        }
        false
    }

    /// The text of a scalar node (after aliases).
    pub fn scalar(&self, id: NodeId) -> Option<&str> {
        match &self.nodes[self.resolve(id)].kind {
            Kind::Scalar { text, .. } => Some(text),
            _ => None,
        }
    }

    /// Where a field path (`nodes[1].lever_arms.cores[0]`) is written: the node of a
    /// scalar value, the key of a mapping or list value (`lever_arms:`), or the deepest
    /// node on the way there that exists; with whether all of the path was found.
    pub fn lookup(&self, path: &str) -> (NodeId, bool) {
        let mut id = self.root;
        let mut key_of_id: Option<NodeId> = None;
        for segment in segments(path) {
            let here = self.resolve(id);
            let next = match (&self.nodes[here].kind, segment) {
                (Kind::Map(entries), Segment::Key(key)) => entries
                    .iter()
                    .find(|(k, _)| self.scalar(*k) == Some(key))
                    .map(|&(k, v)| (v, Some(k))),
                (Kind::Seq(items), Segment::Index(i)) => items.get(i).map(|&v| (v, None)),
                _ => None,
            };
            match next {
                Some((next, key)) => {
                    id = next;
                    key_of_id = key;
                }
                None => return (id, false),
            }
        }
        let container = !matches!(self.nodes[self.resolve(id)].kind, Kind::Scalar { .. });
        match key_of_id {
            Some(key) if container => (key, true),
            _ => (id, true),
        }
    }
}

enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

/// Split `a.b[2].c` into `a`, `b`, `[2]`, `c`.
fn segments(path: &str) -> impl Iterator<Item = Segment<'_>> {
    path.split('.').filter(|p| !p.is_empty()).flat_map(|part| {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        let key = (!key.is_empty()).then_some(Segment::Key(key));
        let indices = rest
            .split('[')
            .filter_map(|i| i.trim_end_matches(']').parse::<usize>().ok())
            .map(Segment::Index);
        key.into_iter().chain(indices)
    })
}

/// Converts the parser's marks (characters) into [`Location`]s (bytes for the index).
pub(crate) struct Locator<'t> {
    text: &'t str,
    ascii: bool,
    /// Byte offset of each line's start (at least one: line 1 at 0).
    line_starts: Vec<usize>,
}

impl<'t> Locator<'t> {
    pub fn new(text: &'t str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Locator {
            text,
            ascii: text.is_ascii(),
            line_starts,
        }
    }

    /// The location of a mark; a mark past the last line (the parser's end of input) is
    /// put at the end of the last line, so that every location is inside the file.
    pub fn location(&self, mark: Mark) -> Location {
        let lines = self.line_starts.len();
        let (line, col) = if mark.line > lines {
            let last = self.line_text(lines).unwrap_or_default();
            (lines, last.chars().count())
        } else {
            (mark.line.max(1), mark.col)
        };
        let start = self.line_starts[line - 1];
        let text = self.line_text(line).unwrap_or_default();
        let col = col.min(text.chars().count());
        let index = if self.ascii {
            start + col
        } else {
            start + text.char_indices().nth(col).map_or(text.len(), |(i, _)| i)
        };
        Location {
            line,
            column: col + 1,
            index,
        }
    }

    /// The text of 1-based line `line`, without its line break.
    pub fn line_text(&self, line: usize) -> Option<&'t str> {
        let start = *self.line_starts.get(line.checked_sub(1)?)?;
        let end = self
            .line_starts
            .get(line)
            .map_or(self.text.len(), |&e| e - 1);
        Some(self.text[start..end.max(start)].trim_end_matches('\r'))
    }
}

fn mark(span: &Span) -> Mark {
    Mark {
        char_index: span.start.index(),
        line: span.start.line(),
        col: span.start.col(),
    }
}

/// A problem found while building the tree.
pub(crate) struct Problem {
    pub mark: Mark,
    pub message: String,
    pub hint: Option<String>,
}

impl Problem {
    fn new(mark: Mark, message: impl Into<String>, hint: Option<&str>) -> Self {
        Problem {
            mark,
            message: message.into(),
            hint: hint.map(str::to_owned),
        }
    }

    pub fn into_diagnostic(self, locator: &Locator<'_>) -> Diagnostic {
        let mut d = Diagnostic::error("", self.message, None).at(locator.location(self.mark));
        d.hint = self.hint;
        d
    }
}

/// A container being built: its node and, for a mapping, the key awaiting its value.
struct Open {
    id: NodeId,
    anchor: usize,
    pending_key: Option<NodeId>,
    /// Keys seen in this mapping: text → the key node.
    keys: HashMap<String, NodeId>,
    /// The current entry is a duplicate: drop its value.
    skip_value: bool,
    /// Expanded size so far.
    size: usize,
}

/// Build the tree of `text`. `Err` holds every problem found before the parser stopped
/// (duplicate keys, then the syntax or limit error that stopped it, if any); `Ok` may
/// come with duplicate-key problems too (the tree keeps each key's first occurrence).
pub(crate) fn build(text: &str) -> Result<(Tree, Vec<Problem>), Vec<Problem>> {
    let mut nodes: Vec<Node> = Vec::new();
    let mut sizes: Vec<usize> = Vec::new();
    let mut anchors: HashMap<usize, NodeId> = HashMap::new();
    let mut stack: Vec<Open> = Vec::new();
    let mut problems: Vec<Problem> = Vec::new();
    let mut root: Option<NodeId> = None;
    let mut documents = 0usize;
    let mut parser = Parser::new_from_str(text);

    loop {
        let (event, span) = match parser.next_event() {
            None => break,
            Some(Ok(pair)) => pair,
            Some(Err(err)) => {
                problems.push(syntax_problem(text, &err));
                return Err(problems);
            }
        };
        let at = mark(&span);
        // A new node (scalar, alias, or the start of a container).
        let new: Option<(Kind, usize, Option<String>)> = match event {
            Event::StreamStart | Event::StreamEnd | Event::Nothing | Event::DocumentEnd => None,
            Event::DocumentStart(_) => {
                documents += 1;
                if documents > 1 {
                    problems.push(Problem::new(
                        at,
                        "the file holds more than one YAML document",
                        Some(
                            "a file holds one sensor description: remove the `---` separator and what follows",
                        ),
                    ));
                    return Err(problems);
                }
                None
            }
            Event::Scalar(value, style, anchor, tag) => {
                let tag = match tag {
                    None => None,
                    Some(tag) if tag.is_yaml_core_schema() => Some(tag.suffix.clone()),
                    Some(tag) => {
                        problems.push(Problem::new(
                            at,
                            format!("unsupported YAML tag `{tag}`"),
                            Some("sensor descriptions use no tags: remove it"),
                        ));
                        return Err(problems);
                    }
                };
                Some((
                    Kind::Scalar {
                        text: value.into_owned(),
                        plain: style == ScalarStyle::Plain,
                        tag,
                    },
                    anchor,
                    None,
                ))
            }
            Event::Alias(anchor) => match anchors.get(&anchor) {
                Some(&target) => Some((Kind::Alias(target), 0, None)),
                None => {
                    problems.push(Problem::new(
                        at,
                        "this alias refers to a node that contains it",
                        Some("an alias (`*name`) may only repeat a node that is complete"),
                    ));
                    return Err(problems);
                }
            },
            Event::SequenceStart(anchor, ref tag) | Event::MappingStart(anchor, ref tag) => {
                if let Some(tag) = tag.as_ref().filter(|t| !t.is_yaml_core_schema()) {
                    problems.push(Problem::new(
                        at,
                        format!("unsupported YAML tag `{tag}`"),
                        Some("sensor descriptions use no tags: remove it"),
                    ));
                    return Err(problems);
                }
                if stack.len() >= MAX_NESTING_DEPTH {
                    problems.push(depth_problem(at));
                    return Err(problems);
                }
                let kind = if matches!(event, Event::SequenceStart(..)) {
                    Kind::Seq(Vec::new())
                } else {
                    Kind::Map(Vec::new())
                };
                let id = nodes.len();
                nodes.push(Node { start: at, kind });
                sizes.push(1);
                stack.push(Open {
                    id,
                    anchor,
                    pending_key: None,
                    keys: HashMap::new(),
                    skip_value: false,
                    size: 1,
                });
                continue;
            }
            Event::SequenceEnd | Event::MappingEnd => {
                let Some(open) = stack.pop() else {
                    continue;
                };
                if open.size > MAX_EXPANDED_NODES {
                    problems.push(alias_bomb(nodes[open.id].start));
                    return Err(problems);
                }
                sizes[open.id] = open.size;
                if open.anchor != 0 {
                    anchors.insert(open.anchor, open.id);
                }
                if let Err(p) = attach(&mut nodes, &mut stack, &mut problems, open.id, open.size) {
                    problems.push(p);
                    return Err(problems);
                }
                if stack.is_empty() {
                    root = root.or(Some(open.id));
                }
                continue;
            }
        };
        let Some((kind, anchor, _)) = new else {
            continue;
        };
        let size = match kind {
            Kind::Alias(target) => sizes[target],
            _ => 1,
        };
        let id = nodes.len();
        nodes.push(Node { start: at, kind });
        sizes.push(size);
        if anchor != 0 {
            anchors.insert(anchor, id);
        }
        if let Err(p) = attach(&mut nodes, &mut stack, &mut problems, id, size) {
            problems.push(p);
            return Err(problems);
        }
        if stack.is_empty() {
            root = root.or(Some(id));
        }
    }
    match root {
        Some(root) => Ok((Tree { nodes, root }, problems)),
        None => {
            problems.push(Problem::new(
                Mark {
                    char_index: 0,
                    line: 1,
                    col: 0,
                },
                "the file holds no YAML document",
                None,
            ));
            Err(problems)
        }
    }
}

fn alias_bomb(at: Mark) -> Problem {
    Problem::new(
        at,
        format!("aliases here expand to more than {MAX_EXPANDED_NODES} nodes"),
        Some("the document nests or repeats aliases far deeper than any sensor needs"),
    )
}

/// Put a finished node into the container being built (as a key, a value or an item).
fn attach(
    nodes: &mut [Node],
    stack: &mut [Open],
    problems: &mut Vec<Problem>,
    id: NodeId,
    size: usize,
) -> Result<(), Problem> {
    let Some(open) = stack.last_mut() else {
        return Ok(());
    };
    open.size = open.size.saturating_add(size);
    if open.size > MAX_EXPANDED_NODES {
        return Err(alias_bomb(nodes[id].start));
    }
    let container = open.id;
    let is_map = matches!(nodes[container].kind, Kind::Map(_));
    if !is_map {
        if let Kind::Seq(items) = &mut nodes[container].kind {
            items.push(id);
        }
        return Ok(());
    }
    match open.pending_key.take() {
        None => {
            // A key.
            let text = match &nodes[id].kind {
                Kind::Scalar { text, .. } => text.clone(),
                Kind::Alias(t) => match &nodes[*t].kind {
                    Kind::Scalar { text, .. } => text.clone(),
                    _ => return Err(complex_key(nodes[id].start)),
                },
                _ => return Err(complex_key(nodes[id].start)),
            };
            open.skip_value = false;
            if let Some(&first) = open.keys.get(&text) {
                let f = nodes[first].start;
                problems.push(Problem::new(
                    nodes[id].start,
                    format!(
                        "duplicate key `{text}` (first at line {} column {})",
                        f.line,
                        f.col + 1
                    ),
                    Some("each key may appear once in a mapping: remove one of them"),
                ));
                open.skip_value = true;
            } else {
                open.keys.insert(text, id);
            }
            open.pending_key = Some(id);
        }
        Some(key) => {
            if !open.skip_value
                && let Kind::Map(entries) = &mut nodes[container].kind
            {
                entries.push((key, id));
            }
            open.skip_value = false;
        }
    }
    Ok(())
}

fn complex_key(at: Mark) -> Problem {
    Problem::new(
        at,
        "a key must be plain text, not a list or a mapping",
        Some("write `key: value`; a `? ` line starts a complex key, which descriptions do not use"),
    )
}

fn syntax_problem(text: &str, err: &ScanError) -> Problem {
    let m = err.marker();
    let at = Mark {
        char_index: m.index(),
        line: m.line(),
        col: m.col(),
    };
    // The hint comes from the source line, not from the parser's wording.
    // (A plain scalar's error is marked at its start; the tab may be on the next line.)
    let locator = Locator::new(text);
    let tab_indented = |n: usize| {
        let line = locator.line_text(n).unwrap_or_default();
        line[..line.len() - line.trim_start().len()].contains('\t')
    };
    let hint = if tab_indented(at.line) || tab_indented(at.line + 1) {
        Some("indent with spaces: YAML does not allow tabs for indentation")
    } else {
        None
    };
    // The scanner looks ahead through flow collections (`[[[…`) before it gives their
    // events, and stops at its own limit of 255 levels: say it as the depth limit, which
    // an unbalanced count of open brackets before the error shows.
    let before: &str = match text.char_indices().nth(at.char_index) {
        Some((i, _)) => &text[..i],
        None => text,
    };
    let open = before.bytes().filter(|b| matches!(b, b'[' | b'{')).count();
    let close = before.bytes().filter(|b| matches!(b, b']' | b'}')).count();
    if open.saturating_sub(close) > MAX_NESTING_DEPTH {
        return depth_problem(at);
    }
    Problem::new(at, err.info().to_owned(), hint)
}

fn depth_problem(at: Mark) -> Problem {
    Problem::new(
        at,
        format!("the document nests more than {MAX_NESTING_DEPTH} levels of lists and mappings"),
        Some("a sensor description nests about 7 levels; is this the right file?"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(text: &str) -> Tree {
        match build(text) {
            Ok((t, p)) if p.is_empty() => t,
            _ => panic!("does not build: {text}"),
        }
    }

    #[test]
    fn lookup_walks_keys_and_indices() {
        let text = "a:\n  b:\n    - x\n    - c: 1\n";
        let t = tree(text);
        let (id, found) = t.lookup("a.b[1].c");
        assert!(found);
        assert_eq!(t.scalar(id), Some("1"));
        assert_eq!((t.nodes[id].start.line, t.nodes[id].start.col), (4, 9));
        let (id, found) = t.lookup("a.b[1].missing");
        assert!(!found);
        assert_eq!(t.nodes[id].start.line, 4);
    }

    #[test]
    fn duplicates_are_reported_at_the_duplicate_with_the_first() {
        let (t, problems) = build("a: 1\nb: 2\na: 3\n").ok().expect("builds");
        assert_eq!(problems.len(), 1);
        assert_eq!((problems[0].mark.line, problems[0].mark.col), (3, 0));
        assert!(problems[0].message.contains("first at line 1 column 1"));
        // The first occurrence is kept.
        let (id, _) = t.lookup("a");
        assert_eq!(t.scalar(id), Some("1"));
    }

    #[test]
    fn depth_is_limited_before_parsing_on() {
        let deep = "[".repeat(100_000);
        let problems = build(&deep).err().expect("too deep");
        let last = problems.last().expect("a problem");
        assert!(
            last.message.contains("nests more than 64"),
            "{}",
            last.message
        );
        // In flow style the scanner stops at its own limit (255) first; in block style
        // the tree stops at the first level too deep.
        assert!(last.mark.col <= 256, "{}", last.mark.col);
        let block: String = (0..1000)
            .map(|i| format!("{}k{i}:\n", " ".repeat(i)))
            .collect();
        let problems = build(&block).err().expect("too deep");
        let last = problems.last().expect("a problem");
        assert!(
            last.message.contains("nests more than 64"),
            "{}",
            last.message
        );
        assert_eq!(last.mark.line, MAX_NESTING_DEPTH + 1);
    }

    #[test]
    fn locator_counts_bytes_for_the_index_and_characters_for_the_column() {
        let text = "é: 1\nkey: ü\n";
        let l = Locator::new(text);
        // `ü` is the 6th character of line 2; line 2 starts at byte 6.
        let loc = l.location(Mark {
            char_index: 10,
            line: 2,
            col: 5,
        });
        assert_eq!((loc.line, loc.column, loc.index), (2, 6, 11));
        assert_eq!(&text[loc.index..], "ü\n");
        assert_eq!(l.line_text(2), Some("key: ü"));
        assert_eq!(l.line_text(3), Some(""));
        assert_eq!(l.line_text(4), None);
    }
}
