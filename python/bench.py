#!/usr/bin/env python3
"""Time a batch reconstruction from Python against `bragg bench`.

The frames are the ones `bragg bench` times (`bragg.sweep`: the forward model's bends
sweeping the tip angle from −90° to +90° at ΔT = 0.5 K), made before the clock starts.
Each figure is the median of `--runs` passes over the batch, as `bragg bench` reports
its own. A pass is one `Sensor.reconstruct` call: frames in, every output array out
(tip, centreline, node values, diagnostics) — the conversions to NumPy arrays included,
which `bragg bench` (the engine alone, results discarded) does not pay —; again writing
into the arrays of an earlier result (`out=`: no fresh memory for the kernel to fault in
and zero); and with `centerline=False` (the tip, node values and diagnostics only).

    python3 python/bench.py [--sensor sensors/reference-cdm.yaml] [--frames 10000]
        [--runs 7] [--threads 1,2] [--rounds 1] [--bragg target/release/bragg]

On a shared machine the load changes from second to second: `--rounds R` alternates the
two, R times (`bragg bench`, then every Python configuration, then `bragg bench` again
…), and each ratio is taken within its round; the summary gives each configuration's
median ratio over the rounds. The load average is recorded with each round, and how many
cores the process got before and after it (two threads hashing against one: 2.0 means
two free cores), without which no two-thread figure means anything.

Each round also times more threads against one thread call by call (`speedup`: `--runs`
pairs alternating the two, each timed call after an untimed one of its own configuration,
the median of the pairs' time ratios), so that the speed-up is not spoilt by the machine
changing between two blocks of calls; and the summary gives
the fastest one-thread call over the fastest two-thread call of all rounds
(`fastest_vs_one_thread`: what the split achieves when the host lets both cores run, as
timeit reads repeated timings).

Prints one JSON object: per round the CLI's figure, per configuration the Python figure
and its ratios to the CLI, and the paired speed-ups; then the summaries.
"""

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

# This file sits next to the source folder bragg/ (no extension module in it): import the
# installed package, not that folder.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
import bragg  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def cli_bench(binary, sensor, frames, runs):
    out = subprocess.run(
        [str(binary), "bench", str(sensor), "--frames", str(frames), "--runs", str(runs),
         "--format", "json"],
        check=True, capture_output=True, text=True, cwd=ROOT,
    ).stdout
    return json.loads(out)


def python_bench(sensor, frames, runs, threads, centerline, reuse=False):
    sensor.reconstruct(frames[: min(len(frames), 1000)], threads=threads)  # warm up
    out = sensor.reconstruct(frames, threads=threads, centerline=centerline) if reuse else None
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        result = sensor.reconstruct(frames, threads=threads, centerline=centerline, out=out)
        times.append(time.perf_counter() - start)
        assert result.ok.all()
    median = statistics.median(times)
    return {
        "threads": threads,
        "centerline": centerline,
        "out": reuse,
        "frames_per_s": len(frames) / median,
        "us_per_frame": median / len(frames) * 1e6,
    }


def paired_speedup(sensor, frames, runs, threads, centerline, reuse=False):
    """One thread against `threads`, call by call: `runs` pairs alternating the two, and
    the median of each pair's time ratio (a slow second for the machine spoils one pair,
    not a whole block of calls), and each side's fastest call (what the code does when
    the machine lets it: timeit's reading of repeated timings)."""
    out = sensor.reconstruct(frames, threads=1, centerline=centerline) if reuse else None
    ratios = []
    fastest = [float("inf"), float("inf")]
    for _ in range(runs):
        times = []
        for t in (1, threads):
            # Each timed call follows an untimed one of the same configuration: the steady
            # state of a loop over batches. On a virtual machine a core that has idled for
            # the other configuration's call comes back slowly (measured here: a two-thread
            # batch 13.9 ms after the second core idled, 10.7 ms after it worked).
            sensor.reconstruct(frames, threads=t, centerline=centerline, out=out)
            start = time.perf_counter()
            result = sensor.reconstruct(frames, threads=t, centerline=centerline, out=out)
            times.append(time.perf_counter() - start)
            assert result.ok.all()
        ratios.append(times[0] / times[1])
        fastest = [min(f, t) for f, t in zip(fastest, times)]
    return statistics.median(ratios), fastest


