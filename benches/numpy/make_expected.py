"""Build the NumPy cross-check fixtures in tests/fixtures/numpy/.

For each sensor, a fixed set of frames is synthesised from the strain law
(d(lambda)/lambda0 = K_eps,k * kappa' * (lx cos phi' - lz sin phi') + K_T,k * dT per core,
each core with its own optics; temperature-reference cores carry no strain; helical cores
at their lever arm averaged over the grating, i.e. constant curvature over each grating)
and reconstructed by the independent NumPy pipeline (pipeline.py):

- frames*.csv: `frame,<fiber>.<node>,...` or `<fiber>.<core>.<node>` for multicore fibers
  (grouped by node, fibers within a node, cores within a fiber), the wavelengths in nm
  printed with repr (round-trip exact);
- expected*.json: per frame the per-node quantities, the tip, the tip angle and the
  centreline at every sample.

Run from anywhere:  python3 benches/numpy/make_expected.py
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import scipy

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

import yaml  # noqa: E402
from pipeline import MCF7_VARIANTS, MCF_VARIANTS, VARIANTS, Pipeline, cdm_bend, forward_wavelengths, in_plane_raw, spatial_bend, twisted_bend, variant_yaml  # noqa: E402

OUT = ROOT / "tests" / "fixtures" / "numpy"

# |cos(phi)| below this: the gain C_p/C_n is chosen by round-off (RM D2: a heated straight
# sensor reads phi near -90 deg); kappa' below this: the direction is undefined.
GAIN_AMBIGUOUS_COS = 1e-9
DIRECTION_UNDEFINED_KAPPA = 1e-14


def reference_frames(pipe):
    """The frames for the three-node reference sensor."""
    frames = [
        ("straight", pipe.lam0.copy()),
        ("heated +10 K", forward_wavelengths(pipe, 0.0, 0.0, 10.0)),
    ]
    for a in (-90.0, -45.0, 30.0, 90.0):
        frames.append((f"CDM bend {a:+.0f} deg", cdm_bend(pipe, a)))
    # S shape: the proximal node (AA3, s = 25 mm) bends one way, the distal (AA1) the other
    kr, pr = in_plane_raw(pipe, [-0.030, 0.0025, 0.035])
    frames.append(("S shape", forward_wavelengths(pipe, kr, pr)))
    # random-ish: out-of-plane directions and a different temperature at each node
    frames.append(
        (
            "random-ish bend",
            forward_wavelengths(
                pipe,
                [0.021, 0.034, 0.012],
                np.radians([12.0, -23.0, 161.0]),
                [3.5, -1.25, 6.0],
            ),
        )
    )
    return frames


def five_node_frames(pipe):
    """The same kinds of frame for the five-node layout."""
    frames = [
        ("straight", pipe.lam0.copy()),
        ("heated +10 K", forward_wavelengths(pipe, 0.0, 0.0, 10.0)),
    ]
    for a in (-90.0, -45.0, 30.0, 90.0):
        frames.append((f"CDM bend {a:+.0f} deg", cdm_bend(pipe, a)))
    s = pipe.s
    # k from -0.032 at the distal node to +0.038 at the proximal one, no node at zero
    kr, pr = in_plane_raw(pipe, 0.003 - 0.035 * np.cos(math.pi * (s - s[0]) / (s[-1] - s[0])))
    frames.append(("S shape", forward_wavelengths(pipe, kr, pr)))
    frames.append(
        (
            "random-ish bend",
            forward_wavelengths(
                pipe,
                [0.018, 0.031, 0.026, 0.009, 0.022],
                np.radians([8.0, -17.0, 24.0, 171.0, -4.0]),
                [2.0, -1.5, 4.25, 0.5, -3.0],
            ),
        )
    )
    return frames


def needle_frames(pipe):
    """Frames for the spatial, bonded needle (three cores, four nodes, 165 mm)."""
    frames = [
        ("straight", pipe.lam0.copy()),
        ("heated +15 K", forward_wavelengths(pipe, 0.0, 0.0, 15.0)),
    ]
    # constant curvature vectors (a circle of the needle) in several directions
    for kap, psi, dt in ((0.004, 0.0, 0.0), (0.003, 37.0, 12.0), (0.005, 90.0, -20.0), (0.0025, 180.0, 5.0), (0.0045, -120.0, 30.0)):
        v = (kap * math.cos(math.radians(psi)), kap * math.sin(math.radians(psi)))
        frames.append((f"bend {kap:g}/mm at {psi:+.0f} deg, {dt:+.0f} K", spatial_bend(pipe, v, dt)))
    # a tip-loaded cantilever: curvature growing linearly from the tip, one direction
    s = pipe.s
    kap = 0.0045 * s / pipe.length
    psi = math.radians(-65.0)
    frames.append(("cantilever, kappa ~ s, -65 deg", forward_wavelengths(pipe, kap, psi, 0.0)))
    # random bends: direction and temperature different at every node
    frames.append(
        (
            "random bend A",
            forward_wavelengths(pipe, [0.0012, 0.0041, 0.0027, 0.0009], np.radians([15.0, 140.0, -100.0, 60.0]), [3.0, -2.5, 7.0, 1.5]),
        )
    )
    frames.append(
        (
            "random bend B",
            forward_wavelengths(pipe, [0.0048, 0.0006, 0.0033, 0.0021], np.radians([-170.0, -35.0, 95.0, 175.0]), [-12.0, 4.0, -6.5, 9.0]),
        )
    )
    # an S shape in space: direction turning by 180 deg along the needle
    frames.append(("S shape in space", forward_wavelengths(pipe, 0.003, np.radians([10.0, 70.0, 130.0, 190.0]), 2.0)))
    return frames


def mcf_frames(pipe):
    """Frames for the spatial, bonded multicore catheters (10 nodes over 200 mm, 20 over
    400 mm): curvatures scaled by 200 mm / L so that the bend angles are alike."""
    nn = len(pipe.nodes)
    j = np.arange(nn)
    sc = 200.0 / pipe.length
    frames = [
        ("straight", pipe.lam0.copy()),
        ("heated +10 K", forward_wavelengths(pipe, 0.0, 0.0, 10.0)),
    ]
    # constant curvature vectors (circles) in several directions, with temperature
    for kap, psi, dt in ((0.004, 0.0, 0.0), (0.003, 37.0, 12.0), (0.006, 90.0, -20.0), (0.0025, 180.0, 5.0), (0.0045, -120.0, 30.0)):
        kap *= sc
        v = (kap * math.cos(math.radians(psi)), kap * math.sin(math.radians(psi)))
        frames.append((f"bend {kap:g}/mm at {psi:+.0f} deg, {dt:+.0f} K", spatial_bend(pipe, v, dt)))
    # random bends: curvature, direction and temperature different at every node
    # (deterministic formulas, not a random generator)
    frames.append(
        (
            "random bend A",
            forward_wavelengths(
                pipe,
                sc * (0.0035 + 0.0025 * np.sin(2.3 * j + 0.4)),
                np.radians(-150.0 + 47.0 * j),
                6.0 * np.cos(1.7 * j),
            ),
        )
    )
    frames.append(
        (
            "random bend B",
            forward_wavelengths(
                pipe,
                sc * (0.004 + 0.003 * np.cos(3.1 * j + 1.0)),
                np.radians(170.0 * np.sin(0.9 * j + 0.3)),
                -4.0 + 9.0 * np.sin(0.7 * j),
            ),
        )
    )
    # an S shape in space: direction turning by 180 deg from tip to base
    frames.append(("S shape in space", forward_wavelengths(pipe, sc * 0.004, np.radians(10.0 + 180.0 * j / (nn - 1)), 4.0)))
    # a helically wound fiber that twists: uniformly, and at a rate that grows toward the
    # tip (the helix chirps under each grating, which the reconstruction does not model:
    # both implementations must read it alike), the bend constant or turning
    if any(ch["helix"] is not None for n in pipe.nodes for ch in n["channels"]) and pipe.bonded and pipe.offset == 0.0:
        frames.append(("twisting 0.005 rad/mm, bend 0.004/mm at +20 deg", twisted_bend(pipe, (0.004 * sc * math.cos(0.35), 0.004 * sc * math.sin(0.35)), 0.005)))
        frames.append(("twisting -0.004 rad/mm, bend 0.001/mm at -60 deg, +7 K", twisted_bend(pipe, (0.001 * sc * math.cos(-1.047), 0.001 * sc * math.sin(-1.047)), -0.004, 0.0, 7.0)))
        turning = np.column_stack([sc * 0.0035 * np.cos(np.radians(-40.0 + 150.0 * j / (nn - 1))), sc * 0.0035 * np.sin(np.radians(-40.0 + 150.0 * j / (nn - 1)))])
        frames.append(("twist 0.002 + 2e-5 s' rad/mm, a turning bend, -3 K", twisted_bend(pipe, turning, 0.002, 2e-5, -3.0)))
    return frames


def expected_frame(pipe, index, name, lam):
    r = pipe.reconstruct(lam)
    nodes = []
    for j, (n, st) in enumerate(zip(pipe.nodes, r["nodes"])):
        cos_phi = math.cos(st["phi"])
        nodes.append(
            {
                "id": n["id"],
                "kappa_raw_per_mm": st["kappa_raw"],
                "phi_raw_rad": st["phi_raw"],
                "phi_raw_deg": math.degrees(st["phi_raw"]),
                "kappa_per_mm": st["kappa"],
                "phi_rad": st["phi"],
                "phi_deg": math.degrees(st["phi"]),
                "gain": st["gain"],
                "gain_ambiguous": bool(abs(cos_phi) < GAIN_AMBIGUOUS_COS),
                "direction_defined": bool(st["kappa_raw"] >= DIRECTION_UNDEFINED_KAPPA),
                "k_per_mm": st["k"],
                "out_of_plane_per_mm": st["out_of_plane"],
                "curvature_vector_per_mm": [st["k_vec"][0], st["k_vec"][1]],
                "s_cdm_mm": float(r["s_cm"][j]),
                "s_prime_mm": float(r["s_prime"][j]),
                "kappa_cm_per_mm": float(r["kappa_cm"][j]),
                "cdm_curvature_vector_per_mm": [float(v) for v in r["kappa_cm_vec"][j]],
                "temperature_term": st["temperature_term"],
                "twist_rate_rad_per_mm": st["twist_rate"],
                "twist_angle_rad": float(r["twist_angle"][j]) if "twist_angle" in r else 0.0,
            }
        )
    # every node stays on the flexible segment (the engine's slide-off rule is not modelled)
    assert np.all(r["s_prime"] >= 0.0), (name, r["s_prime"])
    out = {
        "frame": index,
        "name": name,
        "nodes": nodes,
        "tip_mm": [float(v) for v in r["tip"]],
        "tip_tangent": [float(v) for v in r["tip_tangent"]],
        "tip_angle_rad": r["tip_angle"],
        "tip_angle_deg": math.degrees(r["tip_angle"]),
    }
    if pipe.spatial:
        out["centerline_mm"] = [[float(x), float(y), float(z)] for x, y, z in zip(r["x"], r["y"], r["z"])]
    else:
        out["centerline_mm"] = [[float(x), float(y)] for x, y in zip(r["x"], r["y"])]
    return out


def write(sensor_rel, frames_fn, csv_name, json_name, variant=None, own_frames=False):
    """Reconstruct frames_fn's frames; write the CSV (unless a variant, which reuses its
    base sensor's frames, or a variant with `own_frames`, whose physics differs: its
    frames are synthesised with its own optics) and the expected JSON."""
    text = (ROOT / sensor_rel).read_text(encoding="utf-8")
    all_variants = {**VARIANTS, **MCF_VARIANTS, **MCF7_VARIANTS}
    if variant is not None:
        text = variant_yaml(text, **all_variants[variant])
    pipe = Pipeline(yaml.safe_load(text))
    frames = frames_fn(pipe)
    if variant is None or own_frames:
        with open(OUT / csv_name, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["frame", *pipe.columns])
            for i, (_, lam) in enumerate(frames):
                w.writerow([i, *[repr(float(v)) for v in lam]])
    else:
        # the variant's frames are its base sensor's, byte for byte
        with open(OUT / csv_name, encoding="utf-8") as f:
            rows = list(csv.reader(f))
        assert rows[0][1:] == pipe.columns
        for (_, lam), row in zip(frames, rows[1:], strict=True):
            assert [float(v) for v in row[1:]] == [float(v) for v in lam]
    # the batched path must agree with the per-frame path on the fixture frames
    closed = pipe._closed_form
    if closed:
        batch = pipe.reconstruct_batch(np.array([lam for _, lam in frames]))
    doc = {
        "generator": "benches/numpy/make_expected.py (independent NumPy/SciPy pipeline)",
        "sensor": sensor_rel,
        "variant": None if variant is None else {"name": variant, "changes": all_variants[variant]},
        "spatial": pipe.spatial,
        "frames_csv": csv_name,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "columns": pipe.columns,
        "samples": pipe.samples,
        "s_grid_mm": [float(v) for v in pipe.grid],
        "gain_ambiguous_cos_below": GAIN_AMBIGUOUS_COS,
        "direction_undefined_kappa_below": DIRECTION_UNDEFINED_KAPPA,
        "frames": [],
    }
    for i, (name, lam) in enumerate(frames):
        e = expected_frame(pipe, i, name, lam)
        if closed:
            c = np.array(e["centerline_mm"])
            dev = np.max(np.hypot(batch["x"][i] - c[:, 0], batch["y"][i] - c[:, 1]))
            assert dev < 1e-12, (name, dev)
        doc["frames"].append(e)
    with open(OUT / json_name, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    print(f"{sensor_rel}{'' if variant is None else ' [' + variant + ']'}: {len(frames)} frames -> {csv_name}, {json_name}")
    for e in doc["frames"]:
        amb = [n["id"] for n in e["nodes"] if n["gain_ambiguous"] or not n["direction_defined"]]
        print(
            f"  {e['frame']}: {e['name']:32s} tip ({', '.join(f'{v:+10.5f}' for v in e['tip_mm'])}) mm"
            f"  {e['tip_angle_deg']:+9.4f} deg" + (f"  round-off-ambiguous gain/direction at {amb}" if amb else "")
        )


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    write("sensors/reference-cdm.yaml", reference_frames, "frames.csv", "expected.json")
    write("sensors/two-fiber-five-node.yaml", five_node_frames, "frames-five-node.csv", "expected-five-node.json")
    write("sensors/needle-three-fiber.yaml", needle_frames, "frames-needle.csv", "expected-needle.json")
    # planar variants by text replacement: the reference sensor with every variant, the
    # five-node layout with the two other interpolations
    for v in VARIANTS:
        write("sensors/reference-cdm.yaml", reference_frames, "frames.csv", f"expected-{v}.json", variant=v)
    for v in ("natural", "linear-constant"):
        write("sensors/two-fiber-five-node.yaml", five_node_frames, "frames-five-node.csv", f"expected-five-node-{v}.json", variant=v)
    # multicore fibers: the 4-core catheter (reference core), its variants, the helical 7-core
    write("sensors/mcf-4core-catheter.yaml", mcf_frames, "frames-mcf4.csv", "expected-mcf4.json")
    write("sensors/mcf-4core-catheter.yaml", mcf_frames, "frames-mcf4.csv", "expected-mcf4-common-mode.json", variant="mcf4-common-mode")
    # the centre core's own K_T changes what it reads: frames synthesised with it
    write(
        "sensors/mcf-4core-catheter.yaml",
        mcf_frames,
        "frames-mcf4-core-optics.csv",
        "expected-mcf4-core-optics.json",
        variant="mcf4-core-optics",
        own_frames=True,
    )
    write("sensors/mcf-7core-helical.yaml", mcf_frames, "frames-mcf7-helical.csv", "expected-mcf7-helical.json")
    write("sensors/mcf-7core-helical.yaml", mcf_frames, "frames-mcf7-helical.csv", "expected-mcf7-twist-zero.json", variant="mcf7-twist-zero")


if __name__ == "__main__":
    main()
