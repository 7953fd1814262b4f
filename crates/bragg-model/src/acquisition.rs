//! The `acquisition` section checked and resolved: which interrogator channel carries
//! which frame column's peak, in which wavelength window.
//!
//! [`peak_map`] works from the description alone (it needs the fibers' ids, cores and
//! reference wavelengths, not the mechanics), so it can run in the same validation pass
//! as every other check and be called again by whoever reads an interrogator.

use bragg_desc as desc;
use bragg_desc::Diagnostic;

/// The most interrogator channels a description may name (a 16-channel Hyperion).
pub const MAX_CHANNEL: u32 = 16;

/// One grating's window on its channel.
#[derive(Debug, Clone, PartialEq)]
pub struct GratingWindow {
    /// The frame column the grating's peak feeds: `<fiber>.<node>`,
    /// `<fiber>.<core>.<node>`, or the same with a reference grating's id.
    pub column: String,
    /// The grating's id within its fiber (node id or reference grating id).
    pub grating: String,
    /// λ₀, nm.
    pub reference_nm: f64,
    /// Lower edge, nm (inside).
    pub low_nm: f64,
    /// Upper edge, nm (outside).
    pub high_nm: f64,
    /// Was the window given in the description (not derived)?
    pub explicit: bool,
}

impl GratingWindow {
    /// Is `nm` in the window, `[low, high)`?
    pub fn contains(&self, nm: f64) -> bool {
        self.low_nm <= nm && nm < self.high_nm
    }
}

/// The windows of one interrogator channel, in ascending wavelength, never overlapping.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelWindows {
    /// The channel, 1-based.
    pub channel: u32,
    /// Its windows, sorted by `low_nm`.
    pub windows: Vec<GratingWindow>,
}

/// Every channel used, in ascending channel order.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakMap {
    channels: Vec<ChannelWindows>,
}

impl PeakMap {
    /// The channels, ascending.
    pub fn channels(&self) -> &[ChannelWindows] {
        &self.channels
    }

    /// The highest channel number used.
    pub fn max_channel(&self) -> u32 {
        self.channels.last().map_or(0, |c| c.channel)
    }

    /// The window feeding `column`, with its channel.
    pub fn window_of(&self, column: &str) -> Option<(u32, &GratingWindow)> {
        self.channels.iter().find_map(|c| {
            c.windows
                .iter()
                .find(|w| w.column == column)
                .map(|w| (c.channel, w))
        })
    }
}

/// One optical core with gratings: a single-core fiber or a core of a multicore fiber.
struct Core<'a> {
    /// `fiber` or `fiber.core`.
    id: String,
    fiber: &'a str,
    core: Option<&'a str>,
    /// (grating id, λ₀).
    gratings: Vec<(&'a str, f64)>,
}

fn cores(d: &desc::SensorDescription) -> Vec<Core<'_>> {
    let mut out = Vec::new();
    for f in &d.fibers {
        if f.multicore.is_some() && f.core.is_none() {
            for c in &f.cores {
                out.push(Core {
                    id: format!("{}.{}", f.id, c.core),
                    fiber: &f.id,
                    core: Some(&c.core),
                    gratings: c
                        .gratings
                        .iter()
                        .map(|g| (g.node.as_str(), g.reference_wavelength_nm))
                        .chain(
                            c.reference_gratings
                                .iter()
                                .map(|r| (r.id.as_str(), r.reference_wavelength_nm)),
                        )
                        .collect(),
                });
            }
        } else {
            out.push(Core {
                id: f.id.clone(),
                fiber: &f.id,
                core: None,
                gratings: f
                    .gratings
                    .iter()
                    .map(|g| (g.node.as_str(), g.reference_wavelength_nm))
                    .chain(
                        f.reference_gratings
                            .iter()
                            .map(|r| (r.id.as_str(), r.reference_wavelength_nm)),
                    )
                    .collect(),
            });
        }
    }
    out
}

fn strain_shift_fraction(d: &desc::SensorDescription) -> f64 {
    let k = match d.optics.strain_response {
        desc::StrainResponse::StrainCoefficient { strain_coefficient } => strain_coefficient,
        desc::StrainResponse::PhotoElastic {
            photo_elastic_coefficient,
        } => 1.0 - photo_elastic_coefficient,
    };
    k * d.optics.strain_limit_percent / 100.0
}

