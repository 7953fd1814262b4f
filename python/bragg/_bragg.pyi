"""Type stubs of the extension module ``bragg._bragg`` (the Rust library through PyO3).

Shapes use n = frames, m = columns (gratings), k = nodes, p = centreline points
(``Sensor.samples``), d = 2 for planar manipulators and 3 for spatial ones. Float arrays
are float64, C-ordered, and owned by the caller once returned (no copy is made on the
way out). Input frames that are already float64 and C-contiguous are read in place.
"""

from os import PathLike
from typing import Any, Iterator, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

class DescriptionError(ValueError):
    """An invalid sensor description.

    ``str(error)`` is the rendered message: ``file:line:column: error: path: message``,
    the source line with a caret, and the hint, for every problem found.
    """

    diagnostics: list[Diagnostic]
    """Every problem found in one pass: errors first, then warnings."""
    report: dict[str, Any]
    """What ``bragg check --format json`` prints for the file (``valid`` False,
    ``errors``, ``warnings``)."""

class Diagnostic:
    """One problem in a description."""

    @property
    def severity(self) -> Literal["error", "warning"]: ...
    @property
    def path(self) -> str:
        """Field path, e.g. ``nodes[1].arc_position_mm``; ``""`` for the document."""
    @property
    def line(self) -> Optional[int]:
        """1-based line, when the parser knows it (syntax and type errors)."""
    @property
    def column(self) -> Optional[int]:
        """1-based column, when the parser knows it."""
    @property
    def message(self) -> str:
        """What is wrong, with the offending value."""
    @property
    def hint(self) -> Optional[str]:
        """What to do about it."""

def load(path: Union[str, PathLike[str]]) -> Sensor:
    """Load and validate a sensor description (YAML) from a file.

    Raises ``DescriptionError`` for an invalid description, ``OSError`` (e.g.
    ``FileNotFoundError``) for an unreadable file.
    """

def loads(text: str, name: str = "<string>") -> Sensor:
    """Load and validate a sensor description from YAML text; ``name`` stands for the file
    in messages and in ``check()``'s ``file``."""

ArrayLike = Union[npt.ArrayLike, Any]
"""A float array of frames, or a pandas DataFrame whose columns include the sensor's."""

