//! A reconstructed shape as OpenIGTLink sends it: the centreline as a `POLYDATA`
//! polyline with a curvature per point, the tip pose as a `TRANSFORM`.

use crate::codec::{DeviceName, PointScalars, PolyData, PolyDataError, Timestamp, Transform};

/// Name of the curvature point attribute (1/mm).
pub const CURVATURE_ATTRIBUTE: &str = "curvature_per_mm";

/// One shape, in the manipulator frame, mm (f64 as the engine gives it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Shape {
    /// Centreline points, base to tip.
    pub centerline_mm: Vec<[f64; 3]>,
    /// Tip position.
    pub tip_mm: [f64; 3],
    /// The tip frame, row-major: its columns are the images of x, y (the tip tangent) and
    /// z ([`bragg_engine`'s `Frame::tip_rotation`], rotation-minimising along the
    /// centreline).
    pub tip_rotation: [[f64; 3]; 3],
}

impl Shape {
    /// Overwrite with another shape, reusing this one's buffer.
    pub fn set(
        &mut self,
        centerline_mm: &[[f64; 3]],
        tip_mm: [f64; 3],
        tip_rotation: [[f64; 3]; 3],
    ) {
        self.centerline_mm.clear();
        self.centerline_mm.extend_from_slice(centerline_mm);
        self.tip_mm = tip_mm;
        self.tip_rotation = tip_rotation;
    }

    /// Copy another shape into this one, reusing this one's buffer.
    pub fn copy_from(&mut self, other: &Shape) {
        self.set(&other.centerline_mm, other.tip_mm, other.tip_rotation);
    }
}

/// The tip pose from a tip frame (row-major, columns the images of x, y, z — the engine's
/// rotation-minimising tip frame): translation = the tip. A frame with a non-finite entry
/// gives the identity rotation.
pub fn tip_pose(tip_mm: [f64; 3], rotation: [[f64; 3]; 3]) -> Transform {
    let translation = tip_mm.map(|v| v as f32);
    if !rotation.iter().flatten().all(|v| v.is_finite()) {
        return Transform {
            translation,
            ..Transform::IDENTITY
        };
    }
    let mut columns = [[0f32; 3]; 3];
    for (j, column) in columns.iter_mut().enumerate() {
        for (i, e) in column.iter_mut().enumerate() {
            *e = rotation[i][j] as f32;
        }
    }
    Transform {
        rotation: columns,
        translation,
    }
}

/// The tip pose from a tangent alone: translation = the tip, rotation = the smallest rotation that takes the
/// base tangent +y onto the tip tangent (Rodrigues' formula about +y × t).
///
/// So a straight sensor sends the identity rotation, and a planar sensor (tangent
/// (sin θ, cos θ, 0)) sends the rotation by −θ about z. The roll about the tangent is the
/// transported (rotation-minimising) one only for planar shapes; for spatial shapes it
/// is the direct minimal rotation's (the shapes use [`tip_pose`] with the transported
/// frame). A tangent that is not a finite non-zero vector gives the identity rotation.
pub fn tip_transform(tip_mm: [f64; 3], tangent: [f64; 3]) -> Transform {
    let norm = tangent.iter().map(|v| v * v).sum::<f64>().sqrt();
    let translation = tip_mm.map(|v| v as f32);
    if !(norm > 1e-12) || !norm.is_finite() {
        return Transform {
            translation,
            ..Transform::IDENTITY
        };
    }
    let [bx, by, bz] = tangent.map(|v| v / norm);
    // a = +y; v = a × b, c = a · b.
    let (vx, vy, vz) = (bz, 0.0, -bx);
    let c = by;
    let r: [[f64; 3]; 3] = if c < -1.0 + 1e-12 {
        // Opposite: a half turn about z (the planar limit θ → ±π).
        [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
    } else {
        // R = I + [v]× + [v]×² / (1 + c), rows i, columns j.
        let k = 1.0 / (1.0 + c);
        let vx_m = [[0.0, -vz, vy], [vz, 0.0, -vx], [-vy, vx, 0.0]];
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                let sq: f64 = (0..3).map(|m| vx_m[i][m] * vx_m[m][j]).sum();
                *e = f64::from(u8::from(i == j)) + vx_m[i][j] + k * sq;
            }
        }
        r
    };
    let mut rotation = [[0f32; 3]; 3];
    for (j, column) in rotation.iter_mut().enumerate() {
        for (i, e) in column.iter_mut().enumerate() {
            *e = r[i][j] as f32;
        }
    }
    Transform {
        rotation,
        translation,
    }
}

