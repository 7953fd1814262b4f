//! Deserializing the `kind`-tagged enums so that their errors keep their place.
//!
//! serde reads an internally tagged enum into a buffer and picks the variant only after the
//! whole mapping has been read. An error in a variant's fields (an unknown or mistyped
//! field, an unknown `kind` value inside) is then raised outside the mapping, and
//! serde_yaml_ng can only attach the path and line of whatever encloses it: for the fifth
//! element of `cross_section.elements`, the path of the list and the first element's line;
//! for `manipulator.mount`, the document itself at line 1. serde also silently ignores
//! extra keys next to a variant that has no fields (`lever_arms: { kind: cross_section,
//! cores: … }`), `deny_unknown_fields` notwithstanding.
//!
//! [`tagged`] and [`tagged_seq`] read the tagged mapping as a YAML value while the
//! deserializer is still inside it, and deserialize the variant from that value there, so
//! an error carries the mapping's own path and line; they also reject extra keys next to
//! field-less variants. The YAML format and the schema are unchanged.

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{self, DeserializeOwned, DeserializeSeed, Deserializer, MapAccess, SeqAccess};

/// An enum tagged with `kind`.
pub(crate) trait Tagged: DeserializeOwned {
    /// What the YAML should hold, for "invalid type … expected …" messages.
    const EXPECTING: &'static str;

    /// Does this variant have no fields besides `kind`?
    fn is_unit(&self) -> bool {
        false
    }
}

/// Deserialize one `kind`-tagged mapping in place.
pub(crate) fn tagged<'de, D, T>(deserializer: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Tagged,
{
    deserializer.deserialize_map(TaggedVisitor(PhantomData))
}

/// Deserialize a sequence of `kind`-tagged mappings, each in place.
pub(crate) fn tagged_seq<'de, D, T>(deserializer: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Tagged,
{
    deserializer.deserialize_seq(SeqVisitor(PhantomData))
}

struct TaggedVisitor<T>(PhantomData<T>);

impl<'de, T: Tagged> de::Visitor<'de> for TaggedVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(T::EXPECTING)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        let value = serde_yaml_ng::Value::deserialize(de::value::MapAccessDeserializer::new(map))?;
        let extra_key = value.as_mapping().and_then(|m| {
            m.keys()
                .find(|k| k.as_str() != Some("kind"))
                .map(|k| match k.as_str() {
                    Some(s) => s.to_owned(),
                    None => format!("{k:?}"),
                })
        });
        let parsed: T = serde_yaml_ng::from_value(value).map_err(de::Error::custom)?;
        match extra_key {
            Some(key) if parsed.is_unit() => Err(de::Error::custom(format_args!(
                "unknown field `{key}`: this `kind` takes no other fields"
            ))),
            _ => Ok(parsed),
        }
    }
}

struct SeqVisitor<T>(PhantomData<T>);

impl<'de, T: Tagged> de::Visitor<'de> for SeqVisitor<T> {
    type Value = Vec<T>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a list, each entry {}", T::EXPECTING)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1024));
        while let Some(item) = seq.next_element_seed(Seed::<T>(PhantomData))? {
            out.push(item);
        }
        Ok(out)
    }
}

struct Seed<T>(PhantomData<T>);

impl<'de, T: Tagged> DeserializeSeed<'de> for Seed<T> {
    type Value = T;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<T, D::Error> {
        tagged(deserializer)
    }
}

use crate::types::{Element, Friction, LeverArms, Manipulator, StrainResponse};

impl Tagged for StrainResponse {
    const EXPECTING: &'static str =
        "a mapping with `kind: strain_coefficient` or `kind: photo_elastic`";
}

impl Tagged for Element {
    const EXPECTING: &'static str = "a mapping with `kind: solid`, `kind: hole` or `kind: core`";
}

impl Tagged for LeverArms {
    const EXPECTING: &'static str =
        "a mapping with `kind: cross_section`, `kind: cartesian` or `kind: polar`";

    fn is_unit(&self) -> bool {
        matches!(self, LeverArms::CrossSection)
    }
}

impl Tagged for Friction {
    const EXPECTING: &'static str = "a mapping with `kind: none` or `kind: per_sign`";

    fn is_unit(&self) -> bool {
        matches!(self, Friction::None)
    }
}

impl Tagged for Manipulator {
    const EXPECTING: &'static str = "a mapping with `kind: planar` or `kind: spatial`";
}
