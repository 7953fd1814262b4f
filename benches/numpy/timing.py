"""Time the NumPy pipeline on the reference sensor (351 output points).

- per frame: ``Pipeline.reconstruct`` on one frame at a time, median over the frames;
- batched: ``Pipeline.reconstruct_batch`` on many frames in one call, time per frame
  (median over repeats).

Usage: python3 benches/numpy/timing.py [--frames 400] [--batch 10000] [--repeats 5]

BLAS is limited to one thread (unless the environment says otherwise), like the
single-threaded Rust engine it is compared with.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np
import scipy

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from pipeline import Pipeline, forward_wavelengths  # noqa: E402

SENSOR = HERE.parents[1] / "sensors" / "reference-cdm.yaml"


def random_frames(pipe, count, seed=2024):
    """Bends within the calibration range, random directions and temperatures."""
    rng = np.random.default_rng(seed)
    out = np.empty((count, len(pipe.columns)))
    for i in range(count):
        kr = rng.uniform(0.0, 0.045, len(pipe.nodes))
        pr = rng.choice([0.0, math.pi], len(pipe.nodes)) + rng.normal(0.0, 0.05, len(pipe.nodes))
        dt = rng.uniform(-5.0, 5.0, len(pipe.nodes))
        out[i] = forward_wavelengths(pipe, kr, pr, dt)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=400, help="frames timed one at a time (>= 200)")
    ap.add_argument("--batch", type=int, default=10000, help="frames per batched call")
    ap.add_argument("--repeats", type=int, default=5, help="batched calls timed")
    args = ap.parse_args()

    pipe = Pipeline(SENSOR)
    assert pipe.samples == 351
    frames = random_frames(pipe, max(args.frames, args.batch))

    # warm-up
    for fr in frames[:20]:
        pipe.reconstruct(fr)
    pipe.reconstruct_batch(frames[:100])

    per = []
    for fr in frames[: args.frames]:
        t0 = time.perf_counter()
        pipe.reconstruct(fr)
        per.append(time.perf_counter() - t0)

    batch = frames[: args.batch]
    calls = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        pipe.reconstruct_batch(batch)
        calls.append(time.perf_counter() - t0)

    med = statistics.median(per)
    q1, q3 = np.percentile(per, [25, 75])
    bmed = statistics.median(calls)
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")
    print(
        f"cpus {os.cpu_count()}, BLAS threads {os.environ['OPENBLAS_NUM_THREADS']},"
        f" load average {os.getloadavg()[0]:.2f}"
    )
    print(f"sensor {pipe.name}, {len(pipe.nodes)} nodes, {pipe.samples} samples")
    print(
        f"per-frame reconstruct: median {med * 1e6:.1f} us over {len(per)} frames"
        f" (IQR {q1 * 1e6:.1f}-{q3 * 1e6:.1f} us)"
    )
    print(
        f"batched reconstruct_batch: {len(batch)} frames per call, median {bmed:.3f} s per call"
        f" over {len(calls)} calls = {bmed / len(batch) * 1e6:.2f} us per frame"
    )


if __name__ == "__main__":
    main()
