//! Validity is a type invariant: whatever a description says, load → compile → engine →
//! reconstruct / uncertainty returns values or errors and never panics.
//!
//! The descriptions are mutations of the shipped sensors: one number replaced by an
//! awkward value (zero, negative, tiny, huge, beyond u32, non-finite), the sample count
//! set anywhere from 0 to beyond the limit, nodes dropped or repeated, and an option set to
//! each of its values. Whatever loads is compiled and run on frames near its reference
//! (some with lost peaks, non-finite or wildly wrong wavelengths), with noise levels that
//! include invalid ones. Kept to a few seconds in debug: 48 cases, sample counts above
//! 401 are lowered for the engine (one test below runs the largest count allowed).
//!
//! Sensors edited through the model's editors (lever arms, friction gains, twist offsets,
//! channel offset, sample count: ordinary, zero, negative, huge and non-finite values,
//! node indices past the end) and dense arrays of any node count run the same way, on
//! frames of any length and value as well as near the reference.

use std::panic::{AssertUnwindSafe, catch_unwind};

use bragg_model::{MAX_SAMPLES, Samples};
use proptest::prelude::*;

#[path = "support/dense_array.rs"]
mod dense_array;

const SENSORS: [&str; 7] = [
    include_str!("../sensors/reference-cdm.yaml"),
    include_str!("../sensors/reference-cdm-design.yaml"),
    include_str!("../sensors/two-fiber-five-node.yaml"),
    include_str!("../sensors/three-fiber-120.yaml"),
    include_str!("../sensors/needle-three-fiber.yaml"),
    include_str!("../sensors/mcf-4core-catheter.yaml"),
    include_str!("../sensors/mcf-7core-helical.yaml"),
];

/// Values a number in a description is replaced by.
const AWKWARD: [&str; 16] = [
    "0",
    "-1",
    "1",
    "2",
    "0.5",
    "1e-300",
    "-1e-9",
    "1e308",
    "-1e308",
    "4294967295",
    "4294967296",
    "99999999999999999999",
    ".nan",
    ".inf",
    "-.inf",
    "3",
];

/// Options and the values each may take (an unknown value included).
const OPTIONS: [(&str, &[&str]); 6] = [
    (
        "interpolation",
        &["not_a_knot", "natural", "linear", "cubic"],
    ),
    ("extrapolation", &["extend", "constant", "none"]),
    (
        "temperature_compensation",
        &[
            "none",
            "common_mode",
            "reference_core",
            "reference_grating",
            "x",
        ],
    ),
    ("mount", &["tip_fixed_sliding", "bonded", "glued"]),
    ("twist", &["auto", "zero", "estimate", "maybe"]),
    ("kind", &["planar", "spatial", "cross_section", "none"]),
];

/// The byte ranges of the numbers in `text` (outside comments).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let bytes = code.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            let starts = bytes[i].is_ascii_digit()
                && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
            if starts {
                let start = if i > 0 && bytes[i - 1] == b'-' {
                    i - 1
                } else {
                    i
                };
                let mut j = i;
                while j < bytes.len()
                    && (bytes[j].is_ascii_digit() || matches!(bytes[j], b'.' | b'e' | b'E' | b'-'))
                {
                    j += 1;
                }
                out.push((offset + start, offset + j));
                i = j;
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    out
}

