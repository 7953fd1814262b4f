//! # bragg-python — Bragg from Python
//!
//! The extension module `bragg._bragg` behind the Python package `bragg` (python/bragg):
//! thin `#[pyclass]` wrappers over the library's types. Descriptions load through
//! `bragg-model` (invalid ones raise `DescriptionError` with every diagnostic), checks
//! report through `bragg_eval::check` (the data of `bragg check --format json`), frames
//! reconstruct through `bragg-engine` (one engine per thread, the GIL released; see
//! `batch`), simulations and evaluations through `bragg_eval::simulate` and
//! `bragg_sim`'s metrics, layout comparisons through `bragg_eval::compare`.
//!
//! Not for: logic of its own. Every number is the library's; this crate moves arrays in
//! and out (read-only views of the caller's float64 arrays, results handed to NumPy
//! without copies) and maps errors onto Python exceptions.

mod batch;
mod diag;
mod live;

use std::path::PathBuf;

use bragg::compile::{Geometry, Plan};
use bragg::model::acquisition::PeakMap;
use bragg::model::{Diagnostic, Sensor};
use numpy::ndarray::{Array, IxDyn};
use numpy::{
    IntoPyArray, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use batch::{B, F};
use diag::{DescriptionError, PyDiagnostic};

/// A serialisable report as Python objects (through `json.loads`, so the values are
/// exactly those the command line prints with `--format json`).
pub(crate) fn json_to_python<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyValueError::new_err(format!("cannot serialise the report: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// An array of `shape` that takes over `data` (no copy).
fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<T>,
) -> PyResult<Py<PyAny>> {
    let a = Array::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

/// A validated, compiled sensor description.
#[pyclass(frozen, module = "bragg._bragg", name = "Sensor")]
struct PySensor {
    /// The file name (or the name given to `loads`).
    file: String,
    sensor: Sensor,
    warnings: Vec<Diagnostic>,
    plan: Plan,
    /// The `acquisition` section's peak map (which channel each fiber is on), if any.
    map: Option<PeakMap>,
}

impl PySensor {
    fn new(
        file: String,
        sensor: Sensor,
        warnings: Vec<Diagnostic>,
        map: Option<PeakMap>,
    ) -> PySensor {
        let plan = bragg::compile::compile(&sensor);
        PySensor {
            file,
            sensor,
            warnings,
            plan,
            map,
        }
    }

    fn from_bytes(py: Python<'_>, file: String, bytes: &[u8]) -> PyResult<PySensor> {
        match diag::load(bytes) {
            Ok(v) => {
                // Validation checked the section; the map is built from the description.
                let map = bragg::desc::parse(bytes)
                    .ok()
                    .and_then(|d| bragg::model::acquisition::peak_map(&d).ok().flatten());
                Ok(PySensor::new(file, v.sensor, v.warnings, map))
            }
            Err(diagnostics) => Err(diag::description_error(
                py,
                &file,
                std::str::from_utf8(bytes).ok(),
                &diagnostics,
            )),
        }
    }

    fn is_spatial(&self) -> bool {
        matches!(self.plan.geometry(), Geometry::Spatial { .. })
    }
}

/// Load and validate a sensor description (YAML) from a file.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<PySensor> {
    let bytes = std::fs::read(&path)?;
    PySensor::from_bytes(py, path.display().to_string(), &bytes)
}

/// Load and validate a sensor description (YAML) from text.
#[pyfunction]
#[pyo3(signature = (text, name = "<string>"))]
fn loads(py: Python<'_>, text: &str, name: &str) -> PyResult<PySensor> {
    PySensor::from_bytes(py, name.to_owned(), text.as_bytes())
}

/// A float64 matrix of frames from an array-like or a DataFrame with the sensor's columns.
fn frames_matrix<'py>(
    py: Python<'py>,
    sensor: &PySensor,
    data: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let is_ndarray = data.is_instance(&np.getattr("ndarray")?)?;
    let values = if !is_ndarray && data.hasattr("columns")? && data.hasattr("to_numpy")? {
        // A DataFrame: its columns by name, in the sensor's order.
        let have: Vec<String> = data
            .getattr("columns")?
            .try_iter()?
            .map(|c| c.and_then(|c| c.str().map(|s| s.to_string())))
            .collect::<PyResult<_>>()?;
        let missing: Vec<&str> = sensor
            .plan
            .columns()
            .iter()
            .filter(|c| !have.contains(c))
            .map(String::as_str)
            .collect();
        if !missing.is_empty() {
            return Err(PyValueError::new_err(format!(
                "{what}: the DataFrame lacks the column{} {}; the sensor's columns are {}",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", "),
                sensor.plan.columns().join(", ")
            )));
        }
        let selected = data.get_item(PyList::new(py, sensor.plan.columns())?)?;
        selected.call_method("to_numpy", (), Some(&kwargs))?
    } else {
        np.call_method("ascontiguousarray", (data,), Some(&kwargs))?
    };
    let values = np.call_method("ascontiguousarray", (values,), Some(&kwargs))?;
    let array = values.cast_into::<numpy::PyArrayDyn<f64>>()?;
    if array.ndim() != 2 {
        return Err(PyValueError::new_err(format!(
            "{what}: expected a 2-D array (n_frames, {}), got shape {:?}{}",
            sensor.plan.columns().len(),
            array.shape(),
            if array.ndim() == 1 {
                "; for one frame use x[None, :]"
            } else {
                ""
            }
        )));
    }
    if array.shape()[1] != sensor.plan.columns().len() {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {} columns ({}), got shape {:?}",
            sensor.plan.columns().len(),
            sensor.plan.columns().join(", "),
            array.shape()
        )));
    }
    let array = array.cast_into::<numpy::PyArray2<f64>>()?;
    Ok(array.readonly())
}

