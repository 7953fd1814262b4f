"""bragg.Interrogator / Sensor.stream (the live-acquisition Source as an iterator of
items) against bragg.serve (the simulator servers of bragg-acq), over loopback only,
each test bounded in frames and seconds."""

import re
import socket
import subprocess
import threading
import time

import numpy as np
import pytest

import bragg
from conftest import ROOT
from test_reconstruct import write_frames

REFERENCE = ROOT / "sensors" / "reference-cdm.yaml"  # has an `acquisition` section
NEEDLE = ROOT / "sensors" / "needle-three-fiber.yaml"  # has none


@pytest.fixture(scope="module")
def sensor():
    return bragg.load(REFERENCE)


@pytest.fixture(scope="module")
def frames(sensor):
    # Tip angles −36° … 36°: every peak inside its grating's window.
    return bragg.simulate(sensor, shape="constant", steps=11, noise_pm=2.0,
                          seed=5).wavelengths_nm[3:-3]


def fm(w):
    """The sm130 sends wavelengths as integer counts of 1e-6 nm (its default
    granularity): what the client can recover, derived from the frames directly."""
    return np.round(np.asarray(w) * 1e6) / 1e6


def items(source, limit=100):
    out = []
    for item in source:
        out.append(item)
        assert len(out) <= limit, "the source did not stop"
    return out


@pytest.mark.parametrize("protocol", ["sm130", "hyperion"])
def test_frames_arrive_in_order_and_reconstruct(sensor, frames, protocol):
    with bragg.serve(sensor, frames, protocol=protocol) as server:
        assert server.running and server.url.startswith(f"{protocol}://127.0.0.1:")
        assert all(host == "127.0.0.1" for host, _ in server.addresses)
        assert len(server.addresses) == (2 if protocol == "hyperion" else 1)
        with bragg.Interrogator(server.url, sensor, timeout_s=2.0, frames=len(frames)) as src:
            assert src.live and src.columns == sensor.columns and not src.closed
            got = items(src)
            assert src.closed  # the end closes the connection
    assert not server.running
    events = [i for i in got if i.kind == "event"]
    received = [i for i in got if i.kind == "frame"]
    assert events[0].event_kind == "connected" and "serial number" in events[0].event
    assert len(received) == len(frames)
    assert all(i.ok and i.error is None and i.ghost_peaks == 0 for i in received)
    assert [i.id for i in received] == list(range(len(frames)))
    assert [i.line for i in received] == list(range(1, len(frames) + 1))
    counters = [i.counter for i in received]
    assert counters == sorted(counters) and len(set(counters)) == len(counters)
    assert all(i.serial and i.timestamp_s is not None and i.time_s >= 0 for i in received)
    w = np.stack([i.wavelengths_nm for i in received])
    assert w.shape == frames.shape and w.dtype == np.float64
    np.testing.assert_allclose(w, fm(frames) if protocol == "sm130" else frames, rtol=0,
                               atol=1e-9)
    # The frames reconstruct as the served ones do, within the wire's resolution.
    a, b = sensor.reconstruct(w), sensor.reconstruct(frames)
    assert a.ok.all()
    np.testing.assert_allclose(a.tip_mm, b.tip_mm, atol=1e-3)


def test_sensor_stream_is_the_interrogator(sensor, frames):
    with bragg.serve(sensor, frames, protocol="sm130", looping=True) as server:
        with sensor.stream(server.url, frames=3) as src:
            got = [i for i in items(src) if i.kind == "frame"]
    assert len(got) == 3
    np.testing.assert_allclose(np.stack([i.wavelengths_nm for i in got]), fm(frames[:3]),
                               rtol=0, atol=1e-9)


def test_bad_frames_are_values_and_the_stream_goes_on(sensor, frames):
    with bragg.serve(sensor, frames, drop_every=3, ghost_every=2) as server:
        with bragg.Interrogator(server.url, sensor, frames=5) as src:
            got = [i for i in items(src) if i.kind != "event"]
    assert [i.kind for i in got] == ["frame", "frame", "rejected", "frame", "frame"]
    for i in got:
        if i.kind == "rejected":
            assert not i.ok and i.wavelengths_nm is None
            assert "channel 1" in i.error and "f1." in i.error, i.error
            assert i.line == 3 and "rejected" in repr(i)
        else:
            assert i.ok and i.error is None
    # A ghost peak (outside every window) in every second frame, counted, not fatal.
    assert [i.ghost_peaks for i in got if i.kind == "frame"] == [0, 1, 1, 0]