def parallelism(threads=2, size=32 << 20):
    """How many cores this process gets right now: `threads` threads hashing (hashlib
    releases the GIL) against one, as a speedup (2.0: two free cores). A control for the
    thread figures on a shared machine."""
    data = b"\0" * size

    def one():
        hashlib.sha256(data).digest()

    start = time.perf_counter()
    one()
    single = time.perf_counter() - start
    pool = [threading.Thread(target=one) for _ in range(threads)]
    start = time.perf_counter()
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    return threads * single / (time.perf_counter() - start)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sensor", default=str(ROOT / "sensors" / "reference-cdm.yaml"))
    p.add_argument("--frames", type=int, default=10_000)
    p.add_argument("--runs", type=int, default=7)
    p.add_argument("--threads", default="1,2")
    p.add_argument("--rounds", type=int, default=1)
    p.add_argument("--bragg", default=os.environ.get("BRAGG_BIN", str(ROOT / "target" / "release" / "bragg")))
    args = p.parse_args(argv)

    sensor = bragg.load(args.sensor)
    frames = bragg.sweep(sensor, args.frames)
    threads = [int(t) for t in args.threads.split(",")]
    report = {
        "sensor": sensor.name,
        "frames": args.frames,
        "samples": sensor.samples,
        "runs": args.runs,
        "cpus": os.cpu_count(),
        "rounds": [],
    }
    for _ in range(args.rounds):
        load_before = os.getloadavg()[0]
        cli = cli_bench(args.bragg, args.sensor, args.frames, args.runs)
        round_ = {
            "load_average_1min": load_before,
            "parallelism_before": parallelism(),
            "cli": {k: cli[k] for k in ("frames_per_s", "us_per_frame", "simd")},
            "python": [],
        }
        for centerline, reuse in ((True, False), (True, True), (False, False)):
            for t in threads:
                r = python_bench(sensor, frames, args.runs, t, centerline, reuse)
                r["time_vs_cli"] = r["us_per_frame"] / cli["us_per_frame"]
                r["speedup_vs_cli"] = r["frames_per_s"] / cli["frames_per_s"]
                round_["python"].append(r)
        round_["speedup"] = []
        for centerline, reuse in ((True, False), (True, True), (False, False)):
            for t in threads:
                if t > 1:
                    ratio, fastest = paired_speedup(sensor, frames, args.runs, t, centerline, reuse)
                    round_["speedup"].append({
                        "threads": t,
                        "centerline": centerline,
                        "out": reuse,
                        "vs_one_thread": ratio,
                        "fastest_s": {"1": fastest[0], str(t): fastest[1]},
                    })
        round_["parallelism_after"] = parallelism()
        report["rounds"].append(round_)
    summary = []
    for i, first in enumerate(report["rounds"][0]["python"]):
        ratios = [r["python"][i]["time_vs_cli"] for r in report["rounds"]]
        summary.append({
            "threads": first["threads"],
            "centerline": first["centerline"],
            "out": first["out"],
            "median_time_vs_cli": statistics.median(ratios),
            "median_speedup_vs_cli": statistics.median(1 / x for x in ratios),
            "best_time_vs_cli": min(ratios),
        })
    report["summary"] = summary
    report["speedup_summary"] = [
        {
            "threads": first["threads"],
            "centerline": first["centerline"],
            "out": first["out"],
            "median_vs_one_thread": statistics.median(
                r["speedup"][i]["vs_one_thread"] for r in report["rounds"]
            ),
            "range": [
                min(r["speedup"][i]["vs_one_thread"] for r in report["rounds"]),
                max(r["speedup"][i]["vs_one_thread"] for r in report["rounds"]),
            ],
            # The fastest one-thread call over the fastest many-thread call, every round.
            "fastest_vs_one_thread": min(
                r["speedup"][i]["fastest_s"]["1"] for r in report["rounds"]
            ) / min(
                r["speedup"][i]["fastest_s"][str(first["threads"])] for r in report["rounds"]
            ),
        }
        for i, first in enumerate(report["rounds"][0]["speedup"])
    ]
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
