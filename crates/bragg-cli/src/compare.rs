//! `bragg compare`: several candidate layouts side by side on the same case suite.
//!
//! The suite, its figures and its JSON contract are [`bragg_eval::compare`]'s (see there
//! for what every figure means); this module reads the descriptions, shows a progress bar
//! on a terminal, and renders the report: JSON as the report serialises, markdown tables,
//! CSV (one row per layout × case) and the `--plot` SVG bar chart.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use bragg_eval::compare::{CaseOut, LayoutOut, NoiseOut, Progress, Report, Suite};
use indicatif::{ProgressBar, ProgressStyle};

use crate::Failure;
use crate::reconstruct::Fatal;

pub use bragg_eval::compare::{DEFAULT_CASES, DEFAULT_STEPS, default_cases};

/// Report format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportFormat {
    /// Markdown tables.
    Markdown,
    /// One JSON object.
    Json,
    /// One CSV row per layout × case.
    Csv,
}

/// What `bragg compare` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// The layouts' sensor descriptions.
    pub sensors: Vec<PathBuf>,
    /// Case names (shape families, planar or spatial); empty: [`default_cases`].
    pub cases: Vec<String>,
    /// Frames per case.
    pub steps: usize,
    /// Noise levels σ, pm; the first is the working level of the case errors.
    pub noise_pm: Vec<f64>,
    /// Temperature changes of the leakage test, K (non-zero).
    pub temperature_k: Vec<f64>,
    /// Noisy trials per frame (σ > 0).
    pub trials: usize,
    /// Seed of the noise and of `random-smooth`.
    pub seed: u64,
    /// Report format.
    pub format: ReportFormat,
    /// SVG bar chart to write.
    pub plot: Option<PathBuf>,
}

/// Run the command; returns the exit status. A case a layout cannot carry is a result,
/// not a failure: the status is 0 whenever every description is valid.
pub fn run(request: &Request) -> Result<u8, Failure> {
    if request.sensors.is_empty() {
        return Err(Fatal("at least one sensor description is needed".into()).into());
    }
    let mut inputs = bragg_io::Inputs::new();
    for path in &request.sensors {
        inputs.add("the sensor", path);
    }
    if let Some(path) = &request.plot {
        inputs.check_output("the plot", path)?;
    }
    inputs.check_stdout()?;
    let suite = Suite::new(
        &request.cases,
        request.steps,
        &request.noise_pm,
        &request.temperature_k,
        request.trials,
        request.seed,
    )
    .map_err(|e| Fatal(e.to_string()))?;
    let mut sensors = Vec::with_capacity(request.sensors.len());
    let mut invalid = String::new();
    let color = std::io::stderr().is_terminal();
    for path in &request.sensors {
        let checked = crate::check::check_file(path);
        match checked.result {
            Ok(validated) => sensors.push((path.display().to_string(), validated.sensor)),
            Err(_) => invalid.push_str(&checked.text(color)),
        }
    }
    if !invalid.is_empty() {
        return Err(Fatal(invalid).into());
    }
    let suite = suite.for_layouts(&sensors.iter().map(|(_, s)| s).collect::<Vec<_>>());

    let progress = progress_bar((sensors.len() * (suite.cases.len() + 1)) as u64);
    let report = bragg_eval::compare::compare(&sensors, &suite, &mut |name, step| match step {
        Progress::Starting(what) => progress.set_message(format!("{name}: {what}")),
        Progress::Done => progress.inc(1),
    });
    progress.finish_and_clear();

    let text = match request.format {
        ReportFormat::Json => {
            let mut text = serde_json::to_string_pretty(&report)
                .map_err(|e| Fatal(format!("cannot format the report: {e}")))?;
            text.push('\n');
            text
        }
        ReportFormat::Markdown => markdown(&report),
        ReportFormat::Csv => csv_table(&report)?,
    };
    if let Some(path) = &request.plot {
        plot(path, &report)?;
    }
    crate::print_product(text.as_bytes())?;
    Ok(crate::EXIT_OK)
}

