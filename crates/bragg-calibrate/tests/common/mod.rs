//! Shared by the calibration tests: the shipped sensors, the paper's Table II and III
//! values, and jig data generated from the strain law — independently of the crate's
//! own model code (nothing here calls bragg-calibrate to make its expectations).

#![allow(dead_code)] // each test file uses a part

use bragg_calibrate::{Groove, Jig};
use bragg_model::Sensor;
use bragg_model::math::Vec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub const REFERENCE: &str = include_str!("../../../../sensors/reference-cdm.yaml");
pub const DESIGN: &str = include_str!("../../../../sensors/reference-cdm-design.yaml");

/// K_ε of the reference sensors (1 − p_ε, p_ε = 0.22).
pub const K_EPS: f64 = 0.78;
/// The paper's jig arc length.
pub const ARC_MM: f64 = 35.0;
/// The reference channel offset d.
pub const OFFSET_MM: f64 = 2.45;

/// Table II: (r1, θ1, r2, θ2) per node, mm and degrees; α = σ θ with σ = (+1, −1).
pub const TABLE_II: [(f64, f64, f64, f64); 3] = [
    (0.159, 60.848, 0.159, 60.848),
    (0.150, 60.790, 0.158, 60.790),
    (0.155, 60.733, 0.154, 60.733),
];
/// Table III: (C_p, C_n) per node.
pub const TABLE_III: [(f64, f64); 3] = [(1.024, 0.917), (0.945, 0.836), (0.985, 0.655)];

/// Parse, optionally edit, and validate a description.
pub fn sensor(yaml: &str, edit: impl FnOnce(&mut bragg_desc::SensorDescription)) -> Sensor {
    let mut d = bragg_desc::parse(yaml.as_bytes()).expect("parses");
    edit(&mut d);
    bragg_model::validate(&d).expect("valid").sensor
}

/// The same sensor without the temperature column (2 × 2 node matrices).
pub fn without_temperature(d: &mut bragg_desc::SensorDescription) {
    d.optics.temperature_compensation = bragg_desc::TemperatureCompensation::None;
}

/// Table II lever arms per node, (ℓx, ℓz) with ℓz = z_c + r cos α.
pub fn table_ii_arms(zc: f64) -> Vec<Vec<Vec2>> {
    TABLE_II
        .iter()
        .map(|&(r1, t1, r2, t2)| {
            let a1 = t1.to_radians();
            let a2 = -t2.to_radians();
            vec![
                Vec2::new(r1 * a1.sin(), zc + r1 * a1.cos()),
                Vec2::new(r2 * a2.sin(), zc + r2 * a2.cos()),
            ]
        })
        .collect()
}

/// The design lever arms: lumen centres (±r sin 120°, r − r cos 120°), r = 0.1 mm, minus
/// the centroid (0, z_c).
pub fn design_arms(zc: f64) -> Vec<Vec<Vec2>> {
    let x = 0.1 * 120f64.to_radians().sin();
    let z = 0.1 - 0.1 * 120f64.to_radians().cos();
    (0..3)
        .map(|_| vec![Vec2::new(x, z - zc), Vec2::new(-x, z - zc)])
        .collect()
}

/// The strain law of one core: Λ = K_ε κ (ℓx cos φ − ℓz sin φ) (+ K_T ΔT, here 0).
pub fn strain(arm: Vec2, kappa: f64, phi: f64) -> f64 {
    K_EPS * kappa * (arm.x * phi.cos() - arm.y * phi.sin())
}

/// Grooves from `from` to `to` degrees every `step`, in one direction.
pub fn grooves(from: i32, to: i32, step: usize, direction_deg: f64) -> Vec<Groove> {
    (from..=to)
        .step_by(step)
        .map(|g| Groove::new(f64::from(g), ARC_MM).with_direction(direction_deg))
        .collect()
}

/// The fit set (−90…90 every 10) and the validation set (−85…85 every 10).
pub fn fit_grooves(direction_deg: f64) -> Vec<Groove> {
    grooves(-90, 90, 10, direction_deg)
}
pub fn validation_grooves(direction_deg: f64) -> Vec<Groove> {
    grooves(-85, 85, 10, direction_deg)
}