/// A reference: one row (n_columns,), or rows whose mean is taken (as `--reference`).
fn reference_vector<'py>(
    py: Python<'py>,
    sensor: &PySensor,
    data: &Bound<'py, PyAny>,
) -> PyResult<Vec<f64>> {
    let np = py.import("numpy")?;
    let is_ndarray = data.is_instance(&np.getattr("ndarray")?)?;
    let one_row = !data.hasattr("columns")? || is_ndarray;
    if one_row {
        let kwargs = PyDict::new(py);
        kwargs.set_item("dtype", np.getattr("float64")?)?;
        let values = np.call_method("ascontiguousarray", (data,), Some(&kwargs))?;
        if let Ok(v) = values.extract::<PyReadonlyArray1<'_, f64>>() {
            let v = v.as_slice()?.to_vec();
            if v.len() != sensor.plan.columns().len() {
                return Err(PyValueError::new_err(format!(
                    "reference_nm: expected {} values ({}), got {}",
                    sensor.plan.columns().len(),
                    sensor.plan.columns().join(", "),
                    v.len()
                )));
            }
            return Ok(v);
        }
    }
    // Rows: their mean, summed in row order as `bragg reconstruct --reference` does.
    let rows = frames_matrix(py, sensor, data, "reference_nm")?;
    let m = sensor.plan.columns().len();
    let values = rows.as_slice()?;
    let count = values.len() / m.max(1);
    if count == 0 {
        return Err(PyValueError::new_err(
            "reference_nm: no rows; the reference is the mean of its rows",
        ));
    }
    let mut sum = vec![0.0; m];
    for row in values.chunks_exact(m) {
        for (s, v) in sum.iter_mut().zip(row) {
            *s += v;
        }
    }
    Ok(sum.into_iter().map(|s| s / count as f64).collect())
}

/// How `uncertainty=` reads: False/None off, True 1 pm, a number σ in pm.
fn uncertainty_pm(value: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if value.is_none() {
        return Ok(None);
    }
    if let Ok(flag) = value.cast::<pyo3::types::PyBool>() {
        return Ok(flag.is_true().then_some(1.0));
    }
    let sigma: f64 = value.extract().map_err(|_| {
        PyTypeError::new_err("uncertainty: expected False, True (1 pm) or a noise σ in pm")
    })?;
    if !(sigma >= 0.0) || !sigma.is_finite() {
        return Err(PyValueError::new_err(format!(
            "uncertainty: the noise σ {sigma} pm is not a finite non-negative number"
        )));
    }
    Ok(Some(sigma))
}

fn thread_count(threads: Option<usize>, frames: usize) -> PyResult<usize> {
    match threads {
        None => Ok(batch::default_threads(frames)),
        Some(0) => Err(PyValueError::new_err("threads: at least 1")),
        Some(n) => Ok(n),
    }
}

/// The result of `Sensor.reconstruct`: one row per input frame; rejected frames have
/// `ok` False, their error in `errors`, NaN in the float arrays.
#[pyclass(frozen, module = "bragg._bragg", name = "Reconstruction")]
struct Reconstruction {
    #[pyo3(get)]
    ok: Py<PyAny>,
    #[pyo3(get)]
    errors: Py<PyAny>,
    #[pyo3(get)]
    tip_mm: Py<PyAny>,
    #[pyo3(get)]
    tip_angle_deg: Py<PyAny>,
    #[pyo3(get)]
    centerline_mm: Option<Py<PyAny>>,
    #[pyo3(get)]
    arc_mm: Py<PyAny>,
    #[pyo3(get)]
    node_ids: Vec<String>,
    #[pyo3(get)]
    curvature_per_mm: Py<PyAny>,
    #[pyo3(get)]
    direction_deg: Py<PyAny>,
    #[pyo3(get)]
    curvature_vector_per_mm: Py<PyAny>,
    #[pyo3(get)]
    cdm_arc_mm: Py<PyAny>,
    #[pyo3(get)]
    cdm_curvature_vector_per_mm: Py<PyAny>,
    #[pyo3(get)]
    raw_curvature_per_mm: Py<PyAny>,
    #[pyo3(get)]
    raw_direction_deg: Py<PyAny>,
    #[pyo3(get)]
    temperature_term: Py<PyAny>,
    #[pyo3(get)]
    temperature_k: Py<PyAny>,
    #[pyo3(get)]
    twist_rate_rad_per_mm: Py<PyAny>,
    #[pyo3(get)]
    in_segment: Py<PyAny>,
    #[pyo3(get)]
    diagnostics: Py<PyAny>,
    #[pyo3(get)]
    tip_std_mm: Option<Py<PyAny>>,
    #[pyo3(get)]
    point_std_mm: Option<Py<PyAny>>,
    #[pyo3(get)]
    mechanics: Option<Py<PyAny>>,
    #[pyo3(get)]
    columns: Vec<String>,
    frames: usize,
    rejected: usize,
}