/// A bar on stderr when it is a terminal; nothing otherwise.
fn progress_bar(len: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) =
        ProgressStyle::with_template("compare [{bar:30}] {pos}/{len} {msg} ({elapsed})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// A length in mm for a table: four decimals, or three significant digits below 10⁻³.
fn mm(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.2e}")
    } else {
        format!("{v:.4}")
    }
}

/// A small figure in scientific notation; – when absent.
fn sci(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2e}"))
}

/// Table labels: the description names, with the file where two layouts share a name.
fn labels(layouts: &[LayoutOut]) -> Vec<String> {
    layouts
        .iter()
        .map(|l| {
            let shared = layouts.iter().filter(|o| o.sensor == l.sensor).count() > 1;
            if shared {
                format!("{} ({})", l.sensor, l.file)
            } else {
                l.sensor.clone()
            }
        })
        .collect()
}

fn cell_text(text: &str) -> String {
    text.replace('|', "\\|")
}

fn markdown(report: &Report) -> String {
    let s = &report.settings;
    let layouts = &report.layouts;
    let names = labels(layouts);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Layout comparison: {} layouts × {} cases\n",
        layouts.len(),
        s.cases.len()
    );
    let working = s.noise_pm[0];
    let trials = if working > 0.0 { s.trials } else { 1 };
    let _ = writeln!(
        out,
        "Each layout reconstructs its own forward model's frames (truth sensor = the layout): \
         {} frames per case (`--steps`), each with σ = {working} pm interrogator noise in {trials} \
         trial(s) (seed {}); errors are over frames and trials, in mm.",
        s.steps, s.seed
    );
    let lengths: Vec<String> = layouts.iter().map(|l| format!("{}", l.length_mm)).collect();
    if s.same_length {
        let _ = writeln!(
            out,
            "All layouts sit on a {} mm flexible segment.\n",
            lengths.first().map_or("?", String::as_str)
        );
    } else {
        let _ = writeln!(
            out,
            "**The layouts' manipulators differ in length** ({} mm): each runs the cases scaled \
             to its own length L (tip-angle sweeps of ±90° over L, obstacle and contact \
             positions × L/35), so the errors compare like with like but are not in the same \
             absolute geometry.\n",
            lengths.join(", ")
        );
    }

    let _ = writeln!(out, "## Figures of merit\n");
    let _ = writeln!(
        out,
        "| layout | cases carried | worst bias: mean tip error (mm) | worst bias: max shape error (mm) | noise gain: tip (mm/pm) | noise gain: worst node κ (1/mm per pm) | worst scaled cond. |"
    );
    let _ = writeln!(out, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    let with_case = |v: Option<f64>, case: &Option<String>| match (v, case) {
        (Some(v), Some(case)) => format!("{} ({case})", mm(v)),
        (Some(v), None) => mm(v),
        _ => "–".to_owned(),
    };
    for (l, name) in layouts.iter().zip(&names) {
        let _ = writeln!(
            out,
            "| {} | {} / {} | {} | {} | {} | {} | {} |",
            cell_text(name),
            l.cases_carried,
            l.cases.len(),
            with_case(l.worst_bias_tip_mean_mm, &l.worst_bias_tip_case),
            with_case(l.worst_bias_shape_max_mm, &l.worst_bias_shape_case),
            l.noise_gain
                .tip_mm_per_pm
                .map_or_else(|| "–".to_owned(), mm),
            sci(Some(l.noise_gain.curvature_per_mm_per_pm)),
            l.worst_scaled_condition_number
                .map_or_else(|| "∞".to_owned(), |v| format!("{v:.3}")),
        );
    }

    let _ = writeln!(out, "\n## Layouts\n");
    let _ = writeln!(
        out,
        "| layout | L (mm) | nodes / cores | strain-limit κ: sensor, manipulator (1/mm) | peak strain (% of limit) | cond.: scaled, plain | µs / frame | temperature leakage: uniform, gradient (1/(mm·K)) | tip drift: uniform, gradient (mm/K) | tip std / σ: Monte Carlo (mm/pm) | predicted (mm/pm) |"
    );
    let _ = writeln!(
        out,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for (l, name) in layouts.iter().zip(&names) {
        // One figure per noise level above 0, labelled when there are several.
        let per_level = |pick: fn(&NoiseOut) -> Option<f64>| -> String {
            let levels = l.noise.iter().filter(|n| n.noise_pm > 0.0).count();
            let cells: Vec<String> = l
                .noise
                .iter()
                .filter_map(|n| {
                    pick(n).map(|v| {
                        if levels > 1 {
                            format!("{} at {} pm", mm(v), n.noise_pm)
                        } else {
                            mm(v)
                        }
                    })
                })
                .collect();
            if cells.is_empty() {
                "–".to_owned()
            } else {
                cells.join(", ")
            }
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} / {} | {:.4}, {:.4} | {} | {}, {} | {} | {}, {} | {}, {} | {} | {} |",
            cell_text(name),
            l.length_mm,
            l.nodes,
            l.cores,
            l.strain_limit_curvature_per_mm,
            l.strain_limit_manipulator_curvature_per_mm,
            l.peak_strain_percent_of_limit
                .map_or_else(|| "–".to_owned(), |v| format!("{v:.1}")),
            l.worst_scaled_condition_number
                .map_or_else(|| "∞".to_owned(), |v| format!("{v:.3}")),
            l.worst_condition_number
                .map_or_else(|| "∞".to_owned(), |v| format!("{v:.1}")),
            l.us_per_frame
                .map_or_else(|| "–".to_owned(), |v| format!("{v:.2}")),
            sci(l.temperature_leakage_per_mm_k),
            sci(l.temperature_gradient_leakage_per_mm_k),
            sci(l.temperature_tip_mm_per_k),
            sci(l.temperature_gradient_tip_mm_per_k),
            per_level(|n| n.tip_std_mm_per_pm),
            per_level(|n| n.predicted_tip_std_mm_per_pm),
        );
    }

    let header = |out: &mut String, title: &str| {
        let _ = writeln!(out, "\n## {title}\n");
        let _ = write!(out, "| case |");
        for name in &names {
            let _ = write!(out, " {} |", cell_text(name));
        }
        let _ = write!(out, "\n| --- |");
        for _ in &names {
            let _ = write!(out, " ---: |");
        }
        let _ = writeln!(out);
    };
    type Pick = fn(&CaseOut) -> (Option<f64>, Option<f64>);
    let tables: [(&str, Pick); 2] = [
        ("Tip error (mm): mean / max", |c| {
            (c.tip_mean_mm, c.tip_max_mm)
        }),
        ("Shape error (mm): mean / max", |c| {
            (c.shape_mean_mm, c.shape_max_mm)
        }),
    ];
    for (title, pick) in tables {
        header(&mut out, &format!("{title} (best mean in bold)"));
        for (k, case) in s.cases.iter().enumerate() {
            let cells: Vec<Option<&CaseOut>> = layouts.iter().map(|l| l.cases.get(k)).collect();
            let best = cells
                .iter()
                .filter_map(|c| c.filter(|c| c.ok()).and_then(|c| pick(c).0))
                .reduce(f64::min);
            let _ = write!(out, "| {case} |");
            for c in cells {
                let text = match c {
                    Some(c) if c.ok() => match pick(c) {
                        (Some(mean), Some(max)) => {
                            let m = mm(mean);
                            if layouts.len() > 1 && Some(mean) == best {
                                format!("**{m}** / {}", mm(max))
                            } else {
                                format!("{m} / {}", mm(max))
                            }
                        }
                        _ => "–".to_owned(),
                    },
                    Some(c) => cell_text(&c.status.to_string()),
                    None => "–".to_owned(),
                };
                let _ = write!(out, " {text} |");
            }
            let _ = writeln!(out);
        }
    }

    let temperatures: Vec<String> = s.temperature_k.iter().map(|t| format!("{t} K")).collect();
    let noises: Vec<String> = s
        .noise_pm
        .iter()
        .filter(|&&v| v > 0.0)
        .map(|v| format!("{v} pm"))
        .collect();
    let _ = writeln!(out, "\nWhat the columns mean:\n");
    let _ = writeln!(
        out,
        "- **worst bias**: per case, the reconstruction of its noise-free frames against the \
         truth (mean tip error; largest shape error); the largest over the cases the layout \
         carries, with that case. A layout that is precise but wrong shows it here, beside \
         its noise gain. **Cases carried** counts the cases with figures."
    );
    let _ = writeln!(
        out,
        "- **noise gain**: the linearised spread for σ = 1 pm on every grating at the \
         straight frame (`Engine::noise_gain`, as `bragg check`): the tip's RMS radial \
         spread, and the worst node's curvature spread. **Scaled cond.**: the worst node's \
         condition number with unit-norm columns — unit free, so it compares designs \
         (1 for orthogonal columns); the plain condition number (**cond.** plain) mixes the \
         mm-scaled bending columns with the unitless temperature column and does not."
    );
    let _ = writeln!(
        out,
        "- **strain-limit κ**: the sensor curvature at which the first core of any node reaches \
         the strain limit (the model's `max_curvature_per_mm`, smallest node), and the \
         manipulator curvature that puts it there (with gains, twist and the channel offset). \
         **Peak strain**: the largest true core strain (forward model) of the suite's \
         noise-free frames, cases it cannot carry included."
    );
    let _ = writeln!(
        out,
        "- **temperature leakage**: a straight sensor heated by ΔT = {} (noise-free), \
         uniformly and as a gradient ΔT·s/L from 0 at the sensor tip: the largest \
         reconstructed node curvature per kelvin of ΔT; **tip drift** the tip's \
         displacement per kelvin (largest over the ΔT values).",
        temperatures.join(", ")
    );
    if noises.is_empty() {
        let _ = writeln!(
            out,
            "- **tip std / σ**: not measured (no noise level above 0 pm)."
        );
    } else {
        let _ = writeln!(
            out,
            "- **tip std / σ**: at σ = {}, the Monte-Carlo standard deviation of the \
             reconstructed tip over {} trials (√ trace of its covariance), RMS over every \
             frame of the cases the layout carries, divided by σ; **predicted**: the \
             linearised spread (`Engine::uncertainty`, √ trace of the tip covariance) at \
             each of the same noise-free frames, RMS over them (not at the straight pose), \
             divided by σ.",
            noises.join(", "),
            s.trials
        );
    }
    let _ = writeln!(
        out,
        "- **µs / frame**: median wall time of one `Engine::reconstruct` call over the suite's \
         frames (this machine, now; compare within one run)."
    );
    out
}

