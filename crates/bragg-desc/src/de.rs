//! serde deserialization from the located tree: every error knows its node.
//!
//! The deserializer carries the field path and the node it is at; an error raised there
//! (by serde's derived code, through the structured constructors of [`de::Error`]) is
//! stamped with both on its way out. Hints are chosen from that structure — what was
//! found, what was expected — never from message text.
//!
//! Internally tagged enums (`kind: …`) are buffered by serde's derived code before the
//! variant is chosen, so an error in a variant's field reaches the deserializer at the
//! enclosing mapping without a place. There the tree is searched for what the error names
//! (the unknown key, the offending value) and the error is placed at it.

use std::fmt;

use serde::de::{
    self, DeserializeSeed, IntoDeserializer, MapAccess, SeqAccess, Unexpected, Visitor,
};

use crate::tree::{Kind, NodeId, Tree};

/// What the error is about, kept apart for placing it and choosing a hint.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Found {
    /// A scalar with this text, or of this plain value.
    Text(String),
    Float(f64),
    Int(i128),
    Bool(bool),
    Null,
    /// A key name (unknown or duplicate field).
    Key(String),
    Seq,
    Map,
    Other,
}

/// A deserialization error, located once it has passed through the node it concerns.
#[derive(Debug, Clone)]
pub(crate) struct Error {
    pub message: String,
    pub hint: Option<&'static str>,
    pub found: Found,
    /// Set on the way out: the node and the field path.
    pub place: Option<(NodeId, String)>,
}

impl Error {
    fn new(message: String, hint: Option<&'static str>, found: Found) -> Self {
        Error {
            message,
            hint,
            found,
            place: None,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

fn found_of(unexp: &Unexpected<'_>) -> Found {
    match *unexp {
        Unexpected::Str(s) => Found::Text(s.to_owned()),
        Unexpected::Float(x) => Found::Float(x),
        Unexpected::Unsigned(u) => Found::Int(i128::from(u)),
        Unexpected::Signed(i) => Found::Int(i128::from(i)),
        Unexpected::Bool(b) => Found::Bool(b),
        Unexpected::Unit | Unexpected::Option => Found::Null,
        Unexpected::Seq => Found::Seq,
        Unexpected::Map => Found::Map,
        _ => Found::Other,
    }
}

const NUMBER: &[&str] = &["f64", "u32", "u64", "i64", "f32", "usize"];

fn type_hint(found: &Found, expected: &str) -> Option<&'static str> {
    let number = NUMBER.contains(&expected);
    match found {
        _ if expected == "struct SensorDescription" => Some(
            "a sensor description is a mapping of `key: value` lines: `name`, `sensor_length_mm`, `optics`, `cross_section`, `fibers`, `nodes`, `manipulator`",
        ),
        Found::Float(_) if expected.starts_with('u') || expected.starts_with('i') => {
            Some("a whole number is expected here")
        }
        Found::Text(_) if number => {
            Some("numbers are plain decimals without units (the unit is in the key name)")
        }
        Found::Int(_) | Found::Float(_) | Found::Bool(_) | Found::Null
            if expected == "a string" =>
        {
            Some("quote text that YAML would read as a number, a boolean or null: `\"123\"`")
        }
        _ if expected.contains("a mapping") || expected.starts_with("struct") => {
            Some("expected `key: value` pairs here (a block of indented lines or `{ key: value }`)")
        }
        _ => None,
    }
}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error::new(msg.to_string(), None, Found::Other)
    }

    fn invalid_type(unexp: Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        let expected = exp.to_string();
        let found = found_of(&unexp);
        let hint = type_hint(&found, &expected);
        Error::new(
            format!("invalid type: {unexp}, expected {expected}"),
            hint,
            found,
        )
    }

    fn invalid_value(unexp: Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        let found = found_of(&unexp);
        Error::new(
            format!("invalid value: {unexp}, expected {exp}"),
            None,
            found,
        )
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        Error::new(
            format!("unknown variant `{variant}`, {}", one_of(expected)),
            Some("alternatives are tagged by `kind`; use one of the listed names"),
            Found::Text(variant.to_owned()),
        )
    }

    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        unknown_field(field, expected)
    }

    fn missing_field(field: &'static str) -> Self {
        Error::new(
            format!("missing field `{field}`"),
            Some("this field has no default: physical quantities are never assumed"),
            Found::Other,
        )
    }

    fn duplicate_field(field: &'static str) -> Self {
        Error::new(
            format!("duplicate field `{field}`"),
            Some("each key may appear once in a mapping"),
            Found::Key(field.to_owned()),
        )
    }
}

