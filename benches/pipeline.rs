//! Criterion benchmarks of the pipeline on the shipped sensors.
//!
//! `cargo bench --bench pipeline` runs them; `-- --save-baseline main` stores a baseline
//! and `-- --baseline main` compares against it (see README, "Performance").

use std::hint::black_box;

use bragg::engine::Engine;
use bragg::model::Sensor;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

const SENSORS: [(&str, &str); 7] = [
    (
        "reference-cdm",
        include_str!("../sensors/reference-cdm.yaml"),
    ),
    (
        "reference-cdm-design",
        include_str!("../sensors/reference-cdm-design.yaml"),
    ),
    (
        "three-fiber-120",
        include_str!("../sensors/three-fiber-120.yaml"),
    ),
    (
        "two-fiber-five-node",
        include_str!("../sensors/two-fiber-five-node.yaml"),
    ),
    (
        "needle-three-fiber",
        include_str!("../sensors/needle-three-fiber.yaml"),
    ),
    (
        "mcf-4core-catheter",
        include_str!("../sensors/mcf-4core-catheter.yaml"),
    ),
    (
        "mcf-7core-helical",
        include_str!("../sensors/mcf-7core-helical.yaml"),
    ),
];

fn sensor(yaml: &str) -> Sensor {
    match bragg::model::load(yaml.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("shipped sensor does not validate: {d:?}"),
    }
}

/// Frames of bends from −90° to +90° tip angle at 0.5 K, from the forward model
/// (`bragg::eval::frames::sweep`: each core's own K_ε and K_T, reference gratings, the
/// mount and friction): realistic inputs, different every frame.
fn frames(s: &Sensor, count: usize) -> Vec<Vec<f64>> {
    match bragg::eval::frames::sweep(s, count) {
        Ok(frames) => frames,
        Err(e) => panic!("{}: cannot synthesise frames: {e}", s.name()),
    }
}

fn per_frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("reconstruct");
    for (name, yaml) in SENSORS {
        for samples in [351, 101] {
            let mut s = sensor(yaml);
            s = s.with_samples(bragg_model::Samples::new(samples).expect("a valid sample count"));
            let mut engine = Engine::new(bragg::compile::compile(&s));
            let frames = frames(&s, 64);
            let mut i = 0;
            group.bench_function(BenchmarkId::new(name, samples), |b| {
                b.iter(|| {
                    i = (i + 1) % frames.len();
                    let frame = engine
                        .reconstruct(black_box(&frames[i]))
                        .expect("good frame");
                    black_box(frame.tip);
                })
            });
        }
    }
    group.finish();
}

/// Spatial manipulators: `three-fiber-120` with its manipulator made spatial (channel at
/// 0°), against the same frames as `reconstruct` — the spatial walk's cost next to the
/// planar one's (`reconstruct/three-fiber-120`). Shipped spatial sensors run in
/// `reconstruct` with the others.
fn per_frame_spatial(c: &mut Criterion) {
    let mut group = c.benchmark_group("reconstruct-spatial");
    let yaml = SENSORS[2].1.replace(
        "  kind: planar\n",
        "  kind: spatial\n  channel_direction_deg: 0.0\n",
    );
    for samples in [351, 101] {
        let mut s = sensor(&yaml);
        assert!(matches!(
            s.manipulator().kind,
            bragg::model::ManipulatorKind::Spatial { .. }
        ));
        s = s.with_samples(bragg_model::Samples::new(samples).expect("a valid sample count"));
        let mut engine = Engine::new(bragg::compile::compile(&s));
        let frames = frames(&s, 64);
        let mut i = 0;
        group.bench_function(BenchmarkId::new("three-fiber-120", samples), |b| {
            b.iter(|| {
                i = (i + 1) % frames.len();
                let frame = engine
                    .reconstruct(black_box(&frames[i]))
                    .expect("good frame");
                black_box(frame.tip);
            })
        });
    }
    group.finish();
}

fn batch(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch");
    let s = sensor(SENSORS[0].1);
    let mut engine = Engine::new(bragg::compile::compile(&s));
    let frames = frames(&s, 10_000);
    group.throughput(Throughput::Elements(frames.len() as u64));
    group.sample_size(20);
    group.bench_function("reference-cdm/351", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for w in &frames {
                sum += engine.reconstruct(black_box(w)).expect("good frame").tip[0];
            }
            black_box(sum)
        })
    });
    group.finish();
}