/// One mutation of a description's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace number `index` (modulo their count) by `AWKWARD[value]`.
    Number { index: usize, value: usize },
    /// Set `reconstruction.samples`.
    Samples(u64),
    /// Set option `OPTIONS[option]` (every occurrence) to its `value`-th value.
    Option { option: usize, value: usize },
    /// Keep only the first `keep` nodes (by id: the gratings at the others stay, and
    /// name nodes that no longer exist).
    DropNodes { keep: usize },
    /// Repeat the first node's entry (a duplicate id, out of order).
    RepeatNode,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..AWKWARD.len())
            .prop_map(|(index, value)| Mutation::Number { index, value }),
        1 => prop_oneof![Just(0u64), Just(1), Just(2), Just(3), Just(MAX_SAMPLES as u64),
                         Just(MAX_SAMPLES as u64 + 1), Just(u64::from(u32::MAX)), 0u64..1000]
            .prop_map(Mutation::Samples),
        2 => (0..OPTIONS.len(), 0usize..8)
            .prop_map(|(option, value)| Mutation::Option { option, value }),
        1 => (0usize..4).prop_map(|keep| Mutation::DropNodes { keep }),
        1 => Just(Mutation::RepeatNode),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    match *m {
        Mutation::Number { index, value } => {
            let spans = numbers(text);
            if spans.is_empty() {
                return text.to_owned();
            }
            let (a, b) = spans[index % spans.len()];
            format!("{}{}{}", &text[..a], AWKWARD[value], &text[b..])
        }
        Mutation::Samples(n) => set_value(text, "samples", &n.to_string()),
        Mutation::Option { option, value } => {
            let (key, values) = OPTIONS[option];
            set_value(text, key, values[value % values.len()])
        }
        Mutation::DropNodes { keep } => {
            let Some(start) = text.find("\nnodes:\n") else {
                return text.to_owned();
            };
            let body = start + "\nnodes:\n".len();
            let end = text[body..]
                .find("\n\n")
                .or_else(|| text[body..].find("\nmanipulator:"))
                .map_or(text.len(), |e| body + e + 1);
            let entries: Vec<&str> = text[body..end].split_inclusive("\n  - ").collect();
            let kept: String = entries.iter().take(keep.max(1)).copied().collect();
            format!(
                "{}{}{}",
                &text[..body],
                kept.trim_end_matches("  - "),
                &text[end..]
            )
        }
        Mutation::RepeatNode => {
            let Some(start) = text.find("\nnodes:\n  - ") else {
                return text.to_owned();
            };
            let body = start + "\nnodes:\n".len();
            let next = text[body + 4..]
                .find("\n  - ")
                .map_or(text.len(), |e| body + 4 + e + 1);
            let entry = &text[body..next];
            format!("{}{entry}{}", &text[..next], &text[next..])
        }
    }
}

/// Replace the value after every `key:` (block or flow style) by `value`.
fn set_value(text: &str, key: &str, value: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let pattern = format!("{key}:");
    while let Some(i) = rest.find(&pattern) {
        let boundary = i == 0
            || !rest.as_bytes()[i - 1].is_ascii_alphanumeric() && rest.as_bytes()[i - 1] != b'_';
        let after = i + pattern.len();
        out.push_str(&rest[..after]);
        rest = &rest[after..];
        if !boundary {
            continue;
        }
        let trimmed = rest.trim_start_matches(' ');
        let len = trimmed.find([',', '}', '\n', '#']).unwrap_or(trimmed.len());
        let old = trimmed[..len].trim_end();
        if old.is_empty() || old.starts_with('{') {
            continue;
        }
        out.push(' ');
        out.push_str(value);
        rest = &trimmed[old.len()..];
    }
    out.push_str(rest);
    out
}

/// A frame: the reference wavelengths moved by `shift` (relative, per column, cycled),
/// with column `bad` (if any) replaced by `bad_value`.
fn frame(reference: &[f64], shift: &[f64], bad: Option<(usize, f64)>) -> Vec<f64> {
    let mut out: Vec<f64> = reference
        .iter()
        .enumerate()
        .map(|(c, r)| r * (1.0 + shift[c % shift.len()]))
        .collect();
    if let Some((c, v)) = bad
        && !out.is_empty()
    {
        let n = out.len();
        out[c % n] = v;
    }
    out
}

/// Run a description through the whole pipeline; panics propagate.
fn run(yaml: &str, shifts: &[Vec<f64>], bad: Option<(usize, f64)>, sigma_pm: f64) {
    let Ok(validated) = bragg_model::load(yaml.as_bytes()) else {
        return;
    };
    let mut sensor = validated.sensor;
    if sensor.reconstruction().samples.get() > 401 {
        sensor = sensor.with_samples(Samples::new(401).expect("a valid sample count"));
    }
    let plan = bragg_compile::compile(&sensor);
    let _ = plan.describe();
    let mut engine = bragg_engine::Engine::new(plan);
    let reference = engine.reference_nm().to_vec();
    let _ = engine.noise_gain();
    for (i, shift) in shifts.iter().enumerate() {
        let wavelengths = frame(&reference, shift, if i == 0 { bad } else { None });
        let _ = engine.reconstruct(&wavelengths);
        let _ = engine.uncertainty(&wavelengths, sigma_pm);
        // A wrong length is an error too.
        let _ = engine.reconstruct(&wavelengths[..wavelengths.len().saturating_sub(1)]);
    }
    let _ = engine.set_reference(&frame(&reference, &[1e-3], bad));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn mutated_descriptions_run_to_values_or_errors(
        sensor in 0..SENSORS.len(),
        mutations in prop::collection::vec(mutation(), 1..4),
        shifts in prop::collection::vec(prop::collection::vec(-2e-3f64..2e-3, 1..8), 1..3),
        bad in prop::option::of((any::<usize>(), prop_oneof![
            Just(0.0), Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(1e300),
            Just(1500.0), Just(1600.0)
        ])),
        sigma_pm in prop_oneof![Just(0.0), Just(1.0), Just(-1.0), Just(f64::NAN), Just(1e300)],
    ) {
        let yaml = mutations.iter().fold(SENSORS[sensor].to_owned(), |t, m| apply(&t, m));
        let outcome = catch_unwind(AssertUnwindSafe(|| run(&yaml, &shifts, bad, sigma_pm)));
        prop_assert!(outcome.is_ok(), "panicked on mutations {mutations:?} of sensor {sensor}");
    }
}

