//! The mechanics reconstruction beside not-a-knot on the mechanics and classic families,
//! for the reference three-node sensor and the five-node design, at 0 and 1 pm: the
//! accuracy table of README.md and docs/reference-model.md.
//!
//! `cargo run --release --example mechanics_eval [steps] [trials]` (defaults 19 and 5).

use bragg::eval::mechanics::{self, CLASSIC, Suite, UNASSUMED};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let steps: usize = args.next().map_or(Ok(19), |a| a.parse())?;
    let trials: usize = args.next().map_or(Ok(5), |a| a.parse())?;
    let m = mechanics::reference_mechanics().ok_or("no mechanics section")?;
    let suite = Suite {
        cases: UNASSUMED
            .iter()
            .chain(&CLASSIC)
            .map(|s| (*s).to_owned())
            .collect(),
        steps,
        noise_pm: vec![0.0, 1.0],
        trials,
        seed: 7,
    };
    for yaml in [bragg::eval::REFERENCE_SENSOR, bragg::eval::FIVE_NODE_SENSOR] {
        let desc = bragg::desc::parse(yaml.as_bytes())?;
        let base = bragg::model::validate(&desc)
            .map_err(|d| format!("{d:?}"))?
            .sensor;
        let mech = mechanics::with_mechanics(&desc, &m).map_err(|d| format!("{d:?}"))?;
        let report = mechanics::evaluate(&base, &mech, &suite)?;
        println!(
            "\n### {} ({steps} frames, {trials} trials at 1 pm)\n",
            report.layout
        );
        println!(
            "| family | σ (pm) | not_a_knot tip mean / max (mm) | mechanics tip mean / max (mm) | not_a_knot shape mean / max (mm) | mechanics shape mean / max (mm) | fell back |"
        );
        println!("| --- | --- | --- | --- | --- | --- | --- |");
        for r in &report.rows {
            println!(
                "| {} | {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {:.3} / {:.3} | {} / {} |",
                r.case,
                r.noise_pm,
                r.baseline.tip_mean_mm,
                r.baseline.tip_max_mm,
                r.mechanics.tip_mean_mm,
                r.mechanics.tip_max_mm,
                r.baseline.shape_mean_mm,
                r.baseline.shape_max_mm,
                r.mechanics.shape_mean_mm,
                r.mechanics.shape_max_mm,
                r.mechanics.fell_back,
                r.reconstructions,
            );
        }
        for sigma in [0.0, 1.0] {
            let t = mechanics::targets(&report, sigma);
            let met = t.met();
            println!(
                "\n{sigma} pm: unassumed Σ tip mean {:.3} mm vs {:.3} mm (≤ ½: {}), worst ratio {:.2} (≤ 1.1: {}); classic worst ratio {:.2} (≤ 1.1: {})",
                t.unassumed_mechanics_mm,
                t.unassumed_baseline_mm,
                met[0],
                t.unassumed_worst_ratio,
                met[1],
                t.classic_worst_ratio,
                met[2]
            );
        }
        println!(
            "mean mechanics reconstruction: {:.1} µs",
            report.mechanics_mean_us
        );
    }
    Ok(())
}
