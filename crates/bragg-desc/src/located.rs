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

use serde::de::{self, DeserializeOwned, DeserializeSeed, Deserializer, MapAccess, SeqAccess};

/// An enum tagged with `kind`.
pub(crate) trait Tagged: DeserializeOwned {
    /// What the YAML should hold, for "invalid type … expected …" messages.
    const EXPECTING: &'static str;

    /// The fields (besides `kind`) of the variant named `kind`, in declaration order;
    /// `None` for a name that is not a variant (serde reports that).
    fn fields(kind: &str) -> Option<&'static [&'static str]>;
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

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<T, A::Error> {
        // Read entry by entry so that an unknown key is reported while the parser is
        // still at it: serde_yaml_ng then locates the error at that key, not at the
        // mapping (the `kind:` line).
        let mut mapping = serde_yaml_ng::Mapping::new();
        let mut fields: Option<&'static [&'static str]> = None;
        let mut before_kind: Vec<String> = Vec::new();
        while let Some(key) = map.next_key_seed(KeySeed(fields))? {
            let name = key.as_str().map(str::to_owned);
            if mapping.contains_key(&key) {
                return Err(de::Error::custom(format_args!(
                    "duplicate field `{}`",
                    name.as_deref().unwrap_or("?")
                )));
            }
            if let (Some(other), None) = (name.as_deref(), fields)
                && other != "kind"
            {
                before_kind.push(other.to_owned());
            }
            let value = map.next_value::<serde_yaml_ng::Value>()?;
            if name.as_deref() == Some("kind") {
                fields = value.as_str().and_then(T::fields);
                if let Some(allowed) = fields
                    && let Some(bad) = before_kind.iter().find(|k| !allowed.contains(&k.as_str()))
                {
                    return Err(unknown_field(bad, allowed));
                }
            }
            mapping.insert(key, value);
        }
        let parsed: T = serde_yaml_ng::from_value(serde_yaml_ng::Value::Mapping(mapping))
            .map_err(de::Error::custom)?;
        Ok(parsed)
    }
}

/// Reads one key of a tagged mapping and rejects it, located at the key itself, when the
/// variant is known and has no such field.
struct KeySeed(Option<&'static [&'static str]>);

impl<'de> DeserializeSeed<'de> for KeySeed {
    type Value = serde_yaml_ng::Value;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Self::Value, D::Error> {
        // The check runs inside the key's own `deserialize_*` call: serde_yaml_ng locates
        // an error raised there at the key's scalar.
        deserializer.deserialize_any(KeyVisitor(self.0))
    }
}

struct KeyVisitor(Option<&'static [&'static str]>);

impl<'de> de::Visitor<'de> for KeyVisitor {
    type Value = serde_yaml_ng::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a field name")
    }

    fn visit_str<E: de::Error>(self, name: &str) -> Result<Self::Value, E> {
        if let Some(allowed) = self.0
            && name != "kind"
            && !allowed.contains(&name)
        {
            return Err(unknown_field(name, allowed));
        }
        Ok(serde_yaml_ng::Value::String(name.to_owned()))
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
        Ok(serde_yaml_ng::Value::Bool(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(serde_yaml_ng::Value::Number(v.into()))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        Ok(serde_yaml_ng::Value::Number(v.into()))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(serde_yaml_ng::Value::Number(v.into()))
    }

    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        Ok(serde_yaml_ng::Value::Null)
    }
}

/// serde's message for an unknown field, with our note for variants without fields.
fn unknown_field<E: de::Error>(key: &str, allowed: &[&str]) -> E {
    if allowed.is_empty() {
        E::custom(format_args!(
            "unknown field `{key}`: this `kind` takes no other fields"
        ))
    } else {
        let list: Vec<String> = allowed.iter().map(|f| format!("`{f}`")).collect();
        let expected = match list.len() {
            1 => format!("expected {}", list[0]),
            2 => format!("expected {} or {}", list[0], list[1]),
            _ => format!("expected one of {}", list.join(", ")),
        };
        E::custom(format_args!("unknown field `{key}`, {expected}"))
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

use crate::types::{Element, Friction, LeverArms, Manipulator, MulticoreCore, StrainResponse};

impl Tagged for MulticoreCore {
    const EXPECTING: &'static str = "a mapping with `kind: polar` or `kind: cartesian`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "polar" => Some(&["id", "radius_mm", "angle_deg", "helix"]),
            "cartesian" => Some(&["id", "x_mm", "z_mm", "helix"]),
            _ => None,
        }
    }
}