class Sensor:
    """A validated sensor description, compiled for reconstruction."""

    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def columns(self) -> list[str]:
        """Frame columns ``<fiber id>.<node id>`` in the order ``reconstruct`` reads."""
    @property
    def node_ids(self) -> list[str]:
        """Node ids, from the sensor tip."""
    @property
    def node_arc_positions_mm(self) -> FloatArray:
        """(k,) node arc positions from the sensor's distal tip, mm."""
    @property
    def length_mm(self) -> float:
        """The manipulator's flexible length L, mm: the centreline spans s' ∈ [0, L]."""
    @property
    def sensor_length_mm(self) -> float:
        """The sensing unit's length from its distal tip, mm."""
    @property
    def samples(self) -> int:
        """Centreline points p per frame."""
    @property
    def spatial(self) -> bool:
        """True for a spatial manipulator (d = 3), False for a planar one (d = 2)."""
    @property
    def reference_nm(self) -> FloatArray:
        """(m,) the description's reference wavelengths, nm."""
    @property
    def warnings(self) -> list[Diagnostic]: ...
    def describe(self) -> str:
        """The compiled plan in words (``bragg compile``)."""
    def with_samples(self, samples: int) -> Sensor:
        """The same sensor with ``samples`` ≥ 2 centreline points (``--samples``); warns
        (``UserWarning``) when the grid is coarse for the sensor's curvatures (a tangent
        turn above 0.1 rad per step at its strain limit), as the command line does."""
    def check(self) -> dict[str, Any]:
        """What ``bragg check --format json`` reports: ``neutral_axis`` (mm),
        ``bending_stiffness_n_mm2``, per node its matrix, pseudo-inverse, rank, singular
        values, condition numbers, noise gain and curvature limit (1/mm), the layout's
        noise gain per pm, and the warnings. Infinite values are None, as in the JSON."""
    def reconstruct(
        self,
        wavelengths_nm: ArrayLike,
        reference_nm: Optional[ArrayLike] = None,
        uncertainty: Union[bool, float, None] = None,
        threads: Optional[int] = None,
        centerline: bool = True,
        out: Optional[Reconstruction] = None,
    ) -> Reconstruction:
        """Reconstruct frames of wavelengths.

        ``wavelengths_nm``: (n, m) float array in ``columns`` order, nm, or a DataFrame
        with those column names (extra columns such as ``frame`` and ``time_s`` are
        ignored). ``reference_nm``: (m,) wavelengths, or rows whose column mean is the
        reference (``bragg reconstruct --reference``); default: the description's.
        ``uncertainty``: False/None none, True the spread per 1 pm of noise, a number the
        noise σ in pm. ``threads``: engines run in parallel, the GIL released (default:
        the machine's cores, at most one per 256 frames); results do not depend on it
        (the batch is cut into runs of 256 frames that the threads take in turn, each
        run starting the rod fit of ``interpolation: mechanics`` cold, so a batch of
        more than 256 frames of such a sensor differs from ``bragg reconstruct``'s one
        warm-started sequence by the fit's tolerance).
        ``centerline``: False leaves ``centerline_mm`` None (the tip, node values and
        diagnostics only: 8·p·d bytes per frame less to write).
        ``out``: an earlier result of as many frames, made with the same ``uncertainty``
        and ``centerline``, whose arrays are written over (NumPy's ``out=``): no fresh
        memory for a stream of batches (a fresh (n, p, d) centreline is memory the
        kernel must fault in and zero, which costs about as much as the reconstruction
        itself); the result returned holds those same arrays. Raises ``ValueError`` if
        an array has another shape, is read-only, or is in use (e.g. as the input).

        A bad frame never raises: its ``ok`` is False and ``errors`` says why. Raises
        ``ValueError`` for input of the wrong shape or columns, or a reference the
        engine refuses.
        """
    @property
    def acquisition(self) -> Optional[list[dict[str, Any]]]:
        """The ``acquisition`` section: per interrogator channel (ascending) a dict with
        ``channel`` (1-based) and ``windows``, each with ``column``, ``grating``,
        ``reference_nm``, ``low_nm`` (inside), ``high_nm`` (outside), in nm, and
        ``explicit`` (given in the description, not derived); what ``bragg check
        --format json`` reports as ``acquisition``. None without the section."""
    @property
    def has_acquisition(self) -> bool:
        """Does the description have an ``acquisition`` section (which interrogator
        channel each fiber is on, the gratings' peak windows)? ``stream`` from an
        interrogator and ``serve`` need one."""
    def stream(
        self,
        url: str,
        timeout_s: float = 2.0,
        frames: Optional[int] = None,
        duration_s: Optional[float] = None,
    ) -> Interrogator:
        """``Interrogator(url, self, …)``: frames from a frames file or an interrogator."""
    def compare(
        self,
        *others: Sensor,
        cases: Optional[Sequence[str]] = None,
        steps: int = 7,
        noise_pm: Optional[Sequence[float]] = None,
        temperature_k: Optional[Sequence[float]] = None,
        trials: int = 20,
        seed: int = 0,
    ) -> dict[str, Any]:
        """Run the layout comparison suite on this sensor and ``others`` (``bragg compare
        --format json``'s report as a dict). Defaults: the default cases, 1 pm, 10 K."""