/// An edit of a loaded sensor through its editors (node indices taken modulo the node
/// count, one past it included).
#[derive(Debug, Clone)]
enum Edit {
    /// The node's arms scaled by `scale`, or `arbitrary` ones (any count) when `None`.
    LeverArms {
        node: usize,
        scale: Option<f64>,
        arbitrary: Vec<(f64, f64)>,
        polar: bool,
    },
    Friction {
        node: usize,
        positive: f64,
        negative: f64,
    },
    Twist {
        node: usize,
        offset_rad: f64,
    },
    Offset(f64),
    Samples(usize),
}

fn awkward_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0f64..2.0,
        1 => prop_oneof![Just(0.0), Just(-1.0), Just(1e-300), Just(1e300), Just(-1e300),
                         Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (
            any::<usize>(),
            prop::option::of(prop_oneof![0.5f64..2.0, awkward_value()]),
            prop::collection::vec((awkward_value(), awkward_value()), 0..8),
            any::<bool>()
        )
            .prop_map(|(node, scale, arbitrary, polar)| Edit::LeverArms {
                node,
                scale,
                arbitrary,
                polar
            }),
        (
            any::<usize>(),
            prop_oneof![0.5f64..2.0, awkward_value()],
            prop_oneof![0.5f64..2.0, awkward_value()]
        )
            .prop_map(|(node, positive, negative)| Edit::Friction {
                node,
                positive,
                negative
            }),
        (any::<usize>(), awkward_value())
            .prop_map(|(node, offset_rad)| Edit::Twist { node, offset_rad }),
        prop_oneof![0.0f64..3.0, awkward_value()].prop_map(Edit::Offset),
        prop_oneof![
            0usize..500,
            Just(MAX_SAMPLES),
            Just(MAX_SAMPLES + 1),
            Just(usize::MAX)
        ]
        .prop_map(Edit::Samples),
    ]
}

/// Apply `e` to `s`: the edited sensor, or `s` unchanged where the edit is refused.
fn apply_edit(s: bragg_model::Sensor, e: &Edit) -> bragg_model::Sensor {
    use bragg_model::math::Vec2;
    let nodes = s.nodes().len();
    let edited = match *e {
        Edit::LeverArms {
            node,
            scale,
            ref arbitrary,
            polar,
        } => {
            let j = node % (nodes + 1);
            let arms: Vec<Vec2> = match (scale, s.nodes().get(j)) {
                (Some(f), Some(n)) => n.cores().iter().map(|c| c.lever_arm() * f).collect(),
                _ => arbitrary.iter().map(|&(x, z)| Vec2::new(x, z)).collect(),
            };
            let form = if polar {
                bragg_model::LeverArmForm::Polar
            } else {
                bragg_model::LeverArmForm::Cartesian
            };
            s.clone().with_lever_arms(j, &arms, form)
        }
        Edit::Friction {
            node,
            positive,
            negative,
        } => s.clone().with_friction(
            node % (nodes + 1),
            bragg_model::FrictionGains { positive, negative },
        ),
        Edit::Twist { node, offset_rad } => s
            .clone()
            .with_twist_offset_rad(node % (nodes + 1), offset_rad),
        Edit::Offset(d) => s.clone().with_channel_offset_mm(d),
        Edit::Samples(n) => match Samples::new(n) {
            Ok(n) => Ok(s.clone().with_samples(n)),
            Err(_) => return s,
        },
    };
    edited.unwrap_or(s)
}

/// Run a sensor through compile → engine on frames given as they are (any length, any
/// values) and relative to its reference; panics propagate.
fn run_sensor(mut sensor: bragg_model::Sensor, raw: &[Vec<f64>], shifts: &[f64], sigma_pm: f64) {
    if sensor.reconstruction().samples.get() > 401 {
        sensor = sensor.with_samples(Samples::new(401).expect("a valid sample count"));
    }
    let mut engine = bragg_engine::Engine::new(bragg_compile::compile(&sensor));
    let reference = engine.reference_nm().to_vec();
    let near = frame(&reference, shifts, None);
    let mut longer = near.clone();
    longer.push(1550.0);
    for w in raw
        .iter()
        .map(Vec::as_slice)
        .chain([near.as_slice(), longer.as_slice(), &[]])
    {
        let _ = engine.reconstruct(w);
        let _ = engine.uncertainty(w, sigma_pm);
        let _ = engine.set_reference(w);
    }
}

