//! The paper's published data, in one place.
//!
//! The paper is the reference configuration's source, cited as docs/reference-model.md
//! does: G. Amirkhani, A. Goodridge, M. Esfandiari, H. Phalen, J. H. Ma, I. Iordachita and
//! M. Armand, *Design and Fabrication of a Fiber Bragg Grating Shape Sensor for Shape
//! Reconstruction of a Continuum Manipulator* (2023, arXiv:2303.03613,
//! doi:10.48550/arXiv.2303.03613): the two-fiber, three-node sensor in a cable-driven
//! continuum manipulator; §, equation and table numbers are the paper's. The values are transcribed from its text and tables as
//! docs/reference-model.md quotes them ("The reference sensor", "Calibration (§IV-C)",
//! "Error metrics (Tables IV–V)"); the shipped `sensors/reference-cdm.yaml` carries the
//! same Table II and III values, traced line by line.
//!
//! Table I is not here: neither docs/reference-model.md nor the code quotes it, and a value
//! that cannot be traced to the page it came from does not belong in this module.
//!
//! What the paper measured comes from a real sensor with real calibration and camera
//! errors: its Tables IV and V are anchors printed beside simulated experiments, never
//! targets to tune to or test fixtures to match.

use serde::Serialize;

/// §II-B and §III-A: the sensing unit's geometry and materials (mm, GPa).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Materials {
    /// Polycarbonate tube outer diameter D_t, mm.
    pub tube_diameter_mm: f64,
    /// Tube Young's modulus E_t, GPa.
    pub tube_modulus_gpa: f64,
    /// Diameter of each of the three lumens D_l, mm.
    pub lumen_diameter_mm: f64,
    /// Coated fiber diameter D_f, mm.
    pub fiber_diameter_mm: f64,
    /// Fiber Young's modulus E_f, GPa.
    pub fiber_modulus_gpa: f64,
    /// NiTi rod diameter D_nw, mm.
    pub rod_diameter_mm: f64,
    /// NiTi rod Young's modulus E_nw, GPa.
    pub rod_modulus_gpa: f64,
    /// Photo-elastic coefficient p_ε (§III-A); K_ε = 1 − p_ε.
    pub photo_elastic_coefficient: f64,
    /// The fibers' strain range, as a fraction ("up to 1.5 %", §II-B).
    pub strain_limit: f64,
    /// The neutral-axis offset z_c as printed (eq. 2), mm; eq. (2) with the lumen-circle
    /// radius of deviation D1 gives 0.095525 mm.
    pub neutral_axis_printed_mm: f64,
    /// The CDM's flexible length L, mm (§II-A).
    pub flexible_length_mm: f64,
    /// The CDM's overall length, mm (§II-A).
    pub overall_length_mm: f64,
    /// The channel offset d of the sensing unit from the CDM centreline, mm (§II-B).
    pub channel_offset_mm: f64,
    /// Grating length, mm (§II-B).
    pub grating_length_mm: f64,
    /// Grating centres from the sensor tip, mm (§II-B).
    pub node_arc_positions_mm: [f64; 3],
}

/// §II-B, §III-A.
pub const MATERIALS: Materials = Materials {
    tube_diameter_mm: 0.5,
    tube_modulus_gpa: 2.6,
    lumen_diameter_mm: 0.15,
    fiber_diameter_mm: 0.12,
    fiber_modulus_gpa: 70.0,
    rod_diameter_mm: 0.125,
    rod_modulus_gpa: 75.0,
    photo_elastic_coefficient: 0.22,
    strain_limit: 0.015,
    neutral_axis_printed_mm: 0.095,
    flexible_length_mm: 35.0,
    overall_length_mm: 70.0,
    channel_offset_mm: 2.45,
    grating_length_mm: 5.0,
    node_arc_positions_mm: [5.0, 15.0, 25.0],
};

/// The paper's jig: every groove's arc length, mm (§IV-C, "35 mm in the paper").
pub const JIG_ARC_MM: f64 = 35.0;

/// Table II: the calibrated polar node geometry of one active area.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableIiRow {
    /// Active area, 1-based (AA1 is the most distal).
    pub node: u32,
    /// r_1j, r_2j: the radius of fiber 1's and fiber 2's core, mm.
    pub radius_mm: [f64; 2],
    /// θ_j, degrees; core k sits at α = σ_k·θ_j with σ = (+1, −1).
    pub theta_deg: f64,
}

/// Fiber signs σ_k of Table II's angles (α = σ_k·θ_j).
pub const TABLE_II_SIGNS: [f64; 2] = [1.0, -1.0];