#[pymethods]
impl Reconstruction {
    fn __len__(&self) -> usize {
        self.frames
    }

    /// Frames rejected.
    #[getter]
    fn rejected(&self) -> usize {
        self.rejected
    }

    fn __repr__(&self) -> String {
        format!(
            "Reconstruction({} frames, {} rejected, columns={:?})",
            self.frames, self.rejected, self.columns
        )
    }
}

/// The arrays of an earlier result as the outputs of a new batch (`out=`).
fn reused_outputs<'py>(
    py: Python<'py>,
    r: &Reconstruction,
    layout: &batch::Layout,
    frames: usize,
) -> PyResult<batch::Outputs<'py>> {
    let bind = |a: &Py<PyAny>| Some(a.bind(py).clone());
    let diagnostics = r.diagnostics.bind(py);
    let diag = |key: &'static str| (key, diagnostics.get_item(key).ok());
    let mechanics = r.mechanics.as_ref().map(|m| m.bind(py).clone());
    let mech = |key: &'static str| (key, mechanics.as_ref().and_then(|m| m.get_item(key).ok()));
    let f = vec![
        ("tip_mm", bind(&r.tip_mm)),
        ("tip_angle_deg", bind(&r.tip_angle_deg)),
        ("centerline_mm", r.centerline_mm.as_ref().and_then(bind)),
        ("curvature_per_mm", bind(&r.curvature_per_mm)),
        ("direction_deg", bind(&r.direction_deg)),
        ("curvature_vector_per_mm", bind(&r.curvature_vector_per_mm)),
        ("cdm_arc_mm", bind(&r.cdm_arc_mm)),
        (
            "cdm_curvature_vector_per_mm",
            bind(&r.cdm_curvature_vector_per_mm),
        ),
        ("raw_curvature_per_mm", bind(&r.raw_curvature_per_mm)),
        ("raw_direction_deg", bind(&r.raw_direction_deg)),
        ("temperature_term", bind(&r.temperature_term)),
        ("temperature_k", bind(&r.temperature_k)),
        ("twist_rate_rad_per_mm", bind(&r.twist_rate_rad_per_mm)),
        diag("max_strain"),
        diag("profile_max_curvature_per_mm"),
        diag("extrapolated_proximal_mm"),
        diag("extrapolated_distal_mm"),
        diag("max_out_of_plane_per_mm"),
        ("tip_std_mm", r.tip_std_mm.as_ref().and_then(bind)),
        ("point_std_mm", r.point_std_mm.as_ref().and_then(bind)),
        mech("chi_squared"),
        mech("cable_moment_nmm"),
        mech("cable_tension_n"),
        mech("loads"),
    ];
    let b = vec![
        ("ok", bind(&r.ok)),
        ("in_segment", bind(&r.in_segment)),
        diag("strain_exceeded"),
        diag("profile_strain_exceeded"),
    ];
    let (_, max_strain_column) = diag("max_strain_column");
    batch::Outputs::reuse(py, layout, frames, f, b, max_strain_column)
}

