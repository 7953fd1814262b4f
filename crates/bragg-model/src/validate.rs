//! From a description to a validated [`Sensor`]: every problem found in one pass.
//!
//! Each check records a [`Diagnostic`] with the field path and carries on, so a user sees
//! all the problems of a file at once. Derived checks (node matrices, strain limits) run
//! for every part whose inputs were valid, even when other parts were not.

use std::collections::HashMap;

use bragg_desc as desc;
use bragg_desc::{Diagnostic, Diagnostics};

use crate::limits::{MAX_COLUMNS, MAX_NODES, Samples};
use crate::math::{
    GEOMETRY_TOLERANCE_MM, ILL_CONDITIONED, ILL_CONDITIONED_SCALED, N_PER_MM2_PER_GPA, Vec2,
};
use crate::node_matrix::{
    CoreRow, analyse, node_matrix_rows, reference_core_solve, reference_grating_solve,
    twist_coefficient,
};
use crate::section::{self, ElementRole, SectionElement};
use crate::sensor::*;

mod mechanics;

/// A validated sensor with the warnings found on the way.
#[derive(Debug, Clone)]
pub struct Validated {
    /// The model.
    pub sensor: Sensor,
    /// Warnings (never errors).
    pub warnings: Vec<Diagnostic>,
}

/// Validate a description. On failure the list holds every error and warning found.
pub fn validate(d: &desc::SensorDescription) -> Result<Validated, Vec<Diagnostic>> {
    let mut v = Validator::default();
    let sensor = v.run(d);
    // The `acquisition` section (channels and peak windows), checked on its own.
    let acquisition = match crate::acquisition::peak_map_with_warnings(d) {
        Ok((map, warnings)) => {
            v.diagnostics.extend(warnings);
            map
        }
        Err(problems) => {
            v.diagnostics.extend(problems);
            None
        }
    };
    match sensor {
        Some(mut sensor) if !v.has_errors() => {
            sensor.acquisition = acquisition;
            Ok(Validated {
                sensor,
                warnings: v.diagnostics,
            })
        }
        None if !v.has_errors() => {
            // Every refusal of the validator is an error recorded; this keeps one that
            // was not from passing as a refusal with nothing to say.
            v.error(
                "",
                "the description could not be compiled into a sensor".to_owned(),
                "this is a bug of Bragg's validator: please report the description",
            );
            v.diagnostics.sort_by_key(|d| std::cmp::Reverse(d.severity));
            Err(v.diagnostics)
        }
        _ => {
            // Errors first, then warnings, each in the order found.
            v.diagnostics.sort_by_key(|d| std::cmp::Reverse(d.severity));
            Err(v.diagnostics)
        }
    }
}

/// Parse and validate the bytes of a YAML description.
///
/// On failure [`Diagnostics`] holds every problem found, each placed at its line and
/// column (the validator's field paths are looked up in the parsed file's source map);
/// the warnings of a valid sensor are placed the same way.
pub fn load(bytes: &[u8]) -> Result<Validated, Diagnostics> {
    let parsed = desc::parse_located(bytes)?;
    match validate(&parsed.description) {
        Ok(mut validated) => {
            parsed.source.locate_all(&mut validated.warnings);
            Ok(validated)
        }
        Err(mut diagnostics) => {
            parsed.source.locate_all(&mut diagnostics);
            Err(Diagnostics::new(
                diagnostics,
                Some(parsed.source.text().clone()),
            ))
        }
    }
}

/// What a node is built from, checked and in engine units (see [`Validator::node`]);
/// `None` for an input that was not valid (its error is already recorded).
pub(crate) struct NodeInput<'a> {
    /// Node id.
    pub(crate) id: &'a str,
    /// Arc position, mm.
    pub(crate) arc_position_mm: f64,
    /// Whether the arc position was valid.
    pub(crate) arc_ok: bool,
    /// The rows: (fiber index, λ₀ nm, grating length mm), in fiber order.
    pub(crate) rows: &'a [(usize, f64, f64)],
    /// The rows' lever arms and their form.
    pub(crate) arms: Option<(Vec<Vec2>, LeverArmForm)>,
    /// Friction gains.
    pub(crate) friction: Option<FrictionGains>,
    /// Twist offset φ_t, rad.
    pub(crate) twist_offset_rad: Option<f64>,
}

/// The parts of a sensor that a node's system depends on (`None`: not valid).
#[derive(Clone, Copy)]
pub(crate) struct NodeContext<'a> {
    pub(crate) fibers: &'a [Option<Fiber>],
    pub(crate) reference_gratings: Option<&'a [ReferenceGrating]>,
    pub(crate) optics: Option<&'a Optics>,
    pub(crate) centroid: Option<Vec2>,
    pub(crate) manipulator: Option<&'a Manipulator>,
    pub(crate) reconstruction: Option<&'a Reconstruction>,
}

#[derive(Default)]
pub(crate) struct Validator {
    pub(crate) diagnostics: Vec<Diagnostic>,
}

use crate::math::is_positive as positive;

