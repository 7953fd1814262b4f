//! The best any reconstruction linear in the three node curvatures can do on issue 15's
//! mechanics families, its free part fitted to those very families
//! (`bragg::eval::bound`): the figures README.md and docs/reference-model.md quote beside
//! the accuracy targets.
//!
//! `cargo run --release --example mechanics_bound [steps] [starts] [iterations]` (defaults 19, 4 and 400).

use bragg::eval::bound::{BoundSuite, Class, linear_bound};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let steps: usize = args.next().map_or(Ok(19), |a| a.parse())?;
    let starts: usize = args.next().map_or(Ok(4), |a| a.parse())?;
    let iterations: usize = args.next().map_or(Ok(400), |a| a.parse())?;
    let desc = bragg::desc::parse(bragg::eval::REFERENCE_SENSOR.as_bytes())?;
    let sensor = bragg::model::validate(&desc)
        .map_err(|d| format!("{d:?}"))?
        .sensor;
    for class in [Class::KeepsLines, Class::AnyLinear] {
        let suite = BoundSuite {
            starts,
            iterations,
            ..BoundSuite::issue_15(steps, class)
        };
        let r = linear_bound(&sensor, &suite)?;
        println!("\n### {} — {class:?} ({steps} frames a family)\n", r.layout);
        println!(
            "| family | frames | not_a_knot (engine) | not_a_knot (w = 0, trapezoid) | best linear |"
        );
        println!("| --- | --- | --- | --- | --- |");
        for row in &r.rows {
            println!(
                "| {} | {} | {:.3} | {:.3} | {:.3} |",
                row.case,
                row.frames,
                row.engine_tip_mean_mm,
                row.baseline_tip_mean_mm,
                row.bound_tip_mean_mm
            );
        }
        println!(
            "\nΣ over the objective families: not_a_knot {:.3} mm, best found {:.3} mm ({:.0} %); per start: {:?} mm after {:?} iterations",
            r.objective_baseline_mm,
            r.objective_bound_mm,
            100.0 * r.objective_bound_mm / r.objective_baseline_mm,
            r.start_objectives_mm
                .iter()
                .map(|f| (f * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>(),
            r.start_iterations
        );
    }
    Ok(())
}