fn reconstruction(
    py: Python<'_>,
    sensor: &PySensor,
    mut out: batch::Outputs<'_>,
    frames: usize,
    uncertainty: bool,
    centerline: bool,
) -> PyResult<Reconstruction> {
    let layout = batch::Layout::of(&sensor.plan, uncertainty, centerline);
    let (n, p) = (frames, layout.points);
    let diagnostics = PyDict::new(py);
    diagnostics.set_item("max_strain", out.array(F::MaxStrain))?;
    diagnostics.set_item("max_strain_column", out.max_strain_column())?;
    diagnostics.set_item("strain_limit", sensor.plan.strain_limit())?;
    diagnostics.set_item("strain_exceeded", out.bools(B::StrainExceeded))?;
    diagnostics.set_item(
        "profile_max_curvature_per_mm",
        out.array(F::ProfileMaxCurvature),
    )?;
    diagnostics.set_item(
        "profile_strain_exceeded",
        out.bools(B::ProfileStrainExceeded),
    )?;
    diagnostics.set_item(
        "extrapolated_proximal_mm",
        out.array(F::ExtrapolatedProximal),
    )?;
    diagnostics.set_item("extrapolated_distal_mm", out.array(F::ExtrapolatedDistal))?;
    diagnostics.set_item("max_out_of_plane_per_mm", out.array(F::MaxOutOfPlane))?;
    let h = sensor.plan.step_mm();
    let arc: Vec<f64> = (0..p)
        .map(|i| {
            if i + 1 == p {
                sensor.plan.length_mm()
            } else {
                i as f64 * h
            }
        })
        .collect();
    let mechanics = match sensor.plan.mechanics() {
        Some(plan) => {
            let m = PyDict::new(py);
            let status: Vec<Option<String>> = out
                .status
                .iter()
                .map(|s| s.map(|s| s.to_string()))
                .collect();
            m.set_item("status", status)?;
            m.set_item(
                "iterations",
                array(py, &[n], std::mem::take(&mut out.iterations))?,
            )?;
            m.set_item("chi_squared", out.array(F::ChiSquared))?;
            m.set_item("cable_moment_nmm", out.array(F::CableMoment))?;
            m.set_item("cable_tension_n", out.array(F::CableTension))?;
            m.set_item("loads", out.array(F::MechanicsLoads))?;
            let kinds = PyList::empty(py);
            for load in &plan.loads {
                let (kind, from_mm, to_mm) = bragg::engine::mechanics::describe_load(load);
                let d = PyDict::new(py);
                d.set_item("kind", kind)?;
                d.set_item("from_mm", from_mm)?;
                d.set_item("to_mm", to_mm)?;
                kinds.append(d)?;
            }
            m.set_item("load_kinds", kinds)?;
            Some(m.into_any().unbind())
        }
        None => None,
    };
    let rejected = out.errors.iter().filter(|e| e.is_some()).count();
    let errors = PyList::new(py, std::mem::take(&mut out.errors))?
        .into_any()
        .unbind();
    Ok(Reconstruction {
        ok: out.bools(B::Ok),
        errors,
        tip_mm: out.array(F::Tip),
        tip_angle_deg: out.array(F::TipAngleDeg),
        centerline_mm: centerline.then(|| out.array(F::Centerline)),
        arc_mm: array(py, &[p], arc)?,
        node_ids: sensor
            .plan
            .nodes()
            .iter()
            .map(|n| n.id().to_owned())
            .collect(),
        curvature_per_mm: out.array(F::Curvature),
        direction_deg: out.array(F::DirectionDeg),
        curvature_vector_per_mm: out.array(F::CurvatureVector),
        cdm_arc_mm: out.array(F::CdmArc),
        cdm_curvature_vector_per_mm: out.array(F::CdmCurvatureVector),
        raw_curvature_per_mm: out.array(F::RawCurvature),
        raw_direction_deg: out.array(F::RawDirectionDeg),
        temperature_term: out.array(F::TemperatureTerm),
        temperature_k: out.array(F::TemperatureK),
        twist_rate_rad_per_mm: out.array(F::TwistRate),
        in_segment: out.bools(B::InSegment),
        diagnostics: diagnostics.into_any().unbind(),
        tip_std_mm: uncertainty.then(|| out.array(F::TipStd)),
        point_std_mm: uncertainty.then(|| out.array(F::PointStd)),
        mechanics,
        columns: sensor.plan.columns().to_vec(),
        frames: n,
        rejected,
    })
}

#[pymethods]
impl PySensor {
    /// The description's name.
    #[getter]
    fn name(&self) -> &str {
        self.sensor.name()
    }