class Reconstruction:
    """The result of ``Sensor.reconstruct``: row i is input frame i. Rejected frames have
    ``ok[i]`` False, ``errors[i]`` the reason, and NaN in every float array."""

    @property
    def ok(self) -> BoolArray:
        """(n,) was the frame reconstructed?"""
    @property
    def errors(self) -> list[Optional[str]]:
        """(n,) why each rejected frame was rejected; None for the others."""
    @property
    def rejected(self) -> int: ...
    @property
    def columns(self) -> list[str]: ...
    @property
    def node_ids(self) -> list[str]: ...
    @property
    def tip_mm(self) -> FloatArray:
        """(n, d) tip position in the manipulator frame, mm."""
    @property
    def tip_angle_deg(self) -> FloatArray:
        """(n,) planar: signed tip angle from +y toward +x; spatial: angle between the tip
        and base tangents, degrees."""
    @property
    def centerline_mm(self) -> Optional[FloatArray]:
        """(n, p, d) centreline points at ``arc_mm``, mm (None with ``centerline=False``)."""
    @property
    def arc_mm(self) -> FloatArray:
        """(p,) manipulator arc s' of the centreline points, mm."""
    @property
    def curvature_per_mm(self) -> FloatArray:
        """(n, k) compensated node curvature κ_j, 1/mm."""
    @property
    def direction_deg(self) -> FloatArray:
        """(n, k) compensated bending direction φ_j, degrees."""
    @property
    def curvature_vector_per_mm(self) -> FloatArray:
        """(n, k, 2) (κ cos φ, κ sin φ), 1/mm; [..., 0] is the signed in-plane curvature
        of planar manipulators, [..., 1] the out-of-plane part."""
    @property
    def cdm_arc_mm(self) -> FloatArray:
        """(n, k) node arc s'_j on the manipulator from its proximal end, mm."""
    @property
    def cdm_curvature_vector_per_mm(self) -> FloatArray:
        """(n, k, 2) the manipulator's curvature vector at the nodes, 1/mm."""
    @property
    def raw_curvature_per_mm(self) -> FloatArray:
        """(n, k) raw node curvature κ'_j before compensation, 1/mm."""
    @property
    def raw_direction_deg(self) -> FloatArray:
        """(n, k) raw bending direction φ'_j, degrees."""
    @property
    def temperature_term(self) -> FloatArray:
        """(n, k) common-mode term K_T·ΔT."""
    @property
    def temperature_k(self) -> FloatArray:
        """(n, k) ΔT, K (NaN without a temperature column or with K_T = 0)."""
    @property
    def twist_rate_rad_per_mm(self) -> FloatArray:
        """(n, k) estimated twist rate τ, rad/mm (0 where not estimated)."""
    @property
    def in_segment(self) -> BoolArray:
        """(n, k) is the node on the flexible segment?"""
    @property
    def diagnostics(self) -> dict[str, Any]:
        """Per-frame diagnostics, arrays of shape (n,): ``max_strain``,
        ``max_strain_column`` (index into ``columns``, −1 if rejected), ``strain_exceeded``,
        ``profile_max_curvature_per_mm``, ``profile_strain_exceeded``,
        ``extrapolated_proximal_mm``, ``extrapolated_distal_mm``,
        ``max_out_of_plane_per_mm``; and the scalar ``strain_limit``."""
    @property
    def tip_std_mm(self) -> Optional[FloatArray]:
        """(n,) with ``uncertainty``: √trace of the tip covariance, mm."""
    @property
    def point_std_mm(self) -> Optional[FloatArray]:
        """(n, p) with ``uncertainty``: √trace of each point's covariance, mm."""
    @property
    def mechanics(self) -> Optional[dict[str, Any]]:
        """With ``reconstruction.interpolation: mechanics``, each frame's rod fit (None
        without the section), as ``bragg reconstruct``'s ``mechanics``: ``status``
        (list: ``"fitted"`` or ``"fell back: <why>"``, None for a rejected frame),
        ``iterations`` (n,) int64 (−1 rejected), ``chi_squared`` (n,),
        ``cable_moment_nmm`` (n,) N·mm, ``cable_tension_n`` (n,) N, ``loads`` (n, L) in
        the order of ``load_kinds`` (L dicts: ``kind`` ``"force_n"`` (N) or
        ``"load_n_per_mm"`` (N/mm), ``from_mm``, ``to_mm``); NaN where the fit fell back
        or the frame was rejected."""
    def __len__(self) -> int: ...

