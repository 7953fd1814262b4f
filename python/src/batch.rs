//! Frames in, arrays out: a batch of frames split over threads, one engine each, with the
//! GIL released. Nothing here computes a number of its own: every value is a field of the
//! engine's `Frame` (or `Spread`), converted exactly as `bragg reconstruct` converts it
//! for its JSON output, so the two agree bit for bit.

use bragg::engine::{Engine, FrameError, Geometry, MechanicsStatus, Plan};
use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Mutex;

/// f64 outputs at least this large (bytes) are kept for reuse: a large batch's (every one
/// is written whole by the frames; smaller ones come from the allocator's free lists).
const CACHED_MIN_BYTES: usize = 64 << 10;
/// A run's centrelines at least this large (bytes) are written with non-temporal stores:
/// larger than a core's cache, so better not left in it.
const STREAM_MIN_BYTES: usize = 1 << 20;
/// At most this many bytes of cached arrays nobody else holds (the memory the cache keeps
/// alive), and at most this many arrays tracked (those still held elsewhere cost nothing
/// but their place in the list): `r = sensor.reconstruct(w)` in a loop reuses the arrays
/// of the result it replaces.
const CACHED_MAX_BYTES: usize = 256 << 20;
const CACHED_MAX_ARRAYS: usize = 64;

/// Large output arrays handed out before, kept so that their memory can serve a later
/// batch once nothing else refers to them (the cache's reference the only one left).
///
/// Memory that is new to the process costs as much as writing it: the kernel faults it in
/// and zeroes it first (a fifth of a 10 000-frame batch). A batch's centreline is written
/// whole (every point of every frame; a rejected frame's row NaN), so an array nobody
/// holds any more can be written over without zeroing; one that is still referred to
/// (a result, a view, a buffer export all count) is never touched. Oldest first out.
static CACHE: Mutex<Vec<Py<PyArrayDyn<f64>>>> = Mutex::new(Vec::new());

/// Is the cache's reference to `a` the only one?
///
/// (`get_refcnt` is deprecated in favour of the `unsafe` `ffi::Py_REFCNT`, which this
/// crate's lints forbid; on the GIL builds the abi3 wheel targets the two are the same
/// read.)
#[allow(deprecated)]
fn unreferenced(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    a.get_refcnt() == 1
}

/// An f64 array of `shape` for outputs that the batch writes whole: a free cached array of
/// that shape, or new zeros (kept in the cache when large).
///
/// The cache's lock is held only for list operations and reads of reference counts,
/// shapes and flags: NumPy releases the GIL while it allocates a large array, and
/// dropping an array may free memory, so both happen with the lock released (a thread
/// holding the lock while waiting for the GIL, and another holding the GIL while waiting
/// for the lock, would deadlock).
fn whole_output<'py>(py: Python<'py>, shape: &[usize]) -> Bound<'py, PyArrayDyn<f64>> {
    let bytes = shape.iter().product::<usize>() * std::mem::size_of::<f64>();
    if !(CACHED_MIN_BYTES..=CACHED_MAX_BYTES).contains(&bytes) {
        return PyArrayDyn::zeros(py, IxDyn(shape), false);
    }
    loop {
        // Only the cache refers to it: take it out of the list.
        let candidate = {
            let mut cache = lock_cache();
            cache
                .iter()
                .position(|a| {
                    let a = a.bind(py);
                    unreferenced(a) && a.shape() == shape && a.is_contiguous()
                })
                .map(|i| cache.remove(i))
        };
        let Some(candidate) = candidate else {
            break;
        };
        let array = candidate.bind(py).clone();
        // It can still be written (not made read-only): reused, the most recently used
        // last. Otherwise it is let go.
        if array.try_readwrite().is_ok() {
            lock_cache().push(candidate);
            return array;
        }
    }
    let array = PyArrayDyn::zeros(py, IxDyn(shape), false);
    let evicted = {
        let mut cache = lock_cache();
        cache.push(array.clone().unbind());
        evict(py, &mut cache)
    };
    drop(evicted);
    array
}

