//! Use Bragg as a library: load a sensor description, compile it once, and reconstruct
//! frames of wavelengths in a loop, as an interrogator callback would.
//!
//! ```sh
//! cargo run --release --example reconstruct_frame
//! ```

use bragg::engine::Engine;

fn main() {
    let yaml = include_str!("../sensors/reference-cdm.yaml");
    let validated = match bragg::model::load(yaml.as_bytes()) {
        Ok(v) => v,
        Err(diagnostics) => {
            for d in diagnostics {
                eprintln!("{d}");
            }
            std::process::exit(1);
        }
    };
    let mut engine = Engine::new(bragg::compile::compile(&validated.sensor));
    println!("columns: {}", engine.plan().columns().join(", "));

    // A frame in the plan's column order (f1.aa1, f2.aa1, f1.aa2, …), in nm: fiber 1's
    // gratings stretched and fiber 2's compressed by 0.1 nm — a positive deflection.
    let reference = engine.reference_nm().to_vec();
    let frame: Vec<f64> = reference
        .iter()
        .enumerate()
        .map(|(i, &r)| if i % 2 == 0 { r + 0.1 } else { r - 0.1 })
        .collect();
    match engine.reconstruct(&frame) {
        Ok(_) => {
            let shape = engine.frame();
            for (plan, node) in engine.plan().nodes().iter().zip(&shape.nodes) {
                println!(
                    "{}: κ = {:.6} 1/mm at φ = {:+.3}°, on the CDM at s' = {:.3} mm",
                    plan.id(),
                    node.curvature_per_mm,
                    node.direction_rad.to_degrees(),
                    node.cdm_arc_mm
                );
            }
            println!(
                "tip at ({:.4}, {:.4}) mm, tip angle {:.3}°",
                shape.tip[0],
                shape.tip[1],
                shape.tip_angle_rad.to_degrees()
            );
        }
        Err(e) => eprintln!("frame rejected: {e}"),
    }
}
