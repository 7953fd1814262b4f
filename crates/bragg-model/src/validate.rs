//! From a description to a validated [`Sensor`]: every problem found in one pass.
//!
//! Each check records a [`Diagnostic`] with the field path and carries on, so a user sees
//! all the problems of a file at once. Derived checks (node matrices, strain limits) run
//! for every part whose inputs were valid, even when other parts were not.

use std::collections::HashMap;

use bragg_desc as desc;
use bragg_desc::Diagnostic;

use crate::math::{GEOMETRY_TOLERANCE_MM, ILL_CONDITIONED, N_PER_MM2_PER_GPA, Vec2};
use crate::node_matrix::{analyse, node_matrix};
use crate::section::{self, ElementRole, SectionElement};
use crate::sensor::*;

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
    match sensor {
        Some(sensor) if !v.has_errors() => Ok(Validated {
            sensor,
            warnings: v.diagnostics,
        }),
        _ => {
            // Errors first, then warnings, each in the order found.
            v.diagnostics.sort_by_key(|d| std::cmp::Reverse(d.severity));
            Err(v.diagnostics)
        }
    }
}

/// Parse and validate the bytes of a YAML description.
pub fn load(bytes: &[u8]) -> Result<Validated, Vec<Diagnostic>> {
    let description = desc::parse(bytes).map_err(|d| vec![d])?;
    validate(&description)
}

#[derive(Default)]
struct Validator {
    diagnostics: Vec<Diagnostic>,
}

use crate::math::is_positive as positive;

