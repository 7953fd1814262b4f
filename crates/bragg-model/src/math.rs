//! Aliases and unit constants shared by the model and every later stage.
//!
//! Inside the model everything is in mm, N, rad: GPa become N/mm², degrees become
//! radians, percent becomes a fraction. No bare number of unknown unit leaves this crate.

/// A 2-vector in the cross-section frame {n}: (x, z), in mm.
pub type Vec2 = nalgebra::Vector2<f64>;

/// A small dense matrix (node matrices: cores × unknowns).
pub type DMat = nalgebra::DMatrix<f64>;

/// N/mm² per GPa.
pub const N_PER_MM2_PER_GPA: f64 = 1.0e3;

/// Two circles closer than this (mm) count as touching, not overlapping.
pub const GEOMETRY_TOLERANCE_MM: f64 = 1.0e-9;

/// Node matrices with a 2-norm condition number above this get a warning.
pub const ILL_CONDITIONED: f64 = 1.0e3;

/// Spatial node matrices whose column-scaled condition number is above this get a
/// warning: their weakest combination of unknowns is amplified a hundred times more than
/// with orthogonal columns.
pub const ILL_CONDITIONED_SCALED: f64 = 1.0e2;

/// Is `x` a finite number greater than zero? False for NaN and infinities.
pub fn is_positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

/// Wrap an angle into (−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = angle - TAU * ((angle + PI) / TAU).floor();
    // `wrapped` lies in [−π, π); move the closed end to +π.
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    #[allow(clippy::float_cmp)] // exact: the closed end must be π itself
    fn wrap_angle_maps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(0.25) - 0.25).abs() < 1e-15);
        assert!((wrap_angle(-0.25 - 4.0 * PI) + 0.25).abs() < 1e-12);
    }
}
