//! The mechanics reconstruction's part of the plan: the rod's fixed grid, the stiffness
//! and the load resultants per grid interval, the priors.

use bragg_model::Sensor;
pub use bragg_model::mechanics::LoadBasis;

/// Largest step of the rod's fixed grid, mm (the engine adds the nodes' arcs per frame).
pub const ROD_STEP_MM: f64 = 1.0;

/// The compiled mechanics of a planar manipulator.
///
/// Parameters of the fit, in order: the cable moment M at the tip (N·mm), then one per
/// [`LoadBasis`] entry (a lateral force in N, or a lateral load in N/mm).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MechanicsPlan {
    /// Fixed grid s'_0 = 0 < … < s'_K = L, mm: every stiffness break, load arc and span
    /// end, and steps of at most [`ROD_STEP_MM`] between.
    pub grid: Vec<f64>,
    /// Per grid interval: 1/EI, 1/(N·mm²).
    pub inv_stiffness: Vec<f64>,
    /// Per grid interval and load (row-major, intervals × loads): (a, b) with the load's
    /// share of the lateral resultant N_x(s) = Σ_i p_i·(a_i + b_i·s) of the loads distal
    /// to s on that interval (a point force: (1, 0) before it, (0, 0) after; a
    /// distributed load: (v − u, 0) before its span, (v, −1) inside, (0, 0) after).
    pub resultant: Vec<[f64; 2]>,
    /// The loads fitted besides the cable moment.
    pub loads: Vec<LoadBasis>,
    /// Prior σ per parameter (cable moment first): the cable's is weak, EI(L)·2π/L (a
    /// free tip angle of a full turn).
    pub sigma: Vec<f64>,
    /// Cable-moment decay toward the base, 1/mm.
    pub cable_decay_per_mm: f64,
    /// Cable offset, mm (tension = moment / offset).
    pub cable_offset_mm: f64,
    /// Per plan node: the σ of its curvature, 1/mm: the noise gain × the measurement
    /// noise and the model error, in quadrature.
    pub node_sigma_per_mm: Vec<f64>,
}

impl MechanicsPlan {
    /// Number of fitted parameters (the cable moment and the loads).
    pub fn parameters(&self) -> usize {
        self.sigma.len()
    }

    /// Number of fixed grid intervals.
    pub fn intervals(&self) -> usize {
        self.inv_stiffness.len()
    }
}

/// The mechanics plan of `sensor`, when it reconstructs with its mechanics.
pub(crate) fn compile(sensor: &Sensor) -> Option<MechanicsPlan> {
    if sensor.reconstruction().interpolation != bragg_model::Interpolation::Mechanics {
        return None;
    }
    let m = sensor.mechanics()?;
    let l = sensor.manipulator().flexible_length_mm;
    let loads = m.load_basis(l);
    let mut breaks = vec![0.0, l];
    breaks.extend(m.stiffness.iter().map(|p| p.from_mm));
    for load in &loads {
        match *load {
            LoadBasis::Point { arc_mm, .. } => breaks.push(arc_mm),
            LoadBasis::Distributed { from_mm, to_mm, .. } => {
                breaks.push(from_mm);
                breaks.push(to_mm);
            }
        }
    }
    breaks.retain(|s| (0.0..=l).contains(s));
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * l);
    let mut grid = vec![0.0];
    for w in breaks.windows(2) {
        let steps = ((w[1] - w[0]) / ROD_STEP_MM).ceil().max(1.0) as usize;
        for i in 1..=steps {
            grid.push(if i == steps {
                w[1]
            } else {
                w[0] + (w[1] - w[0]) * i as f64 / steps as f64
            });
        }
    }
    let intervals = grid.len() - 1;
    let mut inv_stiffness = Vec::with_capacity(intervals);
    let mut resultant = Vec::with_capacity(intervals * loads.len());
    for k in 0..intervals {
        let mid = 0.5 * (grid[k] + grid[k + 1]);
        inv_stiffness.push(1.0 / m.stiffness_at(mid));
        for load in &loads {
            resultant.push(match *load {
                LoadBasis::Point { arc_mm, .. } => {
                    if arc_mm > mid {
                        [1.0, 0.0]
                    } else {
                        [0.0, 0.0]
                    }
                }
                LoadBasis::Distributed { from_mm, to_mm, .. } => {
                    if mid < from_mm {
                        [to_mm - from_mm, 0.0]
                    } else if mid < to_mm {
                        [to_mm, -1.0]
                    } else {
                        [0.0, 0.0]
                    }
                }
            });
        }
    }
    let mut sigma = vec![m.stiffness_at(l) * std::f64::consts::TAU / l];
    sigma.extend(loads.iter().map(|load| match *load {
        LoadBasis::Point { sigma_n, .. } => sigma_n,
        LoadBasis::Distributed { sigma_n_per_mm, .. } => sigma_n_per_mm,
    }));
    let node_sigma_per_mm = sensor
        .nodes()
        .iter()
        .map(|n| {
            (n.noise().curvature_per_mm_per_pm * m.measurement_noise_pm)
                .hypot(m.model_error_per_mm)
                .max(1e-12)
        })
        .collect();
    Some(MechanicsPlan {
        grid,
        inv_stiffness,
        resultant,
        loads,
        sigma,
        cable_decay_per_mm: m.cable_decay_per_mm,
        cable_offset_mm: m.cable_offset_mm,
        node_sigma_per_mm,
    })
}