/// serde's "unknown field" message, with our note for variants without fields.
pub(crate) fn unknown_field(field: &str, expected: &[&str]) -> Error {
    if expected.is_empty() {
        Error::new(
            format!("unknown field `{field}`: this `kind` takes no other fields"),
            Some("remove it, or choose the `kind` that has this field"),
            Found::Key(field.to_owned()),
        )
    } else {
        Error::new(
            format!("unknown field `{field}`, {}", one_of(expected)),
            Some(
                "check the spelling; units are part of key names (`diameter_mm`, `youngs_modulus_gpa`, `angle_deg`)",
            ),
            Found::Key(field.to_owned()),
        )
    }
}

fn one_of(names: &[&str]) -> String {
    let list: Vec<String> = names.iter().map(|f| format!("`{f}`")).collect();
    match list.len() {
        0 => "there are none".to_owned(),
        1 => format!("expected {}", list[0]),
        2 => format!("expected {} or {}", list[0], list[1]),
        _ => format!("expected one of {}", list.join(", ")),
    }
}

/// A plain scalar's value under the YAML 1.2 core schema.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Plain {
    Null,
    Bool(bool),
    Int(i128),
    Float(f64),
    /// Written as a number but beyond the f64 range (`1e400`).
    TooLarge,
    Str,
}

fn resolve(text: &str) -> Plain {
    match text {
        "" | "~" | "null" | "Null" | "NULL" => return Plain::Null,
        "true" | "True" | "TRUE" => return Plain::Bool(true),
        "false" | "False" | "FALSE" => return Plain::Bool(false),
        ".inf" | ".Inf" | ".INF" | "+.inf" | "+.Inf" | "+.INF" => {
            return Plain::Float(f64::INFINITY);
        }
        "-.inf" | "-.Inf" | "-.INF" => return Plain::Float(f64::NEG_INFINITY),
        ".nan" | ".NaN" | ".NAN" => return Plain::Float(f64::NAN),
        _ => {}
    }
    let (negative, digits) = match text.as_bytes()[0] {
        b'-' => (true, &text[1..]),
        b'+' => (false, &text[1..]),
        _ => (false, text),
    };
    let radix = |prefix: &str, radix: u32| {
        digits
            .strip_prefix(prefix)
            .filter(|d| !d.is_empty() && !d.starts_with(['+', '-']))
            .and_then(|d| i128::from_str_radix(d, radix).ok())
            .map(|v| Plain::Int(if negative { -v } else { v }))
    };
    if let Some(v) = radix("0x", 16).or_else(|| radix("0o", 8)) {
        return v;
    }
    if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
        if let Ok(v) = text.parse::<i128>() {
            return Plain::Int(v);
        }
        return Plain::TooLarge;
    }
    // Floats: digits with a point and/or an exponent; Rust's parser is stricter than that
    // only about words like `inf` and `nan`, which are handled above.
    let float_like = digits.bytes().any(|b| b.is_ascii_digit())
        && digits
            .bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'+' | b'-'));
    if float_like && let Ok(v) = text.parse::<f64>() {
        return if v.is_finite() {
            Plain::Float(v)
        } else {
            Plain::TooLarge
        };
    }
    Plain::Str
}

/// The deserializer at one node.
pub(crate) struct De<'t> {
    pub tree: &'t Tree,
    pub node: NodeId,
    pub path: String,
}

