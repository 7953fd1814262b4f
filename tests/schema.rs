//! The committed JSON schema is exactly what `bragg schema` generates, and every shipped
//! sensor points editors at it and validates.

use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The first line every `sensors/*.yaml` starts with (the schema path relative to
/// `sensors/`).
const SCHEMA_LINE: &str = "# yaml-language-server: $schema=../schemas/sensor.schema.json";

#[test]
fn committed_schema_is_the_generated_one() {
    let dir = root().join("schemas");
    let mut entries: Vec<String> = std::fs::read_dir(&dir)
        .expect("schemas/ exists")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    entries.sort();
    assert_eq!(
        entries,
        [bragg_desc::SCHEMA_FILE_NAME],
        "schemas/ must hold exactly the generated schema"
    );
    let committed =
        std::fs::read_to_string(dir.join(bragg_desc::SCHEMA_FILE_NAME)).expect("read schema");
    assert!(
        committed == bragg_desc::schema_json(),
        "schemas/{} is out of date: run `cargo run -- schema -o schemas` and commit it",
        bragg_desc::SCHEMA_FILE_NAME
    );
}

#[test]
fn schema_states_required_fields_and_defaults() {
    let schema: serde_json::Value =
        serde_json::from_str(&bragg_desc::schema_json()).expect("schema is JSON");
    assert_eq!(
        schema["$schema"],
        "https://json-schema.org/draft/2020-12/schema"
    );
    // Physical quantities have no defaults: exactly these top-level fields are required.
    let mut required: Vec<&str> = schema["required"]
        .as_array()
        .expect("required")
        .iter()
        .filter_map(serde_json::Value::as_str)
        .collect();
    required.sort_unstable();
    assert_eq!(
        required,
        [
            "cross_section",
            "fibers",
            "manipulator",
            "name",
            "nodes",
            "optics",
            "sensor_length_mm"
        ]
    );
    assert_eq!(schema["additionalProperties"], false);
    // The documented defaults are in the schema.
    let defs = &schema["$defs"];
    assert_eq!(
        defs["Optics"]["properties"]["strain_limit_percent"]["default"],
        1.5
    );
    let samples = &defs["Reconstruction"]["properties"]["samples"];
    assert_eq!(samples["default"], 351);
    assert_eq!(samples["minimum"], 2);
    // Every field name that is a physical quantity carries its unit.
    let text = bragg_desc::schema_json();
    for key in [
        "\"diameter_mm\"",
        "\"youngs_modulus_gpa\"",
        "\"angle_deg\"",
        "\"reference_wavelength_nm\"",
    ] {
        assert!(text.contains(key), "{key}");
    }
}

#[test]
fn every_shipped_sensor_points_at_the_schema_and_is_valid() {
    let mut count = 0;
    for entry in std::fs::read_dir(root().join("sensors")).expect("sensors/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "yaml") {
            continue;
        }
        let bytes = std::fs::read(&path).expect("read sensor");
        let text = std::str::from_utf8(&bytes).expect("UTF-8");
        assert_eq!(
            text.lines().next(),
            Some(SCHEMA_LINE),
            "{} must start with `{SCHEMA_LINE}`",
            path.display()
        );
        assert!(SCHEMA_LINE.ends_with(bragg_desc::SCHEMA_FILE_NAME));
        if let Err(diagnostics) = bragg_model::load(&bytes) {
            panic!("{} is invalid: {diagnostics:#?}", path.display());
        }
        count += 1;
    }
    assert!(count >= 1, "no sensors/*.yaml");
}
