//! Frames in, arrays out: a batch of frames split over threads, one engine each, with the
//! GIL released. Nothing here computes a number of its own: every value is a field of the
//! engine's `Frame` (or `Spread`), converted exactly as `bragg reconstruct` converts it
//! for its JSON output, so the two agree bit for bit.

use bragg::engine::{Engine, FrameError, Geometry, Plan};

/// The f64 outputs, in buffer order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum F {
    Tip,
    TipAngleDeg,
    Centerline,
    Curvature,
    DirectionDeg,
    CurvatureVector,
    CdmArc,
    CdmCurvatureVector,
    RawCurvature,
    RawDirectionDeg,
    TemperatureTerm,
    TemperatureK,
    TwistRate,
    MaxStrain,
    ProfileMaxCurvature,
    ExtrapolatedProximal,
    ExtrapolatedDistal,
    MaxOutOfPlane,
    TipStd,
    PointStd,
}

/// How many f64 outputs there are.
pub const F_COUNT: usize = F::PointStd as usize + 1;

/// The boolean outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum B {
    Ok,
    InSegment,
    StrainExceeded,
    ProfileStrainExceeded,
}

/// How many boolean outputs there are.
pub const B_COUNT: usize = B::ProfileStrainExceeded as usize + 1;

/// The sizes of one frame's outputs.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    /// Centreline points.
    pub points: usize,
    /// 2 (planar) or 3 (spatial).
    pub dim: usize,
    /// Nodes.
    pub nodes: usize,
    /// Spread computed?
    pub uncertainty: bool,
    /// Centreline points written (else only the tip and the node values)?
    pub centerline: bool,
}

impl Layout {
    /// The layout of `plan`'s frames.
    pub fn of(plan: &Plan, uncertainty: bool, centerline: bool) -> Layout {
        Layout {
            points: plan.samples().get(),
            dim: match plan.geometry() {
                Geometry::Planar => 2,
                Geometry::Spatial { .. } => 3,
            },
            nodes: plan.nodes().len(),
            uncertainty,
            centerline,
        }
    }

    /// Per-frame width of an f64 output.
    pub fn width(&self, f: F) -> usize {
        let (p, d, n) = (self.points, self.dim, self.nodes);
        match f {
            F::Tip => d,
            F::Centerline => p * d * usize::from(self.centerline),
            F::Curvature
            | F::DirectionDeg
            | F::CdmArc
            | F::RawCurvature
            | F::RawDirectionDeg
            | F::TemperatureTerm
            | F::TemperatureK
            | F::TwistRate => n,
            F::CurvatureVector | F::CdmCurvatureVector => 2 * n,
            F::TipStd => usize::from(self.uncertainty),
            F::PointStd => p * usize::from(self.uncertainty),
            F::TipAngleDeg
            | F::MaxStrain
            | F::ProfileMaxCurvature
            | F::ExtrapolatedProximal
            | F::ExtrapolatedDistal
            | F::MaxOutOfPlane => 1,
        }
    }

    /// Per-frame width of a boolean output.
    pub fn bwidth(&self, b: B) -> usize {
        match b {
            B::InSegment => self.nodes,
            B::Ok | B::StrainExceeded | B::ProfileStrainExceeded => 1,
        }
    }
}

const ALL_F: [F; F_COUNT] = [
    F::Tip,
    F::TipAngleDeg,
    F::Centerline,
    F::Curvature,
    F::DirectionDeg,
    F::CurvatureVector,
    F::CdmArc,
    F::CdmCurvatureVector,
    F::RawCurvature,
    F::RawDirectionDeg,
    F::TemperatureTerm,
    F::TemperatureK,
    F::TwistRate,
    F::MaxStrain,
    F::ProfileMaxCurvature,
    F::ExtrapolatedProximal,
    F::ExtrapolatedDistal,
    F::MaxOutOfPlane,
    F::TipStd,
    F::PointStd,
];

const ALL_B: [B; B_COUNT] = [
    B::Ok,
    B::InSegment,
    B::StrainExceeded,
    B::ProfileStrainExceeded,
];

/// Every output of a batch, frame after frame (rejected frames: NaN, false, −1, and
/// their error).
pub struct Outputs {
    /// f64 outputs, indexed by `F as usize`.
    pub f: Vec<Vec<f64>>,
    /// Boolean outputs, indexed by `B as usize`.
    pub b: Vec<Vec<bool>>,
    /// Column of the largest strain (−1 for a rejected frame).
    pub max_strain_column: Vec<i64>,
    /// The error of each rejected frame.
    pub errors: Vec<Option<String>>,
}

impl Outputs {
    /// Buffers for `frames` frames: zeroed (the allocator's zeroed pages, written once
    /// by the frames); a rejected frame's rows are set to NaN when it is rejected.
    pub fn new(layout: &Layout, frames: usize) -> Outputs {
        Outputs {
            f: ALL_F
                .iter()
                .map(|&f| vec![0.0; layout.width(f) * frames])
                .collect(),
            b: ALL_B
                .iter()
                .map(|&b| vec![false; layout.bwidth(b) * frames])
                .collect(),
            max_strain_column: vec![-1; frames],
            errors: vec![None; frames],
        }
    }

