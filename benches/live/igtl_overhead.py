"""What the OpenIGTLink output costs `bragg reconstruct` (issue 12, item 6).

1. Added latency at 1 kHz input: frames are written to stdin at 1000 per second while a
   client of `--igtl-listen` drains the messages; Bragg's own summary line gives the time
   from a frame's shape published to its messages written to the socket (p50, p99), at
   the default 30 Hz display rate and at 1000 Hz (every frame sent).
2. Throughput: the same frames piped as fast as possible, with and without an attached
   client, in alternation; the ratio of the best wall times (best of `ROUNDS`, which
   is what load on a shared machine leaves least touched).
3. The same for `bragg view SENSOR -`: the time until the page state says the source
   has ended, with a Server-Sent-Events client reading every event (as the page does)
   against a lone poll of `/state` every 20 ms.

Usage: python3 benches/live/igtl_overhead.py [path/to/bragg] (default target/release/bragg).
Standard library only; loopback only.
"""

import json
import os
import re
import signal
import urllib.request
import socket
import subprocess
import sys
import tempfile
import threading
import time

BRAGG = sys.argv[1] if len(sys.argv) > 1 else "target/release/bragg"
SENSOR = "sensors/reference-cdm.yaml"
ROUNDS = int(os.environ.get("ROUNDS", "7"))


def frames(steps):
    path = os.path.join(tempfile.mkdtemp(), "frames.csv")
    subprocess.run([BRAGG, "simulate", SENSOR, "--shape", "constant", "--steps", str(steps),
                    "--noise-pm", "1", "-o", path], check=True, stderr=subprocess.DEVNULL)
    with open(path) as f:
        lines = f.read().splitlines(keepends=True)
    return lines[0], lines[1:]


def drain(sock):
    while sock.recv(1 << 16):
        pass


def run(header, rows, igtl_args, pace_hz=None):
    args = [BRAGG, "reconstruct", SENSOR, "-"]
    if igtl_args is not None:
        args += ["--igtl-listen", "127.0.0.1:0"] + igtl_args
    p = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True, bufsize=1)
    client = None
    if igtl_args is not None:
        line = p.stderr.readline()
        addr = re.search(r"listening on (\S+):(\d+)", line)
        client = socket.create_connection((addr.group(1), int(addr.group(2))))
        threading.Thread(target=drain, args=(client,), daemon=True).start()
        while "connected" not in p.stderr.readline():
            pass
    start = time.perf_counter()
    p.stdin.write(header)
    if pace_hz is None:
        p.stdin.write("".join(rows))
    else:
        period = 1.0 / pace_hz
        t = time.perf_counter()
        for row in rows:
            p.stdin.write(row)
            p.stdin.flush()
            t += period
            delay = t - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
    p.stdin.close()
    err = p.stderr.read()
    p.wait()
    elapsed = time.perf_counter() - start
    if client:
        client.close()
    summary = [l for l in err.splitlines() if "shapes reconstructed" in l]
    return elapsed, (summary[0] if summary else "")


def sse(url, counter):
    try:
        with urllib.request.urlopen(url, timeout=60) as r:
            for line in r:
                if line.startswith(b"data: "):
                    counter[0] += 1
    except OSError:
        pass


def view_run(header, rows, attach):
    p = subprocess.Popen([BRAGG, "view", SENSOR, "-"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    # The stdin source reads its header before the page is served.
    p.stdin.write(header)
    p.stdin.flush()
    url = re.search(r"(http://\S+)", p.stdout.readline()).group(1).rstrip("/")
    events = [0]
    if attach:
        threading.Thread(target=sse, args=(url + "/events", events), daemon=True).start()
        time.sleep(0.2)
    start = time.perf_counter()
    p.stdin.write("".join(rows))
    p.stdin.close()
    while True:
        with urllib.request.urlopen(url + "/state", timeout=10) as r:
            state = json.load(r)
        if state["ended"]:
            break
        time.sleep(0.02)
    elapsed = time.perf_counter() - start
    p.send_signal(signal.SIGINT)
    try:
        p.wait(timeout=5)
    except subprocess.TimeoutExpired:
        p.kill()
    return elapsed, state["frames"], events[0]


def main():
    header, rows = frames(5000)
    print(f"machine: {os.uname().machine}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    for rate in ["30", "1000"]:
        _, summary = run(header, rows, ["--igtl-rate-hz", rate], pace_hz=1000)
        print(f"1 kHz input, --igtl-rate-hz {rate}: {summary}")
    header, rows = frames(10000)  # `simulate --steps` is at most 10 000: repeat them
    rows = rows * 10
    base, live = [], []
    for _ in range(ROUNDS):
        base.append(run(header, rows, None)[0])
        live.append(run(header, rows, [])[0])
    b, l = min(base), min(live)
    print(f"reconstruct, 100000 frames through stdin: without {b:.3f} s, with an IGTL "
          f"client {l:.3f} s (best of {ROUNDS}, alternating): {100 * (l / b - 1):+.1f} %")
    base, live = [], []
    for _ in range(ROUNDS):
        base.append(view_run(header, rows, False))
        live.append(view_run(header, rows, True))
    b, l = min(t for t, _, _ in base), min(t for t, _, _ in live)
    frames_seen = {f for _, f, _ in base + live}
    sent = max(e for _, _, e in live)
    print(f"view, 100000 frames through stdin (frames counted {sorted(frames_seen)}): "
          f"without {b:.3f} s, with a page reading the events ({sent} events) {l:.3f} s "
          f"(best of {ROUNDS}, alternating): {100 * (l / b - 1):+.1f} %")


if __name__ == "__main__":
    main()