/// Table II.
pub const TABLE_II: [TableIiRow; 3] = [
    TableIiRow {
        node: 1,
        radius_mm: [0.159, 0.159],
        theta_deg: 60.848,
    },
    TableIiRow {
        node: 2,
        radius_mm: [0.150, 0.158],
        theta_deg: 60.790,
    },
    TableIiRow {
        node: 3,
        radius_mm: [0.155, 0.154],
        theta_deg: 60.733,
    },
];

/// Table III: one active area's friction gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableIiiRow {
    /// Active area, 1-based.
    pub node: u32,
    /// C_p, for bends toward positive deflection.
    pub positive: f64,
    /// C_n, for bends toward negative deflection.
    pub negative: f64,
}

/// Table III.
pub const TABLE_III: [TableIiiRow; 3] = [
    TableIiiRow {
        node: 1,
        positive: 1.024,
        negative: 0.917,
    },
    TableIiiRow {
        node: 2,
        positive: 0.945,
        negative: 0.836,
    },
    TableIiiRow {
        node: 3,
        positive: 0.985,
        negative: 0.655,
    },
];

/// A mean ± standard deviation, mm or 1/mm or degrees as named where it is used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

const fn ms(mean: f64, std: f64) -> MeanStd {
    MeanStd { mean, std }
}

/// §IV-C: the validation errors the paper reports for its calibrations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CalibrationValidation {
    /// Node geometry (eq. 21): curvature error, 1/mm.
    pub geometry_curvature_per_mm: MeanStd,
    /// Node geometry: direction error, degrees.
    pub geometry_direction_deg: MeanStd,
    /// Friction gains (eq. 22): curvature error of positive bends, 1/mm.
    pub gains_positive_curvature_per_mm: MeanStd,
    /// Friction gains: curvature error of negative bends, 1/mm.
    pub gains_negative_curvature_per_mm: MeanStd,
}

/// §IV-C.
pub const CALIBRATION_VALIDATION: CalibrationValidation = CalibrationValidation {
    geometry_curvature_per_mm: ms(4.704e-4, 5.730e-4),
    geometry_direction_deg: ms(0.057, 0.019),
    gains_positive_curvature_per_mm: ms(4.295e-4, 4.585e-4),
    gains_negative_curvature_per_mm: ms(4.414e-4, 3.842e-4),
};

/// Shape and tip errors of one step and one side of Table IV, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepErrors {
    /// Shape error mean.
    pub shape_mean_mm: f64,
    /// Shape error standard deviation.
    pub shape_std_mm: f64,
    /// Shape error maximum.
    pub shape_max_mm: f64,
    /// Tip error mean.
    pub tip_mean_mm: f64,
    /// Tip error standard deviation.
    pub tip_std_mm: f64,
}

const fn step(v: [f64; 5]) -> StepErrors {
    StepErrors {
        shape_mean_mm: v[0],
        shape_std_mm: v[1],
        shape_max_mm: v[2],
        tip_mean_mm: v[3],
        tip_std_mm: v[4],
    }
}

/// The half of the free-bending experiment a Table IV row belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cycle {
    /// The tip angle stepping up, 18° a step.
    Bending,
    /// Stepping back down.
    Straightening,
}

impl Cycle {
    /// The word the paper's table uses.
    pub fn name(self) -> &'static str {
        match self {
            Cycle::Bending => "bending",
            Cycle::Straightening => "straightening",
        }
    }
}

/// One row of Table IV: free bending or straightening at step n (tip angle 18°·n), both
/// deflections.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableIvRow {
    /// Bending or straightening.
    pub cycle: Cycle,
    /// Step n: the tip angle is 18°·n.
    pub step: u32,
    /// Positive deflection.
    pub positive: StepErrors,
    /// Negative deflection.
    pub negative: StepErrors,
}

impl TableIvRow {
    /// The step's tip angle, degrees.
    pub fn tip_angle_deg(&self) -> f64 {
        18.0 * f64::from(self.step)
    }
}

const fn iv(cycle: Cycle, step_: u32, positive: [f64; 5], negative: [f64; 5]) -> TableIvRow {
    TableIvRow {
        cycle,
        step: step_,
        positive: step(positive),
        negative: step(negative),
    }
}