    /// Take the buffer of `f` out (left empty).
    pub fn take(&mut self, f: F) -> Vec<f64> {
        std::mem::take(&mut self.f[f as usize])
    }

    /// Take the buffer of `b` out (left empty).
    pub fn take_bool(&mut self, b: B) -> Vec<bool> {
        std::mem::take(&mut self.b[b as usize])
    }
}

/// The mutable view of a run of frames in [`Outputs`].
struct Chunk<'a> {
    f: Vec<&'a mut [f64]>,
    b: Vec<&'a mut [bool]>,
    max_strain_column: &'a mut [i64],
    errors: &'a mut [Option<String>],
}

impl<'a> Chunk<'a> {
    fn of(out: &'a mut Outputs) -> Chunk<'a> {
        Chunk {
            f: out.f.iter_mut().map(Vec::as_mut_slice).collect(),
            b: out.b.iter_mut().map(Vec::as_mut_slice).collect(),
            max_strain_column: &mut out.max_strain_column,
            errors: &mut out.errors,
        }
    }

    /// Split off the first `frames` frames.
    fn split(self, layout: &Layout, frames: usize) -> (Chunk<'a>, Chunk<'a>) {
        let mut fa = Vec::with_capacity(F_COUNT);
        let mut fb = Vec::with_capacity(F_COUNT);
        for (s, &f) in self.f.into_iter().zip(&ALL_F) {
            let (a, b) = s.split_at_mut(layout.width(f) * frames);
            fa.push(a);
            fb.push(b);
        }
        let mut ba = Vec::with_capacity(B_COUNT);
        let mut bb = Vec::with_capacity(B_COUNT);
        for (s, &b) in self.b.into_iter().zip(&ALL_B) {
            let (x, y) = s.split_at_mut(layout.bwidth(b) * frames);
            ba.push(x);
            bb.push(y);
        }
        let (ma, mb) = self.max_strain_column.split_at_mut(frames);
        let (ea, eb) = self.errors.split_at_mut(frames);
        (
            Chunk {
                f: fa,
                b: ba,
                max_strain_column: ma,
                errors: ea,
            },
            Chunk {
                f: fb,
                b: bb,
                max_strain_column: mb,
                errors: eb,
            },
        )
    }

    fn row(&mut self, layout: &Layout, f: F, i: usize) -> &mut [f64] {
        let w = layout.width(f);
        &mut self.f[f as usize][i * w..(i + 1) * w]
    }

    fn brow(&mut self, layout: &Layout, b: B, i: usize) -> &mut [bool] {
        let w = layout.bwidth(b);
        &mut self.b[b as usize][i * w..(i + 1) * w]
    }
}

/// What a batch runs with.
pub struct Batch<'a> {
    /// The plan (each thread's engine gets a copy).
    pub plan: &'a Plan,
    /// The reference wavelengths, when not the plan's.
    pub reference_nm: Option<&'a [f64]>,
    /// Noise σ of the spread, pm (`None`: no spread).
    pub uncertainty_pm: Option<f64>,
    /// Write each frame's centreline?
    pub centerline: bool,
    /// Threads (≥ 1).
    pub threads: usize,
}

/// Frames per thread below which a batch is not split further.
pub const MIN_FRAMES_PER_THREAD: usize = 256;

/// The threads a batch of `frames` frames uses when the caller does not say: the
/// machine's parallelism, at most one thread per [`MIN_FRAMES_PER_THREAD`] frames.
pub fn default_threads(frames: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    cores.min(frames.div_ceil(MIN_FRAMES_PER_THREAD)).max(1)
}

/// A reference the engine refuses, in the words of `bragg reconstruct --reference`.
pub fn reference_error(e: &FrameError, plan: &Plan) -> String {
    match *e {
        FrameError::BadReference { column, value_nm } => format!(
            "column `{}`: the reference wavelength {value_nm} nm is not a finite positive number",
            plan.columns().get(column).map_or("?", String::as_str),
        ),
        ref other => other.to_string(),
    }
}

/// An engine for `batch`.
///
/// # Errors
/// A reference the engine refuses, in words.
pub fn engine(batch: &Batch<'_>) -> Result<Engine, String> {
    let mut engine = Engine::new(batch.plan.clone());
    if let Some(reference) = batch.reference_nm {
        engine
            .set_reference(reference)
            .map_err(|e| reference_error(&e, batch.plan))?;
    }
    Ok(engine)
}

