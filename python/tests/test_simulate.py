"""bragg.simulate, bragg.evaluate, bragg.sweep, bragg.shapes and Sensor.compare against
`bragg simulate`, `bragg evaluate` and `bragg compare` (same settings, same numbers)."""

import json

import numpy as np
import pytest

import bragg
from conftest import ROOT, SENSORS, rel
from test_reconstruct import bits, read_frames

REFERENCE = ROOT / "sensors" / "reference-cdm.yaml"
NEEDLE = ROOT / "sensors" / "needle-three-fiber.yaml"


@pytest.mark.parametrize(
    "path,shape",
    [(REFERENCE, "random-smooth"), (REFERENCE, "contact-middle"), (NEEDLE, "bend-direction")],
    ids=lambda v: getattr(v, "stem", v),
)
def test_simulation_equals_the_cli(path, shape, cli, tmp_path):
    sensor = bragg.load(path)
    frames_csv, truth_json, ref_csv = (tmp_path / n for n in ("f.csv", "t.json", "r.csv"))
    cli("simulate", rel(path), "--shape", shape, "--steps", 6, "--noise-pm", 3,
        "--seed", 11, "--temperature-k", -2, "--grating-average",
        "-o", frames_csv, "--truth", truth_json, "--reference-out", ref_csv)
    sim = bragg.simulate(sensor, shape=shape, steps=6, noise_pm=3.0, seed=11,
                         temperature_k=-2.0, grating_average=True)
    columns, frames = read_frames(frames_csv)
    assert sim.columns == columns == sensor.columns
    assert np.array_equal(sim.wavelengths_nm, frames)
    _, reference = read_frames(ref_csv)
    assert np.array_equal(sim.reference_nm, reference[0])
    truth = json.loads(truth_json.read_text())
    assert len(sim) == len(truth["frames"]) == 6
    assert sim.shape == shape
    for i, t in enumerate(truth["frames"]):
        bits(t["centerline_mm"], sim.centerline_mm[i])
        bits(t["tip_mm"], sim.tip_mm[i])
        bits(t["tip_angle_deg"], sim.tip_angle_deg[i])
        assert sim.labels[i] == t.get("label")
        nodes = t["nodes"]
        assert [n["id"] for n in nodes] == sim.node_ids
        for key in ("sensor_arc_mm", "cdm_arc_mm", "cdm_curvature_per_mm",
                    "sensor_curvature_per_mm", "temperature_k"):
            bits([n[key] for n in nodes], getattr(sim, key)[i])
        if sensor.spatial:
            bits([n["cdm_curvature_vector_per_mm"] for n in nodes],
                 sim.cdm_curvature_vector_per_mm[i])
            bits([n["sensor_curvature_vector_per_mm"] for n in nodes],
                 sim.sensor_curvature_vector_per_mm[i])
    assert sim.arc_mm[0] == 0.0 and sim.arc_mm[-1] == pytest.approx(truth["length_mm"])
    assert sim.centerline_mm.shape == (6, truth["samples"], 3 if sensor.spatial else 2)


def test_evaluate_equals_the_cli(cli, tmp_path):
    design = ROOT / "sensors" / "reference-cdm-design.yaml"
    truth_sensor = bragg.load(REFERENCE)
    sensor = bragg.load(design)
    frames_csv, truth_json = tmp_path / "f.csv", tmp_path / "t.json"
    cli("simulate", rel(design), "--truth-sensor", rel(REFERENCE), "--shape", "s-curve",
        "--steps", 5, "--noise-pm", 1, "-o", frames_csv, "--truth", truth_json)
    _, out, _ = cli("evaluate", rel(design), frames_csv, "--truth", truth_json,
                    "--format", "json")
    expected = json.loads(out)
    sim = bragg.simulate(sensor, shape="s-curve", steps=5, noise_pm=1.0,
                         truth_sensor=truth_sensor)
    got = bragg.evaluate(sensor, sim)
    assert got["ok"].all() and got["errors"] == [None] * 5
    for i, f in enumerate(expected["frames"]):
        for key in ("shape_mean_mm", "shape_std_mm", "shape_max_mm"):
            bits(f[key], got[key][i])
        bits(f["tip_error_mm"], got["tip_error_mm"][i])
        # `bragg evaluate` echoes the truth file's angle as serde_json parsed it (not
        # always correctly rounded: it differs from the file by an ulp at times); the
        # file's own value is the simulation's.
        truth = json.loads(truth_json.read_text())["frames"][i]["tip_angle_deg"]
        bits(truth, got["tip_angle_deg"][i])
    for key, value in expected["overall"].items():
        bits(value, got["overall"][key])
    assert got["overall"]["frames"] == 5


def test_evaluate_with_rejected_frames_and_a_reference():
    sensor = bragg.load(REFERENCE)
    sim = bragg.simulate(sensor, shape="constant", steps=3)
    sim.wavelengths_nm[1, 0] = 1700.0  # the arrays are the caller's
    got = bragg.evaluate(sensor, sim, reference_nm=sim.reference_nm)
    assert got["ok"].tolist() == [True, False, True]
    assert "plausible window" in got["errors"][1]
    assert np.isnan(got["shape_mean_mm"][1])
    assert got["overall"]["frames"] == 2
    # Noise-free frames of the sensor itself: the errors are the model's, micrometres.
    assert got["overall"]["tip_mean_mm"] < 0.05
    sim.wavelengths_nm[:] = np.nan
    none = bragg.evaluate(sensor, sim)
    assert none["overall"]["frames"] == 0 and none["overall"]["shape_mean_mm"] is None
    other = bragg.load(NEEDLE)
    with pytest.raises(ValueError, match="columns"):
        bragg.evaluate(other, sim)


