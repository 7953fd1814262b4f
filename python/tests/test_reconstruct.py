"""Sensor.reconstruct against `bragg reconstruct --format jsonl`: every number equal, bit
for bit, on frames `bragg simulate` wrote for every shipped sensor; rejected frames,
references, uncertainty, threads, DataFrames and the errors of bad input."""

import csv
import json
import threading

import numpy as np
import pytest

import bragg
from conftest import ROOT, SENSORS, rel

REFERENCE = ROOT / "sensors" / "reference-cdm.yaml"


def read_frames(path):
    """The frames CSV as (header, rows of floats)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    start = 1 if header[0] == "frame" else 0
    values = np.array([[float(v) for v in r[start:]] for r in rows[1:]], dtype=np.float64)
    return header[start:], values


def write_frames(path, columns, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", *columns])
        for i, r in enumerate(rows):
            w.writerow([i, *[repr(float(v)) for v in r]])


def bits(expected, got):
    """Equal as float64, signs of zeros included; JSON null is NaN."""
    e = np.array(
        json.loads(json.dumps(expected).replace("null", "NaN")), dtype=np.float64
    )
    g = np.asarray(got, dtype=np.float64)
    assert e.shape == g.shape, (e.shape, g.shape)
    assert np.array_equal(e, g, equal_nan=True), np.max(np.abs(e - g))
    assert np.array_equal(np.signbit(e), np.signbit(g))


def check_frame(record, r, i, spatial, uncertainty=False):
    assert r.ok[i] and r.errors[i] is None
    bits(record["tip_mm"], r.tip_mm[i])
    bits(record["tip_angle_deg"], r.tip_angle_deg[i])
    bits(record["centerline_mm"], r.centerline_mm[i])
    nodes = record["nodes"]
    assert [n["id"] for n in nodes] == r.node_ids
    bits([n["curvature_per_mm"] for n in nodes], r.curvature_per_mm[i])
    bits([n["direction_deg"] for n in nodes], r.direction_deg[i])
    bits([n["cdm_arc_mm"] for n in nodes], r.cdm_arc_mm[i])
    bits([n["raw_curvature_per_mm"] for n in nodes], r.raw_curvature_per_mm[i])
    bits([n["raw_direction_deg"] for n in nodes], r.raw_direction_deg[i])
    bits([n["out_of_plane_per_mm"] for n in nodes], r.curvature_vector_per_mm[i, :, 1])
    bits([n["temperature_term"] for n in nodes], r.temperature_term[i])
    assert [n["in_segment"] for n in nodes] == r.in_segment[i].tolist()
    if spatial:
        bits([n["curvature_vector_per_mm"] for n in nodes], r.curvature_vector_per_mm[i])
        bits([n["cdm_curvature_vector_per_mm"] for n in nodes], r.cdm_curvature_vector_per_mm[i])
    else:
        bits([n["signed_curvature_per_mm"] for n in nodes], r.curvature_vector_per_mm[i, :, 0])
        bits([n["cdm_curvature_per_mm"] for n in nodes], r.cdm_curvature_vector_per_mm[i, :, 0])
    d = record["diagnostics"]
    g = r.diagnostics
    for key in (
        "max_strain",
        "profile_max_curvature_per_mm",
        "extrapolated_proximal_mm",
        "extrapolated_distal_mm",
        "max_out_of_plane_per_mm",
    ):
        bits(d[key], g[key][i])
    assert d["strain_limit"] == g["strain_limit"]
    assert d["max_strain_column"] == r.columns[g["max_strain_column"][i]]
    assert d["strain_exceeded"] == bool(g["strain_exceeded"][i])
    assert d["profile_strain_exceeded"] == bool(g["profile_strain_exceeded"][i])
    bits(d["temperature_k"], r.temperature_k[i])
    if uncertainty:
        bits(record["tip_std_mm"], r.tip_std_mm[i])
        bits(record["point_std_mm"], r.point_std_mm[i])
    m = record.get("mechanics")
    if m is None:
        assert r.mechanics is None
    else:
        got = r.mechanics
        assert got["status"][i] == m["status"]
        assert got["iterations"][i] == m["iterations"]
        for key in ("chi_squared", "cable_moment_nmm", "cable_tension_n"):
            bits(m[key], got[key][i])
        bits([load["value"] for load in m["loads"]], got["loads"][i])
        assert [(k["kind"], k["from_mm"], k["to_mm"]) for k in got["load_kinds"]] == [
            (load["kind"], load["from_mm"], load["to_mm"]) for load in m["loads"]
        ]


def shape_for(sensor):
    return "helix" if sensor.spatial else "s-curve"


@pytest.mark.parametrize("path", SENSORS, ids=lambda p: p.stem)
def test_numbers_equal_the_cli_bit_for_bit(path, cli, tmp_path):
    sensor = bragg.load(path)
    frames_csv = tmp_path / "frames.csv"
    cli(
        "simulate", rel(path), "--shape", shape_for(sensor), "--steps", 7,
        "--noise-pm", 2, "--temperature-k", 1.5, "--seed", 5, "-o", frames_csv,
    )
    columns, frames = read_frames(frames_csv)
    assert columns == sensor.columns
    _, out, _ = cli("reconstruct", rel(path), frames_csv, "--format", "jsonl")
    records = [json.loads(line) for line in out.splitlines()]
    r = sensor.reconstruct(frames)
    assert len(r) == len(records) == 7
    for i, record in enumerate(records):
        check_frame(record, r, i, sensor.spatial)
    d = 3 if sensor.spatial else 2
    assert r.tip_mm.shape == (7, d)
    assert r.centerline_mm.shape == (7, sensor.samples, d)
    assert r.curvature_per_mm.shape == (7, len(sensor.node_ids))
    assert r.curvature_vector_per_mm.shape == (7, len(sensor.node_ids), 2)
    assert r.tip_mm.dtype == np.float64 and r.ok.dtype == np.bool_
    assert r.arc_mm[0] == 0.0 and r.arc_mm[-1] == sensor.length_mm
    assert r.tip_std_mm is None and r.point_std_mm is None


@pytest.mark.parametrize(
    "path",
    [ROOT / "sensors" / "reference-cdm.yaml", ROOT / "sensors" / "needle-three-fiber.yaml"],
    ids=lambda p: p.stem,
)
def test_uncertainty_and_reference_equal_the_cli(path, cli, tmp_path):
    sensor = bragg.load(path)
    frames_csv, ref_csv = tmp_path / "frames.csv", tmp_path / "ref.csv"
    cli("simulate", rel(path), "--shape", "constant", "--steps", 4, "--noise-pm", 1,
        "-o", frames_csv)
    _, frames = read_frames(frames_csv)
    # A reference of three rows: its mean replaces the description's.
    ref_rows = sensor.reference_nm[None, :] * np.array([[1.0], [1.0 + 1e-6], [1.0 - 3e-7]])
    write_frames(ref_csv, sensor.columns, ref_rows)
    _, ref_rows = read_frames(ref_csv)
    _, out, _ = cli("reconstruct", rel(path), frames_csv, "--reference", ref_csv,
                    "--uncertainty", "--noise-pm", 2.5)
    records = [json.loads(line) for line in out.splitlines()]
    r = sensor.reconstruct(frames, reference_nm=ref_rows, uncertainty=2.5)
    for i, record in enumerate(records):
        check_frame(record, r, i, sensor.spatial, uncertainty=True)
    # One row is the reference itself; True is 1 pm.
    one = sensor.reconstruct(frames, reference_nm=ref_rows.mean(axis=0), uncertainty=True)
    np.testing.assert_allclose(one.tip_mm, r.tip_mm, rtol=0, atol=1e-9)
    np.testing.assert_allclose(one.tip_std_mm * 2.5, r.tip_std_mm, rtol=1e-12)


def test_bad_frames_are_records_and_the_batch_goes_on(cli, tmp_path):
    sensor = bragg.load(REFERENCE)
    frames_csv = tmp_path / "frames.csv"
    cli("simulate", rel(REFERENCE), "--shape", "constant", "--steps", 5, "-o", frames_csv)
    _, frames = read_frames(frames_csv)
    frames[1, 2] = 1600.0  # a lost peak: outside the grating's window
    frames[3, 0] = np.nan  # not a number
    bad_csv = tmp_path / "bad.csv"
    write_frames(bad_csv, sensor.columns, frames)
    status, out, _ = cli("reconstruct", rel(REFERENCE), bad_csv)
    assert status == 3
    records = [json.loads(line) for line in out.splitlines()]
    r = sensor.reconstruct(frames)
    assert r.ok.tolist() == [True, False, True, False, True]
    assert r.rejected == 2
    assert r.errors[0] is None
    assert r.errors[1] == records[1]["error"]
    assert "f1.aa2" in r.errors[1] and "plausible window" in r.errors[1]
    assert "f1.aa1" in r.errors[3] and "not a finite number" in r.errors[3]
    assert np.isnan(r.tip_mm[1]).all() and np.isnan(r.centerline_mm[3]).all()
    assert r.diagnostics["max_strain_column"][1] == -1
    for i in (0, 2, 4):
        check_frame(records[i], r, i, False)


def test_threads_do_not_change_the_numbers():
    sensor = bragg.load(REFERENCE)
    frames = np.tile(bragg.sweep(sensor, 91), (11, 1))
    frames[500, 1] = np.inf
    one = sensor.reconstruct(frames, threads=1)
    for threads in (2, 3, 7):
        many = sensor.reconstruct(frames, threads=threads)
        assert many.errors == one.errors
        for name in ("tip_mm", "centerline_mm", "curvature_per_mm", "direction_deg",
                     "temperature_k"):
            assert np.array_equal(getattr(one, name), getattr(many, name), equal_nan=True)
    assert one.ok.sum() == 1000
    with pytest.raises(ValueError, match="threads"):
        sensor.reconstruct(frames, threads=0)


def test_the_gil_is_released_during_a_batch():
    sensor = bragg.load(REFERENCE)
    frames = np.tile(bragg.sweep(sensor, 100), (200, 1))
    done = threading.Event()
    ticks = 0

    def run():
        sensor.reconstruct(frames, threads=1)
        done.set()

    t = threading.Thread(target=run)
    t.start()
    while not done.is_set():
        ticks += 1
    t.join()
    # Python kept running on this thread while the batch ran on the other.
    assert ticks > 1000


def test_input_conversions_and_shapes():
    sensor = bragg.load(REFERENCE)
    frames = bragg.sweep(sensor, 4)
    base = sensor.reconstruct(frames)
    # Other layouts and dtypes are converted (a copy); lists work too.
    assert np.array_equal(sensor.reconstruct(np.asfortranarray(frames)).tip_mm, base.tip_mm)
    assert np.array_equal(sensor.reconstruct(frames.tolist()).tip_mm, base.tip_mm)
    f32 = sensor.reconstruct(frames.astype(np.float32))
    assert f32.tip_mm.shape == base.tip_mm.shape
    empty = sensor.reconstruct(np.zeros((0, len(sensor.columns))))
    assert len(empty) == 0 and empty.tip_mm.shape == (0, 2)
    assert "Reconstruction(4 frames, 0 rejected" in repr(base)
    light = sensor.reconstruct(frames, centerline=False)
    assert light.centerline_mm is None
    assert np.array_equal(light.tip_mm, base.tip_mm)
    assert np.array_equal(light.curvature_per_mm, base.curvature_per_mm)


def test_bad_input_says_what_to_fix():
    sensor = bragg.load(REFERENCE)
    frames = bragg.sweep(sensor, 3)
    with pytest.raises(ValueError, match=r"expected 6 columns \(f1.aa1, f2.aa1"):
        sensor.reconstruct(frames[:, :5])
    with pytest.raises(ValueError, match=r"x\[None, :\]"):
        sensor.reconstruct(frames[0])
    with pytest.raises(ValueError, match="2-D"):
        sensor.reconstruct(frames[None])
    with pytest.raises((ValueError, TypeError)):
        sensor.reconstruct([["a"] * 6])
    with pytest.raises(ValueError, match="reference_nm: expected 6 values"):
        sensor.reconstruct(frames, reference_nm=np.ones(5))
    bad = sensor.reference_nm.copy()
    bad[2] = -1.0
    with pytest.raises(ValueError, match="f1.aa2"):
        sensor.reconstruct(frames, reference_nm=bad)
    with pytest.raises(ValueError, match="no rows"):
        sensor.reconstruct(frames, reference_nm=np.zeros((0, 6)))
    with pytest.raises(ValueError, match="uncertainty"):
        sensor.reconstruct(frames, uncertainty=-1.0)
    with pytest.raises(TypeError, match="uncertainty"):
        sensor.reconstruct(frames, uncertainty="yes")
    assert sensor.reconstruct(frames, uncertainty=False).tip_std_mm is None


def test_a_dataframe_is_read_by_column_name(cli, tmp_path):
    pd = pytest.importorskip("pandas")
    sensor = bragg.load(REFERENCE)
    frames_csv = tmp_path / "frames.csv"
    cli("simulate", rel(REFERENCE), "--shape", "linear", "--steps", 3, "-o", frames_csv)
    columns, frames = read_frames(frames_csv)
    df = pd.DataFrame(frames, columns=columns)
    df.insert(0, "frame", range(len(df)))
    shuffled = df[["frame", *reversed(sensor.columns)]]
    r = sensor.reconstruct(shuffled)
    assert np.array_equal(r.tip_mm, sensor.reconstruct(frames).tip_mm)
    ref = pd.DataFrame([sensor.reference_nm], columns=sensor.columns)
    assert np.array_equal(sensor.reconstruct(df, reference_nm=ref).tip_mm, r.tip_mm)
    with pytest.raises(ValueError, match="lacks the column f2.aa3"):
        sensor.reconstruct(df.drop(columns=["f2.aa3"]))


ARRAYS = ("ok", "tip_mm", "tip_angle_deg", "centerline_mm", "curvature_per_mm", "direction_deg",
          "curvature_vector_per_mm", "cdm_arc_mm", "cdm_curvature_vector_per_mm",
          "raw_curvature_per_mm", "raw_direction_deg", "temperature_term", "temperature_k",
          "twist_rate_rad_per_mm", "in_segment", "tip_std_mm", "point_std_mm")


def same_result(a, b):
    """Every array and diagnostic of two results equal, NaN where NaN."""
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert x.shape == y.shape and x.dtype == y.dtype, name
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
    for key, x in a.diagnostics.items():
        y = b.diagnostics[key]
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), key
        else:
            assert x == y, key
    assert a.errors == b.errors and a.rejected == b.rejected


def test_out_writes_into_an_earlier_result():
    sensor = bragg.load(REFERENCE)
    first = bragg.simulate(sensor, shape="constant", steps=7).wavelengths_nm
    second = bragg.simulate(sensor, shape="s-curve", steps=7, noise_pm=1.0).wavelengths_nm
    first[2, 1] = np.nan  # rejected in the first batch, fine in the second …
    second[4, 0] = 1700.0  # … and the other way round
    for kwargs in ({}, {"uncertainty": True}, {"centerline": False}, {"threads": 2}):
        r = sensor.reconstruct(first, **kwargs)
        arrays = {name: getattr(r, name) for name in ARRAYS}
        again = sensor.reconstruct(second, out=r, **kwargs)
        # The same arrays, written over …
        for name, a in arrays.items():
            assert getattr(again, name) is a, name
        assert again.diagnostics["max_strain"] is r.diagnostics["max_strain"]
        # … holding exactly what a fresh result holds (rejected rows reset too).
        same_result(again, sensor.reconstruct(second, **kwargs))
        assert again.ok.tolist() == [True] * 4 + [False] + [True] * 2
        assert again.diagnostics["max_strain_column"][4] == -1


def test_out_errors_say_what_to_fix():
    sensor = bragg.load(REFERENCE)
    frames = bragg.sweep(sensor, 6)
    r = sensor.reconstruct(frames)
    with pytest.raises(ValueError, match=r"out: `tip_mm` has shape \[6, 2\], this batch needs \[5, 2\]"):
        sensor.reconstruct(frames[:5], out=r)
    with pytest.raises(ValueError, match="out: the result has no `centerline_mm`"):
        sensor.reconstruct(frames, out=sensor.reconstruct(frames, centerline=False))
    with pytest.raises(ValueError, match="out: the result has no `tip_std_mm`"):
        sensor.reconstruct(frames, uncertainty=True, out=r)
    with pytest.raises(TypeError):
        sensor.reconstruct(frames, out=r.tip_mm)
    # An output that is the input (a view of the same memory) is refused, not raced.
    alias = sensor.reconstruct(frames)
    view = alias.curvature_vector_per_mm.reshape(6, 6)
    view[:] = frames
    with pytest.raises(ValueError, match="out: an array of the result cannot be written"):
        sensor.reconstruct(view, out=alias)
    r.tip_mm.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        sensor.reconstruct(frames, out=r)
    r.diagnostics.pop("max_strain")
    with pytest.raises(ValueError, match="no `max_strain`"):
        sensor.reconstruct(frames, out=r)


def test_large_outputs_reuse_only_arrays_nobody_holds():
    """The centreline of a large batch is written into a cached array once nothing refers
    to it: the values are a fresh result's (rejected rows included), and an array still
    held — a result, a view, one made read-only — is never written over."""
    import gc

    sensor = bragg.load(REFERENCE)
    n = 400  # 400 × 351 × 2 float64 = 2.2 MB: above the 1 MiB the cache keeps
    w1 = bragg.simulate(sensor, shape="constant", steps=n).wavelengths_nm
    w2 = bragg.simulate(sensor, shape="s-curve", steps=n, noise_pm=1.0).wavelengths_nm
    w2[7, 3] = np.nan  # a rejected frame: its row must be NaN, not the old values
    bragg.release_cached_arrays()
    expected = sensor.reconstruct(w2)
    want = expected.centerline_mm.copy()
    assert np.isnan(want[7]).all()
    for uncertainty in (None, True):
        bragg.release_cached_arrays()  # no free array left from the round before
        first = sensor.reconstruct(w1, uncertainty=uncertainty)
        held = first.centerline_mm
        held_copy = held.copy()
        address = held.__array_interface__["data"][0]
        second = sensor.reconstruct(w2, uncertainty=uncertainty)
        # Still held: not reused, not touched.
        assert second.centerline_mm.__array_interface__["data"][0] != address
        assert np.array_equal(held, held_copy)
        np.testing.assert_array_equal(second.centerline_mm, want)
        # Let go of the first batch: its memory serves the next, written whole.
        del first, held
        gc.collect()
        third = sensor.reconstruct(w2, uncertainty=uncertainty)
        assert third.centerline_mm.__array_interface__["data"][0] == address
        np.testing.assert_array_equal(third.centerline_mm, want)
        # Every other output reused too (all f64 outputs of a batch this large are cached)
        # holds what a result in new memory holds, rejected row included.
        bragg.release_cached_arrays()
        same_result(third, sensor.reconstruct(w2, uncertainty=uncertainty))
        # A view keeps its array from reuse, and so does a read-only flag.
        view = third.centerline_mm[3:5]
        kept = view.copy()
        readonly = second.centerline_mm
        readonly.flags.writeable = False
        frozen = readonly.copy()
        del third, second
        gc.collect()
        for _ in range(3):
            sensor.reconstruct(w1, uncertainty=uncertainty)
        assert np.array_equal(view, kept)
        assert np.array_equal(readonly, frozen, equal_nan=True)
        del view, readonly
        gc.collect()
    assert bragg.release_cached_arrays() > 0
    assert bragg.release_cached_arrays() == 0


@pytest.mark.parametrize("name", ["reference-cdm.yaml", "needle-three-fiber.yaml"])
def test_a_large_batch_streams_the_same_centrelines_as_small_ones(name):
    """A batch whose centrelines exceed 1 MiB writes them with non-temporal stores (2-D
    and 3-D points); small batches write them plainly: the same bits either way."""
    sensor = bragg.load(ROOT / "sensors" / name)
    n = 400
    w = bragg.simulate(sensor, shape=bragg.shapes()[0], steps=n, noise_pm=1.0).wavelengths_nm
    w = w + np.linspace(-0.2, 0.2, n)[:, None]  # a spread of shapes
    w[11, 0] = np.nan
    large = sensor.reconstruct(w)
    assert large.centerline_mm.nbytes > 1 << 20
    small = np.concatenate([sensor.reconstruct(w[i:i + 20]).centerline_mm
                            for i in range(0, n, 20)])
    assert small.shape == large.centerline_mm.shape
    assert np.array_equal(large.centerline_mm, small, equal_nan=True)
    assert np.isnan(large.centerline_mm[11]).all() and not large.ok[11]
    two = sensor.reconstruct(w, threads=2)
    assert np.array_equal(two.centerline_mm, small, equal_nan=True)


def test_batches_from_several_python_threads_at_once():
    """Two Python threads reconstructing large batches at the same time (the GIL released
    in each, NumPy releasing it again while it allocates): both finish, each with its own
    frames' values. (The output cache once held its lock across such an allocation and
    deadlocked.)"""
    sensor = bragg.load(REFERENCE)
    a = bragg.simulate(sensor, shape="constant", steps=600).wavelengths_nm
    b = bragg.simulate(sensor, shape="s-curve", steps=600, noise_pm=1.0).wavelengths_nm
    want = {0: sensor.reconstruct(a).centerline_mm.copy(),
            1: sensor.reconstruct(b).centerline_mm.copy()}
    results, errors = {}, []

    def work(k, frames):
        try:
            for _ in range(6):
                r = sensor.reconstruct(frames, threads=1)
                results[k] = r.centerline_mm.copy()
                assert np.array_equal(results[k], want[k])
        except Exception as e:  # reported below, from the main thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k, f)) for k, f in ((0, a), (1, b))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not any(t.is_alive() for t in threads), "a batch never finished (deadlock?)"
    assert not errors, errors
    assert set(results) == {0, 1}


def test_threads_share_out_runs_without_changing_a_bit():
    """A batch is cut into runs of 256 frames that the threads take as they finish; each
    run starts the mechanics fit cold (`Engine::forget_warm_start`), so the numbers are
    the same on any number of threads — for the warm-started rod fit too — and each run's
    are those of that run reconstructed on its own."""
    sensor = bragg.load(ROOT / "sensors" / "reference-cdm-mechanics.yaml")
    n = 600  # three runs: 256, 256, 88
    w = bragg.simulate(sensor, shape="contact-middle", steps=n, noise_pm=1.0, seed=3).wavelengths_nm
    one = sensor.reconstruct(w, threads=1)
    assert one.ok.sum() > n // 2
    for threads in (2, 3, 8):
        other = sensor.reconstruct(w, threads=threads)
        assert np.array_equal(other.centerline_mm, one.centerline_mm, equal_nan=True)
        assert np.array_equal(other.tip_mm, one.tip_mm, equal_nan=True)
        assert np.array_equal(other.tip_angle_deg, one.tip_angle_deg, equal_nan=True)
    runs = [sensor.reconstruct(w[i:i + 256], threads=1) for i in range(0, n, 256)]
    assert np.array_equal(np.concatenate([r.centerline_mm for r in runs]), one.centerline_mm,
                          equal_nan=True)


def test_the_rod_fit_of_every_frame_is_reported():
    """`interpolation: mechanics`: each frame's fit (status, iterations, χ², cable moment
    and tension, every load, NaN where the fit fell back), a rejected frame's None, −1 and
    NaN; the same arrays written again through `out=`; no `mechanics` without the
    section."""
    sensor = bragg.load(ROOT / "sensors" / "reference-cdm-mechanics.yaml")
    w = bragg.simulate(sensor, shape="linear", steps=19).wavelengths_nm
    w[4, 2] = np.nan
    r = sensor.reconstruct(w)
    m = r.mechanics
    n, p = len(w), len(m["load_kinds"])
    assert m["loads"].shape == (n, p) and m["chi_squared"].shape == (n,)
    assert m["iterations"].dtype == np.int64
    assert m["status"][4] is None and m["iterations"][4] == -1
    assert np.isnan(m["loads"][4]).all() and np.isnan(m["cable_moment_nmm"][4])
    fitted = [i for i, s in enumerate(m["status"]) if s == "fitted"]
    fell = [i for i, s in enumerate(m["status"]) if s and s.startswith("fell back: ")]
    assert len(fitted) > n // 2 and fell  # the ±90° ends of `linear` fall back
    assert np.isfinite(m["loads"][fitted]).all() and np.isnan(m["loads"][fell]).all()
    # The tension is the moment over the cable offset, frame by frame.
    ratio = m["cable_moment_nmm"][fitted] / m["cable_tension_n"][fitted]
    assert np.allclose(ratio, ratio[0]) and ratio[0] > 0
    assert [k["kind"] for k in m["load_kinds"]][:1] == ["force_n"]
    again = sensor.reconstruct(w, out=r)
    assert again.mechanics["loads"] is m["loads"]
    assert np.array_equal(again.mechanics["loads"], sensor.reconstruct(w).mechanics["loads"],
                          equal_nan=True)
    assert bragg.load(REFERENCE).reconstruct(w).mechanics is None