/// Reconstruct `wavelengths` (frames of `plan.columns.len()` values, row after row).
///
/// # Errors
/// A reference the engine refuses (nothing reconstructed). Bad frames are not errors:
/// they are recorded in the outputs and the batch goes on.
pub fn run(batch: &Batch<'_>, wavelengths: &[f64]) -> Result<Outputs, String> {
    let columns = batch.plan.columns().len().max(1);
    let frames = wavelengths.len() / columns;
    let layout = Layout::of(batch.plan, batch.uncertainty_pm.is_some(), batch.centerline);
    let mut out = Outputs::new(&layout, frames);
    let threads = batch.threads.clamp(1, frames.max(1));
    let mut engines = (0..threads)
        .map(|_| engine(batch))
        .collect::<Result<Vec<_>, _>>()?;
    let per = frames.div_ceil(threads);
    let mut rest = Chunk::of(&mut out);
    let mut jobs = Vec::with_capacity(threads);
    for t in 0..threads {
        let start = (t * per).min(frames);
        let count = per.min(frames - start);
        let (chunk, tail) = rest.split(&layout, count);
        rest = tail;
        jobs.push((
            chunk,
            &wavelengths[start * columns..(start + count) * columns],
        ));
    }
    if threads == 1 {
        if let (Some((chunk, w)), Some(engine)) = (jobs.pop(), engines.first_mut()) {
            work(engine, batch, &layout, w, chunk);
        }
    } else {
        std::thread::scope(|scope| {
            for ((chunk, w), engine) in jobs.into_iter().zip(engines.iter_mut()) {
                let layout = &layout;
                scope.spawn(move || work(engine, batch, layout, w, chunk));
            }
        });
    }
    Ok(out)
}

/// Degrees from radians; a negative zero becomes 0 (as `bragg reconstruct` prints it).
fn degrees(rad: f64) -> f64 {
    rad.to_degrees() + 0.0
}

fn work(engine: &mut Engine, batch: &Batch<'_>, layout: &Layout, w: &[f64], mut out: Chunk<'_>) {
    let columns = batch.plan.columns().len().max(1);
    let plan = batch.plan;
    let kt = plan.temperature_coefficient_per_k();
    let d = layout.dim;
    for (i, frame_nm) in w.chunks_exact(columns).enumerate() {
        let spread = match batch.uncertainty_pm {
            None => engine.reconstruct(frame_nm).map(|_| None),
            Some(sigma) => engine.uncertainty(frame_nm, sigma).map(Some),
        };
        let spread = match spread {
            Ok(spread) => spread,
            Err(e) => {
                out.errors[i] = Some(bragg::eval::describe_frame_error(&e, plan));
                for f in ALL_F {
                    out.row(layout, f, i).fill(f64::NAN);
                }
                continue;
            }
        };
        let frame = engine.frame();
        out.brow(layout, B::Ok, i)[0] = true;
        out.row(layout, F::Tip, i).copy_from_slice(&frame.tip[..d]);
        out.row(layout, F::TipAngleDeg, i)[0] = frame.tip_angle_rad.to_degrees();
        for (dst, p) in out
            .row(layout, F::Centerline, i)
            .chunks_exact_mut(d)
            .zip(&frame.centerline)
        {
            dst.copy_from_slice(&p[..d]);
        }
        for (j, n) in frame.nodes.iter().enumerate() {
            out.row(layout, F::Curvature, i)[j] = n.curvature_per_mm + 0.0;
            out.row(layout, F::DirectionDeg, i)[j] = degrees(n.direction_rad);
            out.row(layout, F::CurvatureVector, i)[2 * j..2 * j + 2]
                .copy_from_slice(&n.curvature_vector.map(|v| v + 0.0));
            out.row(layout, F::CdmArc, i)[j] = n.cdm_arc_mm;
            out.row(layout, F::CdmCurvatureVector, i)[2 * j..2 * j + 2]
                .copy_from_slice(&n.cdm_curvature_vector);
            out.row(layout, F::RawCurvature, i)[j] = n.raw_curvature_per_mm;
            out.row(layout, F::RawDirectionDeg, i)[j] = degrees(n.raw_direction_rad);
            out.row(layout, F::TemperatureTerm, i)[j] = n.temperature_term + 0.0;
            out.row(layout, F::TemperatureK, i)[j] = if plan.temperature() && kt != 0.0 {
                n.temperature_term / kt
            } else {
                f64::NAN
            };
            out.row(layout, F::TwistRate, i)[j] = n.twist_rate_rad_per_mm;
            out.brow(layout, B::InSegment, i)[j] = n.in_segment;
        }
        let g = &frame.diagnostics;
        out.row(layout, F::MaxStrain, i)[0] = g.max_strain;
        out.max_strain_column[i] = i64::try_from(g.max_strain_column).unwrap_or(-1);
        out.row(layout, F::ProfileMaxCurvature, i)[0] = g.profile_max_curvature_per_mm;
        out.row(layout, F::ExtrapolatedProximal, i)[0] = g.extrapolated_proximal_mm;
        out.row(layout, F::ExtrapolatedDistal, i)[0] = g.extrapolated_distal_mm;
        out.row(layout, F::MaxOutOfPlane, i)[0] = g.max_out_of_plane_per_mm;
        out.brow(layout, B::StrainExceeded, i)[0] = g.strain_exceeded();
        out.brow(layout, B::ProfileStrainExceeded, i)[0] = g.profile_strain_exceeded();
        if let Some(s) = spread {
            out.row(layout, F::TipStd, i)[0] = s.tip_std_mm;
            for (dst, v) in out
                .row(layout, F::PointStd, i)
                .iter_mut()
                .zip(&s.point_std_mm)
            {
                *dst = *v;
            }
        }
    }
}