/// What one node's cores see in a groove: (κ', φ') in the sensor frame.
pub type Seen = dyn Fn(usize, &Groove) -> (f64, f64);

/// The sensor alone in the groove, twisted by `twist_rad`: κ' = |g|/a, φ' = φ_gt + φ_t.
pub fn alone(twist_rad: f64) -> impl Fn(usize, &Groove) -> (f64, f64) {
    move |_, g| {
        let c = g.groove_deg.to_radians() / g.arc_length_mm;
        let flip = if c < 0.0 { std::f64::consts::PI } else { 0.0 };
        (c.abs(), g.direction_deg.to_radians() + flip + twist_rad)
    }
}

/// The manipulator in an in-plane groove with friction gains `gains[j]`: the sensor has
/// k = κ_g/(1 − d κ_g) and the gratings read κ' = |k|/C (C by the sign of k), φ' = 0 or π.
pub fn in_manipulator(gains: Vec<(f64, f64)>) -> impl Fn(usize, &Groove) -> (f64, f64) {
    move |j, g| {
        let kg = g.groove_deg.to_radians() / g.arc_length_mm;
        let k = kg / (1.0 - OFFSET_MM * kg);
        let (cp, cn) = gains[j];
        if k >= 0.0 {
            (k / cp, 0.0)
        } else {
            (-k / cn, std::f64::consts::PI)
        }
    }
}

/// Wavelength rows (nm), node by node and fiber order within a node (the jig columns),
/// for lever arms `arms`, with Gaussian noise of `noise_pm` picometres (seeded).
pub fn wavelength_rows(
    sensor: &Sensor,
    arms: &[Vec<Vec2>],
    grooves: &[Groove],
    seen: &Seen,
    noise_pm: f64,
    seed: u64,
) -> Vec<(Groove, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0, noise_pm.max(1e-300) * 1e-3).expect("normal");
    grooves
        .iter()
        .map(|g| {
            let mut row = Vec::new();
            for (j, node) in sensor.nodes().iter().enumerate() {
                let (kappa, phi) = seen(j, g);
                for (k, core) in node.cores().iter().enumerate() {
                    let l0 = core.reference_wavelength_nm();
                    let noise = if noise_pm > 0.0 {
                        normal.sample(&mut rng)
                    } else {
                        0.0
                    };
                    row.push(l0 * (1.0 + strain(arms[j][k], kappa, phi)) + noise);
                }
            }
            (*g, row)
        })
        .collect()
}

/// A jig from wavelength rows against the description's reference wavelengths.
pub fn jig(sensor: &Sensor, rows: Vec<(Groove, Vec<f64>)>) -> Jig {
    let reference = Jig::reference_wavelengths(sensor);
    Jig::from_wavelengths(sensor, rows, &reference).expect("jig")
}

/// The minimum-norm solution B = Aᵀ(AAᵀ)⁻¹Λ for A = [−K ℓz, K ℓx, 1] (two cores), or
/// A⁻¹Λ without the temperature column: written out, not the crate's SVD.
pub fn min_norm(arms: &[Vec2], temperature: bool, lambda: &[f64]) -> [f64; 2] {
    let rows: Vec<Vec<f64>> = arms
        .iter()
        .map(|a| {
            let mut r = vec![-K_EPS * a.y, K_EPS * a.x];
            if temperature {
                r.push(1.0);
            }
            r
        })
        .collect();
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
    // Gram matrix AAᵀ (2 × 2) and its inverse.
    let (g11, g12, g22) = (
        dot(&rows[0], &rows[0]),
        dot(&rows[0], &rows[1]),
        dot(&rows[1], &rows[1]),
    );
    let det = g11 * g22 - g12 * g12;
    let u = [
        (g22 * lambda[0] - g12 * lambda[1]) / det,
        (-g12 * lambda[0] + g11 * lambda[1]) / det,
    ];
    [
        rows[0][0] * u[0] + rows[1][0] * u[1],
        rows[0][1] * u[0] + rows[1][1] * u[1],
    ]
}

/// Relative standard deviation of a wavelength reading of `noise_pm` at λ₀ = 1550 nm.
pub fn strain_noise(noise_pm: f64) -> f64 {
    noise_pm * 1e-3 / 1550.0
}