    /// The file it was loaded from (or the name given to `loads`).
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    /// The frame columns `<fiber id>.<node id>`, in the order `reconstruct` expects.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.plan.columns().to_vec()
    }

    /// Node ids, from the sensor tip.
    #[getter]
    fn node_ids(&self) -> Vec<String> {
        self.plan
            .nodes()
            .iter()
            .map(|n| n.id().to_owned())
            .collect()
    }

    /// Node arc positions from the sensor's distal tip, mm, shape (n_nodes,).
    #[getter]
    fn node_arc_positions_mm(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let v: Vec<f64> = self
            .plan
            .nodes()
            .iter()
            .map(|n| n.arc_position_mm())
            .collect();
        array(py, &[v.len()], v)
    }

    /// The manipulator's flexible length L, mm (the centreline runs over [0, L]).
    #[getter]
    fn length_mm(&self) -> f64 {
        self.plan.length_mm()
    }

    /// The sensing unit's length from its distal tip, mm.
    #[getter]
    fn sensor_length_mm(&self) -> f64 {
        self.sensor.sensor_length_mm()
    }

    /// Centreline points per frame.
    #[getter]
    fn samples(&self) -> usize {
        self.plan.samples().get()
    }

    /// Is the manipulator spatial (3-D points) rather than planar (2-D)?
    #[getter]
    fn spatial(&self) -> bool {
        self.is_spatial()
    }

    /// The description's reference wavelengths, nm, shape (n_columns,).
    #[getter]
    fn reference_nm(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        array(
            py,
            &[self.plan.reference_nm().len()],
            self.plan.reference_nm().to_vec(),
        )
    }

    /// Warnings of a valid description.
    #[getter]
    fn warnings(&self) -> Vec<PyDiagnostic> {
        diag::to_python(&self.warnings)
    }

    /// The compiled plan in words (`bragg compile`).
    fn describe(&self) -> String {
        self.plan.describe()
    }

    /// The same sensor with `samples` centreline points per frame (`--samples`); a grid
    /// too coarse for the sensor's curvatures warns as the command line does.
    fn with_samples(&self, py: Python<'_>, samples: usize) -> PyResult<PySensor> {
        let count = bragg::model::Samples::new(samples)
            .map_err(|e| PyValueError::new_err(format!("samples {samples}: {e}")))?;
        let sensor = self.sensor.clone().with_samples(count);
        if let Some(warning) = bragg::eval::coarse_grid_warning(&sensor, samples) {
            let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
            let message = std::ffi::CString::new(format!("samples {samples}: {warning}"))
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            PyErr::warn(py, &category, &message, 1)?;
        }
        Ok(PySensor::new(
            self.file.clone(),
            sensor,
            self.warnings.clone(),
            self.map.clone(),
        ))
    }

    /// What `bragg check --format json` reports for this description, as a dict.
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let validated = bragg::model::Validated {
            sensor: self.sensor.clone(),
            warnings: self.warnings.clone(),
        };
        let report = bragg::eval::check::CheckReport::new(
            &self.file,
            &Ok::<_, Vec<bragg::model::Diagnostic>>(validated),
        );
        json_to_python(py, &report)
    }

    /// Reconstruct frames; see the stub (`bragg/_bragg.pyi`) for shapes and units.
    #[pyo3(signature = (wavelengths_nm, reference_nm = None, uncertainty = None, threads = None, centerline = true, out = None))]
    #[allow(clippy::too_many_arguments)]
    fn reconstruct(
        &self,
        py: Python<'_>,
        wavelengths_nm: &Bound<'_, PyAny>,
        reference_nm: Option<&Bound<'_, PyAny>>,
        uncertainty: Option<&Bound<'_, PyAny>>,
        threads: Option<usize>,
        centerline: bool,
        out: Option<PyRef<'_, Reconstruction>>,
    ) -> PyResult<Reconstruction> {
        let frames = frames_matrix(py, self, wavelengths_nm, "wavelengths_nm")?;
        let reference = reference_nm
            .filter(|r| !r.is_none())
            .map(|r| reference_vector(py, self, r))
            .transpose()?;
        let sigma = match uncertainty {
            Some(u) => uncertainty_pm(u)?,
            None => None,
        };
        let n = frames.shape()[0];
        let batch = batch::Batch {
            plan: &self.plan,
            reference_nm: reference.as_deref(),
            uncertainty_pm: sigma,
            threads: thread_count(threads, n)?,
            centerline,
        };
        let layout = batch::Layout::of(&self.plan, sigma.is_some(), centerline);
        let out = out
            .map(|r| reused_outputs(py, &r, &layout, n))
            .transpose()?;
        let out = batch::run(py, &batch, frames.as_slice()?, out)?;
        reconstruction(py, self, out, n, sigma.is_some(), centerline)
    }

    /// Frames from a frames file or an interrogator (`sm130://HOST[:PORT]`,
    /// `hyperion://HOST[:PORT]`), one `Item` at a time; see the stub.
    #[pyo3(signature = (url, timeout_s = 2.0, frames = None, duration_s = None))]
    fn stream(
        &self,
        url: &str,
        timeout_s: f64,
        frames: Option<u64>,
        duration_s: Option<f64>,
    ) -> PyResult<live::Interrogator> {
        live::Interrogator::open(
            url,
            self.plan.columns(),
            self.map.as_ref(),
            timeout_s,
            frames,
            duration_s,
        )
    }

    /// Does the description have an `acquisition` section (channels of an interrogator)?
    #[getter]
    fn has_acquisition(&self) -> bool {
        self.map.is_some()
    }

    /// The `acquisition` section: per interrogator channel (ascending) its gratings' peak
    /// windows — column, grating, reference_nm, low_nm, high_nm (nm), explicit — as
    /// `bragg check --format json` reports them; None without the section.
    #[getter]
    fn acquisition<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_python(py, &bragg::eval::check::acquisition_report(&self.sensor))
    }

    /// Compare this layout with others under the layout suite (`bragg compare`).
    #[pyo3(signature = (*others, cases = None, steps = 7, noise_pm = None, temperature_k = None, trials = 20, seed = 0))]
    #[allow(clippy::too_many_arguments)]
    fn compare<'py>(
        &self,
        py: Python<'py>,
        others: Vec<PyRef<'py, PySensor>>,
        cases: Option<Vec<String>>,
        steps: usize,
        noise_pm: Option<Vec<f64>>,
        temperature_k: Option<Vec<f64>>,
        trials: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let suite = bragg::eval::compare::Suite::new(
            &cases.unwrap_or_default(),
            steps,
            &noise_pm.unwrap_or_else(|| vec![1.0]),
            &temperature_k.unwrap_or_else(|| vec![10.0]),
            trials,
            seed,
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut layouts = vec![(self.file.clone(), self.sensor.clone())];
        layouts.extend(others.iter().map(|o| (o.file.clone(), o.sensor.clone())));
        let report = py.detach(|| bragg::eval::compare::compare(&layouts, &suite, &mut |_, _| {}));
        json_to_python(py, &report)
    }

    fn __repr__(&self) -> String {
        format!(
            "Sensor(name={:?}, file={:?}, columns={}, nodes={}, {})",
            self.sensor.name(),
            self.file,
            self.plan.columns().len(),
            self.plan.nodes().len(),
            if self.is_spatial() {
                "spatial"
            } else {
                "planar"
            }
        )
    }
}