/// Default windows of one core's gratings (sorted by λ₀): each grating λ₀ ± λ₀·K_ε·ε_max,
/// the shift of the strain limit, so that every strain the sensor may see keeps its peak
/// in its window; where two neighbours' windows would overlap, both stop at the midpoint
/// of their reference wavelengths (the window then admits less than the strain limit,
/// which [`peak_map_with_warnings`] reports). Without a usable shift (an invalid strain
/// limit or coefficient, reported elsewhere) the midpoints alone, outer edges mirrored.
fn default_windows(sorted: &[(&str, f64)], shift_fraction: f64) -> Vec<(f64, f64)> {
    let n = sorted.len();
    let usable = shift_fraction.is_finite() && shift_fraction > 0.0;
    (0..n)
        .map(|i| {
            let l0 = sorted[i].1;
            let below = (i > 0).then(|| 0.5 * (sorted[i - 1].1 + l0));
            let above = (i + 1 < n).then(|| 0.5 * (l0 + sorted[i + 1].1));
            if usable {
                let h = (l0 * shift_fraction).abs();
                let low = below.map_or(l0 - h, |b| b.max(l0 - h));
                let high = above.map_or(l0 + h, |a| a.min(l0 + h));
                return (low, high);
            }
            match (below, above) {
                (Some(b), Some(a)) => (b, a),
                (Some(b), None) => (b, l0 + (l0 - b)),
                (None, Some(a)) => (l0 - (a - l0), a),
                (None, None) => (l0, l0),
            }
        })
        .collect()
}

fn finite(x: f64) -> bool {
    x.is_finite()
}

/// Check and resolve the `acquisition` section. `Ok(None)` when the description has
/// none. On failure, every problem found (errors only; paths under `acquisition`).
///
/// # Errors
/// An unknown fiber or core, a core given for a single-core fiber or missing for a
/// multicore one, a channel outside 1–16, a fiber or core named twice or not at all, a
/// window for an unknown grating, a window that is empty or not finite or does not
/// contain its reference wavelength, overlapping windows in one fiber, and two fibers on
/// one channel whose windows collide.
pub fn peak_map(d: &desc::SensorDescription) -> Result<Option<PeakMap>, Vec<Diagnostic>> {
    peak_map_with_warnings(d).map(|(map, _)| map)
}