impl Validator {
    fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }

    fn error(&mut self, path: impl Into<String>, message: impl Into<String>, hint: &str) {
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
    fn positive(&mut self, path: &str, what: &str, x: f64) -> Option<f64> {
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

    fn finite(&mut self, path: &str, what: &str, x: f64) -> Option<f64> {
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
        let node_ids = self.index_ids("nodes", d.nodes.iter().map(|n| n.id.as_str()));
        let fibers = self.fibers(d, &node_ids);
        let nodes = self.nodes(
            d,
            &fibers,
            optics.as_ref(),
            section.as_ref(),
            sensor_length,
            manipulator.as_ref(),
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
                let hint = if a.role == ElementRole::Hole && b.role == ElementRole::Hole {
                    "lumens placed on a pitch circle? Its radius, not its diameter, sets the centres: the paper's '100 µm diameter' lumen circle only works as a 100 µm radius (deviation D1)"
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

    fn fibers(
        &mut self,
        d: &desc::SensorDescription,
        node_ids: &HashMap<&str, usize>,
    ) -> Vec<Option<Fiber>> {
        self.index_ids("fibers", d.fibers.iter().map(|f| f.id.as_str()));
        let element_ids: HashMap<&str, usize> = d
            .cross_section
            .elements
            .iter()
            .enumerate()
            .map(|(i, e)| (e.id(), i))
            .collect();
        let mut core_users: HashMap<&str, usize> = HashMap::new();
        let mut out = Vec::with_capacity(d.fibers.len());
        for (i, f) in d.fibers.iter().enumerate() {
            let base = format!("fibers[{i}]");
            let core = match element_ids.get(f.core.as_str()) {
                None => {
                    self.error(
                        format!("{base}.core"),
                        format!("core `{}` is not an element of the cross-section", f.core),
                        &format!("defined elements: {}", sorted_names(&element_ids)),
                    );
                    None
                }
                Some(&e) => match &d.cross_section.elements[e] {
                    desc::Element::Core { center, .. } => {
                        if let Some(&other) = core_users.get(f.core.as_str()) {
                            self.error(
                                format!("{base}.core"),
                                format!("core `{}` is already used by fibers[{other}]", f.core),
                                "each fiber has its own core element",
                            );
                            None
                        } else {
                            core_users.insert(f.core.as_str(), i);
                            Some((e, Vec2::new(center.x_mm, center.z_mm)))
                        }
                    }
                    other => {
                        let kind = match other {
                            desc::Element::Solid { .. } => "solid",
                            _ => "hole",
                        };
                        self.error(
                            format!("{base}.core"),
                            format!("element `{}` is a {kind}, not a core", f.core),
                            "give the fiber's element `kind: core`",
                        );
                        None
                    }
                },
            };
            let mut seen: HashMap<&str, usize> = HashMap::new();
            for (g, grating) in f.gratings.iter().enumerate() {
                let gpath = format!("{base}.gratings[{g}]");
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
                            f.id, grating.node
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
            out.push(core.map(|(core_element, core_center)| Fiber {
                id: f.id.clone(),
                core_element,
                core_center,
            }));
        }
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn nodes(
        &mut self,
        d: &desc::SensorDescription,
        fibers: &[Option<Fiber>],
        optics: Option<&Optics>,
        section: Option<&Section>,
        sensor_length: Option<f64>,
        manipulator: Option<&Manipulator>,
    ) -> Option<Vec<Node>> {
        let fiber_ids: HashMap<&str, usize> = d
            .fibers
            .iter()
            .enumerate()
            .map(|(i, f)| (f.id.as_str(), i))
            .collect();
        let centroid = section.map(|s| s.properties.centroid);
        let mut out = Vec::with_capacity(d.nodes.len());
        let mut previous: Option<(usize, f64)> = None;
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
            let mut rows: Vec<(usize, &desc::Grating)> = Vec::new();
            for (k, f) in d.fibers.iter().enumerate() {
                if let Some(g) = f.gratings.iter().find(|g| g.node == n.id) {
                    rows.push((k, g));
                }
            }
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
                        let gi = d.fibers[k]
                            .gratings
                            .iter()
                            .position(|other| std::ptr::eq(other, g))
                            .unwrap_or_default();
                        self.error(format!("fibers[{k}].gratings[{gi}]"), format!("the grating of fiber `{}` at node `{}` spans {} to {} mm, outside the sensor (0 to {length} mm)", d.fibers[k].id, n.id, s - half, s + half), "");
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
            // The node matrix, when its inputs are valid.
            let system = match (&arms, optics) {
                (Some((arms, _)), Some(o)) if !arms.is_empty() => {
                    let sys = analyse(node_matrix(arms, o.strain_coefficient, o.temperature));
                    // Rank of the bending columns alone: with a temperature column of ones
                    // the whole matrix can have rank 2 while κ·sin φ is not observable.
                    let bending_rank = analyse(node_matrix(
                        arms,
                        o.strain_coefficient,
                        TemperatureModel::None,
                    ))
                    .map_or(0, |b| b.rank);
                    match sys {
                        Some(_) if bending_rank < 2 => {
                            self.error(
                                format!("{base}.lever_arms"),
                                format!("the matrix of node `{}` has bending rank {bending_rank} (columns κ·sin φ, κ·cos φ): curvature and direction cannot both be measured here", n.id),
                                "a node needs at least two cores whose lever arms are not parallel (not on one line through the neutral axis)",
                            );
                            None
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
                        None => None,
                    }
                }
                _ => None,
            };
            let (Some((arms, form)), Some(friction), Some(twist), Some(system), Some(o), true) =
                (arms, friction, twist, system, optics, s_ok)
            else {
                out.push(None);
                continue;
            };
            let max_curvature = max_curvature(&arms, o.strain_limit, manipulator.map(|m| m.kind));
            out.push(Some(Node {
                id: n.id.clone(),
                arc_position_mm: s,
                cores: rows
                    .iter()
                    .zip(&arms)
                    .map(|(&(k, g), &arm)| NodeCore {
                        fiber: k,
                        lever_arm: arm,
                        reference_wavelength_nm: g.reference_wavelength_nm,
                        grating_length_mm: g.length_mm,
                    })
                    .collect(),
                lever_arm_form: form,
                friction,
                twist_offset_rad: twist.to_radians(),
                system,
                max_curvature_per_mm: max_curvature,
            }));
        }
        let nodes = out.into_iter().collect::<Option<Vec<_>>>()?;
        if let (Some(m), Some(o)) = (manipulator, optics) {
            self.strain_limit_warnings(&nodes, m, o.strain_limit);
        }
        Some(nodes)
    }

    fn gain(&mut self, path: &str, c: f64) -> Option<f64> {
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
                let arms: Option<Vec<Vec2>> = rows
                    .iter()
                    .map(|&(k, _)| fibers[k].as_ref().map(|f| f.core_center - c))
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

    fn manipulator(&mut self, m: &desc::Manipulator) -> Option<Manipulator> {
        let (kind, length, offset, mount, max_kappa) = match m {
            desc::Manipulator::Planar {
                flexible_length_mm,
                channel_offset_mm,
                mount,
                max_curvature_per_mm,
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
        let offset = if offset >= 0.0 && offset.is_finite() {
            Some(offset)
        } else {
            self.error(
                "manipulator.channel_offset_mm",
                format!("the channel offset must be a finite number ≥ 0, got {offset}"),
                "it is the distance from the manipulator centreline to the sensor channel",
            );
            None
        };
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
        if let (Some(d), Some(Some(k))) = (offset, max_kappa)
            && d * k >= 1.0
        {
            self.error(
                "manipulator.max_curvature_per_mm",
                format!("at curvature {k} 1/mm the bend radius {:.4} mm is not larger than the channel offset {d} mm", 1.0 / k),
                "the sensor would cross the manipulator centreline; check units (1/mm, not 1/m)",
            );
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
        let samples = if r.samples >= 2 {
            Some(r.samples as usize)
        } else {
            self.error(
                "reconstruction.samples",
                format!(
                    "at least 2 samples are needed (both ends), got {}",
                    r.samples
                ),
                "the reference uses 351: every 0.1 mm over 35 mm",
            );
            None
        };
        Some(Reconstruction {
            interpolation: match r.interpolation {
                desc::Interpolation::NotAKnot => Interpolation::NotAKnot,
                desc::Interpolation::Natural => Interpolation::Natural,
                desc::Interpolation::Linear => Interpolation::Linear,
            },
            extrapolation: match r.extrapolation {
                desc::Extrapolation::Extend => Extrapolation::Extend,
                desc::Extrapolation::Constant => Extrapolation::Constant,
            },
            samples: samples?,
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
