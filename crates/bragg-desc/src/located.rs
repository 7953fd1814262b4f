//! Deserializing the `kind`-tagged enums so that their errors keep their place.
//!
//! serde reads an internally tagged enum into a buffer and picks the variant only after the
//! whole mapping has been read; serde also silently ignores extra keys next to a variant
//! that has no fields (`lever_arms: { kind: cross_section, cores: … }`),
//! `deny_unknown_fields` notwithstanding. [`tagged`] and [`tagged_seq`] tell the located
//! deserializer (`de.rs`) which fields each `kind` has, so that it checks every key of
//! the tagged mapping against them while it is at that mapping, and reports an unknown
//! one at the key itself. Errors from inside the buffered variant are placed by the
//! deserializer too (it searches the mapping for what the error names). The YAML format
//! and the schema are unchanged.

use std::cell::Cell;
use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, DeserializeOwned, DeserializeSeed, Deserializer, SeqAccess};

/// An enum tagged with `kind`.
pub(crate) trait Tagged: DeserializeOwned {
    /// What the YAML should hold, for "invalid type … expected …" messages.
    const EXPECTING: &'static str;

    /// The fields (besides `kind`) of the variant named `kind`, in declaration order;
    /// `None` for a name that is not a variant (serde reports that).
    fn fields(kind: &str) -> Option<&'static [&'static str]>;
}

/// The field lists of a tagged enum, as the deserializer receives them.
pub(crate) type FieldsOf = fn(&str) -> Option<&'static [&'static str]>;

thread_local! {
    /// Set by [`tagged`] for the one `deserialize_*` call that reads the tagged mapping.
    static FIELDS: Cell<Option<FieldsOf>> = const { Cell::new(None) };
}

/// The field lists for the node being deserialized, if it is a tagged mapping (taken:
/// a node's first `deserialize_*` call consumes them).
pub(crate) fn take_fields() -> Option<FieldsOf> {
    FIELDS.with(Cell::take)
}

/// Deserialize one `kind`-tagged mapping, its keys checked in place.
pub(crate) fn tagged<'de, D, T>(deserializer: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Tagged,
{
    FIELDS.with(|f| f.set(Some(T::fields)));
    let result = T::deserialize(deserializer);
    FIELDS.with(|f| f.set(None));
    result
}

/// Deserialize a sequence of `kind`-tagged mappings, each in place.
pub(crate) fn tagged_seq<'de, D, T>(deserializer: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Tagged,
{
    deserializer.deserialize_seq(SeqVisitor(PhantomData))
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

use crate::types::{
    CableFriction, Element, Friction, LeverArms, Manipulator, MulticoreCore, Stiffness,
    StrainResponse,
};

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

impl Tagged for Stiffness {
    const EXPECTING: &'static str =
        "a mapping with `kind: uniform`, `kind: piecewise` or `kind: from_section`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "uniform" => Some(&["bending_stiffness_n_mm2"]),
            "piecewise" => Some(&["pieces"]),
            "from_section" => Some(&[]),
            _ => None,
        }
    }
}

impl Tagged for CableFriction {
    const EXPECTING: &'static str = "a mapping with `kind: none` or `kind: exponential`";

    fn fields(kind: &str) -> Option<&'static [&'static str]> {
        match kind {
            "none" => Some(&[]),
            "exponential" => Some(&["decay_per_mm"]),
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
                "mechanics",
            ]),
            "spatial" => Some(&[
                "flexible_length_mm",
                "channel_offset_mm",
                "channel_direction_deg",
                "mount",
                "max_curvature_per_mm",
                "mechanics",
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
        check::<Stiffness>(&["uniform", "piecewise", "from_section"]);
        check::<CableFriction>(&["none", "exponential"]);
    }
}
