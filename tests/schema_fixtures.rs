//! The fixtures and the shipped sensors against the committed JSON schema, with an
//! independent JSON-schema validator (`boon`, draft 2020-12): every file that loads
//! (`sensors/`, `tests/fixtures/valid/`, `tests/fixtures/warnings/`) is valid under the
//! schema editors use, and files whose error is one of shape (a wrong type, a missing or
//! unknown field, an unknown enum value) are invalid under it too — so the schema says
//! neither less nor more than the loader about the shape of a description.

use std::path::{Path, PathBuf};

use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn yaml_files(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{dir} has YAML files");
    files
}

/// The YAML document as a JSON value (the data model the schema describes).
fn as_json(path: &Path) -> Value {
    let text = std::fs::read(path).expect("read");
    serde_yaml_ng::from_slice(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

struct Validator {
    schemas: boon::Schemas,
    index: boon::SchemaIndex,
}

impl Validator {
    fn new() -> Validator {
        let path = root().join("schemas").join(bragg_desc::SCHEMA_FILE_NAME);
        let schema: Value = serde_json::from_slice(&std::fs::read(&path).expect("read the schema"))
            .expect("the schema is JSON");
        let mut schemas = boon::Schemas::new();
        let mut compiler = boon::Compiler::new();
        let location = "urn:bragg:sensor.schema.json";
        compiler
            .add_resource(location, schema)
            .expect("schema resource");
        let index = compiler
            .compile(location, &mut schemas)
            .unwrap_or_else(|e| panic!("the schema compiles: {e:#}"));
        Validator { schemas, index }
    }

    fn check(&self, value: &Value) -> Result<(), String> {
        self.schemas
            .validate(value, self.index)
            .map_err(|e| format!("{e:#}"))
    }
}

#[test]
fn every_loadable_description_is_valid_under_the_schema() {
    let v = Validator::new();
    let mut checked = 0;
    for dir in ["sensors", "tests/fixtures/valid", "tests/fixtures/warnings"] {
        for path in yaml_files(dir) {
            if let Err(e) = v.check(&as_json(&path)) {
                panic!("{}: not valid under the schema:\n{e}", path.display());
            }
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked} files");
}

#[test]
fn shape_errors_are_invalid_under_the_schema_too() {
    let v = Validator::new();
    for name in [
        "type-error.yaml",
        "type-error-nested.yaml",
        "type-error-in-element.yaml",
        "missing-field.yaml",
        "missing-field-nested.yaml",
        "unknown-enum-value.yaml",
        "extra-field-on-fieldless-kind.yaml",
        "extra-field-on-friction-none.yaml",
        "top-level-list.yaml",
        "top-level-scalar.yaml",
    ] {
        let path = root().join("tests/fixtures/invalid").join(name);
        assert!(
            v.check(&as_json(&path)).is_err(),
            "{name}: the loader refuses its shape, the schema accepts it"
        );
    }
    // And a valid fixture with one unknown top-level key.
    let mut value = as_json(&root().join("tests/fixtures/valid/two-core-rod.yaml"));
    value
        .as_object_mut()
        .expect("a mapping")
        .insert("colour".to_owned(), Value::from("red"));
    assert!(v.check(&value).is_err(), "unknown keys are refused");
}