impl Validator {
    pub(crate) fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }

    pub(crate) fn error(
        &mut self,
        path: impl Into<String>,
        message: impl Into<String>,
        hint: &str,
    ) {
        let hint = (!hint.is_empty()).then_some(hint);
        self.diagnostics
            .push(Diagnostic::error(path, message, hint));
    }

    fn warn(&mut self, path: impl Into<String>, message: impl Into<String>, hint: &str) {
        let hint = (!hint.is_empty()).then_some(hint);
        self.diagnostics
            .push(Diagnostic::warning(path, message, hint));
    }

    /// Require a finite positive value; returns it if valid.
    pub(crate) fn positive(&mut self, path: &str, what: &str, x: f64) -> Option<f64> {
        if positive(x) {
            Some(x)
        } else {
            self.error(
                path,
                format!("{what} must be a finite number greater than zero, got {x}"),
                "",
            );
            None
        }
    }

    pub(crate) fn finite(&mut self, path: &str, what: &str, x: f64) -> Option<f64> {
        if x.is_finite() {
            Some(x)
        } else {
            self.error(path, format!("{what} must be a finite number, got {x}"), "");
            None
        }
    }

    /// Index ids, reporting empty and duplicate ones.
    fn index_ids<'a>(
        &mut self,
        section: &str,
        ids: impl Iterator<Item = &'a str>,
    ) -> HashMap<&'a str, usize> {
        let mut map = HashMap::new();
        for (i, id) in ids.enumerate() {
            let path = format!("{section}[{i}].id");
            if id.trim().is_empty() {
                self.error(path, "id must not be empty", "");
            } else if let Some(&first) = map.get(id) {
                self.error(
                    path,
                    format!("duplicate id `{id}` (first used at {section}[{first}])"),
                    "ids must be unique within their list",
                );
            } else {
                map.insert(id, i);
            }
        }
        map
    }

    fn run(&mut self, d: &desc::SensorDescription) -> Option<Sensor> {
        if d.name.trim().is_empty() {
            self.error("name", "name must not be empty", "");
        }
        let sensor_length = self.positive("sensor_length_mm", "sensor length", d.sensor_length_mm);
        let optics = self.optics(&d.optics);
        let section = self.section(&d.cross_section);
        let manipulator = self.manipulator(&d.manipulator);
        let reconstruction = self.reconstruction(&d.reconstruction);
        let mechanics = self.mechanics(
            d,
            manipulator.as_ref(),
            section.as_ref().map(|s| &s.properties),
            reconstruction.as_ref(),
        );
        // The resource limits, before anything per node or per column is built.
        if d.nodes.len() > MAX_NODES {
            self.error(
                "nodes",
                format!("{} nodes: at most {MAX_NODES} are allowed", d.nodes.len()),
                "a description is one sensing unit; split a longer array into several sensors",
            );
            return None;
        }
        let flat = flatten(d);
        let columns: usize = flat
            .iter()
            .map(|f| f.gratings.len() + f.reference_gratings.len())
            .sum();
        if columns > MAX_COLUMNS {
            self.error(
                "fibers",
                format!("{columns} gratings: at most {MAX_COLUMNS} frame columns are allowed"),
                "a description is one sensing unit; split a longer array into several sensors",
            );
            return None;
        }
        let node_ids = self.index_ids("nodes", d.nodes.iter().map(|n| n.id.as_str()));
        let fibers = self.fibers(d, &flat, &node_ids, optics.as_ref());
        self.grating_layout(d, &flat);
        let reference_gratings = self.reference_gratings(d, &flat, &fibers, optics.as_ref());
        let nodes = self.nodes(
            d,
            &flat,
            &fibers,
            reference_gratings.as_deref(),
            optics.as_ref(),
            section.as_ref(),
            sensor_length,
            manipulator.as_ref(),
            reconstruction.as_ref(),
        );
        if d.fibers.is_empty() {
            self.error(
                "fibers",
                "no fibers",
                "a sensor needs at least two cores to measure curvature and direction",
            );
        }
        if d.nodes.is_empty() {
            self.error("nodes", "no nodes", "add at least one active area");
        }
        Some(Sensor {
            name: d.name.clone(),
            description: d.description.clone(),
            provenance: d.provenance.clone(),
            sensor_length_mm: sensor_length?,
            optics: optics?,
            section: section?,
            fibers: fibers.into_iter().collect::<Option<Vec<_>>>()?,
            nodes: nodes?,
            manipulator: manipulator?,
            reconstruction: reconstruction?,
            reference_gratings: reference_gratings?,
            acquisition: None,
            mechanics: mechanics?,
        })
    }

    fn optics(&mut self, o: &desc::Optics) -> Option<Optics> {
        let k = match o.strain_response {
            desc::StrainResponse::StrainCoefficient { strain_coefficient } => self.positive(
                "optics.strain_response.strain_coefficient",
                "the strain coefficient K_ε",
                strain_coefficient,
            ),
            desc::StrainResponse::PhotoElastic {
                photo_elastic_coefficient: p,
            } => {
                if p.is_finite() && (0.0..1.0).contains(&p) {
                    Some(1.0 - p)
                } else {
                    self.error(
                        "optics.strain_response.photo_elastic_coefficient",
                        format!("the photo-elastic coefficient p_ε must lie in [0, 1), got {p}"),
                        "K_ε = 1 − p_ε must be positive; silica has p_ε ≈ 0.22",
                    );
                    None
                }
            }
        };
        let kt = self.finite(
            "optics.temperature_coefficient_per_k",
            "the temperature coefficient K_T",
            o.temperature_coefficient_per_k,
        );
        let limit = o.strain_limit_percent;
        let limit = if positive(limit) && limit <= 100.0 {
            Some(limit / 100.0)
        } else {
            self.error(
                "optics.strain_limit_percent",
                format!("the strain limit must lie in (0, 100] percent, got {limit}"),
                "silica fibers are usually rated at 1 to 2 %; the default is 1.5",
            );
            None
        };
        let temperature = match o.temperature_compensation {
            desc::TemperatureCompensation::None => TemperatureModel::None,
            desc::TemperatureCompensation::CommonMode => TemperatureModel::CommonMode,
            desc::TemperatureCompensation::ReferenceCore => TemperatureModel::ReferenceCore,
            desc::TemperatureCompensation::ReferenceGrating => TemperatureModel::ReferenceGrating,
        };
        Some(Optics {
            strain_coefficient: k?,
            temperature_coefficient_per_k: kt?,
            temperature,
            strain_limit: limit?,
        })
    }

    fn section(&mut self, cs: &desc::CrossSection) -> Option<Section> {
        if cs.elements.is_empty() {
            self.error(
                "cross_section.elements",
                "no elements",
                "describe the section as circles: the tube or rod, its lumens and the fibers",
            );
            return None;
        }
        let ids = self.index_ids(
            "cross_section.elements",
            cs.elements.iter().map(desc::Element::id),
        );
        let mut ok = true;
        let mut elements = Vec::with_capacity(cs.elements.len());
        for (i, e) in cs.elements.iter().enumerate() {
            let base = format!("cross_section.elements[{i}]");
            let (role, id, diameter, center, modulus, host) = match e {
                desc::Element::Solid {
                    id,
                    diameter_mm,
                    center,
                    youngs_modulus_gpa,
                    host,
                } => (
                    ElementRole::Solid,
                    id,
                    *diameter_mm,
                    *center,
                    Some(*youngs_modulus_gpa),
                    host.as_deref(),
                ),
                desc::Element::Multicore {
                    id,
                    diameter_mm,
                    center,
                    youngs_modulus_gpa,
                    host,
                    cores,
                } => {
                    ok &= self.multicore_cores(&base, id, *diameter_mm, cores);
                    (
                        ElementRole::Core,
                        id,
                        *diameter_mm,
                        *center,
                        Some(*youngs_modulus_gpa),
                        host.as_deref(),
                    )
                }
                desc::Element::Core {
                    id,
                    diameter_mm,
                    center,
                    youngs_modulus_gpa,
                    host,
                } => (
                    ElementRole::Core,
                    id,
                    *diameter_mm,
                    *center,
                    Some(*youngs_modulus_gpa),
                    host.as_deref(),
                ),
                desc::Element::Hole {
                    id,
                    diameter_mm,
                    center,
                    host,
                } => (
                    ElementRole::Hole,
                    id,
                    *diameter_mm,
                    *center,
                    None,
                    Some(host.as_str()),
                ),
            };
            ok &= self
                .positive(&format!("{base}.diameter_mm"), "the diameter", diameter)
                .is_some();
            ok &= self
                .finite(&format!("{base}.center.x_mm"), "x", center.x_mm)
                .is_some();
            ok &= self
                .finite(&format!("{base}.center.z_mm"), "z", center.z_mm)
                .is_some();
            let modulus = match modulus {
                Some(m) => {
                    let m =
                        self.positive(&format!("{base}.youngs_modulus_gpa"), "Young's modulus", m);
                    ok &= m.is_some();
                    m.unwrap_or(0.0) * N_PER_MM2_PER_GPA
                }
                None => 0.0, // a hole takes its host's modulus below
            };
            let host_index = match host {
                None => None,
                Some(h) => match ids.get(h) {
                    Some(&j) if j == i => {
                        self.error(
                            format!("{base}.host"),
                            format!("element `{id}` names itself as its host"),
                            "",
                        );
                        ok = false;
                        None
                    }
                    Some(&j) => Some(j),
                    None => {
                        self.error(
                            format!("{base}.host"),
                            format!("host `{h}` is not an element of the cross-section"),
                            &format!("defined elements: {}", sorted_names(&ids)),
                        );
                        ok = false;
                        None
                    }
                },
            };
            elements.push(SectionElement {
                id: id.clone(),
                role,
                center: Vec2::new(center.x_mm, center.z_mm),
                diameter_mm: diameter,
                modulus_n_per_mm2: modulus,
                host: host_index,
            });
        }
        // Host chains must end (no cycles); a hole's host must be material.
        for i in 0..elements.len() {
            let mut seen = vec![false; elements.len()];
            let mut at = i;
            while let Some(h) = elements[at].host {
                if seen[h] {
                    self.error(
                        format!("cross_section.elements[{i}].host"),
                        format!("the host chain of `{}` loops", elements[i].id),
                        "every element must sit, through its hosts, in an element that has no host",
                    );
                    ok = false;
                    break;
                }
                seen[h] = true;
                at = h;
            }
        }
        if !ok {
            return None;
        }
        for i in 0..elements.len() {
            let e = &elements[i];
            let base = format!("cross_section.elements[{i}]");
            if let Some(h) = e.host {
                let host = &elements[h];
                if e.role == ElementRole::Hole {
                    if host.role == ElementRole::Hole {
                        self.error(
                            format!("{base}.host"),
                            format!(
                                "hole `{}` is cut from `{}`, which is itself a hole",
                                e.id, host.id
                            ),
                            "a hole removes material: its host must be a solid or a core",
                        );
                        ok = false;
                    } else {
                        elements[i].modulus_n_per_mm2 = host.modulus_n_per_mm2;
                    }
                } else if host.role != ElementRole::Hole {
                    // A solid inside a solid would count its area twice.
                    self.error(
                        format!("{base}.host"),
                        format!("`{}` sits inside the material of `{}`", e.id, host.id),
                        "put it in a hole of that element (a lumen) so the material is not counted twice",
                    );
                    ok = false;
                }
                let (e, host) = (&elements[i], &elements[h]);
                if !section::contains(host.center, host.diameter_mm, e.center, e.diameter_mm) {
                    let reach = (e.center - host.center).norm() + e.diameter_mm / 2.0;
                    self.error(
                        base.clone(),
                        format!(
                            "`{}` (Ø{} mm at ({}, {})) is not inside its host `{}` (Ø{} mm at ({}, {})): it reaches {:.6} mm from the host centre, the host's radius is {} mm",
                            e.id, e.diameter_mm, e.center.x, e.center.y, host.id, host.diameter_mm, host.center.x, host.center.y, reach, host.diameter_mm / 2.0
                        ),
                        "check the centre and that diameters, not radii, are given",
                    );
                    ok = false;
                }
            }
        }
        // Siblings (elements with the same host) must not overlap.
        for i in 0..elements.len() {
            for j in i + 1..elements.len() {
                let (a, b) = (&elements[i], &elements[j]);
                if a.host != b.host
                    || !section::overlap(a.center, a.diameter_mm, b.center, b.diameter_mm)
                {
                    continue;
                }
                let spacing = (a.center - b.center).norm();
                let needed = (a.diameter_mm + b.diameter_mm) / 2.0;
                let on_pitch_circle = a.role == ElementRole::Hole
                    && b.role == ElementRole::Hole
                    && a.host.is_some_and(|h| {
                        // Both on one circle about the host centre, and apart once that
                        // circle's radius is doubled: the radius-for-diameter slip of D1.
                        let c = elements[h].center;
                        let (ra, rb) = ((a.center - c).norm(), (b.center - c).norm());
                        (ra - rb).abs() <= GEOMETRY_TOLERANCE_MM.max(1e-6 * ra)
                            && ra > 0.0
                            && 2.0 * spacing >= needed
                    });
                let hint = if on_pitch_circle {
                    "lumens placed on a pitch circle? Its radius, not its diameter, sets the centres: the paper's '100 µm diameter' lumen circle only works as a 100 µm radius (deviation D1)"
                } else if a.role == ElementRole::Hole && b.role == ElementRole::Hole {
                    "holes cut from one host must not overlap: check their centres, and that diameters, not radii, are given"
                } else {
                    "elements sharing a host must not overlap, or their material is counted twice"
                };
                self.error(
                    format!("cross_section.elements[{j}]"),
                    format!(
                        "`{}` (Ø{} mm) overlaps `{}` (Ø{} mm): centres {:.6} mm apart, at least {:.6} mm needed",
                        b.id, b.diameter_mm, a.id, a.diameter_mm, spacing, needed
                    ),
                    hint,
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        match section::properties(&elements) {
            Some(properties) => Some(Section {
                elements,
                properties,
            }),
            None => {
                self.error(
                    "cross_section.elements",
                    "the section has no material: its net axial stiffness Σ E·A is not positive",
                    "holes remove their host's material; is every hole's host a solid?",
                );
                None
            }
        }
    }

    /// The cores of a multicore element: unique ids, valid positions inside the cladding.
    fn multicore_cores(
        &mut self,
        base: &str,
        id: &str,
        diameter: f64,
        cores: &[desc::MulticoreCore],
    ) -> bool {
        let mut ok = true;
        if cores.is_empty() {
            self.error(
                format!("{base}.cores"),
                format!("multicore fiber `{id}` has no cores"),
                "list its cores by `kind: polar` (radius_mm, angle_deg) or `kind: cartesian` (x_mm, z_mm)",
            );
            return false;
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (k, core) in cores.iter().enumerate() {
            let path = format!("{base}.cores[{k}]");
            if core.id().trim().is_empty() {
                self.error(format!("{path}.id"), "id must not be empty", "");
                ok = false;
            } else if let Some(&first) = seen.get(core.id()) {
                self.error(
                    format!("{path}.id"),
                    format!(
                        "duplicate core id `{}` (first used at cores[{first}])",
                        core.id()
                    ),
                    "core ids must be unique within their fiber",
                );
                ok = false;
            } else {
                seen.insert(core.id(), k);
            }
            match core_offset(core) {
                None => {
                    let field = match core {
                        desc::MulticoreCore::Polar { .. } => "radius_mm",
                        desc::MulticoreCore::Cartesian { .. } => "x_mm",
                    };
                    self.error(
                        format!("{path}.{field}"),
                        "the core position must be finite, with a radius ≥ 0",
                        "",
                    );
                    ok = false;
                }
                Some(o) if positive(diameter) && o.norm() >= diameter / 2.0 => {
                    self.error(
                        path,
                        format!(
                            "core `{}` at {:.6} mm from the centre of `{id}` is not inside its Ø{diameter} mm cladding",
                            core.id(),
                            o.norm()
                        ),
                        "core positions are measured from the fiber centre; check radius versus diameter",
                    );
                    ok = false;
                }
                Some(o) => {
                    if let Some(h) = core.helix() {
                        if !positive(h.pitch_mm) {
                            self.error(
                                format!("{path}.helix.pitch_mm"),
                                format!("the helix pitch must be a finite number greater than zero, got {}", h.pitch_mm),
                                "the length of one full turn of the core about the fiber axis",
                            );
                            ok = false;
                        }
                        if !h.phase_deg.is_finite() {
                            self.error(
                                format!("{path}.helix.phase_deg"),
                                "the helix phase must be a finite number",
                                "",
                            );
                            ok = false;
                        }
                        if o.norm() == 0.0 {
                            self.error(
                                format!("{path}.helix"),
                                format!("core `{}` sits on the fiber axis: it cannot be wound helically", core.id()),
                                "only outer cores wind about the axis; remove `helix` from the central core",
                            );
                            ok = false;
                        }
                    }
                }
            }
        }
        ok
    }

    fn fibers(
        &mut self,
        d: &desc::SensorDescription,
        flat: &[Flat<'_>],
        node_ids: &HashMap<&str, usize>,
        optics: Option<&Optics>,
    ) -> Vec<Option<Fiber>> {
        self.index_ids("fibers", d.fibers.iter().map(|f| f.id.as_str()));
        let element_ids: HashMap<&str, usize> = d
            .cross_section
            .elements
            .iter()
            .enumerate()
            .map(|(i, e)| (e.id(), i))
            .collect();
        let mut element_users: HashMap<usize, usize> = HashMap::new();
        // Per description fiber: the element index and the centre (and helix) of each of
        // its cores.
        type Placed = (Vec2, Option<CoreHelix>);
        let mut placed: Vec<Option<(usize, Vec<Option<Placed>>)>> =
            Vec::with_capacity(d.fibers.len());
        for (i, f) in d.fibers.iter().enumerate() {
            let base = format!("fibers[{i}]");
            let (name, field, want_multi) = match (&f.core, &f.multicore) {
                (Some(c), None) => (c.as_str(), "core", false),
                (None, Some(m)) => (m.as_str(), "multicore", true),
                (Some(_), Some(_)) => {
                    self.error(
                        base.clone(),
                        format!("fiber `{}` names both a `core` and a `multicore` element", f.id),
                        "a single-core fiber names its `core`; a multicore fiber its `multicore` element and lists its `cores`",
                    );
                    placed.push(None);
                    continue;
                }
                (None, None) => {
                    self.error(
                        base.clone(),
                        format!("fiber `{}` names no element: `core` or `multicore` is needed", f.id),
                        "a single-core fiber names its `core` element; a multicore fiber its `multicore` element",
                    );
                    placed.push(None);
                    continue;
                }
            };
            if want_multi && !f.gratings.is_empty() {
                self.error(
                    format!("{base}.gratings"),
                    format!("multicore fiber `{}` lists gratings outside its cores", f.id),
                    "put each grating under the core it is written in: `cores: [{ core: …, gratings: […] }]`",
                );
            }
            if !want_multi && !f.cores.is_empty() {
                self.error(
                    format!("{base}.cores"),
                    format!("single-core fiber `{}` lists cores", f.id),
                    "name a `multicore` element instead of a `core` to give a fiber several cores",
                );
            }
            if want_multi && f.cores.is_empty() {
                self.error(
                    format!("{base}.cores"),
                    format!("multicore fiber `{}` lists no cores", f.id),
                    "list the cores that carry gratings",
                );
            }
            let Some(&e) = element_ids.get(name) else {
                self.error(
                    format!("{base}.{field}"),
                    format!("{field} `{name}` is not an element of the cross-section"),
                    &format!("defined elements: {}", sorted_names(&element_ids)),
                );
                placed.push(None);
                continue;
            };
            if let Some(&other) = element_users.get(&e) {
                self.error(
                    format!("{base}.{field}"),
                    format!("element `{name}` is already used by fibers[{other}]"),
                    "each fiber has its own core or multicore element",
                );
                placed.push(None);
                continue;
            }
            element_users.insert(e, i);
            match (&d.cross_section.elements[e], want_multi) {
                (desc::Element::Core { center, .. }, false) => {
                    placed.push(Some((
                        e,
                        vec![Some((Vec2::new(center.x_mm, center.z_mm), None))],
                    )));
                }
                (desc::Element::Multicore { center, cores, .. }, true) => {
                    let c = Vec2::new(center.x_mm, center.z_mm);
                    let ids: HashMap<&str, &desc::MulticoreCore> =
                        cores.iter().map(|k| (k.id(), k)).collect();
                    let mut seen: HashMap<&str, usize> = HashMap::new();
                    let centres = f
                        .cores
                        .iter()
                        .enumerate()
                        .map(|(k, fc)| {
                            let path = format!("{base}.cores[{k}].core");
                            if let Some(&first) = seen.get(fc.core.as_str()) {
                                self.error(
                                    path,
                                    format!(
                                        "core `{}` is listed twice (also cores[{first}])",
                                        fc.core
                                    ),
                                    "list each core once, with all its gratings",
                                );
                                return None;
                            }
                            seen.insert(fc.core.as_str(), k);
                            match ids.get(fc.core.as_str()) {
                                None => {
                                    let names: Vec<String> =
                                        cores.iter().map(|k| format!("`{}`", k.id())).collect();
                                    self.error(
                                        path,
                                        format!("core `{}` is not a core of `{name}`", fc.core),
                                        &format!("its cores: {}", names.join(", ")),
                                    );
                                    None
                                }
                                Some(core) => core_offset(core).map(|o| {
                                    let helix = core.helix().and_then(|h| {
                                        let r = o.norm();
                                        (positive(h.pitch_mm) && r > 0.0 && h.phase_deg.is_finite())
                                            .then(|| {
                                                let sense = match h.handedness {
                                                    desc::Handedness::Right => 1.0,
                                                    desc::Handedness::Left => -1.0,
                                                };
                                                CoreHelix {
                                                    axis: c,
                                                    radius_mm: r,
                                                    angle_at_tip_rad: o.y.atan2(o.x)
                                                        + h.phase_deg.to_radians(),
                                                    rate_rad_per_mm: sense * std::f64::consts::TAU
                                                        / h.pitch_mm,
                                                }
                                            })
                                    });
                                    let start = helix.map_or(c + o, |h| h.position(0.0));
                                    (start, helix)
                                }),
                            }
                        })
                        .collect();
                    placed.push(Some((e, centres)));
                }
                (other, _) => {
                    let kind = match other {
                        desc::Element::Solid { .. } => "solid",
                        desc::Element::Hole { .. } => "hole",
                        desc::Element::Core { .. } => "core",
                        desc::Element::Multicore { .. } => "multicore",
                    };
                    let hint = if want_multi {
                        "give the fiber's element `kind: multicore`, or name it with `core:`"
                    } else {
                        "give the fiber's element `kind: core`, or name a multicore element with `multicore:`"
                    };
                    self.error(
                        format!("{base}.{field}"),
                        format!("element `{name}` is a {kind}, not a {field}"),
                        hint,
                    );
                    placed.push(None);
                }
            }
        }
        let mut out = Vec::with_capacity(flat.len());
        for fl in flat {
            let mut seen: HashMap<&str, usize> = HashMap::new();
            for (g, grating) in fl.gratings.iter().enumerate() {
                let gpath = format!("{}.gratings[{g}]", fl.path);
                if !node_ids.contains_key(grating.node.as_str()) {
                    self.error(
                        format!("{gpath}.node"),
                        format!("node `{}` is not defined", grating.node),
                        &format!("defined nodes: {}", sorted_names(node_ids)),
                    );
                } else if let Some(&first) = seen.get(grating.node.as_str()) {
                    self.error(
                        format!("{gpath}.node"),
                        format!(
                            "fiber `{}` has two gratings at node `{}` (also gratings[{first}])",
                            fl.id, grating.node
                        ),
                        "a core carries at most one grating per node",
                    );
                } else {
                    seen.insert(grating.node.as_str(), g);
                }
                self.positive(
                    &format!("{gpath}.reference_wavelength_nm"),
                    "the reference wavelength",
                    grating.reference_wavelength_nm,
                );
                self.positive(
                    &format!("{gpath}.length_mm"),
                    "the grating length",
                    grating.length_mm,
                );
            }
            let k_eps = match fl.optics.strain_coefficient {
                Some(k) => self.positive(
                    &format!("{}.optics.strain_coefficient", fl.optics_path),
                    "the strain coefficient K_ε",
                    k,
                ),
                None => optics.map(|o| o.strain_coefficient),
            };
            let k_t = match fl.optics.temperature_coefficient_per_k {
                Some(k) => self.finite(
                    &format!("{}.optics.temperature_coefficient_per_k", fl.optics_path),
                    "the temperature coefficient K_T",
                    k,
                ),
                None => optics.map(|o| o.temperature_coefficient_per_k),
            };
            let centre = placed
                .get(fl.fiber)
                .and_then(Option::as_ref)
                .and_then(|(e, centres)| centres.get(fl.core).copied().flatten().map(|c| (*e, c)));
            out.push(match (centre, k_eps, k_t) {
                (Some((core_element, (core_center, helix))), Some(k_eps), Some(k_t)) => {
                    Some(Fiber {
                        id: fl.id.clone(),
                        core_element,
                        core_center,
                        strain_coefficient: k_eps,
                        temperature_coefficient_per_k: k_t,
                        temperature_reference: fl.temperature_reference,
                        helix,
                    })
                }
                _ => None,
            });
        }
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn nodes(
        &mut self,
        d: &desc::SensorDescription,
        flat: &[Flat<'_>],
        fibers: &[Option<Fiber>],
        reference_gratings: Option<&[ReferenceGrating]>,
        optics: Option<&Optics>,
        section: Option<&Section>,
        sensor_length: Option<f64>,
        manipulator: Option<&Manipulator>,
        reconstruction: Option<&Reconstruction>,
    ) -> Option<Vec<Node>> {
        let fiber_ids: HashMap<&str, usize> = flat
            .iter()
            .enumerate()
            .map(|(i, f)| (f.id.as_str(), i))
            .collect();
        let centroid = section.map(|s| s.properties.centroid);
        // Per core, its first grating at each node id: O(gratings) once, not per node.
        let by_node: Vec<HashMap<&str, &desc::Grating>> = flat
            .iter()
            .map(|f| {
                let mut map = HashMap::with_capacity(f.gratings.len());
                for g in f.gratings {
                    map.entry(g.node.as_str()).or_insert(g);
                }
                map
            })
            .collect();
        let mut out = Vec::with_capacity(d.nodes.len());
        let mut twist_outcomes: Vec<Result<(), NoTwist>> = Vec::with_capacity(d.nodes.len());
        let mut previous: Option<(usize, f64)> = None;
        let context = NodeContext {
            fibers,
            reference_gratings,
            optics,
            centroid,
            manipulator,
            reconstruction,
        };
        for (j, n) in d.nodes.iter().enumerate() {
            let base = format!("nodes[{j}]");
            // Arc position: inside the sensor and the flexible segment, strictly increasing.
            let s = n.arc_position_mm;
            let s_ok = if !(s.is_finite() && s >= 0.0) {
                self.error(
                    format!("{base}.arc_position_mm"),
                    format!("the arc position must be a finite number ≥ 0, got {s}"),
                    "it is measured from the sensor's distal tip",
                );
                false
            } else {
                true
            };
            if s_ok {
                if let Some(length) = sensor_length
                    && s > length
                {
                    self.error(
                        format!("{base}.arc_position_mm"),
                        format!(
                            "node `{}` at {s} mm lies beyond the sensor's length ({length} mm)",
                            n.id
                        ),
                        "arc positions are measured from the sensor's distal tip",
                    );
                }
                if let Some(m) = manipulator
                    && s > m.flexible_length_mm
                {
                    self.error(format!("{base}.arc_position_mm"), format!("node `{}` at {s} mm lies beyond the manipulator's flexible length ({} mm)", n.id, m.flexible_length_mm), "the reconstruction covers the flexible segment only");
                }
                if let Some((pj, ps)) = previous
                    && s <= ps
                {
                    self.error(
                        format!("{base}.arc_position_mm"),
                        format!(
                            "node `{}` at {s} mm does not come after nodes[{pj}] at {ps} mm",
                            n.id
                        ),
                        "list nodes from the tip with strictly increasing arc positions",
                    );
                }
                previous = Some((j, s));
            }
            // The rows: every fiber with a grating at this node, in fiber order.
            let rows: Vec<(usize, &desc::Grating)> = by_node
                .iter()
                .enumerate()
                .filter_map(|(k, map)| map.get(n.id.as_str()).map(|&g| (k, g)))
                .collect();
            if rows.is_empty() {
                self.error(
                    base.clone(),
                    format!("node `{}` has no gratings", n.id),
                    "add a grating with `node: <this id>` to at least two fibers",
                );
            }
            // Grating extents must lie on the sensor.
            if let (true, Some(length)) = (s_ok, sensor_length) {
                for &(k, g) in &rows {
                    let half = g.length_mm / 2.0;
                    if positive(g.length_mm)
                        && (s - half < -GEOMETRY_TOLERANCE_MM
                            || s + half > length + GEOMETRY_TOLERANCE_MM)
                    {
                        let gi = flat[k]
                            .gratings
                            .iter()
                            .position(|other| std::ptr::eq(other, g))
                            .unwrap_or_default();
                        self.error(format!("{}.gratings[{gi}]", flat[k].path), format!("the grating of fiber `{}` at node `{}` spans {} to {} mm, outside the sensor (0 to {length} mm)", flat[k].id, n.id, s - half, s + half), "");
                    }
                }
            }
            let arms = self.lever_arms(&base, n, &rows, &fiber_ids, fibers, centroid);
            // Compensation.
            let friction = match n.compensation.friction {
                desc::Friction::None => Some(FrictionGains {
                    positive: 1.0,
                    negative: 1.0,
                }),
                desc::Friction::PerSign {
                    positive: p,
                    negative: q,
                } => {
                    let p = self.gain(&format!("{base}.compensation.friction.positive"), p);
                    let q = self.gain(&format!("{base}.compensation.friction.negative"), q);
                    // Not `p?`: that would return from `nodes` and skip the later nodes.
                    p.zip(q)
                        .map(|(positive, negative)| FrictionGains { positive, negative })
                }
            };
            let twist = self.finite(
                &format!("{base}.compensation.twist_offset_deg"),
                "the twist offset",
                n.compensation.twist_offset_deg,
            );
            let inputs: Vec<(usize, f64, f64)> = rows
                .iter()
                .map(|&(k, g)| (k, g.reference_wavelength_nm, g.length_mm))
                .collect();
            let (node, twist_outcome) = self.node(
                &base,
                NodeInput {
                    id: &n.id,
                    arc_position_mm: s,
                    arc_ok: s_ok,
                    rows: &inputs,
                    arms,
                    friction,
                    twist_offset_rad: twist.map(f64::to_radians),
                },
                &context,
            );
            twist_outcomes.extend(twist_outcome);
            out.push(node);
        }
        if reconstruction.is_none_or(|r| r.twist != TwistEstimate::Estimate) {
            self.twist_note(flat, fibers, &twist_outcomes);
        }
        let nodes = out.into_iter().collect::<Option<Vec<_>>>()?;
        if let (Some(m), Some(o)) = (manipulator, optics) {
            self.strain_limit_warnings(&nodes, m, o.strain_limit);
        }
        // Only for a node list that is otherwise sound: out-of-order or misplaced nodes
        // are errors of their own, and their extents would mean nothing.
        if let (Some(m), Some(r), false) = (manipulator, reconstruction, self.has_errors()) {
            self.extrapolation_warnings(
                &nodes,
                m,
                r.extrapolation,
                r.interpolation == Interpolation::Mechanics,
            );
        }
        Some(nodes)
    }

    /// Node `n` (field path `base`) from its checked inputs: its core rows, the checks of
    /// its matrix (bending rank, observability, temperature references, twist), the
    /// solve maps of the compensation, its strain and noise limits. The one place these
    /// rules live: the validator calls it for every node of a description, and the
    /// editors of a [`Sensor`] for the nodes they change. `None` (with the errors
    /// recorded) where the node is not valid; also the node's twist outcome where its
    /// rows could be built.
    pub(crate) fn node(
        &mut self,
        base: &str,
        n: NodeInput<'_>,
        context: &NodeContext<'_>,
    ) -> (Option<Node>, Option<Result<(), NoTwist>>) {
        let NodeContext {
            fibers,
            reference_gratings,
            optics,
            centroid,
            manipulator,
            reconstruction,
        } = *context;
        let rows = n.rows;
        let arms = n.arms;
        let friction = n.friction;
        let mut twist_outcome = None;
        // The node matrix, when its inputs are valid.
        let core_rows: Option<Vec<CoreRow>> = match (&arms, optics) {
            (Some((arms, _)), Some(o)) => rows
                .iter()
                .zip(arms)
                .map(|(&(k, _, _), &arm)| {
                    fibers[k].as_ref().map(|f| CoreRow {
                        lever_arm: arm,
                        strain_coefficient: f.strain_coefficient,
                        temperature_weight: if o.temperature_coefficient_per_k == 0.0 {
                            1.0
                        } else {
                            f.temperature_coefficient_per_k / o.temperature_coefficient_per_k
                        },
                        temperature_only: f.temperature_reference,
                        // A helical core about an axis on the neutral axis: a twist of
                        // the fiber then turns the whole section (see `twist_note`).
                        twist_coefficient: match (f.helix, centroid) {
                            (Some(h), Some(c)) if (h.axis - c).norm() <= GEOMETRY_TOLERANCE_MM => {
                                twist_coefficient(
                                    f.strain_coefficient,
                                    h.radius_mm,
                                    h.rate_rad_per_mm,
                                )
                            }
                            _ => 0.0,
                        },
                    })
                })
                .collect(),
            _ => None,
        };
        if let (Some(cr), Some(o)) = (&core_rows, optics) {
            let references = cr.iter().filter(|r| r.temperature_only).count();
            if references > 0 && o.temperature == TemperatureModel::None {
                self.error(
                        base.to_owned(),
                        format!("node `{}` has {references} temperature-reference core(s) but `temperature_compensation` is `none`", n.id),
                        "use `reference_core` (temperature from the reference cores) or `common_mode`, or drop `temperature_reference`",
                    );
            }
            if references == 0 && o.temperature == TemperatureModel::ReferenceCore {
                self.error(
                        base.to_owned(),
                        format!("node `{}` has no temperature-reference core: `reference_core` compensation reads the temperature from one", n.id),
                        "mark the core that sees temperature only with `temperature_reference: true` (the central core of a multicore fiber), or use `common_mode`",
                    );
            }
        }
        if let (Some(cr), Some(o)) = (&core_rows, optics) {
            for (r, &(k, _, _)) in cr.iter().zip(rows) {
                // (A reference core without a temperature term is an error above.)
                let on_axis = r.lever_arm.norm() <= GEOMETRY_TOLERANCE_MM;
                if on_axis && !r.temperature_only && !o.temperature.has_column() {
                    let id = fibers[k].as_ref().map_or("?", |f| f.id.as_str());
                    self.warn(
                            base.to_owned(),
                            format!("core `{id}` contributes nothing at node `{}`: it sits on the neutral axis and there is no temperature term", n.id),
                            "a core on the neutral axis sees temperature only: mark it `temperature_reference: true` and use `temperature_compensation: reference_core` (or `common_mode`), or leave its gratings out",
                        );
                }
            }
        }
        // Twist: estimated where asked for (or `auto`) and the layout determines it.
        let twist_column = match (&core_rows, optics) {
            (Some(cr), Some(o)) if !cr.is_empty() => {
                let estimate = self.twist_column(base, n.id, cr, o, manipulator, reconstruction);
                twist_outcome = Some(estimate);
                estimate.is_ok()
            }
            _ => false,
        };
        let system = match (&core_rows, optics) {
            (Some(cr), Some(o)) if !cr.is_empty() => {
                let sys = analyse(node_matrix_rows(cr, o.temperature, twist_column));
                // Rank of the bending columns alone: with a temperature column of ones
                // the whole matrix can have rank 2 while κ·sin φ is not observable.
                // With `reference_core`, of the cores that are not references.
                let bending_rows: Vec<CoreRow> = cr
                    .iter()
                    .filter(|r| {
                        !(matches!(
                            o.temperature,
                            TemperatureModel::ReferenceCore | TemperatureModel::ReferenceGrating
                        ) && r.temperature_only)
                    })
                    .copied()
                    .collect();
                let bending_rank = if bending_rows.is_empty() {
                    0
                } else {
                    analyse(node_matrix_rows(
                        &bending_rows,
                        TemperatureModel::None,
                        false,
                    ))
                    .map_or(0, |b| b.rank)
                };
                let spatial = matches!(
                    manipulator.map(|m| m.kind),
                    Some(ManipulatorKind::Spatial { .. })
                );
                match sys {
                    Some(_) if bending_rank < 2 => {
                        let unseen = (!bending_rows.is_empty())
                            .then(|| {
                                analyse(node_matrix_rows(
                                    &bending_rows,
                                    TemperatureModel::None,
                                    false,
                                ))
                            })
                            .flatten()
                            .and_then(|b| b.null_space.first().map(|v| unseen_direction(v)))
                            .unwrap_or_default();
                        self.error(
                                format!("{base}.lever_arms"),
                                format!("the matrix of node `{}` has bending rank {bending_rank} (columns κ·sin φ, κ·cos φ): curvature and direction cannot both be measured here{unseen}", n.id),
                                "a node needs at least two cores whose lever arms are not parallel (not on one line through the neutral axis)",
                            );
                        None
                    }
                    Some(sys)
                        if spatial
                            && sys.rank < sys.matrix.ncols()
                            && o.temperature != TemperatureModel::ReferenceGrating =>
                    {
                        // A spatial node solves for every unknown: the whole curvature
                        // vector and, where modelled, the temperature term.
                        let combos: Vec<String> = sys
                            .null_space
                            .iter()
                            .map(|v| undetermined(v, o.temperature_coefficient_per_k))
                            .collect();
                        self.error(
                                format!("{base}.lever_arms"),
                                format!(
                                    "node `{}` is not observable: {} cores for {} unknowns (κ·sin φ, κ·cos φ{}), rank {}: {}",
                                    n.id,
                                    sys.matrix.nrows(),
                                    sys.matrix.ncols(),
                                    if o.temperature.has_column() { ", K_T·ΔT" } else { "" },
                                    sys.rank,
                                    combos.join("; ")
                                ),
                                if o.temperature.has_column() {
                                    "a spatial node with a temperature term needs three cores whose lever arms do not lie on one line; add a core, or use `temperature_compensation: none` if the temperature is constant"
                                } else {
                                    "add a core whose lever arm is not parallel to the others"
                                },
                            );
                        None
                    }
                    Some(sys) if spatial => {
                        if sys.scaled_condition_number > ILL_CONDITIONED_SCALED {
                            self.warn(
                                    format!("{base}.lever_arms"),
                                    format!("node `{}` is nearly unobservable: the condition number of its column-scaled matrix is {:.4e}", n.id, sys.scaled_condition_number),
                                    "the weakest combination of unknowns is amplified by up to this factor more than with orthogonal columns; spread the cores around the neutral axis",
                                );
                        }
                        Some(sys)
                    }
                    Some(sys) => {
                        if sys.condition_number > ILL_CONDITIONED {
                            let extra = if sys.condition_number.is_infinite() {
                                " (rank-deficient: the temperature term cannot be separated from bending)"
                            } else {
                                ""
                            };
                            self.warn(
                                    format!("{base}.lever_arms"),
                                    format!("the matrix of node `{}` is ill-conditioned: condition number {:.4e}{extra}", n.id, sys.condition_number),
                                    "noise is amplified by up to this factor; spread the cores around the neutral axis",
                                );
                        }
                        Some(sys)
                    }
                    None => {
                        self.error(
                            format!("{base}.lever_arms"),
                            format!("the matrix of node `{}` could not be analysed: an entry is not finite", n.id),
                            "lever arms are in mm; one this large overflows the computation: check the units",
                        );
                        None
                    }
                }
            }
            _ => None,
        };
        // `reference_core`: the temperature from the reference cores alone.
        let system = match (system, optics, &core_rows) {
            (Some(mut sys), Some(o), Some(cr))
                if o.temperature == TemperatureModel::ReferenceCore =>
            {
                let only: Vec<bool> = cr.iter().map(|r| r.temperature_only).collect();
                match reference_core_solve(&sys.matrix, &only) {
                    Some(map) => {
                        sys.pseudo_inverse = map;
                        Some(sys)
                    }
                    None => None, // no reference core: reported above
                }
            }
            (system, _, _) => system,
        };
        // `reference_grating`: the temperature from the sensor's reference gratings.
        let (system, reference_map) = match (system, optics, &core_rows, reference_gratings) {
            (Some(mut sys), Some(o), Some(cr), Some(refs))
                if o.temperature == TemperatureModel::ReferenceGrating =>
            {
                let only: Vec<bool> = cr.iter().map(|r| r.temperature_only).collect();
                let weights: Vec<f64> = refs.iter().map(|r| r.temperature_weight).collect();
                match reference_grating_solve(&sys.matrix, &only, &weights) {
                    Some((map, reference)) => {
                        sys.pseudo_inverse = map;
                        (Some(sys), Some(reference))
                    }
                    None => (None, None),
                }
            }
            (system, _, _, _) => (system, None),
        };
        let (Some((arms, form)), Some(friction), Some(twist), Some(system), Some(o), true) =
            (arms, friction, n.twist_offset_rad, system, optics, n.arc_ok)
        else {
            return (None, twist_outcome);
        };
        let bending_arms: Vec<Vec2> = rows
            .iter()
            .zip(&arms)
            .filter(|(row, _)| {
                !fibers[row.0]
                    .as_ref()
                    .is_some_and(|f| f.temperature_reference)
            })
            .map(|(_, &a)| a)
            .collect();
        let max_curvature =
            max_curvature(&bending_arms, o.strain_limit, manipulator.map(|m| m.kind));
        let reference: Vec<f64> = rows.iter().map(|&(_, wavelength, _)| wavelength).collect();
        let noise = noise_gain(
            &system.pseudo_inverse,
            &reference,
            friction,
            twist,
            manipulator.map(|m| m.kind),
            o.temperature_coefficient_per_k,
            twist_column,
        );
        (
            Some(Node {
                id: n.id.to_owned(),
                arc_position_mm: n.arc_position_mm,
                cores: rows
                    .iter()
                    .zip(&arms)
                    .map(|(&(k, wavelength, length), &arm)| {
                        let f = fibers[k].as_ref();
                        NodeCore {
                            fiber: k,
                            lever_arm: arm,
                            reference_wavelength_nm: wavelength,
                            grating_length_mm: length,
                            strain_coefficient: f
                                .map_or(o.strain_coefficient, |f| f.strain_coefficient),
                            temperature_coefficient_per_k: f
                                .map_or(o.temperature_coefficient_per_k, |f| {
                                    f.temperature_coefficient_per_k
                                }),
                            temperature_only: f.is_some_and(|f| f.temperature_reference),
                            helix: match (form, f.and_then(|f| f.helix), centroid) {
                                (LeverArmForm::CrossSection, Some(h), Some(c)) => Some(CoreHelix {
                                    axis: h.axis - c,
                                    ..h
                                }),
                                _ => None,
                            },
                        }
                    })
                    .collect(),
                lever_arm_form: form,
                friction,
                twist_offset_rad: twist,
                estimates_twist: twist_column,
                system,
                reference_map,
                max_curvature_per_mm: max_curvature,
                noise,
            }),
            twist_outcome,
        )
    }

    /// The strain-free reference gratings: valid values, unique ids per fiber, apart from
    /// the fiber's other gratings (place and wavelength), and used exactly when the
    /// compensation is `reference_grating`.
    fn reference_gratings(
        &mut self,
        d: &desc::SensorDescription,
        flat: &[Flat<'_>],
        fibers: &[Option<Fiber>],
        optics: Option<&Optics>,
    ) -> Option<Vec<ReferenceGrating>> {
        let arcs: HashMap<&str, f64> = d
            .nodes
            .iter()
            .map(|n| (n.id.as_str(), n.arc_position_mm))
            .collect();
        let spacing = d.optics.min_peak_spacing_nm;
        let mut out = Vec::new();
        let mut ok = true;
        let mut first_path = None;
        for (k, f) in flat.iter().enumerate() {
            let mut ids: HashMap<&str, usize> = HashMap::new();
            for (i, r) in f.reference_gratings.iter().enumerate() {
                let path = format!("{}.reference_gratings[{i}]", f.path);
                first_path.get_or_insert_with(|| path.clone());
                if r.id.trim().is_empty() {
                    self.error(format!("{path}.id"), "id must not be empty", "");
                    ok = false;
                } else if let Some(&j) = ids.get(r.id.as_str()) {
                    self.error(
                        format!("{path}.id"),
                        format!("duplicate id `{}` (also reference_gratings[{j}])", r.id),
                        "",
                    );
                    ok = false;
                } else if f.gratings.iter().any(|g| g.node == r.id) {
                    self.error(
                        format!("{path}.id"),
                        format!(
                            "reference grating `{}` has a node's id: their columns would clash",
                            r.id
                        ),
                        "give reference gratings ids of their own (`t1`, `handle`)",
                    );
                    ok = false;
                } else {
                    ids.insert(&r.id, i);
                }
                let s = r.arc_position_mm;
                if !(s.is_finite() && s >= 0.0) {
                    self.error(
                        format!("{path}.arc_position_mm"),
                        format!("the arc position must be a finite number ≥ 0, got {s}"),
                        "measured along the fiber from the sensor's distal tip; it may lie beyond the flexible length",
                    );
                    ok = false;
                }
                ok &= self
                    .positive(
                        &format!("{path}.reference_wavelength_nm"),
                        "the reference wavelength",
                        r.reference_wavelength_nm,
                    )
                    .is_some();
                ok &= self
                    .positive(
                        &format!("{path}.length_mm"),
                        "the grating length",
                        r.length_mm,
                    )
                    .is_some();
                // Apart from the fiber's node gratings, in place and in wavelength.
                for g in f.gratings {
                    let Some(&gs) = arcs.get(g.node.as_str()) else {
                        continue;
                    };
                    let gap = (gs - s).abs() - 0.5 * (g.length_mm + r.length_mm);
                    if gap < -GEOMETRY_TOLERANCE_MM {
                        self.error(
                            path.clone(),
                            format!("reference grating `{}` at {s} mm overlaps the grating at node `{}` ({gs} mm) of fiber `{}`", r.id, g.node, f.id),
                            "a fiber cannot hold two gratings at the same place",
                        );
                        ok = false;
                    }
                    if (g.reference_wavelength_nm - r.reference_wavelength_nm).abs() < spacing {
                        self.error(
                            format!("{path}.reference_wavelength_nm"),
                            format!("reference grating `{}` at {} nm is closer than {spacing} nm to the grating at node `{}` ({} nm) of fiber `{}`", r.id, r.reference_wavelength_nm, g.node, g.reference_wavelength_nm, f.id),
                            "give every grating of one fiber its own wavelength band",
                        );
                        ok = false;
                    }
                }
                if let (Some(fiber), Some(o)) = (fibers[k].as_ref(), optics) {
                    out.push(ReferenceGrating {
                        id: r.id.clone(),
                        fiber: k,
                        arc_position_mm: s,
                        reference_wavelength_nm: r.reference_wavelength_nm,
                        length_mm: r.length_mm,
                        temperature_coefficient_per_k: fiber.temperature_coefficient_per_k,
                        temperature_weight: if o.temperature_coefficient_per_k == 0.0 {
                            1.0
                        } else {
                            fiber.temperature_coefficient_per_k / o.temperature_coefficient_per_k
                        },
                    });
                }
            }
        }
        match (optics.map(|o| o.temperature), first_path) {
            (Some(TemperatureModel::ReferenceGrating), None) => {
                self.error(
                    "optics.temperature_compensation",
                    "`reference_grating` compensation, but no fiber has `reference_gratings`",
                    "add a strain-free grating to a fiber: `reference_gratings: [{ id: t1, arc_position_mm: …, reference_wavelength_nm: …, length_mm: … }]`",
                );
                ok = false;
            }
            (Some(t), Some(path)) if t != TemperatureModel::ReferenceGrating => {
                self.error(
                    path,
                    "reference gratings are described but `temperature_compensation` is not `reference_grating`",
                    "set `optics.temperature_compensation: reference_grating`, or remove the reference gratings",
                );
                ok = false;
            }
            _ => {}
        }
        ok.then_some(out)
    }

    /// Within one fiber, gratings must not overlap along it, and their reference
    /// wavelengths must be far enough apart for an interrogator to tell the peaks apart.
    fn grating_layout(&mut self, d: &desc::SensorDescription, flat: &[Flat<'_>]) {
        let arcs: HashMap<&str, f64> = d
            .nodes
            .iter()
            .filter(|n| n.arc_position_mm.is_finite())
            .map(|n| (n.id.as_str(), n.arc_position_mm))
            .collect();
        let spacing = d.optics.min_peak_spacing_nm;
        let spacing_ok = spacing >= 0.0 && spacing.is_finite();
        if !spacing_ok {
            self.error(
                "optics.min_peak_spacing_nm",
                format!("the minimum peak spacing must be a finite number ≥ 0, got {spacing}"),
                "it is the closest two reference wavelengths of one fiber may be; the default is 1.0 nm",
            );
        }
        for f in flat {
            // (grating index, start, end) of the gratings with a known, valid extent.
            let mut extents: Vec<(usize, f64, f64)> = f
                .gratings
                .iter()
                .enumerate()
                .filter_map(|(g, grating)| {
                    let s = *arcs.get(grating.node.as_str())?;
                    positive(grating.length_mm).then(|| {
                        let half = grating.length_mm / 2.0;
                        (g, s - half, s + half)
                    })
                })
                .collect();
            extents.sort_by(|a, b| a.1.total_cmp(&b.1));
            for pair in extents.windows(2) {
                let ((ga, a0, a1), (gb, b0, b1)) = (pair[0], pair[1]);
                // Two gratings at one node, or nodes at one position, are reported as such.
                let same_place = f.gratings[ga].node == f.gratings[gb].node
                    || arcs.get(f.gratings[ga].node.as_str())
                        == arcs.get(f.gratings[gb].node.as_str());
                if !same_place && a1 > b0 + GEOMETRY_TOLERANCE_MM {
                    let (first, second) = (ga.min(gb), ga.max(gb));
                    self.error(
                        format!("{}.gratings[{second}]", f.path),
                        format!(
                            "the gratings of fiber `{}` at nodes `{}` ({a0} to {a1} mm) and `{}` ({b0} to {b1} mm) overlap by {:.6} mm (also gratings[{first}])",
                            f.id,
                            f.gratings[ga].node,
                            f.gratings[gb].node,
                            a1 - b0
                        ),
                        "a fiber cannot hold two gratings at the same place: move the nodes apart or shorten the gratings",
                    );
                }
            }
            if !spacing_ok {
                continue;
            }
            let mut waves: Vec<(usize, f64)> = f
                .gratings
                .iter()
                .enumerate()
                .filter(|(_, g)| positive(g.reference_wavelength_nm))
                .map(|(g, grating)| (g, grating.reference_wavelength_nm))
                .collect();
            waves.sort_by(|a, b| a.1.total_cmp(&b.1));
            for pair in waves.windows(2) {
                let ((ga, la), (gb, lb)) = (pair[0], pair[1]);
                if lb - la < spacing {
                    let (first, second) = (ga.min(gb), ga.max(gb));
                    self.error(
                        format!("{}.gratings[{second}].reference_wavelength_nm", f.path),
                        format!(
                            "fiber `{}` has gratings at {la} nm and {lb} nm, {:.4} nm apart (also gratings[{first}]): closer than the {spacing} nm an interrogator needs to tell two peaks apart",
                            f.id,
                            lb - la
                        ),
                        "give the gratings of one fiber distinct reference wavelengths (a few nm apart), or set optics.min_peak_spacing_nm to what your interrogator resolves",
                    );
                }
            }
        }
    }

    pub(crate) fn gain(&mut self, path: &str, c: f64) -> Option<f64> {
        if positive(c) {
            Some(c)
        } else {
            self.error(
                path,
                format!("a friction gain must be a finite number greater than zero, got {c}"),
                "gains scale the measured curvature; use `kind: none` for no compensation",
            );
            None
        }
    }

    /// Lever arms of the node's rows, in fiber order.
    fn lever_arms(
        &mut self,
        base: &str,
        n: &desc::Node,
        rows: &[(usize, &desc::Grating)],
        fiber_ids: &HashMap<&str, usize>,
        fibers: &[Option<Fiber>],
        centroid: Option<Vec2>,
    ) -> Option<(Vec<Vec2>, LeverArmForm)> {
        let path = format!("{base}.lever_arms");
        match &n.lever_arms {
            desc::LeverArms::CrossSection => {
                let c = centroid?;
                // A helical core reads its lever arm averaged over the grating's length.
                let arms: Option<Vec<Vec2>> = rows
                    .iter()
                    .map(|&(k, g)| {
                        fibers[k].as_ref().map(|f| match &f.helix {
                            Some(h) => h.mean_position(n.arc_position_mm, g.length_mm) - c,
                            None => f.core_center - c,
                        })
                    })
                    .collect();
                Some((arms?, LeverArmForm::CrossSection))
            }
            desc::LeverArms::Cartesian { cores } => {
                let listed: Vec<(&str, Option<Vec2>)> = cores
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        let p = format!("{path}.cores[{i}]");
                        let x =
                            self.finite(&format!("{p}.lever_x_mm"), "the lever arm", a.lever_x_mm);
                        let z =
                            self.finite(&format!("{p}.lever_z_mm"), "the lever arm", a.lever_z_mm);
                        (a.fiber.as_str(), x.zip(z).map(|(x, z)| Vec2::new(x, z)))
                    })
                    .collect();
                let arms = self.match_cores(&path, n, rows, fiber_ids, &listed)?;
                Some((arms, LeverArmForm::Cartesian))
            }
            desc::LeverArms::Polar { cores } => {
                let zc = centroid.map(|c| c.y);
                let listed: Vec<(&str, Option<Vec2>)> = cores
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        let p = format!("{path}.cores[{i}]");
                        let r = self.positive(&format!("{p}.radius_mm"), "the radius", a.radius_mm);
                        let t = self.finite(&format!("{p}.angle_deg"), "the angle", a.angle_deg);
                        let arm = match (r, t, zc) {
                            (Some(r), Some(t), Some(zc)) => {
                                let t = t.to_radians();
                                Some(Vec2::new(r * t.sin(), zc + r * t.cos()))
                            }
                            _ => None,
                        };
                        (a.fiber.as_str(), arm)
                    })
                    .collect();
                let arms = self.match_cores(&path, n, rows, fiber_ids, &listed)?;
                Some((arms, LeverArmForm::Polar))
            }
        }
    }

    /// Check that explicitly listed cores are exactly the node's rows; return them in
    /// fiber order.
    fn match_cores(
        &mut self,
        path: &str,
        n: &desc::Node,
        rows: &[(usize, &desc::Grating)],
        fiber_ids: &HashMap<&str, usize>,
        listed: &[(&str, Option<Vec2>)],
    ) -> Option<Vec<Vec2>> {
        let mut by_fiber: HashMap<usize, (usize, Option<Vec2>)> = HashMap::new();
        let mut ok = true;
        for (i, &(fiber, arm)) in listed.iter().enumerate() {
            let p = format!("{path}.cores[{i}].fiber");
            match fiber_ids.get(fiber) {
                None => {
                    self.error(
                        p,
                        format!("fiber `{fiber}` is not defined"),
                        &format!("defined fibers: {}", sorted_names(fiber_ids)),
                    );
                    ok = false;
                }
                Some(&k) => {
                    if let Some(&(first, _)) = by_fiber.get(&k) {
                        self.error(
                            p,
                            format!("fiber `{fiber}` is listed twice (also cores[{first}])"),
                            "",
                        );
                        ok = false;
                    } else if !rows.iter().any(|&(r, _)| r == k) {
                        self.error(
                            p,
                            format!("fiber `{fiber}` has no grating at node `{}`", n.id),
                            "add the grating to the fiber, or remove this entry",
                        );
                        ok = false;
                    } else {
                        by_fiber.insert(k, (i, arm));
                    }
                }
            }
        }
        let mut arms = Vec::with_capacity(rows.len());
        for &(k, _) in rows {
            match by_fiber.get(&k) {
                Some(&(_, arm)) => arms.push(arm),
                None => {
                    let fiber = fiber_ids
                        .iter()
                        .find(|&(_, &v)| v == k)
                        .map_or("?", |(name, _)| name);
                    self.error(
                        format!("{path}.cores"),
                        format!(
                            "fiber `{fiber}` has a grating at node `{}` but no lever arm here",
                            n.id
                        ),
                        "list every core with a grating at this node",
                    );
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
        arms.into_iter().collect()
    }

    /// Whether node `n` (field path `base`, core rows `cr`) solves for the twist rate: with
    /// `reconstruction.twist: auto` where its layout determines it, with `estimate` at
    /// every node (an error where it cannot), never with `zero`.
    ///
    /// Determined means: a helically wound core about the neutral axis (a straight core
    /// sees no twist to first order), a spatial manipulator, no channel offset (the fiber
    /// on the manipulator's axis, so that a twist turns the whole section about it), and
    /// the columns the node solves for — with the twist column added — of full rank and a
    /// column-scaled condition number no larger than the warning threshold of spatial
    /// nodes. Six helical outer cores and a straight centre pass; helical outer cores alone
    /// with a temperature term do not (the twist column is then a multiple of it).
    fn twist_column(
        &mut self,
        base: &str,
        id: &str,
        cr: &[CoreRow],
        o: &Optics,
        manipulator: Option<&Manipulator>,
        reconstruction: Option<&Reconstruction>,
    ) -> Result<(), NoTwist> {
        let mode = reconstruction.map_or(TwistEstimate::Auto, |r| r.twist);
        let outcome = if !cr
            .iter()
            .any(|r| r.twist_coefficient != 0.0 && !r.temperature_only)
        {
            Err(NoTwist::NoHelix)
        } else if mode == TwistEstimate::Zero {
            Err(NoTwist::Zero)
        } else if !matches!(
            manipulator.map(|m| m.kind),
            Some(ManipulatorKind::Spatial { .. })
        ) {
            Err(NoTwist::Planar)
        } else if manipulator.is_some_and(|m| m.channel_offset_mm != 0.0) {
            Err(NoTwist::Offset)
        } else {
            // The columns the solve determines: all of them for `none` and `common_mode`;
            // for the reference models the temperature comes from the references, and the
            // other unknowns from the other rows.
            let reference = matches!(
                o.temperature,
                TemperatureModel::ReferenceCore | TemperatureModel::ReferenceGrating
            );
            let rows: Vec<CoreRow> = cr
                .iter()
                .filter(|r| !(reference && r.temperature_only))
                .copied()
                .collect();
            let temperature = if reference {
                TemperatureModel::None
            } else {
                o.temperature
            };
            match analyse(node_matrix_rows(&rows, temperature, true)) {
                Some(sys)
                    if sys.rank == sys.matrix.ncols()
                        && sys.scaled_condition_number <= ILL_CONDITIONED_SCALED =>
                {
                    Ok(())
                }
                Some(sys) => Err(NoTwist::Undetermined {
                    scaled_condition_number: sys.scaled_condition_number,
                }),
                None => Err(NoTwist::Undetermined {
                    scaled_condition_number: f64::INFINITY,
                }),
            }
        };
        if let (TwistEstimate::Estimate, Err(reason)) = (mode, outcome) {
            self.error(
                format!("{base}.lever_arms"),
                format!(
                    "node `{}` cannot estimate the twist rate: {}",
                    id,
                    reason.sentence()
                ),
                "use `reconstruction.twist: auto` to estimate it only where the layout determines it, or `zero`",
            );
        }
        outcome
    }

    /// The warning that twist is assumed zero where a fiber with helically wound cores
    /// does not estimate it (`auto` and `zero`; `estimate` made each such node an error).
    fn twist_note(
        &mut self,
        flat: &[Flat<'_>],
        fibers: &[Option<Fiber>],
        outcomes: &[Result<(), NoTwist>],
    ) {
        let Some(k) = fibers
            .iter()
            .position(|f| f.as_ref().is_some_and(|f| f.helix.is_some()))
        else {
            return;
        };
        let assumed: Vec<NoTwist> = outcomes
            .iter()
            .filter_map(|o| o.err())
            .filter(|r| *r != NoTwist::NoHelix)
            .collect();
        let Some(reason) = assumed.first() else {
            return;
        };
        let path = flat[k]
            .path
            .split(".cores")
            .next()
            .unwrap_or("fibers")
            .to_owned();
        let estimated = outcomes.iter().filter(|o| o.is_ok()).count();
        let where_ = if estimated == 0 {
            "the reconstruction assumes it does not twist".to_owned()
        } else {
            format!(
                "twist is estimated at {estimated} node(s) and assumed zero at {}",
                assumed.len()
            )
        };
        self.warn(
            path,
            format!(
                "fiber `{}` has helically wound cores: {where_} ({})",
                flat[k].id.split('.').next().unwrap_or_default(),
                reason.sentence()
            ),
            "a twist of the fiber turns its helix and moves every core's lever arm; keep the fiber from twisting, or give it a layout that determines the twist (a straight central core with helical outer cores, on the manipulator's axis, spatial)",
        );
    }

    fn strain_limit_warnings(&mut self, nodes: &[Node], m: &Manipulator, strain_limit: f64) {
        let Some(kappa) = m.max_curvature_per_mm else {
            return;
        };
        // The sensor runs at offset d: on the inside of a bend of manipulator curvature κ
        // its own curvature is κ/(1 − d·κ) (reference-model step 10 inverted).
        let sensor_kappa = kappa / (1.0 - m.channel_offset_mm * kappa);
        for (j, n) in nodes.iter().enumerate() {
            if n.max_curvature_per_mm < sensor_kappa {
                self.warn(
                    format!("nodes[{j}]"),
                    format!(
                        "at node `{}` a core reaches the {:.3} % strain limit at sensor curvature {:.6} 1/mm, below the {:.6} 1/mm the sensor sees at the manipulator's stated maximum of {kappa} 1/mm",
                        n.id, 100.0 * strain_limit, n.max_curvature_per_mm, sensor_kappa
                    ),
                    "move the cores closer to the neutral axis, or lower manipulator.max_curvature_per_mm",
                );
            }
            // Sliding mount: bent toward the channel at constant κ the sensor covers the
            // segment in L·(1 − d·κ) of its own length; nodes beyond slide onto the shaft.
            let covered = m.flexible_length_mm * (1.0 - m.channel_offset_mm * kappa);
            if m.mount == Mount::TipFixedSliding && n.arc_position_mm > covered {
                self.warn(
                    format!("nodes[{j}].arc_position_mm"),
                    format!(
                        "node `{}` at {} mm slides off the flexible segment onto the straight shaft at the stated maximum curvature ({kappa} 1/mm toward the channel: the sensor covers the segment in {covered:.4} mm)",
                        n.id, n.arc_position_mm
                    ),
                    "there it reads the shaft, not the segment, and the reconstruction leaves it out; place the node more distally to keep it on the segment",
                );
            }
        }
    }

    /// Beyond the outer nodes the profile is extrapolated. On the straight manipulator
    /// the distal stretch is the first node's arc position and the proximal one the
    /// flexible length beyond the last node; either longer than
    /// [`EXTRAPOLATED_FRACTION`] of the flexible length gets a warning that says what
    /// the reconstruction will do there.
    fn extrapolation_warnings(
        &mut self,
        nodes: &[Node],
        m: &Manipulator,
        extrapolation: Extrapolation,
        mechanics: bool,
    ) {
        let (Some(first), Some(last)) = (nodes.first(), nodes.last()) else {
            return;
        };
        let length = m.flexible_length_mm;
        let interpolated = match extrapolation {
            Extrapolation::Extend => {
                "`extrapolation: extend` continues the end piece of the curvature profile there"
            }
            Extrapolation::Constant => {
                "`extrapolation: constant` holds the end node's curvature there"
            }
        };
        let how = if mechanics {
            // With `interpolation: mechanics` the fitted rod's equilibrium spans the whole
            // length; the extrapolation applies to the fallback profile only.
            match extrapolation {
                Extrapolation::Extend => {
                    "`interpolation: mechanics` takes the fitted rod's equilibrium there (its loads and stiffness, not a measurement); a frame whose fit falls back uses `extrapolation: extend`, which continues the end piece of the curvature profile"
                }
                Extrapolation::Constant => {
                    "`interpolation: mechanics` takes the fitted rod's equilibrium there (its loads and stiffness, not a measurement); a frame whose fit falls back uses `extrapolation: constant`, which holds the end node's curvature"
                }
            }
        } else {
            interpolated
        };
        let hint = match extrapolation {
            _ if mechanics => {
                "add a node nearer that end: the rod's curvature there follows from its model and priors, not from a grating; each frame reports the extrapolated lengths and whether the profile exceeds the strain limit"
            }
            Extrapolation::Extend => {
                "add a node nearer that end, or choose `reconstruction.extrapolation: constant`, which cannot run away; each frame reports the extrapolated lengths and whether the profile exceeds the strain limit"
            }
            Extrapolation::Constant => {
                "add a node nearer that end; each frame reports the extrapolated lengths and whether the profile exceeds the strain limit"
            }
        };
        let ends = [
            (0, first, first.arc_position_mm, "distal", "tip"),
            (
                nodes.len() - 1,
                last,
                (length - last.arc_position_mm).max(0.0),
                "proximal",
                "base",
            ),
        ];
        for (j, node, stretch, which, end) in ends {
            if stretch > EXTRAPOLATED_FRACTION * length {
                self.warn(
                    format!("nodes[{j}].arc_position_mm"),
                    format!(
                        "the {which} {stretch} mm of the {length} mm flexible length ({:.0} %) lie beyond node `{}`, between it and the {end}: no grating measures them and {how}",
                        100.0 * stretch / length,
                        node.id
                    ),
                    hint,
                );
            }
        }
    }

    /// The channel offset d: finite and ≥ 0.
    pub(crate) fn channel_offset(&mut self, offset: f64) -> Option<f64> {
        if offset >= 0.0 && offset.is_finite() {
            Some(offset)
        } else {
            self.error(
                "manipulator.channel_offset_mm",
                format!("the channel offset must be a finite number ≥ 0, got {offset}"),
                "it is the distance from the manipulator centreline to the sensor channel",
            );
            None
        }
    }

    /// At the stated largest curvature k the bend radius must exceed the offset d.
    pub(crate) fn offset_within_bend(&mut self, d: f64, k: f64) {
        if d * k >= 1.0 {
            self.error(
                "manipulator.max_curvature_per_mm",
                format!("at curvature {k} 1/mm the bend radius {:.4} mm is not larger than the channel offset {d} mm", 1.0 / k),
                "the sensor would cross the manipulator centreline; check units (1/mm, not 1/m)",
            );
        }
    }

    fn manipulator(&mut self, m: &desc::Manipulator) -> Option<Manipulator> {
        let (kind, length, offset, mount, max_kappa) = match m {
            desc::Manipulator::Planar {
                flexible_length_mm,
                channel_offset_mm,
                mount,
                max_curvature_per_mm,
                ..
            } => (
                Some(ManipulatorKind::Planar),
                *flexible_length_mm,
                *channel_offset_mm,
                *mount,
                *max_curvature_per_mm,
            ),
            desc::Manipulator::Spatial {
                flexible_length_mm,
                channel_offset_mm,
                channel_direction_deg,
                mount,
                max_curvature_per_mm,
                ..
            } => {
                let dir = self.finite(
                    "manipulator.channel_direction_deg",
                    "the channel direction",
                    *channel_direction_deg,
                );
                (
                    dir.map(|d| ManipulatorKind::Spatial {
                        channel_direction_rad: d.to_radians(),
                    }),
                    *flexible_length_mm,
                    *channel_offset_mm,
                    *mount,
                    *max_curvature_per_mm,
                )
            }
        };
        let length = self.positive(
            "manipulator.flexible_length_mm",
            "the flexible length",
            length,
        );
        let offset = self.channel_offset(offset);
        let max_kappa = match max_kappa {
            None => Some(None),
            Some(k) => self
                .positive(
                    "manipulator.max_curvature_per_mm",
                    "the maximum curvature",
                    k,
                )
                .map(Some),
        };
        if let (Some(d), Some(Some(k))) = (offset, max_kappa) {
            self.offset_within_bend(d, k);
        }
        let mount = match mount {
            desc::Mount::TipFixedSliding => Mount::TipFixedSliding,
            desc::Mount::Bonded => Mount::Bonded,
        };
        Some(Manipulator {
            kind: kind?,
            flexible_length_mm: length?,
            channel_offset_mm: offset?,
            mount,
            max_curvature_per_mm: max_kappa?,
        })
    }

    fn reconstruction(&mut self, r: &desc::Reconstruction) -> Option<Reconstruction> {
        // The description's u32 always fits a usize on the targets Bragg builds for; a
        // count beyond usize saturates and is rejected as too many.
        let samples = match Samples::new(usize::try_from(r.samples).unwrap_or(usize::MAX)) {
            Ok(s) => Some(s),
            Err(e) => {
                self.error("reconstruction.samples", e.to_string(), e.hint());
                None
            }
        };
        Some(Reconstruction {
            interpolation: match r.interpolation {
                desc::Interpolation::NotAKnot => Interpolation::NotAKnot,
                desc::Interpolation::Natural => Interpolation::Natural,
                desc::Interpolation::Linear => Interpolation::Linear,
                desc::Interpolation::Mechanics => Interpolation::Mechanics,
            },
            extrapolation: match r.extrapolation {
                desc::Extrapolation::Extend => Extrapolation::Extend,
                desc::Extrapolation::Constant => Extrapolation::Constant,
            },
            samples: samples?,
            twist: match r.twist {
                desc::Twist::Auto => TwistEstimate::Auto,
                desc::Twist::Zero => TwistEstimate::Zero,
                desc::Twist::Estimate => TwistEstimate::Estimate,
            },
        })
    }
}

/// Largest curvature before any core at lever arm ℓ reaches strain ε_lim: the strain of a
/// core is κ·(ℓx cos φ − ℓz sin φ), so in the bending plane (φ ∈ {0, π}) the limit is
/// ε_lim / max|ℓx|, and over all directions ε_lim / max|ℓ|.
pub fn max_curvature(arms: &[Vec2], strain_limit: f64, kind: Option<ManipulatorKind>) -> f64 {
    let reach = arms
        .iter()
        .map(|a| match kind {
            Some(ManipulatorKind::Planar) => a.x.abs(),
            _ => a.norm(),
        })
        .fold(0.0, f64::max);
    if reach > 0.0 {
        strain_limit / reach
    } else {
        f64::INFINITY
    }
}

/// Above this fraction of the flexible length, an end stretch beyond the outer nodes is
/// "a large part" and `bragg check` warns about its extrapolation.
pub const EXTRAPOLATED_FRACTION: f64 = 0.25;

/// The spread of a node's solution under independent wavelength noise of 1 pm on every
/// core: δB = A⁺·diag(1/λ₀)·δλ, so each unknown's standard deviation is the 2-norm of its
/// row of A⁺·diag(1/λ₀), times 1e-3 nm. The curvature is the in-plane component
/// k = κ·cos φ (planar, after the twist offset) or the whole curvature vector (spatial:
/// √(σ₁² + σ₂²), which the twist offset does not change), times the larger friction gain.
pub fn noise_gain(
    pseudo_inverse: &crate::math::DMat,
    reference_nm: &[f64],
    friction: FrictionGains,
    twist_rad: f64,
    kind: Option<ManipulatorKind>,
    temperature_coefficient_per_k: f64,
    twist: bool,
) -> NoiseGain {
    const PM: f64 = 1.0e-3; // nm
    let row = |r: usize, c: usize| pseudo_inverse[(r, c)] / reference_nm[c];
    let cores = reference_nm.len();
    let gain = friction.positive.max(friction.negative);
    let (ct, st) = (twist_rad.cos(), twist_rad.sin());
    let variance: f64 = (0..cores)
        .map(|c| match kind {
            Some(ManipulatorKind::Planar) => {
                let k = row(1, c) * ct + row(0, c) * st;
                k * k
            }
            _ => row(0, c).powi(2) + row(1, c).powi(2),
        })
        .sum();
    let unknowns = pseudo_inverse.nrows();
    let spread = |r: usize| (0..cores).map(|c| row(r, c).powi(2)).sum::<f64>().sqrt() * PM;
    let temperature = (unknowns - usize::from(twist) == 3 && temperature_coefficient_per_k != 0.0)
        .then(|| spread(2) / temperature_coefficient_per_k.abs());
    NoiseGain {
        curvature_per_mm_per_pm: gain * variance.sqrt() * PM,
        temperature_k_per_pm: temperature,
        twist_rad_per_mm_per_pm: twist.then(|| spread(unknowns - 1)),
    }
}

/// ", bending toward φ° (and away from it) is not seen by any core" for a null vector of
/// the bending columns (B1, B2) = κ·(sin φ, cos φ).
fn unseen_direction(v: &[f64]) -> String {
    let phi = v[0].atan2(v[1]).to_degrees();
    let phi = if phi <= -90.0 {
        phi + 180.0
    } else if phi > 90.0 {
        phi - 180.0
    } else {
        phi
    };
    format!(
        ": bending toward φ = {:.1}° (and {:.1}°) is not seen by any core",
        phi + 0.0,
        phi + if phi > 0.0 { -180.0 } else { 180.0 }
    )
}

/// What a null vector (B1, B2[, B3]) of a node matrix leaves undetermined, in words.
/// Why a node does not solve for the twist rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum NoTwist {
    /// No helically wound core about the neutral axis: nothing sees twist.
    NoHelix,
    /// `reconstruction.twist: zero`.
    Zero,
    /// A planar manipulator.
    Planar,
    /// The fiber is off the manipulator's axis (a channel offset).
    Offset,
    /// The layout does not tell the twist from the other unknowns.
    Undetermined { scaled_condition_number: f64 },
}

impl NoTwist {
    fn sentence(self) -> String {
        match self {
            NoTwist::NoHelix => "no helically wound core about the neutral axis sees it".into(),
            NoTwist::Zero => "`reconstruction.twist` is `zero`".into(),
            NoTwist::Planar => "the manipulator is planar".into(),
            NoTwist::Offset => "the fiber sits off the manipulator's axis (`channel_offset_mm` is not 0), where a twist does not turn the section about the neutral axis".into(),
            NoTwist::Undetermined { scaled_condition_number } if scaled_condition_number.is_finite() => format!(
                "the layout hardly tells the twist from the other unknowns (column-scaled condition number {scaled_condition_number:.4e} with a twist column)"
            ),
            NoTwist::Undetermined { .. } => "the layout does not tell the twist from the other unknowns: with a twist column the node's matrix is rank-deficient, the helical cores' common response to twist being a multiple of the temperature term's".into(),
        }
    }
}

fn undetermined(v: &[f64], temperature_coefficient_per_k: f64) -> String {
    // A null vector's sign is arbitrary: take the one whose bend points into
    // (−90°, 90°], so the sentence does not depend on the SVD's choice.
    let flip = {
        let phi = v[0].atan2(v[1]);
        !(phi > -std::f64::consts::FRAC_PI_2 && phi <= std::f64::consts::FRAC_PI_2)
    };
    let v: Vec<f64> = v.iter().map(|&x| if flip { -x } else { x }).collect();
    let bending = v[0].hypot(v[1]);
    let temperature = v.get(2).copied().unwrap_or(0.0);
    if temperature.abs() <= 1e-9 * bending {
        unseen_direction(&v).trim_start_matches(": ").to_owned()
    } else if bending <= 1e-9 * temperature.abs() {
        "the temperature term is not seen by any core".to_owned()
    } else {
        // Scaled to a 0.01 1/mm bend: A·v = 0, so adding v to the unknowns changes no
        // wavelength; a bend of κ toward φ reads as ΔT = −κ·v3/(|v12|·K_T).
        let phi = v[0].atan2(v[1]).to_degrees();
        let kappa = 0.01;
        if temperature_coefficient_per_k == 0.0 {
            return format!(
                "a bend toward φ = {:.1}° cannot be told apart from the temperature term",
                phi + 0.0
            );
        }
        let dt = -kappa * temperature / (bending * temperature_coefficient_per_k);
        format!(
            "a bend of {kappa} 1/mm toward φ = {:.1}° gives the same wavelengths as a temperature change of {:.1} K (bending and temperature cannot be told apart)",
            phi + 0.0,
            dt
        )
    }
}

/// One optical core of the description as a row source: a single-core fiber, or one core
/// of a multicore fiber, flattened in description order.
struct Flat<'a> {
    /// `f1`, or `mcf.c1` for a core of a multicore fiber.
    id: String,
    /// Field path of what holds its gratings: `fibers[0]` or `fibers[1].cores[2]`.
    path: String,
    /// Field path of its `optics` override.
    optics_path: String,
    /// Index of the description fiber, and of the core within it (0 for single-core).
    fiber: usize,
    core: usize,
    gratings: &'a [desc::Grating],
    reference_gratings: &'a [desc::ReferenceGrating],
    temperature_reference: bool,
    /// The fiber's override, with the core's on top.
    optics: desc::OpticsOverride,
}

fn flatten(d: &desc::SensorDescription) -> Vec<Flat<'_>> {
    let mut out = Vec::new();
    for (i, f) in d.fibers.iter().enumerate() {
        let fiber_optics = f.optics.unwrap_or_default();
        if f.multicore.is_some() && f.core.is_none() {
            for (k, c) in f.cores.iter().enumerate() {
                let core_optics = c.optics.unwrap_or_default();
                out.push(Flat {
                    id: format!("{}.{}", f.id, c.core),
                    path: format!("fibers[{i}].cores[{k}]"),
                    optics_path: if core_optics.strain_coefficient.is_some()
                        || core_optics.temperature_coefficient_per_k.is_some()
                    {
                        format!("fibers[{i}].cores[{k}]")
                    } else {
                        format!("fibers[{i}]")
                    },
                    fiber: i,
                    core: k,
                    gratings: &c.gratings,
                    reference_gratings: &c.reference_gratings,
                    temperature_reference: c.temperature_reference,
                    optics: desc::OpticsOverride {
                        strain_coefficient: core_optics
                            .strain_coefficient
                            .or(fiber_optics.strain_coefficient),
                        temperature_coefficient_per_k: core_optics
                            .temperature_coefficient_per_k
                            .or(fiber_optics.temperature_coefficient_per_k),
                    },
                });
            }
        } else {
            out.push(Flat {
                id: f.id.clone(),
                path: format!("fibers[{i}]"),
                optics_path: format!("fibers[{i}]"),
                fiber: i,
                core: 0,
                gratings: &f.gratings,
                reference_gratings: &f.reference_gratings,
                temperature_reference: f.temperature_reference,
                optics: fiber_optics,
            });
        }
    }
    out
}

/// A multicore core's offset from its fiber's centre; `None` for non-finite or negative
/// values (reported by the section check).
fn core_offset(core: &desc::MulticoreCore) -> Option<Vec2> {
    match *core {
        desc::MulticoreCore::Polar {
            radius_mm,
            angle_deg,
            ..
        } => (radius_mm >= 0.0 && radius_mm.is_finite() && angle_deg.is_finite()).then(|| {
            let a = angle_deg.to_radians();
            Vec2::new(radius_mm * a.cos(), radius_mm * a.sin())
        }),
        desc::MulticoreCore::Cartesian { x_mm, z_mm, .. } => {
            (x_mm.is_finite() && z_mm.is_finite()).then(|| Vec2::new(x_mm, z_mm))
        }
    }
}

fn sorted_names(map: &HashMap<&str, usize>) -> String {
    let mut names: Vec<(&str, usize)> = map.iter().map(|(&k, &v)| (k, v)).collect();
    names.sort_by_key(|&(_, v)| v);
    let names: Vec<String> = names.iter().map(|(k, _)| format!("`{k}`")).collect();
    if names.is_empty() {
        "none".to_owned()
    } else {
        names.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::DMat;
    use crate::node_matrix::node_matrix;

    /// Three cores at radius r, 120° apart, one wavelength λ₀: AᵀA's bending block is
    /// (3/2)·K²r²·I and the temperature column is orthogonal to it, so each bending
    /// unknown has σ = σ_Λ/(K·r·√(3/2)) and the temperature term σ_Λ/√3, σ_Λ = σ_λ/λ₀.
    #[test]
    fn noise_gain_of_three_symmetric_cores_is_the_closed_form() {
        let (k, r, lambda, kt) = (0.78, 0.2, 1550.0, 6.45e-6);
        let arms: Vec<Vec2> = (0..3)
            .map(|i| {
                let a = (90.0 + 120.0 * i as f64).to_radians();
                Vec2::new(r * a.cos(), r * a.sin())
            })
            .collect();
        let sys = analyse(node_matrix(&arms, k, TemperatureModel::CommonMode)).expect("svd");
        assert!((sys.scaled_condition_number - 1.0).abs() < 1e-12);
        assert!(sys.null_space.is_empty());
        let sigma = 1e-3 / lambda;
        let gains = FrictionGains {
            positive: 1.0,
            negative: 1.0,
        };
        let one = sigma / (k * r * 1.5_f64.sqrt());
        let planar = noise_gain(
            &sys.pseudo_inverse,
            &[lambda; 3],
            gains,
            0.3,
            Some(ManipulatorKind::Planar),
            kt,
            false,
        );
        assert!((planar.curvature_per_mm_per_pm / one - 1.0).abs() < 1e-12);
        let spatial = noise_gain(
            &sys.pseudo_inverse,
            &[lambda; 3],
            gains,
            0.3,
            Some(ManipulatorKind::Spatial {
                channel_direction_rad: 0.0,
            }),
            kt,
            false,
        );
        assert!((spatial.curvature_per_mm_per_pm / (one * 2.0_f64.sqrt()) - 1.0).abs() < 1e-12);
        let t = spatial.temperature_k_per_pm.expect("temperature column");
        assert!((t / (sigma / 3.0_f64.sqrt() / kt) - 1.0).abs() < 1e-12);
    }

    /// Scaling a column changes the plain condition number, not the scaled one.
    #[test]
    fn scaled_condition_number_ignores_column_units() {
        let a = DMat::from_row_slice(3, 3, &[0.1, 0.0, 1.0, 0.0, 0.1, 1.0, -0.1, -0.1, 1.0]);
        let mut b = a.clone();
        b.column_mut(2).scale_mut(1e3);
        let (sa, sb) = (analyse(a).expect("svd"), analyse(b).expect("svd"));
        assert!((sa.condition_number - sb.condition_number).abs() > 1.0);
        assert!((sa.scaled_condition_number - sb.scaled_condition_number).abs() < 1e-9);
    }

    /// Two cores and three unknowns: one null vector, orthogonal to both rows.
    #[test]
    fn null_space_is_what_no_core_sees() {
        let arms = [Vec2::new(0.3, 0.0), Vec2::new(0.0, 0.3)];
        let sys = analyse(node_matrix(&arms, 0.78, TemperatureModel::CommonMode)).expect("svd");
        assert_eq!(sys.null_space.len(), 1);
        let v = &sys.null_space[0];
        for i in 0..2 {
            let dot: f64 = (0..3).map(|j| sys.matrix[(i, j)] * v[j]).sum();
            assert!(dot.abs() < 1e-12);
        }
        // Bending toward −45° strains both cores alike: like heating (see the fixture
        // invalid/spatial-two-cores-common-mode.yaml for the numbers).
        let text = undetermined(v, 6.45e-6);
        assert!(text.contains("toward φ = -45.0°"), "{text}");
        let dt = 0.01 * 0.78 * 0.3 / (2.0_f64.sqrt() * 6.45e-6);
        assert!(text.contains(&format!("{dt:.1} K")), "{text} vs {dt}");
    }
}