def test_simulate_errors_say_what_to_fix():
    sensor = bragg.load(REFERENCE)
    with pytest.raises(ValueError, match="unknown shape `zigzag`"):
        bragg.simulate(sensor, shape="zigzag")
    with pytest.raises(ValueError, match="needs a spatial manipulator"):
        bragg.simulate(sensor, shape="helix")
    with pytest.raises(ValueError, match="not the sensor's"):
        bragg.simulate(sensor, truth_sensor=bragg.load(NEEDLE))
    with pytest.raises(ValueError, match="noise_pm NaN: not a finite number"):
        bragg.simulate(sensor, noise_pm=float("nan"))
    with pytest.raises(ValueError):
        bragg.simulate(sensor, noise_pm=-1.0)
    with pytest.raises(ValueError, match="steps"):
        bragg.simulate(sensor, steps=0)
    with pytest.raises(OverflowError):
        bragg.simulate(sensor, seed=-1)


def test_simulate_defaults_and_repr():
    sensor = bragg.load(REFERENCE)
    sim = bragg.simulate(sensor)
    assert len(sim) == 19 and sim.shape == "constant"
    assert sim.wavelengths_nm.shape == (19, 6)
    assert sim.labels == [None] * 19
    assert "Simulation(shape=\"constant\", 19 frames" in repr(sim)
    # Noise-free reference: the description's reference wavelengths.
    assert np.array_equal(sim.reference_nm, sensor.reference_nm)


def test_sweep_is_what_bench_times():
    sensor = bragg.load(REFERENCE)
    frames = bragg.sweep(sensor, 5)
    assert frames.shape == (5, 6) and frames.dtype == np.float64
    r = sensor.reconstruct(frames)
    # −90° … +90° of tip angle, reconstructed within a few degrees (three nodes).
    np.testing.assert_allclose(r.tip_angle_deg, [-90, -45, 0, 45, 90], atol=5)
    with pytest.raises(ValueError):
        bragg.sweep(sensor, 0)


def test_shapes():
    names = bragg.shapes()
    assert names[:3] == ["constant", "linear", "s-curve"]
    assert "helix" in names and len(names) == len(set(names))
    for path in SENSORS:
        sensor = bragg.load(path)
        shape = "helix" if sensor.spatial else "constant"
        assert len(bragg.simulate(sensor, shape=shape, steps=2)) == 2


def test_compare_equals_the_cli(cli_json):
    design = ROOT / "sensors" / "reference-cdm-design.yaml"
    expected = cli_json("compare", rel(REFERENCE), rel(design), "--cases", "constant",
                        "--steps", 3, "--trials", 2, "--noise-pm", "1,2", "--format", "json")
    a, b = bragg.load(rel(REFERENCE)), bragg.load(rel(design))
    got = a.compare(b, cases=["constant"], steps=3, trials=2, noise_pm=[1.0, 2.0])

    def strip(value):
        """Timings differ from run to run; everything else must not."""
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if "time" not in k and not k.startswith("us_")}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    assert strip(got) == strip(expected)
    with pytest.raises(ValueError):
        a.compare(cases=["zigzag"])


HELICAL = ROOT / "sensors" / "mcf-7core-helical.yaml"


def test_twist_rate_equals_the_cli(cli, tmp_path):
    """`twist_rate_rad_per_mm` is `bragg simulate --twist-rate-rad-per-mm`: the same frames
    and truth, bit for bit; and it is a real input (the helical cores' wavelengths move)."""
    sensor = bragg.load(HELICAL)
    frames_csv, truth_json = tmp_path / "f.csv", tmp_path / "t.json"
    cli("simulate", rel(HELICAL), "--shape", "helix", "--steps", 4, "--noise-pm", 1,
        "--seed", 3, "--twist-rate-rad-per-mm", -0.004, "-o", frames_csv, "--truth", truth_json)
    sim = bragg.simulate(sensor, shape="helix", steps=4, noise_pm=1.0, seed=3,
                         twist_rate_rad_per_mm=-0.004)
    _, frames = read_frames(frames_csv)
    assert np.array_equal(sim.wavelengths_nm, frames)
    truth = json.loads(truth_json.read_text())
    for i, t in enumerate(truth["frames"]):
        bits(t["centerline_mm"], sim.centerline_mm[i])
        bits(t["tip_mm"], sim.tip_mm[i])
    untwisted = bragg.simulate(sensor, shape="helix", steps=4, noise_pm=1.0, seed=3)
    # The same shape (the truth does not twist with the fiber), other wavelengths.
    assert np.array_equal(untwisted.centerline_mm, sim.centerline_mm)
    assert not np.array_equal(untwisted.wavelengths_nm, sim.wavelengths_nm)
    # The default is no twist.
    zero = bragg.simulate(sensor, shape="helix", steps=4, noise_pm=1.0, seed=3,
                          twist_rate_rad_per_mm=0.0)
    assert np.array_equal(zero.wavelengths_nm, untwisted.wavelengths_nm)


def test_twist_rate_must_be_finite():
    sensor = bragg.load(HELICAL)
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError, match="twist_rate_rad_per_mm: .* not a finite number"):
            bragg.simulate(sensor, shape="helix", steps=2, twist_rate_rad_per_mm=bad)
    with pytest.raises(TypeError):
        bragg.simulate(sensor, shape="helix", twist_rate_rad_per_mm="fast")
