//! Synthetic frames for timing: the forward model's wavelengths for a sweep of bends.

use bragg_model::Sensor;
use bragg_sim::{ForwardError, ForwardOptions, Profile, Temperature};

/// The uniform temperature change of [`sweep`]'s frames, K: small, so that the
/// temperature path of the engine runs as with a real interrogator.
pub const SWEEP_TEMPERATURE_K: f64 = 0.5;

/// `count` frames of `sensor` (in the engine's column order): constant-curvature bends of
/// the manipulator whose tip angle sweeps evenly from −90° to +90° (one frame: −90°), in
/// the channel plane, at ΔT = [`SWEEP_TEMPERATURE_K`] everywhere.
///
/// The wavelengths are the forward model's (`bragg_sim::simulate`: placement on the
/// sliding or bonded mount, friction, twist, each core's own K_ε and K_T, reference
/// gratings), so consecutive frames differ as an interrogator's do and every layout the
/// model accepts gets realistic input. `bragg bench` and the criterion benches time the
/// engine on these; the frames are made before the clock starts.
pub fn sweep(sensor: &Sensor, count: usize) -> Result<Vec<Vec<f64>>, ForwardError> {
    let length = sensor.manipulator().flexible_length_mm;
    let options = ForwardOptions {
        temperature: Temperature::Uniform(SWEEP_TEMPERATURE_K),
        ..ForwardOptions::default()
    };
    (0..count)
        .map(|i| {
            let tip_deg = -90.0 + 180.0 * i as f64 / (count.max(2) - 1) as f64;
            let profile = Profile::Constant(tip_deg.to_radians() / length);
            bragg_sim::simulate(sensor, &profile, &options).map(|s| s.wavelengths_nm)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Sensor {
        bragg_model::load(text.as_bytes())
            .expect("a shipped sensor is valid")
            .sensor
    }

    /// The reference sensor's straight frame (the middle of an odd sweep) is λ₀·(1 + K_T·ΔT)
    /// per grating (no strain), and the sweep's +90° end reconstructs to about 90°.
    #[test]
    fn the_sweep_is_symmetric_about_the_heated_straight_frame() {
        let sensor = load(include_str!("../../../sensors/reference-cdm.yaml"));
        let frames = sweep(&sensor, 5).expect("simulates");
        assert_eq!(frames.len(), 5);
        let kt = sensor.optics().temperature_coefficient_per_k;
        let straight: Vec<f64> = bragg_sim::straight_reference(&sensor)
            .iter()
            .map(|l0| l0 * (1.0 + kt * SWEEP_TEMPERATURE_K))
            .collect();
        for (got, want) in frames[2].iter().zip(&straight) {
            assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
        }
        assert_ne!(frames[0], frames[4]);
        // Every frame is one the engine accepts.
        let mut engine = bragg_engine::Engine::new(bragg_compile::compile(&sensor));
        for f in &frames {
            engine.reconstruct(f).expect("accepted");
        }
        // The +90° frame reconstructs to a tip angle near 90° (three nodes, friction
        // gains: within a few degrees).
        let tip = engine
            .reconstruct(&frames[4])
            .expect("accepted")
            .tip_angle_rad;
        assert!(
            (tip.to_degrees() - 90.0).abs() < 5.0,
            "{}",
            tip.to_degrees()
        );
    }
}