/// [`peak_map`], with the warnings of a valid section: a fiber or core whose gratings lie
/// so close that their default windows, cut at the midpoints, admit less than the strain
/// limit (a larger bend moves a peak out of its window: its frames are rejected).
///
/// # Errors
/// As [`peak_map`].
pub fn peak_map_with_warnings(
    d: &desc::SensorDescription,
) -> Result<(Option<PeakMap>, Vec<Diagnostic>), Vec<Diagnostic>> {
    let Some(acq) = &d.acquisition else {
        return Ok((None, Vec::new()));
    };
    let mut errors = Vec::new();
    let mut warnings = Vec::new();
    let all = cores(d);
    let shift = strain_shift_fraction(d);
    let mut assigned: Vec<Option<usize>> = vec![None; all.len()];
    // (channel, window) per entry that resolved.
    let mut placed: Vec<(u32, String, GratingWindow)> = Vec::new();
    for (i, entry) in acq.channels.iter().enumerate() {
        let path = format!("acquisition.channels[{i}]");
        let fiber = d.fibers.iter().find(|f| f.id == entry.fiber);
        let Some(fiber) = fiber else {
            let ids: Vec<&str> = d.fibers.iter().map(|f| f.id.as_str()).collect();
            errors.push(Diagnostic::error(
                format!("{path}.fiber"),
                format!("unknown fiber `{}`", entry.fiber),
                Some(&format!("the fibers are {}", ids.join(", "))),
            ));
            continue;
        };
        let multicore = fiber.multicore.is_some() && fiber.core.is_none();
        let core_index = match (&entry.core, multicore) {
            (None, false) => all
                .iter()
                .position(|c| c.fiber == fiber.id && c.core.is_none()),
            (Some(core), true) => all
                .iter()
                .position(|c| c.fiber == fiber.id && c.core == Some(core.as_str())),
            (Some(_), false) => {
                errors.push(Diagnostic::error(
                    format!("{path}.core"),
                    format!(
                        "fiber `{}` is a single-core fiber; it has no cores to name",
                        fiber.id
                    ),
                    Some("remove `core`"),
                ));
                continue;
            }
            (None, true) => {
                errors.push(Diagnostic::error(
                    format!("{path}.core"),
                    format!(
                        "fiber `{}` is a multicore fiber; each of its cores needs its own entry with `core`",
                        fiber.id
                    ),
                    None,
                ));
                continue;
            }
        };
        let Some(k) = core_index else {
            let names: Vec<&str> = all
                .iter()
                .filter(|c| c.fiber == fiber.id)
                .filter_map(|c| c.core)
                .collect();
            errors.push(Diagnostic::error(
                format!("{path}.core"),
                format!(
                    "fiber `{}` has no core `{}`",
                    fiber.id,
                    entry.core.as_deref().unwrap_or("")
                ),
                Some(&format!("its cores are {}", names.join(", "))),
            ));
            continue;
        };
        if let Some(first) = assigned[k] {
            errors.push(Diagnostic::error(
                path.clone(),
                format!(
                    "`{}` already has a channel (acquisition.channels[{first}])",
                    all[k].id
                ),
                Some("give each fiber (each core of a multicore fiber) one entry"),
            ));
            continue;
        }
        assigned[k] = Some(i);
        if entry.channel == 0 || entry.channel > MAX_CHANNEL {
            errors.push(Diagnostic::error(
                format!("{path}.channel"),
                format!("channel {} is outside 1 to {MAX_CHANNEL}", entry.channel),
                Some("channels are numbered from 1, as on the instrument's front panel"),
            ));
            continue;
        }
        let core = &all[k];
        let mut sorted = core.gratings.clone();
        sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
        let defaults = default_windows(&sorted, shift);
        let mut windows: Vec<GratingWindow> = sorted
            .iter()
            .zip(&defaults)
            .map(|(&(g, l0), &(low, high))| GratingWindow {
                column: format!("{}.{g}", core.id),
                grating: g.to_owned(),
                reference_nm: l0,
                low_nm: low,
                high_nm: high,
                explicit: false,
            })
            .collect();
        let mut explicit_ok = true;
        for (w, given) in entry.windows.iter().enumerate() {
            let wpath = format!("{path}.windows[{w}]");
            let Some(slot) = windows.iter_mut().find(|x| x.grating == given.grating) else {
                let names: Vec<&str> = sorted.iter().map(|g| g.0).collect();
                errors.push(Diagnostic::error(
                    format!("{wpath}.grating"),
                    format!("`{}` has no grating `{}`", core.id, given.grating),
                    Some(&format!("its gratings are {}", names.join(", "))),
                ));
                explicit_ok = false;
                continue;
            };
            if slot.explicit {
                errors.push(Diagnostic::error(
                    format!("{wpath}.grating"),
                    format!("grating `{}` has two windows", given.grating),
                    None,
                ));
                explicit_ok = false;
                continue;
            }
            if !(finite(given.low_nm) && finite(given.high_nm) && given.low_nm < given.high_nm) {
                errors.push(Diagnostic::error(
                    wpath,
                    format!(
                        "the window [{}, {}) nm is empty or not finite",
                        given.low_nm, given.high_nm
                    ),
                    Some("low_nm must be below high_nm"),
                ));
                explicit_ok = false;
                continue;
            }
            if !(given.low_nm < slot.reference_nm && slot.reference_nm < given.high_nm) {
                errors.push(Diagnostic::error(
                    wpath,
                    format!(
                        "the window [{}, {}) nm does not contain grating `{}`'s reference wavelength {} nm",
                        given.low_nm, given.high_nm, given.grating, slot.reference_nm
                    ),
                    Some("a window must hold its grating's peak at rest"),
                ));
                explicit_ok = false;
                continue;
            }
            slot.low_nm = given.low_nm;
            slot.high_nm = given.high_nm;
            slot.explicit = true;
        }
        if !explicit_ok {
            continue;
        }
        if let Some(w) = narrow_default(&windows, shift, d.optics.strain_limit_percent) {
            warnings.push(w.at(&path, &core.id));
        }
        windows.sort_by(|a, b| a.low_nm.total_cmp(&b.low_nm));
        for pair in windows.windows(2) {
            if pair[1].low_nm < pair[0].high_nm {
                errors.push(Diagnostic::error(
                    format!("{path}.windows"),
                    format!(
                        "the windows of `{}` [{}, {}) nm and `{}` [{}, {}) nm overlap",
                        pair[0].column,
                        pair[0].low_nm,
                        pair[0].high_nm,
                        pair[1].column,
                        pair[1].low_nm,
                        pair[1].high_nm
                    ),
                    Some("a peak must belong to one grating only; narrow one of the windows"),
                ));
            }
        }
        for w in windows {
            placed.push((entry.channel, path.clone(), w));
        }
    }
    for (k, core) in all.iter().enumerate() {
        if assigned[k].is_none() && !core.gratings.is_empty() {
            errors.push(Diagnostic::error(
                "acquisition.channels",
                format!("`{}` has no channel", core.id),
                Some(&match core.core {
                    Some(c) => format!("add `{{ fiber: {}, core: {c}, channel: N }}`", core.fiber),
                    None => format!("add `{{ fiber: {}, channel: N }}`", core.fiber),
                }),
            ));
        }
    }
    // Two fibers on one channel: their windows must not collide.
    let mut channels: Vec<ChannelWindows> = Vec::new();
    placed.sort_by(|a, b| a.0.cmp(&b.0).then(a.2.low_nm.total_cmp(&b.2.low_nm)));
    for (channel, path, w) in &placed {
        if let Some(last) = channels.last_mut().filter(|c| c.channel == *channel) {
            if let Some(prev) = last.windows.last()
                && w.low_nm < prev.high_nm
                && fiber_of(&prev.column, &prev.grating) != fiber_of(&w.column, &w.grating)
            {
                errors.push(Diagnostic::error(
                    path.clone(),
                    format!(
                        "channel {channel}: the window of `{}` [{}, {}) nm collides with that of `{}` [{}, {}) nm",
                        w.column, w.low_nm, w.high_nm, prev.column, prev.low_nm, prev.high_nm
                    ),
                    Some("fibers sharing a channel need disjoint windows: give explicit windows, or use another channel"),
                ));
            }
            last.windows.push(w.clone());
        } else {
            channels.push(ChannelWindows {
                channel: *channel,
                windows: vec![w.clone()],
            });
        }
    }
    if errors.is_empty() {
        Ok((Some(PeakMap { channels }), warnings))
    } else {
        Err(errors)
    }
}