/// Table IV: free bending and straightening, in the paper's row order.
pub const TABLE_IV: [TableIvRow; 9] = [
    iv(
        Cycle::Bending,
        1,
        [0.126, 0.065, 0.261, 0.204, 0.003],
        [0.227, 0.122, 0.407, 0.302, 0.001],
    ),
    iv(
        Cycle::Bending,
        2,
        [0.167, 0.072, 0.281, 0.153, 0.007],
        [0.218, 0.129, 0.467, 0.064, 0.006],
    ),
    iv(
        Cycle::Bending,
        3,
        [0.163, 0.063, 0.280, 0.211, 0.028],
        [0.252, 0.118, 0.488, 0.201, 0.014],
    ),
    iv(
        Cycle::Bending,
        4,
        [0.166, 0.066, 0.283, 0.250, 0.017],
        [0.291, 0.125, 0.511, 0.390, 0.037],
    ),
    iv(
        Cycle::Bending,
        5,
        [0.191, 0.077, 0.305, 0.249, 0.019],
        [0.357, 0.159, 0.617, 0.559, 0.110],
    ),
    iv(
        Cycle::Straightening,
        4,
        [0.271, 0.071, 0.292, 0.187, 0.003],
        [0.296, 0.190, 0.656, 0.656, 0.004],
    ),
    iv(
        Cycle::Straightening,
        3,
        [0.139, 0.064, 0.276, 0.188, 0.009],
        [0.214, 0.093, 0.386, 0.213, 0.003],
    ),
    iv(
        Cycle::Straightening,
        2,
        [0.169, 0.057, 0.263, 0.184, 0.001],
        [0.204, 0.104, 0.377, 0.170, 0.004],
    ),
    iv(
        Cycle::Straightening,
        1,
        [0.142, 0.008, 0.267, 0.185, 0.004],
        [0.210, 0.105, 0.361, 0.238, 0.003],
    ),
];

/// The overall free-environment errors of Table IV per deflection, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Overall {
    /// Shape error.
    pub shape_mm: MeanStd,
    /// Tip error.
    pub tip_mm: MeanStd,
}

/// Table IV, overall, positive deflection.
pub const TABLE_IV_POSITIVE: Overall = Overall {
    shape_mm: ms(0.175, 0.081),
    tip_mm: ms(0.197, 0.094),
};

/// Table IV, overall, negative deflection.
pub const TABLE_IV_NEGATIVE: Overall = Overall {
    shape_mm: ms(0.262, 0.144),
    tip_mm: ms(0.339, 0.202),
};

/// Where the obstacle of a Table V row stood.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Place {
    /// Near the base.
    Proximal,
    /// Mid-segment.
    Middle,
    /// Near the tip.
    Distal,
}

impl Place {
    /// The word used in the case names (`obstacle-proximal`, …).
    pub fn name(self) -> &'static str {
        match self {
            Place::Proximal => "proximal",
            Place::Middle => "middle",
            Place::Distal => "distal",
        }
    }
}

/// One row of Table V: the overall errors with an obstacle, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TableVRow {
    /// Where the obstacle stood.
    pub place: Place,
    /// Shape and tip errors over the row's frames.
    pub errors: Overall,
}

/// Table V, overall per obstacle place.
pub const TABLE_V: [TableVRow; 3] = [
    TableVRow {
        place: Place::Proximal,
        errors: Overall {
            shape_mm: ms(0.436, 0.370),
            tip_mm: ms(0.811, 0.383),
        },
    },
    TableVRow {
        place: Place::Middle,
        errors: Overall {
            shape_mm: ms(0.485, 0.418),
            tip_mm: ms(1.040, 0.327),
        },
    },
    TableVRow {
        place: Place::Distal,
        errors: Overall {
            shape_mm: ms(0.312, 0.261),
            tip_mm: ms(0.680, 0.422),
        },
    },
];