impl<'t> De<'t> {
    fn child(&self, node: NodeId, path: String) -> De<'t> {
        De {
            tree: self.tree,
            node,
            path,
        }
    }

    /// Stamp an error that has no place yet with this node (or, for an error raised in
    /// buffered content below it, with the node below that it names).
    fn place(&self, mut err: Error) -> Error {
        if err.place.is_none() {
            err.place = Some(
                find(self.tree, self.node, &self.path, &err.found)
                    .unwrap_or_else(|| (self.node, self.path.clone())),
            );
        }
        err
    }

    fn scalar(&self) -> Option<(&'t str, bool, Option<&'t str>)> {
        match &self.tree.nodes[self.tree.resolve(self.node)].kind {
            Kind::Scalar { text, plain, tag } => Some((text, *plain, tag.as_deref())),
            _ => None,
        }
    }

    fn any<'de, V: Visitor<'de>>(&self, visitor: V) -> Result<V::Value, Error> {
        let fields = crate::located::take_fields();
        let id = self.tree.resolve(self.node);
        match &self.tree.nodes[id].kind {
            Kind::Scalar { text, plain, tag } => {
                let typed = match tag.as_deref() {
                    Some("str") => Plain::Str,
                    _ if !*plain => Plain::Str,
                    _ => resolve(text),
                };
                match typed {
                    Plain::Null => visitor.visit_unit(),
                    Plain::Bool(b) => visitor.visit_bool(b),
                    Plain::Int(i) => match (u64::try_from(i), i64::try_from(i)) {
                        (Ok(u), _) => visitor.visit_u64(u),
                        (_, Ok(s)) => visitor.visit_i64(s),
                        _ => visitor.visit_i128(i),
                    },
                    Plain::Float(x) => visitor.visit_f64(x),
                    Plain::TooLarge | Plain::Str => visitor.visit_str(text),
                }
            }
            Kind::Seq(items) => visitor.visit_seq(Seq {
                de: self,
                items,
                next: 0,
            }),
            Kind::Map(entries) => {
                if let Some(fields) = fields {
                    self.check_tagged_keys(entries, fields)?;
                }
                visitor.visit_map(Map {
                    de: self,
                    entries,
                    next: 0,
                })
            }
            Kind::Alias(_) => unreachable!("resolved above"),
        }
    }

    /// A `kind`-tagged mapping: every other key must be a field of the named variant;
    /// the first that is not is reported at the key itself.
    fn check_tagged_keys(
        &self,
        entries: &[(NodeId, NodeId)],
        fields: crate::located::FieldsOf,
    ) -> Result<(), Error> {
        let kind = entries
            .iter()
            .find(|(k, _)| self.tree.scalar(*k) == Some("kind"))
            .and_then(|&(_, v)| self.tree.scalar(v));
        let Some(allowed) = kind.and_then(fields) else {
            return Ok(()); // serde reports a missing or unknown `kind`
        };
        for &(key, _) in entries {
            let name = self.tree.scalar(key).unwrap_or_default();
            if name != "kind" && !allowed.contains(&name) {
                let mut err = unknown_field(name, allowed);
                err.place = Some((key, self.path.clone()));
                return Err(err);
            }
        }
        Ok(())
    }
}

/// In the subtree at `node`, the first node (in file order) that `found` names: a key of
/// that name (placed with its mapping's path), or a scalar of that value (with its own).
fn find(tree: &Tree, node: NodeId, path: &str, found: &Found) -> Option<(NodeId, String)> {
    let matches = |text: &str, plain: bool| match found {
        Found::Text(t) => t == text,
        Found::Float(x) => {
            plain
                && matches!(resolve(text), Plain::Float(v) if v == *x || (v.is_nan() && x.is_nan()))
        }
        Found::Int(i) => plain && resolve(text) == Plain::Int(*i),
        Found::Bool(b) => plain && resolve(text) == Plain::Bool(*b),
        Found::Null => plain && resolve(text) == Plain::Null,
        _ => false,
    };
    // An explicit stack (node, path, is a key); the walk is bounded by
    // MAX_EXPANDED_NODES even through aliases.
    let mut stack = vec![(node, path.to_owned(), false)];
    while let Some((id, here, is_key)) = stack.pop() {
        let id = tree.resolve(id);
        match &tree.nodes[id].kind {
            Kind::Scalar { text, plain, .. } => {
                let hit = match found {
                    Found::Key(key) => is_key && key == text,
                    _ => !is_key && matches(text, *plain),
                };
                if hit {
                    return Some((id, here));
                }
            }
            Kind::Seq(items) => {
                for (i, &item) in items.iter().enumerate().rev() {
                    stack.push((item, format!("{here}[{i}]"), false));
                }
            }
            Kind::Map(entries) => {
                for &(k, v) in entries.iter().rev() {
                    let name = tree.scalar(k).unwrap_or_default();
                    stack.push((v, join(&here, name), false));
                    stack.push((k, here.clone(), true));
                }
            }
            Kind::Alias(_) => {}
        }
    }
    None
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

struct Seq<'a, 't> {
    de: &'a De<'t>,
    items: &'t [NodeId],
    next: usize,
}

impl<'de> SeqAccess<'de> for Seq<'_, '_> {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        let Some(&item) = self.items.get(self.next) else {
            return Ok(None);
        };
        let i = self.next;
        self.next += 1;
        let path = format!("{}[{i}]", self.de.path);
        // An error raised after the item's own `deserialize_*` returned (serde's tagged
        // enums choose their variant then) is placed here, at the item.
        let here = self.de.child(item, path.clone());
        seed.deserialize(self.de.child(item, path))
            .map(Some)
            .map_err(|e| here.place(e))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len() - self.next)
    }
}

