//! The paper's experiments, simulated, as a library call: the typed report behind
//! `bragg demo`, printed as a short summary per table.
//!
//! ```sh
//! cargo run --release --example paper_experiments -- 0,1,5
//! ```
//!
//! The optional argument is the list of interrogator noise levels in pm.

use bragg::eval::{demo, paper};

fn main() {
    let noise_pm: Vec<f64> = std::env::args()
        .nth(1)
        .map(|list| {
            list.split(',')
                .filter_map(|v| v.trim().parse().ok())
                .collect()
        })
        .unwrap_or_else(|| vec![0.0, 1.0, 5.0]);
    let settings = demo::Settings {
        noise_pm,
        trials: 5,
        seed: 1,
    };
    let report = match demo::run(&settings) {
        Ok(report) => report,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let c = &report.calibration;
    println!(
        "{}: calibration at σ = {} pm (Tables II and III)",
        report.sensor, c.sigma_pm
    );
    for r in &c.gains {
        println!(
            "  {}: C_p {:.4} (true {:.3}), C_n {:.4} (true {:.3})",
            r.node, r.fitted_positive, r.true_positive, r.fitted_negative, r.true_negative
        );
    }
    for level in &report.free_bending {
        println!(
            "free bending at σ = {} pm (Table IV): shape {:.3} ± {:.3} mm positive (paper {} ± {}), {:.3} ± {:.3} mm negative (paper {} ± {})",
            level.sigma_pm,
            level.positive.shape_mean_mm,
            level.positive.shape_std_mm,
            paper::TABLE_IV_POSITIVE.shape_mm.mean,
            paper::TABLE_IV_POSITIVE.shape_mm.std,
            level.negative.shape_mean_mm,
            level.negative.shape_std_mm,
            paper::TABLE_IV_NEGATIVE.shape_mm.mean,
            paper::TABLE_IV_NEGATIVE.shape_mm.std,
        );
    }
    let o = &report.obstacles;
    println!("obstacles and contacts at σ = {} pm (Table V):", o.sigma_pm);
    for row in &o.rows {
        let paper = row.paper.map_or_else(String::new, |p| {
            format!(
                " (paper {} ± {})",
                p.errors.shape_mm.mean, p.errors.shape_mm.std
            )
        });
        println!(
            "  {}: shape {:.3} ± {:.3} mm, tip {:.3} ± {:.3} mm{paper}",
            row.case,
            row.all.shape_mean_mm,
            row.all.shape_std_mm,
            row.all.tip_mean_mm,
            row.all.tip_std_mm
        );
    }
}