class Simulation:
    """Frames of a shape family from the forward model, with their truth."""

    @property
    def columns(self) -> list[str]: ...
    @property
    def shape(self) -> str: ...
    @property
    def labels(self) -> list[Optional[str]]:
        """Spatial families: each frame's swept value (e.g. ``ψ = 90.0°``)."""
    @property
    def wavelengths_nm(self) -> FloatArray:
        """(n, m) the frames, with noise, nm."""
    @property
    def reference_nm(self) -> FloatArray:
        """(m,) the straight sensor at the reference temperature, with its own noise."""
    @property
    def tip_mm(self) -> FloatArray:
        """(n, d) true tip, mm."""
    @property
    def tip_angle_deg(self) -> FloatArray:
        """(n,) true tip angle, degrees."""
    @property
    def centerline_mm(self) -> FloatArray:
        """(n, p, d) true centreline at ``arc_mm``, mm."""
    @property
    def arc_mm(self) -> FloatArray:
        """(p,) s' of the centreline points, mm."""
    @property
    def node_ids(self) -> list[str]: ...
    @property
    def sensor_arc_mm(self) -> FloatArray:
        """(n, k) node arc s_j from the sensor tip, mm."""
    @property
    def cdm_arc_mm(self) -> FloatArray:
        """(n, k) node arc s'_j on the manipulator, mm."""
    @property
    def cdm_curvature_per_mm(self) -> FloatArray:
        """(n, k) κ_cm(s'_j), 1/mm (signed if planar, |κ| if spatial)."""
    @property
    def sensor_curvature_per_mm(self) -> FloatArray:
        """(n, k) the sensor's curvature k_j, 1/mm."""
    @property
    def cdm_curvature_vector_per_mm(self) -> FloatArray:
        """(n, k, 2) the manipulator's curvature vector, 1/mm."""
    @property
    def sensor_curvature_vector_per_mm(self) -> FloatArray:
        """(n, k, 2) the sensor's curvature vector, 1/mm."""
    @property
    def temperature_k(self) -> FloatArray:
        """(n, k) ΔT, K."""
    def __len__(self) -> int: ...

def simulate(
    sensor: Sensor,
    shape: str = "constant",
    steps: int = 19,
    noise_pm: float = 0.0,
    seed: int = 0,
    temperature_k: float = 0.0,
    grating_average: bool = False,
    truth_sensor: Optional[Sensor] = None,
    twist_rate_rad_per_mm: float = 0.0,
) -> Simulation:
    """Frames of the shape family ``shape`` (``shapes()``) through the forward model of
    ``truth_sensor`` (default: ``sensor``), in ``sensor``'s columns, with seeded noise σ =
    ``noise_pm`` (pm) — the numbers of ``bragg simulate`` with the same settings.

    ``temperature_k``: uniform temperature change of every grating, K.
    ``grating_average``: average each grating's strain over its length.
    ``twist_rate_rad_per_mm``: the fiber twists at this constant rate τ, rad per mm of
    arc (``--twist-rate-rad-per-mm``; spatial families on a spatial sensor): every core
    turns with the section, helically wound cores wind tighter (τ > 0: with a
    right-handed helix) and stretch. 0: no twist.

    Raises ``ValueError`` for an unknown shape, a spatial shape on a planar sensor, other
    gratings in the truth sensor, a non-finite setting, or a frame that cannot be
    simulated."""

def evaluate(
    sensor: Sensor,
    simulation: Simulation,
    reference_nm: Optional[ArrayLike] = None,
) -> dict[str, Any]:
    """Reconstruct ``simulation``'s frames with ``sensor`` and measure them against the
    truth (``bragg evaluate``): arrays (n,) ``ok``, ``shape_mean_mm``, ``shape_std_mm``,
    ``shape_max_mm``, ``tip_error_mm``, ``tip_angle_deg`` (truth), list ``errors``, and
    ``overall`` (frames, shape_mean_mm, shape_std_mm, shape_max_mm, tip_mean_mm,
    tip_std_mm; None when no frame was accepted)."""