def test_a_stalled_interrogator_times_out_with_the_gil_released(sensor, frames):
    with bragg.serve(sensor, frames, stall_after=2) as server:
        src = bragg.Interrogator(server.url, sensor, timeout_s=0.4, duration_s=3.0)
        first = [next(src) for _ in range(3)]
        assert [i.kind for i in first] == ["event", "frame", "frame"]
        # While the source waits for the stalled server, another thread runs Python.
        ticks = []
        stop = threading.Event()

        def count():
            while not stop.is_set():
                ticks.append(1)
                time.sleep(0.001)

        t = threading.Thread(target=count)
        t.start()
        start = time.monotonic()
        timeout = next(src)
        waited = time.monotonic() - start
        stop.set()
        t.join()
        assert timeout.kind == "event" and timeout.event_kind == "timeout", timeout
        assert "no frame for 0.400 s" in timeout.event
        assert 0.3 < waited < 2.0
        assert len(ticks) > 5  # ~400 on a quiet machine with the GIL released; 0 if held
        src.close()
        assert src.closed and "closed" in repr(src)
        with pytest.raises(StopIteration):
            next(src)
        src.close()  # idempotent


def test_close_from_another_thread_ends_a_waiting_next(sensor, frames):
    """A loop blocked in next() on a stalled interrogator (a 20 s timeout) ends as soon as
    another thread closes the source: StopIteration within about 50 ms, not at the
    timeout."""
    with bragg.serve(sensor, frames, stall_after=2) as server:
        src = bragg.Interrogator(server.url, sensor, timeout_s=20.0, duration_s=30.0)
        got = []

        def consume():
            for item in src:
                got.append(item.kind)

        t = threading.Thread(target=consume)
        t.start()
        deadline = time.monotonic() + 5.0
        while got.count("frame") < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert got.count("frame") == 2, got
        time.sleep(0.2)  # the consumer now waits for the stalled server
        start = time.monotonic()
        src.close()
        t.join(timeout=5.0)
        assert not t.is_alive()
        assert time.monotonic() - start < 2.0
        assert src.closed and got == ["event", "frame", "frame"]


def test_no_interrogator_there_is_an_event_and_a_bounded_end(sensor):
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    with bragg.Interrogator(f"sm130://127.0.0.1:{port}", sensor, timeout_s=0.5,
                            duration_s=0.6) as src:
        got = items(src)
    assert time.monotonic() - start < 5.0
    assert got and all(i.kind == "event" for i in got)
    assert got[0].event_kind == "connect_failed" and "cannot connect" in got[0].event


def test_a_frames_file_is_a_source_too(sensor, frames, tmp_path):
    path = tmp_path / "frames.csv"
    write_frames(path, sensor.columns, frames[:3])
    with path.open("a") as f:
        f.write("3," + ",".join(["oops"] * len(sensor.columns)) + "\n")
    with bragg.Interrogator(str(path), sensor) as src:
        assert not src.live and src.name == str(path)
        got = items(src)
    assert [i.kind for i in got] == ["frame"] * 3 + ["rejected"]
    assert np.array_equal(np.stack([i.wavelengths_nm for i in got[:3]]), frames[:3])
    assert [i.id for i in got] == [0, 1, 2, 3] and got[3].line == 5
    assert "oops" in got[3].error and got[0].counter is None


def test_source_errors_say_what_to_fix(sensor, frames, tmp_path):
    with pytest.raises(ValueError, match="unknown scheme"):
        bragg.Interrogator("ftp://127.0.0.1", sensor)
    with pytest.raises(ValueError, match="not a port number"):
        bragg.Interrogator("sm130://127.0.0.1:99999", sensor)
    with pytest.raises(ValueError, match="no `acquisition` section"):
        bragg.Interrogator("sm130://127.0.0.1:1", bragg.load(NEEDLE))
    with pytest.raises(ValueError, match="timeout_s: 0 is not a positive number"):
        bragg.Interrogator("sm130://127.0.0.1:1", sensor, timeout_s=0.0)
    with pytest.raises(ValueError, match="duration_s"):
        bragg.Interrogator("sm130://127.0.0.1:1", sensor, duration_s=float("nan"))
    with pytest.raises(ValueError, match="standard input"):
        bragg.Interrogator("-", sensor)
    with pytest.raises(OSError, match="cannot read"):
        bragg.Interrogator(str(tmp_path / "missing.csv"), sensor)
    other = tmp_path / "other.csv"
    other.write_text("frame,a,b\n0,1,2\n")
    with pytest.raises(ValueError, match="unknown column `a`.*expected the grating columns f1.aa1"):
        bragg.Interrogator(str(other), sensor)
    with pytest.raises(OverflowError):
        bragg.Interrogator("sm130://127.0.0.1:1", sensor, frames=-1)


def test_serve_errors_say_what_to_fix(sensor, frames):
    with pytest.raises(ValueError, match="no `acquisition` section"):
        bragg.serve(bragg.load(NEEDLE), frames)
    with pytest.raises(ValueError, match="protocol: `x30`"):
        bragg.serve(sensor, frames, protocol="x30")
    with pytest.raises(ValueError, match="not an IP address"):
        bragg.serve(sensor, frames, host="localhost")
    with pytest.raises(ValueError, match="rate_hz: -1 is not a positive rate"):
        bragg.serve(sensor, frames, rate_hz=-1.0)
    with pytest.raises(ValueError, match="granularity"):
        bragg.serve(sensor, frames, granularity=0)
    with pytest.raises(ValueError, match="no frames to serve"):
        bragg.serve(sensor, frames[:0])
    with pytest.raises(ValueError, match="expected 6 columns"):
        bragg.serve(sensor, frames[:, :3])
    with bragg.serve(sensor, frames) as server:
        _, port = server.addresses[0]
        with pytest.raises(OSError, match="cannot listen"):
            bragg.serve(sensor, frames, port=port)
    server.stop()  # idempotent
    assert "stopped" in repr(server)