impl Tagged for StrainResponse {
    const EXPECTING: &'static str =
        "a mapping with `kind: strain_coefficient` or `kind: photo_elastic`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "strain_coefficient" => Some(&["strain_coefficient"]),
            "photo_elastic" => Some(&["photo_elastic_coefficient"]),
            _ => None,
        }
    }
}

impl Tagged for Element {
    const EXPECTING: &'static str =
        "a mapping with `kind: solid`, `kind: hole`, `kind: core` or `kind: multicore`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "solid" | "core" => {
                Some(&["id", "diameter_mm", "center", "youngs_modulus_gpa", "host"])
            }
            "multicore" => Some(&[
                "id",
                "diameter_mm",
                "center",
                "youngs_modulus_gpa",
                "host",
                "cores",
            ]),
            "hole" => Some(&["id", "diameter_mm", "center", "host"]),
            _ => None,
        }
    }
}

impl Tagged for LeverArms {
    const EXPECTING: &'static str =
        "a mapping with `kind: cross_section`, `kind: cartesian` or `kind: polar`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "cross_section" => Some(&[]),
            "cartesian" | "polar" => Some(&["cores"]),
            _ => None,
        }
    }
}

impl Tagged for Friction {
    const EXPECTING: &'static str = "a mapping with `kind: none` or `kind: per_sign`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "none" => Some(&[]),
            "per_sign" => Some(&["positive", "negative"]),
            _ => None,
        }
    }
}

impl Tagged for Manipulator {
    const EXPECTING: &'static str = "a mapping with `kind: planar` or `kind: spatial`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "planar" => Some(&[
                "flexible_length_mm",
                "channel_offset_mm",
                "mount",
                "max_curvature_per_mm",
            ]),
            "spatial" => Some(&[
                "flexible_length_mm",
                "channel_offset_mm",
                "channel_direction_deg",
                "mount",
                "max_curvature_per_mm",
            ]),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written field lists must be serde's: probe each variant with an unknown
    /// key and read the fields serde lists in its "unknown field" message.
    fn serde_fields<T: Tagged>(kind: &str) -> Vec<String> {
        let probe = format!("{{ kind: {kind}, zz_probe: 0 }}");
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(&probe).expect("probe");
        let message = match serde_yaml_ng::from_value::<T>(value) {
            Err(e) => e.to_string(),
            Ok(_) => return Vec::new(), // a unit variant ignores it (we reject it ourselves)
        };
        let Some((_, list)) = message.split_once("expected ") else {
            return Vec::new();
        };
        list.split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_owned)
            .filter(|f| f != "kind")
            .collect()
    }

    fn check<T: Tagged>(kinds: &[&str]) {
        for kind in kinds {
            let ours: Vec<String> = T::fields(kind)
                .expect("a variant")
                .iter()
                .map(|f| (*f).to_owned())
                .collect();
            assert_eq!(ours, serde_fields::<T>(kind), "fields of `kind: {kind}`");
        }
    }

    #[test]
    fn field_lists_are_serdes() {
        check::<StrainResponse>(&["strain_coefficient", "photo_elastic"]);
        check::<Element>(&["solid", "hole", "core", "multicore"]);
        check::<MulticoreCore>(&["polar", "cartesian"]);
        check::<LeverArms>(&["cross_section", "cartesian", "polar"]);
        check::<Friction>(&["none", "per_sign"]);
        check::<Manipulator>(&["planar", "spatial"]);
    }
}
