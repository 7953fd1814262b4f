"""An independent OpenIGTLink peer for Bragg's tests, built on pyigtl (PyPI, 0.3.4).

Modes:
  listen ADDR JSONL [--no-curvature]
      Connect to `bragg reconstruct --igtl-listen` twice: a pyigtl client (which receives
      TRANSFORM) and a raw socket (pyigtl cannot unpack POLYDATA). Print `connected`,
      read until Bragg closes, then check every message against pyigtl and JSONL.
  serve JSONL
      Run a pyigtl server for `bragg reconstruct --igtl`; print `port N`; after a line on
      stdin (Bragg has exited) check the TRANSFORM pyigtl received against JSONL.

Checks: headers through pyigtl's parser, CRCs with pyigtl's CRC-64, each POLYDATA body
byte for byte against pyigtl's packing of the same points and line cell (the points from
the JSON output cast to float32), the curvature attribute against the specification's
layout and a numpy Menger curvature, and the last TRANSFORM against the JSON tip.
Prints `ok ...` and exits 0, or raises.
"""

import json
import socket
import struct
import sys
import time

import numpy as np
import pyigtl
from pyigtl.messages import CRC64, MessageBase

HEADER = MessageBase.IGTL_HEADER_SIZE


def frames(path):
    good = []
    with open(path) as f:
        for line in f:
            record = json.loads(line)
            if "error" not in record:
                good.append(record)
    assert good, "no good frame in the JSON output"
    return good


def points_f32(record):
    pts = np.array([p if len(p) == 3 else [p[0], p[1], 0.0] for p in record["centerline_mm"]],
                   dtype=np.float64)
    return pts, pts.astype(np.float32)


def menger(pts):
    """Curvature of the circle through each point and its neighbours; ends copy theirs."""
    n = len(pts)
    k = np.zeros(n)
    if n < 3:
        return k
    a, b, c = pts[:-2], pts[1:-1], pts[2:]
    u, v = b - a, c - b
    cross = np.linalg.norm(np.cross(u, v), axis=1)
    den = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1) * np.linalg.norm(c - a, axis=1)
    k[1:-1] = np.where(den > 0, 2 * cross / np.where(den > 0, den, 1), 0)
    k[0], k[-1] = k[1], k[-2]
    return k


def pyigtl_body(points32):
    n = len(points32)
    lines = np.array([n] + list(range(n)), dtype=np.uint32)
    msg = pyigtl.PolyDataMessage(points=points32, lines=lines, device_name="x")
    return msg.pack()[HEADER:]


def read_messages(sock):
    data = b""
    while True:
        chunk = sock.recv(1 << 16)
        if not chunk:
            break
        data += chunk
    out = []
    at = 0
    while at < len(data):
        assert len(data) - at >= HEADER, "a cut header"
        fields = MessageBase.parse_header(data[at:at + HEADER])
        crc = struct.unpack(">Q", data[at + 50:at + 58])[0]
        assert fields["header_version"] == 1, fields
        body = data[at + HEADER:at + HEADER + fields["body_size"]]
        assert len(body) == fields["body_size"], "a cut body"
        assert CRC64(body) == crc, "CRC mismatch (pyigtl's CRC-64)"
        assert abs(fields["timestamp"] - time.time()) < 600, fields["timestamp"]
        out.append((fields, body))
        at += HEADER + fields["body_size"]
    return out


def check_polydata(body, record, curvature):
    pts64, pts32 = points_f32(record)
    expected = pyigtl_body(pts32)
    n = len(pts32)
    if not curvature:
        assert body == expected, "POLYDATA differs from pyigtl's packing"
        return
    # pyigtl packs no attributes: everything but NATTRIBUTES and the attribute section
    # must be its bytes exactly.
    assert body[:36] == expected[:36], "POLYDATA counts differ from pyigtl's"
    assert struct.unpack(">I", body[36:40])[0] == 1
    assert struct.unpack(">I", expected[36:40])[0] == 0
    assert body[40:len(expected)] == expected[40:], "points/lines differ from pyigtl's"
    rest = body[len(expected):]
    name = b"curvature_per_mm"
    names = name + b"\0"
    if len(names) % 2:
        names += b"\0"
    head = struct.pack(">BBI", 0x00, 1, n)  # point scalars, one component, n values
    assert rest[:6] == head, rest[:6]
    assert rest[6:6 + len(names)] == names, rest[6:6 + len(names)]
    values = np.frombuffer(rest[6 + len(names):], dtype=">f4")
    assert len(values) == n, (len(values), n)
    expected_k = menger(pts64)
    assert np.allclose(values, expected_k, rtol=1e-5, atol=1e-7), (values, expected_k)