fn sigma() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1.0),
        Just(-1.0),
        Just(f64::NAN),
        Just(1e300)
    ]
}

fn raw_frames() -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        prop::collection::vec(
            prop_oneof![3 => 1500.0f64..1600.0, 1 => awkward_value()],
            0..24,
        ),
        0..3,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Whatever the editors accept runs: arbitrary edits of the shipped sensors (refused
    /// ones leave the sensor as it was), then frames of any length and value.
    #[test]
    fn edited_sensors_run_to_values_or_errors(
        sensor in 0..SENSORS.len(),
        edits in prop::collection::vec(edit(), 1..5),
        raw in raw_frames(),
        shifts in prop::collection::vec(-2e-3f64..2e-3, 1..8),
        sigma_pm in sigma(),
    ) {
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let s = bragg_model::load(SENSORS[sensor].as_bytes()).expect("shipped sensors are valid").sensor;
            let s = edits.iter().fold(s, apply_edit);
            run_sensor(s, &raw, &shifts, sigma_pm);
        }));
        prop_assert!(outcome.is_ok(), "panicked on edits {edits:?} of sensor {sensor}");
    }

    /// Dense arrays of any node count up to 40 (the limits allow 10 000; the 1000-node
    /// case is `large_sensor`), mutated, through the whole pipeline.
    #[test]
    fn dense_arrays_of_any_node_count_run_to_values_or_errors(
        n in 1usize..40,
        mutations in prop::collection::vec(mutation(), 0..3),
        raw in raw_frames(),
        shifts in prop::collection::vec(-2e-3f64..2e-3, 1..8),
        sigma_pm in sigma(),
    ) {
        let yaml = mutations.iter().fold(dense_array::description(n), |t, m| apply(&t, m));
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            if let Ok(v) = bragg_model::load(yaml.as_bytes()) {
                run_sensor(v.sensor, &raw, &shifts, sigma_pm);
            }
        }));
        prop_assert!(outcome.is_ok(), "panicked on mutations {mutations:?} of a {n}-node array");
    }
}

/// The mutations do what they say (so the property above explores what it claims).
#[test]
fn mutations_reach_the_validator() {
    let base = SENSORS[2];
    let errors = |yaml: &str| match bragg_model::load(yaml.as_bytes()) {
        Ok(_) => Vec::new(),
        Err(d) => d.iter().map(ToString::to_string).collect::<Vec<_>>(),
    };
    let zero = apply(base, &Mutation::Samples(0));
    assert!(
        errors(&zero)
            .iter()
            .any(|e| e.contains("reconstruction.samples")),
        "{zero}"
    );
    let many = apply(base, &Mutation::Samples(MAX_SAMPLES as u64 + 1));
    assert!(
        errors(&many)
            .iter()
            .any(|e| e.contains("at most 100000 samples")),
        "{:?}",
        errors(&many)
    );
    assert!(errors(&apply(base, &Mutation::Samples(MAX_SAMPLES as u64))).is_empty());
    let linear = apply(
        base,
        &Mutation::Option {
            option: 0,
            value: 2,
        },
    );
    assert!(linear.contains("interpolation: linear"), "{linear}");
    assert!(errors(&linear).is_empty());
    let two = apply(base, &Mutation::DropNodes { keep: 2 });
    assert_eq!(two.matches("arc_position_mm").count(), 2, "{two}");
    assert!(
        !errors(&two).is_empty(),
        "gratings at the dropped nodes name unknown nodes"
    );
    let repeated = apply(base, &Mutation::RepeatNode);
    assert_eq!(repeated.matches("arc_position_mm").count(), 6);
    assert!(errors(&repeated).iter().any(|e| e.contains("duplicate id")));
}

/// The largest sample count allowed runs (reconstruct only: the uncertainty's cost grows
/// with columns × samples).
#[test]
fn the_largest_sample_count_runs() {
    let sensor = bragg_model::load(SENSORS[0].as_bytes())
        .expect("the reference is valid")
        .sensor
        .with_samples(Samples::new(MAX_SAMPLES).expect("the limit is valid"));
    let mut engine = bragg_engine::Engine::new(bragg_compile::compile(&sensor));
    let straight = engine.reference_nm().to_vec();
    let frame = engine.reconstruct(&straight).expect("the straight frame");
    assert_eq!(frame.centerline.len(), MAX_SAMPLES);
    let tip = frame.centerline[MAX_SAMPLES - 1];
    assert!(
        (tip[1] - 35.0).abs() < 1e-9 && tip[0].abs() < 1e-9,
        "{tip:?}"
    );
}
