//! The manipulator's mechanics (`manipulator.mechanics`), validated: the stiffness along
//! the flexible segment, the cable's friction model and the load priors of the mechanics
//! reconstruction (docs/reference-model.md, "The mechanics reconstruction").

/// Candidate forces per point contact: a contact somewhere on [from, to] is modelled by
/// this many forces evenly spread over the range (ends included), each with the
/// contact's σ.
pub const CONTACT_CANDIDATES: usize = 4;

/// Most point contacts a description may state.
pub const MAX_CONTACTS: usize = 4;

/// Most distributed loads a description may state.
pub const MAX_DISTRIBUTED: usize = 4;

/// Most stiffness pieces.
pub const MAX_STIFFNESS_PIECES: usize = 16;

/// One piece of the bending stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessPiece {
    /// Start s', mm (the first piece starts at 0).
    pub from_mm: f64,
    /// EI, N·mm².
    pub bending_stiffness_n_mm2: f64,
}

/// A point contact somewhere on [from, to].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPrior {
    /// Start of the range, mm.
    pub from_mm: f64,
    /// End of the range, mm (≥ start).
    pub to_mm: f64,
    /// σ of its force, N.
    pub sigma_n: f64,
}

/// A uniform lateral load over [from, to].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistributedPrior {
    /// Start, mm.
    pub from_mm: f64,
    /// End, mm (> start).
    pub to_mm: f64,
    /// σ of the load, N/mm.
    pub sigma_n_per_mm: f64,
}

/// One fitted load of the mechanics reconstruction: a unit of it and its prior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadBasis {
    /// A lateral (x) force at one arc, N.
    Point {
        /// s', mm (L for the tip force).
        arc_mm: f64,
        /// σ, N.
        sigma_n: f64,
    },
    /// A uniform lateral (x) load over a span, N/mm.
    Distributed {
        /// Start, mm.
        from_mm: f64,
        /// End, mm.
        to_mm: f64,
        /// σ, N/mm.
        sigma_n_per_mm: f64,
    },
}

/// The validated mechanics of a planar manipulator.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanics {
    /// Bending stiffness, piecewise constant, increasing starts, the first at 0.
    pub stiffness: Vec<StiffnessPiece>,
    /// Cable offset from the centreline, mm (> 0).
    pub cable_offset_mm: f64,
    /// The cable moment decays toward the base as e^{−c(L − s')}: c, 1/mm (0: uniform).
    pub cable_decay_per_mm: f64,
    /// σ of a lateral tip force, N (none: no tip force is fitted).
    pub tip_force_sigma_n: Option<f64>,
    /// Point contacts.
    pub point_contacts: Vec<ContactPrior>,
    /// Distributed loads.
    pub distributed: Vec<DistributedPrior>,
    /// Wavelength noise the node curvatures are weighed by, pm (> 0).
    pub measurement_noise_pm: f64,
    /// Model error added in quadrature to each node's noise, 1/mm (≥ 0).
    pub model_error_per_mm: f64,
}

impl Mechanics {
    /// EI at s', N·mm² (at a break: the distal piece's).
    pub fn stiffness_at(&self, s: f64) -> f64 {
        let i = self.stiffness.partition_point(|p| p.from_mm <= s);
        self.stiffness[i.saturating_sub(1)].bending_stiffness_n_mm2
    }

    /// The loads the reconstruction fits, in order: the tip force, each contact's
    /// [`CONTACT_CANDIDATES`] candidates, each distributed load. `length_mm` is L.
    pub fn load_basis(&self, length_mm: f64) -> Vec<LoadBasis> {
        let mut basis = Vec::new();
        if let Some(sigma_n) = self.tip_force_sigma_n {
            basis.push(LoadBasis::Point {
                arc_mm: length_mm,
                sigma_n,
            });
        }
        for c in &self.point_contacts {
            let n = CONTACT_CANDIDATES;
            for i in 0..n {
                let t = i as f64 / (n - 1) as f64;
                basis.push(LoadBasis::Point {
                    arc_mm: c.from_mm + (c.to_mm - c.from_mm) * t,
                    sigma_n: c.sigma_n,
                });
            }
        }
        for d in &self.distributed {
            basis.push(LoadBasis::Distributed {
                from_mm: d.from_mm,
                to_mm: d.to_mm,
                sigma_n_per_mm: d.sigma_n_per_mm,
            });
        }
        basis
    }
}