fn compile_and_validate(c: &mut Criterion) {
    let mut group = c.benchmark_group("build");
    for (name, yaml) in SENSORS {
        let s = sensor(yaml);
        group.bench_function(BenchmarkId::new("compile", name), |b| {
            b.iter(|| black_box(bragg::compile::compile(black_box(&s))))
        });
        group.bench_function(BenchmarkId::new("parse+validate", name), |b| {
            b.iter(|| black_box(bragg::model::load(black_box(yaml.as_bytes())).is_ok()))
        });
        group.bench_function(BenchmarkId::new("engine-new", name), |b| {
            let plan = bragg::compile::compile(&s);
            b.iter(|| black_box(Engine::new(black_box(plan.clone()))))
        });
    }
    group.finish();
}

#[path = "../tests/support/dense_array.rs"]
mod dense_array;

/// Build time against the node count: a dense array of `n` nodes 1 mm apart on two
/// fibers (as `crates/bragg-engine/tests/large_sensor.rs`), parsed and validated, and
/// compiled. Near-linear in n: compare the 100, 400 and 1000 figures.
fn build_dense(c: &mut Criterion) {
    let mut group = c.benchmark_group("build-dense");
    group.sample_size(10);
    for n in [100, 400, 1000] {
        let yaml = dense_array::description(n);
        let s = sensor(&yaml);
        group.bench_function(BenchmarkId::new("parse+validate", n), |b| {
            b.iter(|| black_box(bragg::model::load(black_box(yaml.as_bytes())).is_ok()))
        });
        group.bench_function(BenchmarkId::new("compile", n), |b| {
            b.iter(|| black_box(bragg::compile::compile(black_box(&s))))
        });
        group.bench_function(BenchmarkId::new("engine-new", n), |b| {
            let plan = bragg::compile::compile(&s);
            b.iter(|| black_box(Engine::new(black_box(plan.clone()))))
        });
    }
    group.finish();
}

/// The linearised spread of a frame (forward-mode Jacobian through steps 1–13) on the
/// reference sensor, at σ = 1 pm, against the same bends as `reconstruct`.
fn uncertainty(c: &mut Criterion) {
    let mut group = c.benchmark_group("uncertainty");
    let s = sensor(SENSORS[0].1);
    let mut engine = Engine::new(bragg::compile::compile(&s));
    let frames = frames(&s, 64);
    let mut i = 0;
    group.bench_function("reference-cdm/351", |b| {
        b.iter(|| {
            i = (i + 1) % frames.len();
            let spread = engine
                .uncertainty(black_box(&frames[i]), 1.0)
                .expect("good frame");
            black_box(spread.tip_std_mm)
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    per_frame,
    per_frame_spatial,
    batch,
    compile_and_validate,
    build_dense
);
criterion_group!(uncertainty_benches, uncertainty);

/// The mechanics reconstruction (`sensors/reference-cdm-mechanics.yaml`: the reference
/// sensor, a cable moment and seven load parameters) beside the same sensor with
/// not-a-knot, on a live-like sequence: 1024 frames from −90° to +90° and back (0.18°
/// apart, so each fit is warm-started from a close frame).
fn mechanics(c: &mut Criterion) {
    let mut group = c.benchmark_group("mechanics");
    for (name, yaml) in [
        (
            "reference-cdm",
            include_str!("../sensors/reference-cdm.yaml"),
        ),
        (
            "reference-cdm-mechanics",
            include_str!("../sensors/reference-cdm-mechanics.yaml"),
        ),
    ] {
        let s = sensor(yaml);
        let mut engine = Engine::new(bragg::compile::compile(&s));
        let mut sweep = frames(&s, 1024);
        let back: Vec<Vec<f64>> = sweep.iter().rev().cloned().collect();
        sweep.extend(back);
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % sweep.len();
                let frame = engine
                    .reconstruct(black_box(&sweep[i]))
                    .expect("good frame");
                black_box(frame.tip);
            })
        });
    }
    group.finish();
}

criterion_group!(mechanics_benches, mechanics);
criterion_main!(benches, uncertainty_benches, mechanics_benches);