fn lock_cache() -> std::sync::MutexGuard<'static, Vec<Py<PyArrayDyn<f64>>>> {
    CACHE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Bound the cache (see [`CACHED_MAX_BYTES`], [`CACHED_MAX_ARRAYS`]); returns the arrays
/// taken out, for the caller to drop once the lock is released.
fn evict(py: Python<'_>, cache: &mut Vec<Py<PyArrayDyn<f64>>>) -> Vec<Py<PyArrayDyn<f64>>> {
    let size = |a: &Py<PyArrayDyn<f64>>| a.bind(py).len() * std::mem::size_of::<f64>();
    let mut out = Vec::new();
    // The memory kept: the least recently used free arrays go first.
    loop {
        let free: usize = cache
            .iter()
            .filter(|a| unreferenced(a.bind(py)))
            .map(size)
            .sum();
        if free <= CACHED_MAX_BYTES {
            break;
        }
        match cache.iter().position(|a| unreferenced(a.bind(py))) {
            Some(i) => out.push(cache.remove(i)),
            None => break,
        }
    }
    // The list: arrays still held elsewhere leave it first (nothing is freed), then the
    // least recently used.
    while cache.len() > CACHED_MAX_ARRAYS {
        let i = cache
            .iter()
            .position(|a| !unreferenced(a.bind(py)))
            .unwrap_or(0);
        out.push(cache.remove(i));
    }
    out
}

/// Let go of every cached array (`bragg.release_cached_arrays()`); returns the bytes that
/// were kept for reuse (those still in use elsewhere stay alive there).
pub fn release_cached_arrays(py: Python<'_>) -> usize {
    let all = std::mem::take(&mut *lock_cache());
    let bytes = all
        .iter()
        .filter(|a| unreferenced(a.bind(py)))
        .map(|a| a.bind(py).len() * std::mem::size_of::<f64>())
        .sum();
    drop(all);
    bytes
}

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
    ChiSquared,
    CableMoment,
    CableTension,
    MechanicsLoads,
}

/// How many f64 outputs there are.
pub const F_COUNT: usize = F::MechanicsLoads as usize + 1;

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
    /// The mechanics fit's loads (`interpolation: mechanics`), else `None`.
    pub loads: Option<usize>,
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
            loads: plan.mechanics().map(|m| m.loads.len()),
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
            F::ChiSquared | F::CableMoment | F::CableTension => usize::from(self.loads.is_some()),
            F::MechanicsLoads => self.loads.unwrap_or(0),
            F::PointStd => p * usize::from(self.uncertainty),
            F::TipAngleDeg
            | F::MaxStrain
            | F::ProfileMaxCurvature
            | F::ExtrapolatedProximal
            | F::ExtrapolatedDistal
            | F::MaxOutOfPlane => 1,
        }
    }

    /// The shape of an f64 output's array for `frames` frames (an output not computed:
    /// `(frames, 0)`).
    pub fn shape(&self, f: F, frames: usize) -> Vec<usize> {
        let (p, d, n) = (self.points, self.dim, self.nodes);
        match (f, self.width(f)) {
            (_, 0) => vec![frames, 0],
            (F::Tip, _) => vec![frames, d],
            (F::Centerline, _) => vec![frames, p, d],
            (F::CurvatureVector | F::CdmCurvatureVector, _) => vec![frames, n, 2],
            (F::PointStd, _) => vec![frames, p],
            (F::MechanicsLoads, w) => vec![frames, w],
            (_, 1) => vec![frames],
            (_, w) => vec![frames, w],
        }
    }

    /// The shape of a boolean output's array for `frames` frames.
    pub fn bshape(&self, b: B, frames: usize) -> Vec<usize> {
        match self.bwidth(b) {
            1 => vec![frames],
            w => vec![frames, w],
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
    F::ChiSquared,
    F::CableMoment,
    F::CableTension,
    F::MechanicsLoads,
];

const ALL_B: [B; B_COUNT] = [
    B::Ok,
    B::InSegment,
    B::StrainExceeded,
    B::ProfileStrainExceeded,
];

/// Every output of a batch, frame after frame, in the NumPy arrays the caller gets
/// (rejected frames: NaN, false, −1, and their error).
///
/// The arrays are NumPy's own, allocated once per batch with their final shapes (NumPy
/// asks the kernel for transparent huge pages for large arrays, which makes the first
/// write of a 56 MB centreline cheap), and the engines write into disjoint runs of their
/// rows: nothing is copied after the engine's frame.
pub struct Outputs<'py> {
    /// f64 outputs, indexed by `F as usize`.
    f: Vec<Bound<'py, PyArrayDyn<f64>>>,
    /// Boolean outputs, indexed by `B as usize`.
    b: Vec<Bound<'py, PyArrayDyn<bool>>>,
    /// Column of the largest strain (−1 for a rejected frame), shape (frames,).
    max_strain_column: Bound<'py, PyArrayDyn<i64>>,
    /// The error of each rejected frame.
    pub errors: Vec<Option<String>>,
    /// The mechanics fit's outcome per frame (`None`: rejected, or no mechanics).
    pub status: Vec<Option<MechanicsStatus>>,
    /// The mechanics fit's Gauss–Newton iterations per frame (−1: rejected, or none).
    pub iterations: Vec<i64>,
}