def check_transform(matrix, record):
    tip = record["tip_mm"]
    tip = np.array(tip if len(tip) == 3 else [tip[0], tip[1], 0.0])
    m = np.asarray(matrix, dtype=np.float64)
    assert np.array_equal(m[:3, 3].astype(np.float32), tip.astype(np.float32)), (m, tip)
    r = m[:3, :3]
    assert np.allclose(r.T @ r, np.eye(3), atol=1e-5), r
    assert abs(np.linalg.det(r) - 1) < 1e-5, r
    theta = np.radians(record["tip_angle_deg"])
    if len(record["tip_mm"]) == 2:
        # Planar: the rotation by -theta about z.
        c, s = np.cos(theta), np.sin(theta)
        assert np.allclose(r, [[c, s, 0], [-s, c, 0], [0, 0, 1]], atol=1e-5), (r, theta)
    else:
        # Spatial: the tip tangent R e_y makes the tip angle with the base tangent +y,
        # and the whole frame is the record's rotation-minimising tip frame (float32).
        assert abs(r[1, 1] - np.cos(theta)) < 1e-5, (r, theta)
        expected = np.asarray(record["tip_rotation"], dtype=np.float64)
        assert np.array_equal(r.astype(np.float32), expected.astype(np.float32)), (r, expected)
    assert np.array_equal(m[3], [0, 0, 0, 1]), m


def listen(addr, jsonl, curvature):
    host, port = addr.rsplit(":", 1)
    client = pyigtl.OpenIGTLinkClient(host=host, port=int(port))
    deadline = time.time() + 20
    while not client.is_connected():
        assert time.time() < deadline, "pyigtl did not connect"
        time.sleep(0.01)
    raw = socket.create_connection((host, int(port)), timeout=30)
    print("connected", flush=True)
    messages = read_messages(raw)
    records = frames(jsonl)
    by_points = {points_f32(r)[1].tobytes(): r for r in records}
    polydata = [(f, b) for f, b in messages if f["message_type"] == "POLYDATA"]
    transforms = [(f, b) for f, b in messages if f["message_type"] == "TRANSFORM"]
    assert polydata and len(polydata) == len(transforms), (len(polydata), len(transforms))
    assert all(f["device_name"] == "BraggShape" for f, _ in polydata)
    assert all(f["device_name"] == "BraggTip" for f, _ in transforms)
    for fields, body in polydata:
        n = struct.unpack(">I", body[:4])[0]
        pts = np.frombuffer(body[40:40 + 12 * n], dtype=">f4").astype(np.float32)
        record = by_points.get(pts.reshape(-1, 3).tobytes())
        assert record is not None, "a POLYDATA whose points are no frame of the JSON output"
        check_polydata(body, record, curvature)
    last = records[-1]
    assert polydata[-1][1][40:40 + 12 * len(last["centerline_mm"])] == \
        points_f32(last)[1].astype(">f4").tobytes(), "the last shape sent is not the last frame"
    # The TRANSFORM through pyigtl's own receiver: the last one it got.
    time.sleep(0.5)
    received = client.wait_for_message("BraggTip", timeout=10)
    assert received is not None, "pyigtl received no TRANSFORM"
    check_transform(received.matrix, last)
    client.stop()
    print(f"ok {len(polydata)} POLYDATA and TRANSFORM pairs of {len(records)} frames", flush=True)


def serve(jsonl):
    server = pyigtl.OpenIGTLinkServer(port=0, local_server=True)
    print(f"port {server.server_address[1]}", flush=True)
    sys.stdin.readline()  # Bragg has exited
    time.sleep(0.3)
    received = server.wait_for_message("BraggTip", timeout=10)
    assert received is not None, "pyigtl's server received no TRANSFORM"
    records = frames(jsonl)
    check_transform(received.matrix, records[-1])
    server.stop()
    print("ok TRANSFORM received by pyigtl's server", flush=True)


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "listen":
        listen(sys.argv[2], sys.argv[3], "--no-curvature" not in sys.argv)
    elif mode == "serve":
        serve(sys.argv[2])
    else:
        raise SystemExit(f"unknown mode {mode}")