def sweep(sensor: Sensor, count: int) -> FloatArray:
    """(count, m) the frames ``bragg bench`` times: constant-curvature bends sweeping the
    tip angle from −90° to +90° at ΔT = 0.5 K, nm."""

def release_cached_arrays() -> int:
    """Let go of the large output arrays ``reconstruct`` keeps for reuse; the bytes freed.

    The centreline and point spreads of a large batch (at most 256 MiB of them) are kept
    after the result that held them is gone, so that the next batch writes
    into memory the process already has instead of memory the kernel must fault in and
    zero. An array still referred to anywhere (a result, a view) is never reused.
    """
    ...

def shapes() -> list[str]:
    """The shape families of ``simulate`` (planar ones, then spatial ones)."""

class Item:
    """One thing a source yields: a frame (``kind == "frame"``), a frame that cannot be
    used (``"rejected"``, with its ``error``), or an event of a live source (``"event"``:
    connected, a failed connection attempt, a timeout, lost frames, …). Nothing raises:
    a bad frame or a dropped connection is an item and the stream goes on."""

    @property
    def kind(self) -> Literal["frame", "rejected", "event"]: ...
    @property
    def ok(self) -> bool:
        """A usable frame?"""
    @property
    def wavelengths_nm(self) -> Optional[FloatArray]:
        """(m,) the frame's wavelengths in ``Sensor.columns`` order, nm (frames only).
        ``sensor.reconstruct(item.wavelengths_nm[None, :])`` reconstructs it."""
    @property
    def error(self) -> Optional[str]:
        """Why a rejected frame cannot be used, naming the channel and grating (e.g. no
        peak, or two, in a grating's window)."""
    @property
    def event(self) -> Optional[str]:
        """An event in words (``no frame for 2.000 s; reconnecting``)."""
    @property
    def event_kind(
        self,
    ) -> Optional[
        Literal[
            "connected", "connect_failed", "disconnected", "timeout", "lost", "counter_reset",
            "other",
        ]
    ]:
        """``other``: an event this version of the package does not name yet (its
        ``event`` text says what happened)."""
    @property
    def lost_frames(self) -> Optional[int]:
        """A ``lost`` event: frames the interrogator acquired that never arrived."""
    @property
    def id(self) -> Union[int, str, None]:
        """The frame's id: a file's ``frame`` column (or its 0-based row), the 0-based
        item index of a live run."""
    @property
    def line(self) -> Optional[int]:
        """1-based line of a file, 1-based item number of a live run."""
    @property
    def time_s(self) -> Optional[float]:
        """The file's ``time_s``; live: the host's seconds since the source opened."""
    @property
    def timestamp_s(self) -> Optional[float]:
        """The interrogator's timestamp, s."""
    @property
    def serial(self) -> Optional[str]:
        """The interrogator's serial number."""
    @property
    def counter(self) -> Optional[int]:
        """The interrogator's acquisition counter, unwrapped (never goes back)."""
    @property
    def ghost_peaks(self) -> int:
        """Peaks outside every grating's window in this frame (live only)."""