/// The curvature of a polyline at each point, 1/mm: at an inner point the curvature of
/// the circle through it and its two neighbours (Menger curvature 4·area / (|a|·|b|·|c|),
/// exact for points on a circle); an end point takes its neighbour's value. Fewer than
/// three points, or coincident neighbours, give 0.
pub fn polyline_curvature(points: &[[f64; 3]], out: &mut Vec<f32>) {
    out.clear();
    let n = points.len();
    if n < 3 {
        out.resize(n, 0.0);
        return;
    }
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let len = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    out.push(0.0);
    for w in points.windows(3) {
        let (u, v) = (sub(w[1], w[0]), sub(w[2], w[1]));
        let cross = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        // 4 · area = 2 |u × v|.
        let denominator = len(u) * len(v) * len(sub(w[2], w[0]));
        let k = if denominator > 0.0 {
            2.0 * len(cross) / denominator
        } else {
            0.0
        };
        out.push(k as f32);
    }
    out.push(out[n - 2]);
    out[0] = out[1];
}

/// Device names and options of the shape messages.
#[derive(Debug, Clone)]
pub struct Devices {
    /// The `POLYDATA` device (the centreline).
    pub shape: DeviceName,
    /// The `TRANSFORM` device (the tip pose).
    pub tip: DeviceName,
    /// Add the curvature point attribute to the `POLYDATA`.
    pub curvature: bool,
}

/// Default device name of the centreline `POLYDATA`.
pub const DEFAULT_SHAPE_DEVICE: &str = "BraggShape";
/// Default device name of the tip `TRANSFORM`.
pub const DEFAULT_TIP_DEVICE: &str = "BraggTip";

impl Default for Devices {
    fn default() -> Devices {
        Devices {
            shape: DeviceName(DEFAULT_SHAPE_DEVICE.to_owned()),
            tip: DeviceName(DEFAULT_TIP_DEVICE.to_owned()),
            curvature: true,
        }
    }
}

/// The `POLYDATA` of a shape (one line cell through the centreline, and the curvature
/// attribute when asked for).
///
/// # Errors
/// None in practice: the points are capped at [`MAX_POINTS`](crate::codec::MAX_POINTS)
/// and the one cell indexes exactly them.
pub fn shape_polydata(shape: &Shape, curvature: bool) -> Result<PolyData, PolyDataError> {
    let points: Vec<[f32; 3]> = shape
        .centerline_mm
        .iter()
        .take(crate::codec::MAX_POINTS)
        .map(|p| p.map(|v| v as f32))
        .collect();
    let mut attributes = Vec::new();
    if curvature {
        let mut k = Vec::with_capacity(points.len());
        polyline_curvature(&shape.centerline_mm[..points.len()], &mut k);
        // The name is a valid constant.
        if let Ok(a) = PointScalars::new(CURVATURE_ATTRIBUTE, k) {
            attributes.push(a);
        }
    }
    PolyData::polyline(points, attributes)
}

/// Append the two messages of a shape to `out`: the `POLYDATA`, then the `TRANSFORM`.
pub fn encode_shape(out: &mut Vec<u8>, shape: &Shape, devices: &Devices, timestamp: Timestamp) {
    if let Ok(polydata) = shape_polydata(shape, devices.curvature) {
        polydata.encode(out, &devices.shape, timestamp);
    }
    tip_pose(shape.tip_mm, shape.tip_rotation).encode(out, &devices.tip, timestamp);
}
