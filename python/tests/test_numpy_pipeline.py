"""The independent NumPy/SciPy implementation of the reference model
(benches/numpy/pipeline.py, written from docs/reference-model.md alone) against the
package, on frames the package simulates. Tolerances are tests/numpy_cross_check.rs's
(benches/numpy/README.md explains them): node curvatures 1e-12 relative, angles 1e-12
rad, arcs 1e-12 mm, centreline 1e-11 mm planar, 1e-10 mm spatial."""

import math
import sys

import numpy as np
import pytest

import bragg
from conftest import ROOT

pytest.importorskip("scipy")
pytest.importorskip("yaml")
sys.path.insert(0, str(ROOT / "benches" / "numpy"))
import pipeline  # noqa: E402

CASES = [
    ("reference-cdm", "s-curve"),
    ("two-fiber-five-node", "random-smooth"),
    ("needle-three-fiber", "bend-direction"),
    ("mcf-4core-catheter", "helix"),
    ("mcf-7core-helical", "bend-direction"),
]


def wrapped(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


@pytest.mark.parametrize("name,shape", CASES, ids=[c[0] for c in CASES])
def test_the_package_agrees_with_the_numpy_pipeline(name, shape):
    path = ROOT / "sensors" / f"{name}.yaml"
    text = path.read_text()
    # The helical 7-core estimates its twist (`twist: auto`) on both sides.
    sensor = bragg.loads(text, name=str(path))
    numpy_side = pipeline.Pipeline(str(path))
    assert numpy_side.columns == sensor.columns
    sim = bragg.simulate(sensor, shape=shape, steps=4, noise_pm=1.0, seed=2, temperature_k=0.8)
    r = sensor.reconstruct(sim.wavelengths_nm)
    assert r.ok.all()
    point_abs = 1e-10 if sensor.spatial else 1e-11
    for i, frame in enumerate(sim.wavelengths_nm):
        want = numpy_side.reconstruct(frame)
        for j, st in enumerate(want["nodes"]):
            kappa = r.curvature_per_mm[i, j]
            assert abs(kappa - st["kappa"]) <= 1e-12 * abs(st["kappa"]) + 1e-16
            assert abs(r.raw_curvature_per_mm[i, j] - st["kappa_raw"]) <= (
                1e-12 * abs(st["kappa_raw"]) + 1e-16
            )
            if st["kappa_raw"] > 1e-9:
                assert wrapped(math.radians(r.direction_deg[i, j]), st["phi"]) < 1e-12
            assert abs(r.temperature_term[i, j] - st["temperature_term"]) < 1e-15
        np.testing.assert_allclose(r.cdm_arc_mm[i], want["s_prime"], rtol=0, atol=1e-12)
        d = 3 if sensor.spatial else 2
        points = np.stack([want["x"], want["y"], want["z"]], axis=1)[:, :d]
        np.testing.assert_allclose(r.centerline_mm[i], points, rtol=0, atol=point_abs)
        np.testing.assert_allclose(r.tip_mm[i], want["tip"][:d], rtol=0, atol=point_abs)
        assert abs(math.radians(r.tip_angle_deg[i]) - want["tip_angle"]) < 1e-10