class Interrogator:
    """Frames from a frames file or an interrogator, as an iterator of ``Item``.

    ``url``: a frames CSV path,
    ``sm130://HOST[:PORT][?mode=unbuffered|buffered|streaming]`` (Micron Optics / Luna
    x30 core; port 1852 by default; polls the latest acquisition, polls the instrument's
    buffer, or reads the streamed frames), or
    ``hyperion://HOST[:PORT][?stream_port=N]`` (Luna Hyperion x55; port 51971, peaks on
    the next port). An interrogator needs the sensor's ``acquisition`` section.

    Each ``next()`` waits with the GIL released, at most about ``timeout_s`` (s) for a
    live source: no frame for that long is a ``timeout`` event and the connection is
    reopened (with backoff 0.1 s doubling to 2 s; each attempt an event). Iteration
    ends at the end of a file, after ``frames`` frames (usable or rejected), after
    ``duration_s`` seconds, or on ``close()``. Ctrl-C takes effect when the current wait
    ends (at most about ``timeout_s``, or the reconnection backoff). Use it as a context
    manager::

        with bragg.Interrogator("sm130://10.0.0.5", sensor, frames=1000) as src:
            for item in src:
                if item.ok:
                    shape = sensor.reconstruct(item.wavelengths_nm[None, :])

    Raises ``ValueError`` for a URL that does not parse, a sensor without an
    ``acquisition`` section (for an interrogator), a non-positive ``timeout_s`` or
    ``duration_s``, a file whose header is not the sensor's columns; ``OSError`` for a
    file that cannot be read. Connection problems
    never raise: they are events.
    """

    def __init__(
        self,
        url: str,
        sensor: Sensor,
        timeout_s: float = 2.0,
        frames: Optional[int] = None,
        duration_s: Optional[float] = None,
    ) -> None: ...
    @property
    def name(self) -> str:
        """The source as messages name it (the file, or the URL with its defaults)."""
    @property
    def live(self) -> bool:
        """An interrogator (not a file)?"""
    @property
    def columns(self) -> list[str]: ...
    @property
    def closed(self) -> bool: ...
    def __iter__(self) -> Iterator[Item]: ...
    def __next__(self) -> Item: ...
    def close(self) -> None:
        """Close the connection or file; iteration stops. Idempotent. A ``next()``
        blocked in another thread finishes first (at most about the timeout)."""
    def __enter__(self) -> Interrogator: ...
    def __exit__(self, *exc: Any) -> bool: ...

class Simulator:
    """A running simulator server (``serve``); stopped by ``stop()``, on leaving a
    ``with`` block, or when collected."""

    @property
    def url(self) -> str:
        """What ``Interrogator`` connects to: ``sm130://127.0.0.1:PORT`` or
        ``hyperion://127.0.0.1:PORT?stream_port=PORT2``."""
    @property
    def addresses(self) -> list[tuple[str, int]]:
        """The bound (host, port): the sm130's, or the Hyperion's command and stream
        ports."""
    @property
    def running(self) -> bool: ...
    def stop(self) -> None:
        """Stop serving and wait for the server's threads (~50 ms). Idempotent."""
    def __enter__(self) -> Simulator: ...
    def __exit__(self, *exc: Any) -> bool: ...

def serve(
    sensor: Sensor,
    wavelengths_nm: ArrayLike,
    protocol: Literal["sm130", "hyperion"] = "sm130",
    host: str = "127.0.0.1",
    port: int = 0,
    rate_hz: Optional[float] = None,
    looping: bool = False,
    drop_every: Optional[int] = None,
    ghost_every: Optional[int] = None,
    disconnect_after: Optional[int] = None,
    stall_after: Optional[int] = None,
    granularity: int = 1_000_000,
) -> Simulator:
    """Serve frames as an interrogator serves its peaks (``bragg serve``), for tests and
    demos without an instrument: the rows of ``wavelengths_nm`` ((n, m) in ``columns``
    order, nm, or a DataFrame) laid out on the channels of the sensor's ``acquisition``
    section. ``host`` an IP address (loopback by default), ``port`` 0 for a free one
    (the Hyperion's stream on the next port, or a free one). Without ``rate_hz`` (Hz)
    each poll or streamed frame is the next row and each connection starts at the first;
    with it, rows are released at that rate and a poll gets the latest. ``looping``:
    start again after the last row (else the connection closes). Faults: drop one peak
    every ``drop_every`` frames, add a peak outside every window every ``ghost_every``,
    close each connection after ``disconnect_after`` frames, stop answering after
    ``stall_after``; ``granularity``: the sm130's counts per nm.

    Raises ``ValueError`` for a sensor without ``acquisition``, an unknown protocol, a
    host that is not an IP address, a non-positive rate, no rows or the wrong columns;
    ``OSError`` when the address cannot be bound.
    """
