//! The paper's experiments, simulated, as a library call: what `bragg demo` prints.
//!
//! ```sh
//! cargo run --release --example paper_experiments -- 0,1,5
//! ```
//!
//! The optional argument is the list of interrogator noise levels in pm.

fn main() {
    let noise_pm: Vec<f64> = std::env::args()
        .nth(1)
        .map(|list| {
            list.split(',')
                .filter_map(|v| v.trim().parse().ok())
                .collect()
        })
        .unwrap_or_else(|| vec![0.0, 1.0, 5.0]);
    let request = bragg_cli::demo::Request {
        noise_pm,
        trials: 5,
        seed: 1,
        svg: None,
    };
    match bragg_cli::demo::report(&request) {
        Ok((text, _drawn)) => print!("{text}"),
        Err(e) => {
            eprintln!("error: {}", e.0);
            std::process::exit(1);
        }
    }
}