def test_a_dropped_connection_is_reopened(sensor, frames):
    with bragg.serve(sensor, frames, disconnect_after=2) as server:
        with bragg.Interrogator(server.url, sensor, frames=4, timeout_s=1.0) as src:
            got = items(src)
    kinds = [i.event_kind or i.kind for i in got]
    assert kinds == ["connected", "frame", "frame", "disconnected", "connected",
                     "counter_reset", "frame", "frame"], kinds
    assert "reconnected" in got[4].event and "connection lost" in got[3].event
    # Each connection starts again at the first row: the counter went back.
    assert [i.counter for i in got if i.kind == "frame"] == [0, 1, 0, 1]
    np.testing.assert_allclose(np.stack([i.wavelengths_nm for i in got[-2:]]),
                               fm(frames[:2]), rtol=0, atol=1e-9)


def test_frames_missed_by_a_slow_reader_are_counted(sensor, frames):
    # Rows released at 100 Hz, read every 50 ms: the counter skips, and says by how much.
    with bragg.serve(sensor, frames, rate_hz=100.0, looping=True) as server:
        with bragg.Interrogator(server.url, sensor, frames=3, timeout_s=1.0) as src:
            got = []
            for item in src:
                got.append(item)
                time.sleep(0.05)
                assert len(got) < 20
    received = [i for i in got if i.kind == "frame"]
    lost = [i for i in got if i.event_kind == "lost"]
    assert len(received) == 3 and lost
    for before, after in zip(received, received[1:]):
        gap = after.counter - before.counter - 1
        between = [i.lost_frames for i in lost
                   if got.index(before) < got.index(i) < got.index(after)]
        assert between == ([gap] if gap else []), (gap, between)
    assert all(i.lost_frames >= 1 and ("frames lost" in i.event or "frame lost" in i.event)
               for i in lost)


@pytest.mark.parametrize("protocol,mode", [("sm130", "streaming=1"), ("sm130", "mode=buffered"),
                                           ("hyperion", "")])
def test_the_command_lines_server_too(sensor, frames, protocol, mode, bragg_bin, tmp_path):
    """The package's client against `bragg serve` (a separate process), streaming and
    buffered sm130 included: the same frames as from the in-process simulator."""
    path = tmp_path / "frames.csv"
    write_frames(path, sensor.columns, frames)
    server = subprocess.Popen(
        [str(bragg_bin), "serve", protocol, str(REFERENCE), str(path), "--bind", "127.0.0.1:0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = server.stdout.readline()  # `listening on 127.0.0.1:PORT …`
        ports = re.findall(r"127\.0\.0\.1:(\d+)", line)
        assert line.startswith("listening on") and ports, line
        url = (f"hyperion://127.0.0.1:{ports[0]}?stream_port={ports[1]}"
               if protocol == "hyperion" else f"sm130://127.0.0.1:{ports[0]}?{mode}")
        with bragg.Interrogator(url, sensor, timeout_s=2.0, frames=len(frames)) as src:
            got = [i for i in items(src) if i.kind == "frame"]
    finally:
        server.kill()
        server.wait(timeout=10)
    w = np.stack([i.wavelengths_nm for i in got])
    np.testing.assert_allclose(w, fm(frames) if protocol == "sm130" else frames, rtol=0,
                               atol=1e-9)


def test_the_acquisition_section_is_the_channel_map_check_reports(sensor):
    """Each fiber's channel and its gratings' windows: the defaults are λ₀ ± λ₀·K_ε·ε_max
    (1.5 % strain, K_ε = 0.78) at the outer edges and the midpoints between a fiber's
    neighbouring reference wavelengths (README, "Peak windows and the strain limit")."""
    acq = sensor.acquisition
    assert acq == sensor.check()["acquisition"]
    assert [c["channel"] for c in acq] == [1, 2]
    f1 = acq[0]["windows"]
    assert [w["column"] for w in f1] == ["f1.aa1", "f1.aa2", "f1.aa3"]
    assert [w["reference_nm"] for w in f1] == [1535.0, 1545.0, 1555.0]
    half = lambda l0: l0 * 0.78 * 0.015
    assert f1[0]["low_nm"] == pytest.approx(1535.0 - half(1535.0), abs=1e-9)
    assert f1[0]["high_nm"] == pytest.approx(1540.0, abs=1e-9)
    assert f1[1]["low_nm"] == pytest.approx(1540.0, abs=1e-9)
    assert f1[2]["high_nm"] == pytest.approx(1555.0 + half(1555.0), abs=1e-9)
    assert not any(w["explicit"] for c in acq for w in c["windows"])
    plain = bragg.loads((ROOT / "sensors" / "reference-cdm.yaml").read_text()
                        .split("acquisition:")[0])
    assert plain.acquisition is None and not plain.has_acquisition