/// The Table V row of an obstacle place named as in the case names.
pub fn table_v(place: &str) -> Option<&'static TableVRow> {
    TABLE_V.iter().find(|r| r.place.name() == place)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/reference-model.md, read as text: every figure it quotes from the paper must
    /// be the one this module holds (a transcription check against the project's own
    /// citation of the paper, not against the code).
    const DOC: &str = include_str!("../../../docs/reference-model.md");

    #[test]
    fn the_reference_model_page_quotes_these_values() {
        for text in [
            "C_p = 1.024, 0.945, 0.985; C_n = 0.917, 0.836, 0.655",
            "4.704·10⁻⁴ ± 5.730·10⁻⁴ 1/mm and 0.057 ± 0.019°",
            "4.295·10⁻⁴ ± 4.585·10⁻⁴ 1/mm (positive)",
            "4.414·10⁻⁴ ± 3.842·10⁻⁴ 1/mm (negative)",
            "shape 0.175 ± 0.081 mm (positive), 0.262 ±\n  0.144 mm (negative), tip 0.197 ± 0.094 / 0.339 ± 0.202 mm",
            "shape 0.436 ±\n  0.370 (proximal), 0.485 ± 0.418 (middle), 0.312 ± 0.261 mm (distal)",
            "OD 0.500 mm, E 2.6 GPa, three Ø0.150 mm lumens",
            "Ø0.125 mm, E 75 GPa",
            "Ø0.120 mm coated, E 70 GPa",
            "1 − p_ε = 1 − 0.22 = 0.78",
            "L = 35 mm flexible, 70 mm overall",
            "2.45 mm",
            "5 mm long, centred at s = 5, 15, 25 mm",
            "the paper rounds to 0.095",
            "(35 mm in the paper)",
        ] {
            assert!(
                DOC.contains(text),
                "docs/reference-model.md no longer says {text:?}"
            );
        }
        let gains = |f: fn(&TableIiiRow) -> f64| {
            TABLE_III
                .iter()
                .map(|r| format!("{:.3}", f(r)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        assert_eq!(gains(|r| r.positive), "1.024, 0.945, 0.985");
        assert_eq!(gains(|r| r.negative), "0.917, 0.836, 0.655");
        let v = CALIBRATION_VALIDATION;
        assert_eq!(
            [
                v.geometry_curvature_per_mm.mean,
                v.geometry_curvature_per_mm.std
            ],
            [4.704e-4, 5.730e-4]
        );
        assert_eq!(
            [v.geometry_direction_deg.mean, v.geometry_direction_deg.std],
            [0.057, 0.019]
        );
        assert_eq!(
            [
                v.gains_positive_curvature_per_mm.mean,
                v.gains_positive_curvature_per_mm.std,
                v.gains_negative_curvature_per_mm.mean,
                v.gains_negative_curvature_per_mm.std
            ],
            [4.295e-4, 4.585e-4, 4.414e-4, 3.842e-4]
        );
        assert_eq!(
            [
                TABLE_IV_POSITIVE.shape_mm.mean,
                TABLE_IV_POSITIVE.shape_mm.std
            ],
            [0.175, 0.081]
        );
        assert_eq!(
            [TABLE_IV_NEGATIVE.tip_mm.mean, TABLE_IV_NEGATIVE.tip_mm.std],
            [0.339, 0.202]
        );
        let shapes: Vec<[f64; 2]> = TABLE_V
            .iter()
            .map(|r| [r.errors.shape_mm.mean, r.errors.shape_mm.std])
            .collect();
        assert_eq!(shapes, [[0.436, 0.370], [0.485, 0.418], [0.312, 0.261]]);
        assert_eq!(MATERIALS.tube_diameter_mm, 0.5);
        assert_eq!(1.0 - MATERIALS.photo_elastic_coefficient, 0.78);
    }

    /// The shipped calibrated sensor carries Table II and III, traced in its comments.
    #[test]
    fn the_shipped_reference_sensor_is_tables_ii_and_iii() {
        let yaml = include_str!("../../../sensors/reference-cdm.yaml");
        let d = bragg_desc::parse(yaml.as_bytes()).expect("parses");
        assert_eq!(d.nodes.len(), 3);
        for ((node, ii), iii) in d.nodes.iter().zip(&TABLE_II).zip(&TABLE_III) {
            match &node.lever_arms {
                bragg_desc::LeverArms::Polar { cores } => {
                    for (k, core) in cores.iter().enumerate() {
                        assert_eq!(core.radius_mm, ii.radius_mm[k], "{}", node.id);
                        assert_eq!(core.angle_deg, TABLE_II_SIGNS[k] * ii.theta_deg);
                    }
                }
                other => panic!("{}: not polar: {other:?}", node.id),
            }
            match &node.compensation.friction {
                bragg_desc::Friction::PerSign { positive, negative } => {
                    assert_eq!((*positive, *negative), (iii.positive, iii.negative));
                }
                other => panic!("{}: {other:?}", node.id),
            }
        }
    }

    #[test]
    fn table_iv_steps_go_up_then_down() {
        let steps: Vec<(Cycle, u32)> = TABLE_IV.iter().map(|r| (r.cycle, r.step)).collect();
        assert_eq!(steps[..5], [1, 2, 3, 4, 5].map(|s| (Cycle::Bending, s)));
        assert_eq!(steps[5..], [4, 3, 2, 1].map(|s| (Cycle::Straightening, s)));
        assert_eq!(TABLE_IV[4].tip_angle_deg(), 90.0);
        assert_eq!(table_v("middle").map(|r| r.errors.tip_mm.mean), Some(1.040));
        assert!(table_v("nowhere").is_none());
    }
}