fn csv_table(report: &Report) -> Result<String, Fatal> {
    let fail = |e: csv::Error| Fatal(format!("cannot format the CSV: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "sensor",
        "file",
        "length_mm",
        "case",
        "status",
        "frames",
        "trials",
        "shape_mean_mm",
        "shape_max_mm",
        "tip_mean_mm",
        "tip_max_mm",
        "tip_noise_std_mm",
        "predicted_tip_noise_std_mm",
        "strain_percent_of_limit",
        "noise_free_tip_mean_mm",
        "noise_free_shape_max_mm",
        "strain_limit_curvature_per_mm",
        "strain_limit_manipulator_curvature_per_mm",
        "spatial",
        "worst_condition_number",
        "worst_scaled_condition_number",
        "noise_gain_tip_mm_per_pm",
        "noise_gain_tip_angle_deg_per_pm",
        "noise_gain_max_point_mm_per_pm",
        "noise_gain_curvature_per_mm_per_pm",
        "noise_gain_temperature_k_per_pm",
        "cases_carried",
        "worst_bias_tip_mean_mm",
        "worst_bias_tip_case",
        "worst_bias_shape_max_mm",
        "worst_bias_shape_case",
        "us_per_frame",
        "temperature_leakage_per_mm_k",
        "temperature_tip_mm_per_k",
        "temperature_gradient_leakage_per_mm_k",
        "temperature_gradient_tip_mm_per_k",
        "noise_tip_std_mm_per_pm",
        "predicted_tip_std_mm_per_pm",
    ])
    .map_err(fail)?;
    let num = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
    for l in &report.layouts {
        for c in &l.cases {
            w.write_record([
                l.sensor.clone(),
                l.file.clone(),
                l.length_mm.to_string(),
                c.case.clone(),
                c.status.to_string(),
                c.frames.to_string(),
                c.trials.to_string(),
                num(c.shape_mean_mm),
                num(c.shape_max_mm),
                num(c.tip_mean_mm),
                num(c.tip_max_mm),
                num(c.tip_noise_std_mm),
                num(c.predicted_tip_noise_std_mm),
                num(c.strain_percent_of_limit),
                num(c.noise_free_tip_mean_mm),
                num(c.noise_free_shape_max_mm),
                l.strain_limit_curvature_per_mm.to_string(),
                l.strain_limit_manipulator_curvature_per_mm.to_string(),
                l.spatial.to_string(),
                num(l.worst_condition_number),
                num(l.worst_scaled_condition_number),
                num(l.noise_gain.tip_mm_per_pm),
                num(l.noise_gain.tip_angle_deg_per_pm),
                num(l.noise_gain.max_point_mm_per_pm),
                l.noise_gain.curvature_per_mm_per_pm.to_string(),
                num(l.noise_gain.temperature_k_per_pm),
                l.cases_carried.to_string(),
                num(l.worst_bias_tip_mean_mm),
                l.worst_bias_tip_case.clone().unwrap_or_default(),
                num(l.worst_bias_shape_max_mm),
                l.worst_bias_shape_case.clone().unwrap_or_default(),
                num(l.us_per_frame),
                num(l.temperature_leakage_per_mm_k),
                num(l.temperature_tip_mm_per_k),
                num(l.temperature_gradient_leakage_per_mm_k),
                num(l.temperature_gradient_tip_mm_per_k),
                num(l.noise_tip_std_mm_per_pm),
                num(l.predicted_tip_std_mm_per_pm),
            ])
            .map_err(fail)?;
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Fatal(format!("cannot format the CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| Fatal(format!("cannot format the CSV: {e}")))
}

/// An SVG bar chart of the mean tip error per case, grouped by case, one colour per layout
/// (Okabe–Ito, the legend above the plotting area so it covers no bar), log scale in plain
/// mm; each bar carries its value and a black tick at the noise-free error, so the part
/// the noise adds reads off the bar; a case a layout cannot carry is marked ×.
fn plot(path: &Path, report: &Report) -> Result<(), crate::Failure> {
    let mut svg = String::new();
    draw(&mut svg, path, report)?;
    crate::write_output(path, svg.as_bytes())
}

/// The subtitle of [`plot`]: what the bars are, under which noise.
fn plot_subtitle(report: &Report) -> String {
    let s = &report.settings;
    let noise = s.noise_pm.first().copied().unwrap_or(0.0);
    let frames = format!("{} frames per case", s.steps);
    let bars = if noise > 0.0 {
        format!(
            "bars: σ = {noise} pm wavelength noise, {} trials × {frames}; black tick: noise-free (none: below the axis)",
            s.trials
        )
    } else {
        format!("bars: noise-free, {frames}")
    };
    format!("{bars}; × the layout cannot carry the case (the table says why)")
}

/// Draw the chart of [`plot`] into `svg`.
fn draw(svg: &mut String, path: &Path, report: &Report) -> Result<(), Fatal> {
    use plotters::prelude::*;
    use plotters::style::FontTransform;
    use plotters::style::text_anchor::{HPos, Pos, VPos};

    let fail = |e: &dyn std::fmt::Display| Fatal(format!("cannot draw {}: {e}", path.display()));
    let cases = &report.settings.cases;
    let layouts = &report.layouts;
    let names = labels(layouts);
    let n = layouts.len().max(1);
    let positive = |v: &Option<f64>| v.filter(|v| *v > 0.0 && v.is_finite());
    // The axis spans the bars; a noise-free error below it has no tick.
    let values: Vec<f64> = layouts
        .iter()
        .flat_map(|l| l.cases.iter().filter(|c| c.ok()))
        .filter_map(|c| positive(&c.tip_mean_mm))
        .collect();
    // Room above the tallest bar for its rotated value label.
    let top = values.iter().copied().fold(1e-3, f64::max);
    let high = top * 5.0;
    let low = 10f64.powf(
        (values.iter().copied().fold(top, f64::min) / 3.0)
            .log10()
            .floor(),
    );
    let group_px = (30 * n as u32 + 36).max(140);
    let width = group_px * cases.len().max(1) as u32 + 110;
    let (legend_rows, per_row) = {
        let per_row = ((width - 100) / 260).max(1) as usize;
        (n.div_ceil(per_row) as u32, per_row)
    };
    let header = 64 + 22 * legend_rows;
    let root = SVGBackend::with_string(svg, (width, 560 + header)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (head, body) = root.split_vertically(header);
    let centre = Pos::new(HPos::Center, VPos::Top);
    head.draw(&Text::new(
        "Mean tip error per case and layout".to_owned(),
        (width as i32 / 2, 8),
        ("sans-serif", 20).into_font().color(&BLACK).pos(centre),
    ))
    .map_err(|e| fail(&e))?;
    head.draw(&Text::new(
        plot_subtitle(report),
        (width as i32 / 2, 34),
        ("sans-serif", 14).into_font().color(&BLACK).pos(centre),
    ))
    .map_err(|e| fail(&e))?;
    for (k, name) in names.iter().enumerate() {
        let (row, col) = ((k / per_row) as i32, (k % per_row) as i32);
        let (x, y) = (90 + 260 * col, 60 + 22 * row);
        let color = crate::figure::color(k);
        head.draw(&Rectangle::new([(x, y), (x + 16, y + 14)], color.filled()))
            .map_err(|e| fail(&e))?;
        head.draw(&Text::new(
            name.clone(),
            (x + 22, y + 1),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(|e| fail(&e))?;
    }
    let mut chart = ChartBuilder::on(&body)
        .margin_left(10)
        .margin_right(20)
        .margin_bottom(10)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..cases.len().max(1) as f64, (low..high).log_scale())
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_desc("mean tip error, mm (log scale)")
        .y_label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&|v| crate::figure::plain(*v, 1))
        .draw()
        .map_err(|e| fail(&e))?;
    // Light separators between the cases.
    let grey = RGBColor(190, 190, 190);
    for i in 1..cases.len() {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(i as f64, low), (i as f64, high)],
                grey.stroke_width(1),
            )))
            .map_err(|e| fail(&e))?;
    }
    let slot = 0.8 / n as f64;
    for (k, layout) in layouts.iter().enumerate() {
        let color = crate::figure::color(k);
        for (i, c) in layout.cases.iter().enumerate() {
            let x0 = i as f64 + 0.1 + k as f64 * slot;
            let (x1, mid) = (x0 + slot * 0.85, x0 + slot * 0.425);
            if !c.ok() {
                chart
                    .draw_series(std::iter::once(Text::new(
                        "×".to_owned(),
                        (mid, low),
                        ("sans-serif", 18)
                            .into_font()
                            .color(&color)
                            .pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )))
                    .map_err(|e| fail(&e))?;
                continue;
            }
            if let Some(v) = positive(&c.tip_mean_mm) {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, low), (x1, v)],
                        color.filled(),
                    )))
                    .map_err(|e| fail(&e))?;
                // The value, rotated, just above the bar.
                let (px, py) = chart.backend_coord(&(mid, v));
                root.draw(&Text::new(
                    crate::figure::plain(v, 2),
                    (px - 6, py - 4),
                    ("sans-serif", 12)
                        .into_font()
                        .transform(FontTransform::Rotate270),
                ))
                .map_err(|e| fail(&e))?;
            }
            if let Some(v) = positive(&c.noise_free_tip_mean_mm)
                .filter(|&v| v >= low && report.settings.noise_pm.first().is_some_and(|&s| s > 0.0))
            {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x0, v), (x1, v)],
                        BLACK.stroke_width(2),
                    )))
                    .map_err(|e| fail(&e))?;
            }
        }
    }
    // Case names under their groups.
    let style = ("sans-serif", 14)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (i, case) in cases.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(i as f64 + 0.5, low));
        root.draw(&Text::new(case.clone(), (x, y + 8), style.clone()))
            .map_err(|e| fail(&e))?;
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}
