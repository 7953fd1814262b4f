#!/usr/bin/env python3
"""A short tour of the bragg package: load a sensor, simulate frames, reconstruct them,
measure the error, read frames live from a (simulated) interrogator, and plot the shapes
(when matplotlib is installed).

    python3 python/examples/tutorial.py [--out DIR]

The plot goes to DIR/tutorial.png (default: a new temporary directory); the script
prints where.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

import bragg

ROOT = Path(__file__).resolve().parents[2]


def main():
    parser = argparse.ArgumentParser(description="The bragg package in six steps.")
    parser.add_argument("--out", type=Path, default=None, help="directory for the plot")
    args = parser.parse_args()

    # 1. Load a description. An invalid one raises bragg.DescriptionError with every
    #    problem (e.diagnostics: path, line, column, message, hint).
    sensor = bragg.load(ROOT / "sensors" / "reference-cdm.yaml")
    print(sensor)
    print("columns:", sensor.columns)
    report = sensor.check()  # what `bragg check --format json` prints
    print("neutral axis (mm):", report["neutral_axis"])
    print("tip noise gain (mm per pm):", report["noise_gain"]["tip_mm_per_pm"])

    try:
        bragg.loads("name: broken\nsensor_length_mm: -1\n", name="broken.yaml")
    except bragg.DescriptionError as e:
        print(f"an invalid description: {len(e.diagnostics)} problems, the first:")
        print("  ", e.diagnostics[0])

    # 2. Simulate: seven S-curves through the forward model, 1 pm of interrogator noise.
    sim = bragg.simulate(sensor, shape="s-curve", steps=7, noise_pm=1.0, seed=1)
    print("frames:", sim.wavelengths_nm.shape, "nm")

    # 3. Reconstruct: (n_frames, n_columns) in, arrays out. A bad frame never raises.
    frames = sim.wavelengths_nm.copy()
    frames[3, 0] = np.nan  # an interrogator that lost a peak
    result = sensor.reconstruct(frames, uncertainty=1.0)
    print("ok:", result.ok.tolist())
    print("frame 3:", result.errors[3])
    print("tips (mm):\n", np.round(result.tip_mm, 3))
    print("tip spread at 1 pm (mm):", np.round(result.tip_std_mm, 4))

    # 4. Evaluate against the truth (the paper's shape and tip errors).
    errors = bragg.evaluate(sensor, sim)
    print("mean shape error (mm):", errors["overall"]["shape_mean_mm"])
    print("mean tip error (mm):", errors["overall"]["tip_mean_mm"])

    # 5. Live: frames from an interrogator, one item at a time. Here the interrogator
    #    is bragg.serve's simulator on loopback (in the lab: "sm130://10.0.0.5"); a frame
    #    that cannot be used, or a dropped connection, is an item, never an exception.
    #    (The two extreme S-curves move peaks out of the gratings' windows of the
    #    description's `acquisition` section; the middle five stay inside. The server
    #    drops a peak of every fourth frame.)
    live = sim.wavelengths_nm[1:-1]
    with bragg.serve(sensor, live, protocol="sm130", drop_every=4) as server:
        with bragg.Interrogator(server.url, sensor, timeout_s=2.0, frames=len(live)) as src:
            for item in src:
                if item.ok:
                    tip = sensor.reconstruct(item.wavelengths_nm[None, :]).tip_mm[0]
                    print(f"live frame {item.counter}: tip {np.round(tip, 3)} mm")
                elif item.kind == "rejected":
                    print(f"live frame rejected: {item.error}")
                else:
                    print(f"live: {item.event}")

    # 6. Plot, if matplotlib is there (Agg: no display needed).
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    out = args.out or Path(tempfile.mkdtemp(prefix="bragg-tutorial-"))
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 6))
    for i in range(len(sim)):
        truth = sim.centerline_mm[i]
        ax.plot(truth[:, 0], truth[:, 1], color="0.7", lw=3)
        if result.ok[i]:
            c = result.centerline_mm[i]
            ax.plot(c[:, 0], c[:, 1], lw=1)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    ax.set_title(f"{sensor.name}: truth (grey) and reconstruction")
    path = out / "tutorial.png"
    fig.savefig(path, dpi=100)
    print("plot:", path)


if __name__ == "__main__":
    main()