/// Frames of a shape family from the forward model, and their truth.
#[pyclass(frozen, module = "bragg._bragg", name = "Simulation")]
struct Simulation {
    #[pyo3(get)]
    columns: Vec<String>,
    #[pyo3(get)]
    shape: String,
    #[pyo3(get)]
    labels: Vec<Option<String>>,
    #[pyo3(get)]
    wavelengths_nm: Py<PyAny>,
    #[pyo3(get)]
    reference_nm: Py<PyAny>,
    #[pyo3(get)]
    tip_mm: Py<PyAny>,
    #[pyo3(get)]
    tip_angle_deg: Py<PyAny>,
    #[pyo3(get)]
    centerline_mm: Py<PyAny>,
    #[pyo3(get)]
    arc_mm: Py<PyAny>,
    #[pyo3(get)]
    node_ids: Vec<String>,
    #[pyo3(get)]
    sensor_arc_mm: Py<PyAny>,
    #[pyo3(get)]
    cdm_arc_mm: Py<PyAny>,
    #[pyo3(get)]
    cdm_curvature_per_mm: Py<PyAny>,
    #[pyo3(get)]
    sensor_curvature_per_mm: Py<PyAny>,
    #[pyo3(get)]
    cdm_curvature_vector_per_mm: Py<PyAny>,
    #[pyo3(get)]
    sensor_curvature_vector_per_mm: Py<PyAny>,
    #[pyo3(get)]
    temperature_k: Py<PyAny>,
    /// Truth centrelines and tips as the metrics want them.
    truth: Vec<(Vec<[f64; 3]>, [f64; 3])>,
}

#[pymethods]
impl Simulation {
    fn __len__(&self) -> usize {
        self.labels.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(shape={:?}, {} frames, columns={:?})",
            self.shape,
            self.labels.len(),
            self.columns
        )
    }
}