/// A core whose default windows admit less strain than the limit.
struct Narrow {
    /// The least admitted strain, %, and the grating it belongs to.
    admitted_percent: f64,
    grating: String,
    limit_percent: f64,
    /// The strain limit's shift at that grating, nm.
    shift_nm: f64,
}

impl Narrow {
    fn at(&self, path: &str, core: &str) -> Diagnostic {
        Diagnostic::warning(
            path,
            format!(
                "the default peak windows of `{core}` admit a strain of only {:.2} % (grating `{}`: its window reaches the midpoint to its neighbour), below the strain limit {} % (a shift of ±{:.1} nm): a larger bend moves a peak out of its window and its frames are rejected",
                self.admitted_percent, self.grating, self.limit_percent, self.shift_nm
            ),
            Some(&format!(
                "to read every shape within the strain limit, space this fiber's reference wavelengths at least {:.1} nm apart (twice the shift); or give explicit windows for the smaller range",
                2.0 * self.shift_nm
            )),
        )
    }
}

/// The narrowest default window of a core, if it admits less than the strain limit.
fn narrow_default(windows: &[GratingWindow], shift: f64, limit_percent: f64) -> Option<Narrow> {
    if !(shift.is_finite() && shift > 0.0) {
        return None;
    }
    windows
        .iter()
        .filter(|w| !w.explicit)
        .map(|w| {
            let reach = (w.reference_nm - w.low_nm).min(w.high_nm - w.reference_nm);
            (w, reach / (w.reference_nm * shift) * limit_percent)
        })
        .filter(|(_, admitted)| *admitted < limit_percent * (1.0 - 1e-9))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(w, admitted)| Narrow {
            admitted_percent: admitted,
            grating: w.grating.clone(),
            limit_percent,
            shift_nm: w.reference_nm * shift,
        })
}

fn fiber_of<'a>(column: &'a str, grating: &str) -> &'a str {
    column
        .strip_suffix(grating)
        .and_then(|c| c.strip_suffix('.'))
        .unwrap_or(column)
}