impl<'py> Outputs<'py> {
    /// Arrays for `frames` frames, written once by the frames: the f64 outputs, which every
    /// frame writes whole, from [`whole_output`] (a large one may be a cached array
    /// nothing refers to any more), the others zeroed; a rejected frame's rows are set to
    /// NaN (its strain column to −1, its flags false) when it is rejected.
    pub fn new(py: Python<'py>, layout: &Layout, frames: usize) -> Outputs<'py> {
        Outputs {
            f: ALL_F
                .iter()
                // Every f64 output is written whole by every frame (a rejected one: NaN).
                .map(|&f| whole_output(py, &layout.shape(f, frames)))
                .collect(),
            b: ALL_B
                .iter()
                .map(|&b| PyArrayDyn::zeros(py, IxDyn(&layout.bshape(b, frames)), false))
                .collect(),
            max_strain_column: PyArrayDyn::zeros(py, IxDyn(&[frames]), false),
            errors: vec![None; frames],
            status: vec![None; frames],
            iterations: vec![-1; frames],
        }
    }

    /// The arrays of an earlier result, to be written over (`reconstruct(out=…)`): in
    /// `F` and `B` order, named (`None`: an output the result does not have); an output
    /// this batch does not write is allocated empty, then the strain columns. Each must
    /// have the shape this batch's outputs have; the run checks that they are writeable
    /// and not in use elsewhere (the input frames, for one).
    ///
    /// # Errors
    /// A missing output, or an array of another type or shape, naming it.
    pub fn reuse(
        py: Python<'py>,
        layout: &Layout,
        frames: usize,
        f: Vec<(&str, Option<Bound<'py, PyAny>>)>,
        b: Vec<(&str, Option<Bound<'py, PyAny>>)>,
        max_strain_column: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Outputs<'py>> {
        fn take<'py, T: numpy::Element>(
            name: &str,
            array: Option<Bound<'py, PyAny>>,
            shape: &[usize],
            fresh: impl FnOnce() -> Bound<'py, PyArrayDyn<T>>,
        ) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
            if shape.contains(&0) {
                return Ok(fresh()); // nothing to write (nor to keep: `None` in the result)
            }
            let Some(array) = array else {
                return Err(PyValueError::new_err(format!(
                    "out: the result has no `{name}`; reuse a result made with the same \
                     `uncertainty` and `centerline`"
                )));
            };
            let array = array.cast_into::<PyArrayDyn<T>>().map_err(|_| {
                PyValueError::new_err(format!(
                    "out: `{name}` is not an array of {}",
                    std::any::type_name::<T>()
                ))
            })?;
            if array.shape() != shape {
                return Err(PyValueError::new_err(format!(
                    "out: `{name}` has shape {:?}, this batch needs {shape:?}; reuse a result \
                     of as many frames, made with the same `uncertainty` and `centerline`",
                    array.shape()
                )));
            }
            Ok(array)
        }
        Ok(Outputs {
            f: f.into_iter()
                .zip(ALL_F)
                .map(|((name, a), which)| {
                    let shape = layout.shape(which, frames);
                    take(name, a, &shape, || {
                        PyArrayDyn::zeros(py, IxDyn(&shape), false)
                    })
                })
                .collect::<PyResult<_>>()?,
            b: b.into_iter()
                .zip(ALL_B)
                .map(|((name, a), which)| {
                    let shape = layout.bshape(which, frames);
                    take(name, a, &shape, || {
                        PyArrayDyn::zeros(py, IxDyn(&shape), false)
                    })
                })
                .collect::<PyResult<_>>()?,
            max_strain_column: take("max_strain_column", max_strain_column, &[frames], || {
                PyArrayDyn::zeros(py, IxDyn(&[frames]), false)
            })?,
            errors: vec![None; frames],
            status: vec![None; frames],
            iterations: vec![-1; frames],
        })
    }

    /// The array of `f`, shaped (frames, …).
    pub fn array(&self, f: F) -> Py<PyAny> {
        self.f[f as usize].clone().into_any().unbind()
    }

    /// The array of `b`, shaped (frames, …).
    pub fn bools(&self, b: B) -> Py<PyAny> {
        self.b[b as usize].clone().into_any().unbind()
    }

    /// The column of each frame's largest strain, shape (frames,).
    pub fn max_strain_column(&self) -> Py<PyAny> {
        self.max_strain_column.clone().into_any().unbind()
    }
}

/// The mutable view of a run of frames in [`Outputs`].
struct Chunk<'a> {
    f: Vec<&'a mut [f64]>,
    b: Vec<&'a mut [bool]>,
    max_strain_column: &'a mut [i64],
    errors: &'a mut [Option<String>],
    status: &'a mut [Option<MechanicsStatus>],
    iterations: &'a mut [i64],
}