/// Simulate a shape family on a sensor (`bragg simulate`).
#[pyfunction]
#[pyo3(signature = (sensor, shape = "constant", steps = 19, noise_pm = 0.0, seed = 0, temperature_k = 0.0, grating_average = false, truth_sensor = None, twist_rate_rad_per_mm = 0.0))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    sensor: &PySensor,
    shape: &str,
    steps: usize,
    noise_pm: f64,
    seed: u64,
    temperature_k: f64,
    grating_average: bool,
    truth_sensor: Option<PyRef<'_, PySensor>>,
    twist_rate_rad_per_mm: f64,
) -> PyResult<Simulation> {
    if steps == 0 {
        return Err(PyValueError::new_err("steps: at least 1 frame"));
    }
    if !twist_rate_rad_per_mm.is_finite() {
        return Err(PyValueError::new_err(format!(
            "twist_rate_rad_per_mm: {twist_rate_rad_per_mm} is not a finite number of rad per mm"
        )));
    }
    let settings = bragg::eval::simulate::Settings {
        shape: shape.to_owned(),
        steps,
        noise_pm,
        temperature_k,
        grating_average,
        twist_rate_rad_per_mm,
        seed,
    };
    let truth = truth_sensor.as_ref().map_or(&sensor.sensor, |t| &t.sensor);
    let sim = py
        .detach(|| bragg::eval::simulate::run(&sensor.sensor, truth, &settings))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let n = sim.frames.len();
    let m = sim.columns.len();
    let d = if sim.spatial { 3 } else { 2 };
    let p = sim.frames.first().map_or(0, |f| f.truth.centerline.len());
    let k = sim.frames.first().map_or(0, |f| f.truth.nodes.len());
    let mut wavelengths = Vec::with_capacity(n * m);
    let mut tips = Vec::with_capacity(n * d);
    let mut angles = Vec::with_capacity(n);
    let mut centerlines = Vec::with_capacity(n * p * d);
    let mut node: Vec<Vec<f64>> = (0..5).map(|_| Vec::with_capacity(n * k)).collect();
    let mut vectors: Vec<Vec<f64>> = (0..2).map(|_| Vec::with_capacity(n * k * 2)).collect();
    let mut labels = Vec::with_capacity(n);
    let mut truth_points = Vec::with_capacity(n);
    for f in sim.frames {
        wavelengths.extend_from_slice(&f.wavelengths_nm);
        tips.extend_from_slice(&f.truth.tip[..d]);
        angles.push(f.truth.tip_angle_rad.to_degrees());
        for q in &f.truth.centerline {
            centerlines.extend_from_slice(&q[..d]);
        }
        for t in &f.truth.nodes {
            node[0].push(t.sensor_arc_mm);
            node[1].push(t.cdm_arc_mm);
            node[2].push(t.cdm_curvature_per_mm);
            node[3].push(t.sensor_curvature_per_mm);
            node[4].push(t.temperature_k);
            vectors[0].extend_from_slice(&t.cdm_curvature_vector);
            vectors[1].extend_from_slice(&t.sensor_curvature_vector);
        }
        labels.push(f.label);
        truth_points.push((f.truth.centerline, f.truth.tip));
    }
    let arc = truth_points
        .first()
        .map(|_| {
            let l = truth.manipulator().flexible_length_mm;
            (0..p)
                .map(|i| l * i as f64 / (p.max(2) - 1) as f64)
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    let mut node = node.into_iter();
    let mut next = || node.next().unwrap_or_default();
    let mut vectors = vectors.into_iter();
    let mut next_v = || vectors.next().unwrap_or_default();
    Ok(Simulation {
        columns: sim.columns,
        shape: shape.to_owned(),
        labels,
        wavelengths_nm: array(py, &[n, m], wavelengths)?,
        reference_nm: array(py, &[m], sim.reference_nm)?,
        tip_mm: array(py, &[n, d], tips)?,
        tip_angle_deg: array(py, &[n], angles)?,
        centerline_mm: array(py, &[n, p, d], centerlines)?,
        arc_mm: array(py, &[p], arc)?,
        node_ids: sensor
            .plan
            .nodes()
            .iter()
            .map(|n| n.id().to_owned())
            .collect(),
        sensor_arc_mm: array(py, &[n, k], next())?,
        cdm_arc_mm: array(py, &[n, k], next())?,
        cdm_curvature_per_mm: array(py, &[n, k], next())?,
        sensor_curvature_per_mm: array(py, &[n, k], next())?,
        temperature_k: array(py, &[n, k], next())?,
        cdm_curvature_vector_per_mm: array(py, &[n, k, 2], next_v())?,
        sensor_curvature_vector_per_mm: array(py, &[n, k, 2], next_v())?,
        truth: truth_points,
    })
}

/// Reconstruct a simulation's frames and measure them against its truth (`bragg
/// evaluate`): per frame the shape error's mean, standard deviation and maximum and the
/// tip error, mm; overall figures over the accepted frames.
#[pyfunction]
#[pyo3(signature = (sensor, simulation, reference_nm = None))]
fn evaluate<'py>(
    py: Python<'py>,
    sensor: &PySensor,
    simulation: &Simulation,
    reference_nm: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    if simulation.columns != sensor.plan.columns() {
        return Err(PyValueError::new_err(format!(
            "the simulation's columns [{}] are not the sensor's [{}]",
            simulation.columns.join(", "),
            sensor.plan.columns().join(", ")
        )));
    }
    let frames = frames_matrix(py, sensor, simulation.wavelengths_nm.bind(py), "simulation")?;
    let reference = reference_nm
        .filter(|r| !r.is_none())
        .map(|r| reference_vector(py, sensor, r))
        .transpose()?;
    let batch = batch::Batch {
        plan: &sensor.plan,
        reference_nm: reference.as_deref(),
        uncertainty_pm: None,
        threads: 1,
        centerline: false,
    };
    let values = frames.as_slice()?;
    let m = sensor.plan.columns().len().max(1);
    let truth = &simulation.truth;
    let result = py.detach(|| -> Result<_, String> {
        let mut engine = batch::engine(&batch)?;
        let mut metrics = Vec::with_capacity(truth.len());
        for (w, (centerline, tip)) in values.chunks_exact(m).zip(truth) {
            metrics.push(match engine.reconstruct(w) {
                Ok(frame) => Ok(bragg::sim::frame_metrics(
                    centerline,
                    *tip,
                    &frame.centerline,
                    frame.tip,
                )),
                Err(e) => Err(bragg::eval::describe_frame_error(&e, &sensor.plan)),
            });
        }
        Ok(metrics)
    });
    let metrics = result.map_err(|e| PyValueError::new_err(format!("reference_nm: {e}")))?;
    let n = metrics.len();
    let pick = |g: fn(&bragg::sim::FrameMetrics) -> f64| -> Vec<f64> {
        metrics
            .iter()
            .map(|m| m.as_ref().map_or(f64::NAN, g))
            .collect()
    };
    let out = PyDict::new(py);
    out.set_item(
        "ok",
        array(py, &[n], metrics.iter().map(Result::is_ok).collect())?,
    )?;
    out.set_item(
        "errors",
        metrics
            .iter()
            .map(|m| m.as_ref().err().cloned())
            .collect::<Vec<_>>(),
    )?;
    out.set_item("tip_angle_deg", simulation.tip_angle_deg.bind(py))?;
    out.set_item("shape_mean_mm", array(py, &[n], pick(|m| m.shape_mean_mm))?)?;
    out.set_item("shape_std_mm", array(py, &[n], pick(|m| m.shape_std_mm))?)?;
    out.set_item("shape_max_mm", array(py, &[n], pick(|m| m.shape_max_mm))?)?;
    out.set_item("tip_error_mm", array(py, &[n], pick(|m| m.tip_mm))?)?;
    let good: Vec<_> = metrics
        .iter()
        .filter_map(|m| m.as_ref().ok().copied())
        .collect();
    let overall = PyDict::new(py);
    let o = (!good.is_empty()).then(|| bragg::sim::overall(&good));
    overall.set_item("frames", good.len())?;
    overall.set_item("shape_mean_mm", o.map(|o| o.shape_mean_mm))?;
    overall.set_item("shape_std_mm", o.map(|o| o.shape_std_mm))?;
    overall.set_item("shape_max_mm", o.map(|o| o.shape_max_mm))?;
    overall.set_item("tip_mean_mm", o.map(|o| o.tip_mean_mm))?;
    overall.set_item("tip_std_mm", o.map(|o| o.tip_std_mm))?;
    out.set_item("overall", overall)?;
    Ok(out)
}

/// `count` frames of the forward model sweeping the tip angle from −90° to +90° at a
/// small uniform temperature change: the frames `bragg bench` times. Shape
/// (count, n_columns), nm.
#[pyfunction]
fn sweep(py: Python<'_>, sensor: &PySensor, count: usize) -> PyResult<Py<PyAny>> {
    if count == 0 {
        return Err(PyValueError::new_err("count: at least 1 frame"));
    }
    let frames = py
        .detach(|| bragg::eval::frames::sweep(&sensor.sensor, count))
        .map_err(|e| PyValueError::new_err(format!("cannot synthesise the frames: {e}")))?;
    let m = sensor.plan.columns().len();
    array(py, &[frames.len(), m], frames.concat())
}

/// Serve frames as an interrogator does (`bragg serve`): a simulator server on `host`
/// (loopback by default) for tests and demos; see the stub.
#[pyfunction]
#[pyo3(signature = (sensor, wavelengths_nm, protocol = "sm130", host = "127.0.0.1", port = 0, rate_hz = None, looping = false, drop_every = None, ghost_every = None, disconnect_after = None, stall_after = None, granularity = 1_000_000))]
#[allow(clippy::too_many_arguments)]
fn serve(
    py: Python<'_>,
    sensor: &PySensor,
    wavelengths_nm: &Bound<'_, PyAny>,
    protocol: &str,
    host: &str,
    port: u16,
    rate_hz: Option<f64>,
    looping: bool,
    drop_every: Option<u64>,
    ghost_every: Option<u64>,
    disconnect_after: Option<u64>,
    stall_after: Option<u64>,
    granularity: u32,
) -> PyResult<live::Simulator> {
    let map = sensor.map.as_ref().ok_or_else(|| {
        PyValueError::new_err(format!(
            "{}: the sensor has no `acquisition` section: it says which channel each fiber is on",
            sensor.file
        ))
    })?;
    let frames = frames_matrix(py, sensor, wavelengths_nm, "wavelengths_nm")?;
    let m = sensor.plan.columns().len().max(1);
    let rows: Vec<Vec<f64>> = frames
        .as_slice()?
        .chunks_exact(m)
        .map(<[f64]>::to_vec)
        .collect();
    let settings = live::ServeSettings {
        protocol,
        host,
        port,
        rate_hz,
        looping,
        faults: bragg_acq::server::Faults {
            drop_every,
            ghost_every,
            disconnect_after,
            stall_after,
            granularity,
        },
    };
    live::Simulator::start(py, map, sensor.plan.columns(), &rows, &settings)
}

/// The names of the shape families `simulate` knows (planar, then spatial).
#[pyfunction]
fn shapes() -> Vec<&'static str> {
    bragg::sim::ALL_SHAPES.to_vec()
}

/// Let go of the large output arrays kept for reuse; returns the bytes freed.
///
/// `reconstruct` keeps its largest outputs (the centreline and the point spreads of a
/// large batch, at most 256 MiB of them) after the result that held them is gone,
/// so that the next batch writes into memory the process already has instead of memory
/// the kernel must fault in and zero; this hands that memory back.
#[pyfunction]
fn release_cached_arrays(py: Python<'_>) -> usize {
    batch::release_cached_arrays(py)
}

#[pymodule]
fn _bragg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DescriptionError", py.get_type::<DescriptionError>())?;
    m.add_class::<PyDiagnostic>()?;
    m.add_class::<PySensor>()?;
    m.add_class::<Reconstruction>()?;
    m.add_class::<Simulation>()?;
    m.add_class::<live::Interrogator>()?;
    m.add_class::<live::PyItem>()?;
    m.add_class::<live::Simulator>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(loads, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(shapes, m)?)?;
    m.add_function(wrap_pyfunction!(serve, m)?)?;
    m.add_function(wrap_pyfunction!(release_cached_arrays, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