struct Map<'a, 't> {
    de: &'a De<'t>,
    entries: &'t [(NodeId, NodeId)],
    next: usize,
}

impl<'de> MapAccess<'de> for Map<'_, '_> {
    type Error = Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        let Some(&(key, _)) = self.entries.get(self.next) else {
            return Ok(None);
        };
        // A key's errors (an unknown field) are the mapping's, placed at the key.
        let de = self.de.child(key, self.de.path.clone());
        seed.deserialize(de).map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Error> {
        let &(key, value) = self
            .entries
            .get(self.next)
            .ok_or_else(|| <Error as de::Error>::custom("a value without its key"))?;
        self.next += 1;
        let name = self.de.tree.scalar(key).unwrap_or_default();
        let path = join(&self.de.path, name);
        let here = self.de.child(value, path.clone());
        seed.deserialize(self.de.child(value, path))
            .map_err(|e| here.place(e))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len() - self.next)
    }
}

macro_rules! via_any {
    ($($method:ident)*) => {
        $(fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
            self.deserialize_any(visitor)
        })*
    };
}

impl<'de> de::Deserializer<'de> for De<'_> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        self.any(visitor).map_err(|e| self.place(e))
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        if let Some((text, true, None)) = self.scalar()
            && resolve(text) == Plain::TooLarge
        {
            let _ = crate::located::take_fields();
            let err = Error::new(
                format!("the number {} is out of range", excerpt(text)),
                Some("this number is too large for a 64-bit float (about ±1.8e308)"),
                Found::Text(text.to_owned()),
            );
            return Err(self.place(err));
        }
        self.deserialize_any(visitor)
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        self.deserialize_f64(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self.scalar() {
            Some((text, true, None)) if resolve(text) == Plain::Null => {
                visitor.visit_none().map_err(|e| self.place(e))
            }
            _ => visitor.visit_some(self),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        // Unit variants written as a plain name (`mount: bonded`).
        let _ = crate::located::take_fields();
        let result = match self.scalar() {
            Some((text, _, _)) => {
                visitor.visit_enum(IntoDeserializer::<Error>::into_deserializer(text))
            }
            None => self.any(visitor),
        };
        result.map_err(|e| self.place(e))
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        let _ = crate::located::take_fields();
        visitor.visit_unit()
    }

    via_any! {
        deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64
        deserialize_i128 deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64
        deserialize_u128 deserialize_char deserialize_str deserialize_string
        deserialize_bytes deserialize_byte_buf deserialize_unit deserialize_seq
        deserialize_map deserialize_identifier
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_any(visitor)
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        _len: usize,
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_any(visitor)
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _len: usize,
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_any(visitor)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        // A struct is a mapping: serde's derived structs would also take a list of the
        // values in order, which YAML descriptions never mean.
        if let Kind::Seq(_) = self.tree.nodes[self.tree.resolve(self.node)].kind {
            let _ = crate::located::take_fields();
            let err = <Error as de::Error>::invalid_type(Unexpected::Seq, &visitor);
            return Err(self.place(err));
        }
        self.deserialize_any(visitor)
    }
}

/// At most 40 characters of `text`, for quoting input in messages.
pub(crate) fn excerpt(text: &str) -> String {
    const MAX: usize = 40;
    if text.chars().count() <= MAX {
        format!("`{text}`")
    } else {
        let head: String = text.chars().take(MAX).collect();
        format!("`{head}…`")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_scalars_resolve_by_the_core_schema() {
        assert_eq!(resolve("~"), Plain::Null);
        assert_eq!(resolve("True"), Plain::Bool(true));
        assert_eq!(resolve("-12"), Plain::Int(-12));
        assert_eq!(resolve("0x1F"), Plain::Int(31));
        assert_eq!(resolve("0o17"), Plain::Int(15));
        assert_eq!(resolve("1.5e-3"), Plain::Float(1.5e-3));
        assert_eq!(resolve(".5"), Plain::Float(0.5));
        assert_eq!(resolve("-.inf"), Plain::Float(f64::NEG_INFINITY));
        assert_eq!(resolve("1e400"), Plain::TooLarge);
        assert_eq!(resolve("40 mm"), Plain::Str);
        assert_eq!(resolve("e5"), Plain::Str);
        assert_eq!(resolve("1.2.3"), Plain::Str);
        assert_eq!(resolve("-"), Plain::Str);
        assert_eq!(resolve("inf"), Plain::Str);
    }

    #[test]
    fn excerpts_are_bounded() {
        assert_eq!(excerpt("abc"), "`abc`");
        assert_eq!(excerpt(&"9".repeat(400)).chars().count(), 43);
    }
}