impl<'a> Chunk<'a> {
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
        let (sa, sb) = self.status.split_at_mut(frames);
        let (ia, ib) = self.iterations.split_at_mut(frames);
        (
            Chunk {
                f: fa,
                b: ba,
                max_strain_column: ma,
                errors: ea,
                status: sa,
                iterations: ia,
            },
            Chunk {
                f: fb,
                b: bb,
                max_strain_column: mb,
                errors: eb,
                status: sb,
                iterations: ib,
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

/// Frames a thread takes at a time. A batch is cut into runs of this many frames, and
/// each thread takes the next run as it finishes its last, so a thread that gets less of
/// the processor (a core busy with something else, a virtual CPU the host holds back)
/// does less of the batch instead of holding the others up at the end. Each run starts
/// with [`Engine::forget_warm_start`], so the results are the same however the runs are
/// shared out — on any number of threads. (A run of 256 reference frames is ≈ 0.35 ms of
/// work; taking one is a lock.)
pub const RUN_FRAMES: usize = 256;

/// The threads a batch of `frames` frames uses when the caller does not say: the
/// machine's parallelism, at most one thread per run of [`RUN_FRAMES`] frames.
pub fn default_threads(frames: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    cores.min(frames.div_ceil(RUN_FRAMES)).max(1)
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

/// Reconstruct `wavelengths` (frames of `plan.columns.len()` values, row after row) into
/// fresh NumPy arrays, the GIL released while the engines run.
///
/// # Errors
/// A reference the engine refuses (`ValueError`, nothing reconstructed). Bad frames are
/// not errors: they are recorded in the outputs and the batch goes on.
pub fn run<'py>(
    py: Python<'py>,
    batch: &Batch<'_>,
    wavelengths: &[f64],
    out: Option<Outputs<'py>>,
) -> PyResult<Outputs<'py>> {
    let columns = batch.plan.columns().len().max(1);
    let frames = wavelengths.len() / columns;
    let layout = Layout::of(batch.plan, batch.uncertainty_pm.is_some(), batch.centerline);
    let threads = batch.threads.clamp(1, frames.div_ceil(RUN_FRAMES).max(1));
    let mut engines = (0..threads)
        .map(|_| engine(batch))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| PyValueError::new_err(format!("reference_nm: {e}")))?;
    let mut out = match out {
        Some(out) => out,
        None => Outputs::new(py, &layout, frames),
    };
    let in_use = |e: numpy::BorrowError| {
        PyValueError::new_err(format!(
            "out: an array of the result cannot be written ({e}): it is read-only, or in \
             use as an input"
        ))
    };
    let mut f_guards: Vec<_> = out
        .f
        .iter()
        .map(PyArrayMethods::try_readwrite)
        .collect::<Result<_, _>>()
        .map_err(in_use)?;
    let mut b_guards: Vec<_> = out
        .b
        .iter()
        .map(PyArrayMethods::try_readwrite)
        .collect::<Result<_, _>>()
        .map_err(in_use)?;
    let mut m_guard = out.max_strain_column.try_readwrite().map_err(in_use)?;
    let slice_error = |e: numpy::AsSliceError| {
        PyValueError::new_err(format!(
            "out: an array of the result is not contiguous ({e})"
        ))
    };
    let mut rest = Chunk {
        f: f_guards
            .iter_mut()
            .map(|g| g.as_slice_mut())
            .collect::<Result<_, _>>()
            .map_err(slice_error)?,
        b: b_guards
            .iter_mut()
            .map(|g| g.as_slice_mut())
            .collect::<Result<_, _>>()
            .map_err(slice_error)?,
        max_strain_column: m_guard.as_slice_mut().map_err(slice_error)?,
        errors: &mut out.errors,
        status: &mut out.status,
        iterations: &mut out.iterations,
    };
    // Runs of RUN_FRAMES frames, taken by the threads in turn as each finishes its last.
    let streaming =
        layout.width(F::Centerline) * frames * std::mem::size_of::<f64>() >= STREAM_MIN_BYTES;
    let mut runs = Vec::with_capacity(frames.div_ceil(RUN_FRAMES));
    let mut start = 0;
    while start < frames {
        let count = RUN_FRAMES.min(frames - start);
        let (chunk, tail) = rest.split(&layout, count);
        rest = tail;
        runs.push((
            chunk,
            &wavelengths[start * columns..(start + count) * columns],
        ));
        start += count;
    }
    let queue = Mutex::new(runs.into_iter());
    let next = || {
        queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .next()
    };
    let worker = |engine: &mut Engine| {
        while let Some((chunk, w)) = next() {
            engine.forget_warm_start();
            frames_into(engine, batch, &layout, w, chunk, streaming);
        }
        #[cfg(target_arch = "x86_64")]
        streamed::fence();
    };
    py.detach(|| {
        if let Some((first, others)) = engines.split_first_mut() {
            std::thread::scope(|scope| {
                for engine in others {
                    scope.spawn(|| worker(engine));
                }
                worker(first);
            });
        }
    });
    drop((f_guards, b_guards, m_guard));
    Ok(out)
}

/// Degrees from radians; a negative zero becomes 0 (as `bragg reconstruct` prints it).
fn degrees(rad: f64) -> f64 {
    rad.to_degrees() + 0.0
}

/// Write a frame's centreline points (their first `d` coordinates) into its row.
///
/// A batch's centrelines are the bulk of its output (56 MB for 10 000 frames of 351
/// points) and are not read again by the batch: on x86-64, when a run's centrelines are
/// larger than a core's cache (`streaming`, [`STREAM_MIN_BYTES`] and up; smaller ones
/// are better left in the cache for the caller), they are written with non-temporal
/// stores, which go to memory without first reading each cache line in and
/// without evicting the engine's working set. Point by point with the width known at
/// compile time elsewhere: a `copy_from_slice` of a run-time width is a `memcpy` call per
/// point, which costs more than the walk. The values are the same either way.
fn store_points(row: &mut [f64], points: &[[f64; 3]], d: usize, streaming: bool) {
    #[cfg(target_arch = "x86_64")]
    if streaming && streamed::store(row, points, d) {
        return;
    }
    if d == 2 {
        for (dst, p) in row.as_chunks_mut::<2>().0.iter_mut().zip(points) {
            *dst = [p[0], p[1]];
        }
    } else {
        for (dst, p) in row.as_chunks_mut::<3>().0.iter_mut().zip(points) {
            *dst = *p;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod streamed {
    use std::arch::x86_64::{__m128d, _mm_set_pd, _mm_sfence, _mm_stream_pd, _mm_stream_si64};

    /// Non-temporal stores of the points into `row` (SSE2, which every x86-64 has); false
    /// (nothing written) when `row` does not have the points' length or, for 2-D points,
    /// is not 16-byte aligned.
    pub fn store(row: &mut [f64], points: &[[f64; 3]], d: usize) -> bool {
        if row.len() != d * points.len() {
            return false;
        }
        if d == 2 {
            if !(row.as_ptr() as usize).is_multiple_of(16) {
                return false;
            }
            for (dst, p) in row.as_chunks_mut::<2>().0.iter_mut().zip(points) {
                // SAFETY: SSE2 is part of every x86-64 processor; `dst` is two writable f64,
                // 16 bytes, at a 16-byte aligned address (the row is aligned and each point
                // is 16 bytes).
                unsafe {
                    let v: __m128d = _mm_set_pd(p[1], p[0]);
                    _mm_stream_pd(dst.as_mut_ptr(), v);
                }
            }
        } else if d == 3 {
            for (dst, p) in row.as_chunks_mut::<3>().0.iter_mut().zip(points) {
                for (x, &v) in dst.iter_mut().zip(p) {
                    // SAFETY: `x` is one writable, 8-byte aligned f64; the store writes its
                    // bits (`to_bits` as i64), nothing else.
                    unsafe {
                        _mm_stream_si64(std::ptr::from_mut(x).cast::<i64>(), v.to_bits() as i64)
                    };
                }
            }
        } else {
            return false;
        }
        true
    }

    /// Order the non-temporal stores before whatever the thread does next (its results are
    /// read by another thread once it is joined).
    pub fn fence() {
        // SAFETY: SSE is part of every x86-64 processor.
        unsafe { _mm_sfence() };
    }
}

fn frames_into(
    engine: &mut Engine,
    batch: &Batch<'_>,
    layout: &Layout,
    w: &[f64],
    mut out: Chunk<'_>,
    streaming: bool,
) {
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
                out.max_strain_column[i] = -1;
                for f in ALL_F {
                    out.row(layout, f, i).fill(f64::NAN);
                }
                for b in ALL_B {
                    out.brow(layout, b, i).fill(false);
                }
                continue;
            }
        };
        let frame = engine.frame();
        out.brow(layout, B::Ok, i)[0] = true;
        out.row(layout, F::Tip, i).copy_from_slice(&frame.tip[..d]);
        out.row(layout, F::TipAngleDeg, i)[0] = frame.tip_angle_rad.to_degrees();
        store_points(
            out.row(layout, F::Centerline, i),
            &frame.centerline,
            d,
            streaming,
        );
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
        if layout.loads.is_some() {
            let m = &frame.mechanics;
            out.status[i] = Some(m.status);
            out.iterations[i] = i64::try_from(m.iterations).unwrap_or(i64::MAX);
            out.row(layout, F::ChiSquared, i)[0] = m.chi_squared;
            out.row(layout, F::CableMoment, i)[0] = m.cable_moment_nmm;
            out.row(layout, F::CableTension, i)[0] = m.cable_tension_n;
            out.row(layout, F::MechanicsLoads, i)
                .copy_from_slice(&m.loads);
        }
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
