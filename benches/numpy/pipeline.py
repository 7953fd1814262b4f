"""An independent NumPy/SciPy implementation of Bragg's reference reconstruction.

Written only from docs/reference-model.md ("The per-frame pipeline", steps 1-13, and
deviations D1-D3) and the sensor description files, without reference to the Rust
engine, so that the two implementations can be checked against each other to round-off.

Supported description features (what reference-cdm.yaml, reference-cdm-design.yaml and
two-fiber-five-node.yaml use):

- optics: photo_elastic strain response, temperature_compensation common_mode | none;
- cross_section: circles (solid | hole | core); the neutral axis is the modulus-weighted
  centroid, a hole subtracting its host's modulus;
- lever arms: polar (calibrated form: lx = r sin a, lz = z_c + r cos a) and
  cross_section (core centre minus the modulus-weighted centroid);
- friction: per_sign | none; twist offsets;
- manipulator: planar, mount tip_fixed_sliding;
- reconstruction: not_a_knot interpolation, extend extrapolation, any sample count.

Entry points:

- ``Pipeline(path_or_dict)`` compiles a sensor;
- ``Pipeline.reconstruct(frame)`` reconstructs one frame of wavelengths (nm), ordered
  as ``Pipeline.columns`` (grouped by node, fibers within a node in declaration order),
  with SciPy's CubicSpline and per-interval Gauss-Legendre quadrature;
- ``Pipeline.reconstruct_batch(frames)`` reconstructs an (F, channels) array at once with
  array operations across frames: a closed form for three nodes (both splines are then
  parabolas); for other node counts it falls back to the per-frame path.

Run ``python3 benches/numpy/pipeline.py`` for the self-checks (closed form against
CubicSpline, quadrature against scipy.integrate.quad and against the closed form for
constant curvature).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import yaml
from scipy.interpolate import CubicSpline

# Gauss-Legendre nodes on [0, 1] for the per-frame path (8 points per sub-interval) and
# for the batched path (4 points per 0.1 mm interval: exact for degree 7; the integrand
# sin(theta(s)) with |theta'| < 0.1 /mm changes so little over 0.1 mm that the error bound
# is ~1e-25 mm per interval).
_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)
_GL8_X = 0.5 * (_GL8_X + 1.0)
_GL8_W = 0.5 * _GL8_W
_GL4_X, _GL4_W = np.polynomial.legendre.leggauss(4)
_GL4_X = 0.5 * (_GL4_X + 1.0)
_GL4_W = 0.5 * _GL4_W


class FrameRejected(ValueError):
    """A frame the reference model refuses (step 10: 1 + d*k_j <= 0)."""


def wrap_pi(phi):
    """Wrap an angle into (-pi, pi] (step 5)."""
    w = phi - 2.0 * np.pi * np.ceil((phi - np.pi) / (2.0 * np.pi))
    return w


def modulus_weighted_centroid(elements):
    """(x_c, z_c) of the circles: sum(E A c) / sum(E A); a hole carries -E of its host."""

    by_id = {e["id"]: e for e in elements}

    def modulus(e):
        if e["kind"] in ("solid", "core"):
            return float(e["youngs_modulus_gpa"])
        if e["kind"] == "hole":
            return -modulus(by_id[e["host"]])
        raise NotImplementedError(f"cross-section element kind {e['kind']!r}")

    ea = 0.0
    eax = 0.0
    eaz = 0.0
    for e in elements:
        r = 0.5 * float(e["diameter_mm"])
        w = modulus(e) * math.pi * r * r
        ea += w
        eax += w * float(e["center"]["x_mm"])
        eaz += w * float(e["center"]["z_mm"])
    return eax / ea, eaz / ea


def _parabola_integral_weights(nodes, upper):
    """W[i, j] = integral from 0 to upper[i] of the Lagrange basis polynomial l_j.

    For a parabola p through (nodes[j], y[j]), integral_0^upper[i] p = (W @ y)[i].
    """
    nodes = np.asarray(nodes, dtype=float)
    w = np.empty((len(upper), 3))
    for j in range(3):
        a, b = [nodes[m] for m in range(3) if m != j]
        den = (nodes[j] - a) * (nodes[j] - b)
        t = np.asarray(upper, dtype=float)
        # integral_0^t (s - a)(s - b) ds
        w[:, j] = (t**3 / 3.0 - (a + b) * t**2 / 2.0 + a * b * t) / den
    return w


class Pipeline:
    """A compiled sensor: everything that does not depend on the frame."""

    def __init__(self, sensor):
        if not isinstance(sensor, dict):
            with open(sensor, encoding="utf-8") as f:
                sensor = yaml.safe_load(f)
        self.sensor = sensor
        self.name = sensor["name"]

        optics = sensor["optics"]
        response = optics["strain_response"]
        if response["kind"] != "photo_elastic":
            raise NotImplementedError(f"strain response {response['kind']!r}")
        self.k_eps = 1.0 - float(response["photo_elastic_coefficient"])
        self.k_t = float(optics["temperature_coefficient_per_k"])
        comp = optics.get("temperature_compensation", "none")
        if comp not in ("common_mode", "none"):
            raise NotImplementedError(f"temperature compensation {comp!r}")
        self.common_mode = comp == "common_mode"

        elements = sensor["cross_section"]["elements"]
        self.centroid = modulus_weighted_centroid(elements)
        by_id = {e["id"]: e for e in elements}

        man = sensor["manipulator"]
        if man["kind"] != "planar":
            raise NotImplementedError(f"manipulator {man['kind']!r}")
        if man["mount"] != "tip_fixed_sliding":
            raise NotImplementedError(f"mount {man['mount']!r}")
        self.length = float(man["flexible_length_mm"])
        self.offset = float(man["channel_offset_mm"])

        rec = sensor.get("reconstruction", {}) or {}
        if rec.get("interpolation", "not_a_knot") != "not_a_knot":
            raise NotImplementedError(f"interpolation {rec['interpolation']!r}")
        if rec.get("extrapolation", "extend") != "extend":
            raise NotImplementedError(f"extrapolation {rec['extrapolation']!r}")
        self.samples = int(rec.get("samples", 351))

        fibers = sensor["fibers"]
        self.nodes = []
        self.columns = []
        lam0 = []
        for node in sensor["nodes"]:
            nid = node["id"]
            # the cores read at this node: fibers in declaration order
            channels = []
            for fib in fibers:
                for g in fib["gratings"]:
                    if g["node"] == nid:
                        channels.append((fib["id"], fib["core"], float(g["reference_wavelength_nm"])))
            arms = node["lever_arms"]
            lever = []
            if arms["kind"] == "cross_section":
                xc, zc = self.centroid
                for _, core, _ in channels:
                    c = by_id[core]["center"]
                    lever.append((float(c["x_mm"]) - xc, float(c["z_mm"]) - zc))
            elif arms["kind"] == "polar":
                zc = self.centroid[1]
                polar = {c["fiber"]: c for c in arms["cores"]}
                for fid, _, _ in channels:
                    c = polar[fid]
                    r = float(c["radius_mm"])
                    a = math.radians(float(c["angle_deg"]))
                    lever.append((r * math.sin(a), zc + r * math.cos(a)))
            else:
                raise NotImplementedError(f"lever arms {arms['kind']!r}")
            rows = []
            for lx, lz in lever:
                row = [-self.k_eps * lz, self.k_eps * lx]
                if self.common_mode:
                    row.append(1.0)
                rows.append(row)
            a_mat = np.array(rows, dtype=float)
            fr = node["compensation"]["friction"]
            if fr["kind"] == "per_sign":
                c_p, c_n = float(fr["positive"]), float(fr["negative"])
            elif fr["kind"] == "none":
                c_p = c_n = 1.0
            else:
                raise NotImplementedError(f"friction {fr['kind']!r}")
            self.nodes.append(
                {
                    "id": nid,
                    "s": float(node["arc_position_mm"]),
                    "lever": lever,
                    "A": a_mat,
                    "pinv": np.linalg.pinv(a_mat),
                    "c_p": c_p,
                    "c_n": c_n,
                    "twist": math.radians(float(node["compensation"].get("twist_offset_deg", 0.0))),
                    "cols": list(range(len(self.columns), len(self.columns) + len(channels))),
                }
            )
            for fid, _, l0 in channels:
                self.columns.append(f"{fid}.{nid}")
                lam0.append(l0)
        self.lam0 = np.array(lam0)
        self.s = np.array([n["s"] for n in self.nodes])
        self.grid = self.length * np.arange(self.samples) / (self.samples - 1)

        # batched closed form (three nodes): integral weights of the sensor parabola
        if len(self.nodes) == 3:
            self._w_sensor = _parabola_integral_weights(self.s, self.s)

    # ----------------------------------------------------------------- steps 1-7
    def node_states(self, frame):
        """Steps 1-7 for one frame: per node kappa', phi', phi, gain, kappa, k."""
        lam = np.asarray(frame, dtype=float)
        ratio = (lam - self.lam0) / self.lam0  # step 1
        out = []
        for n in self.nodes:
            b = n["pinv"] @ ratio[n["cols"]]  # steps 2-3
            kappa_raw = math.hypot(b[0], b[1])  # step 4
            phi_raw = math.atan2(b[0], b[1])
            phi = float(wrap_pi(phi_raw - n["twist"]))  # step 5
            gain = n["c_p"] if math.cos(phi) >= 0.0 else n["c_n"]  # step 6
            kappa = gain * kappa_raw
            k = kappa * math.cos(phi)  # step 7 (D2)
            out.append(
                {
                    "B": b,
                    "kappa_raw": kappa_raw,
                    "phi_raw": phi_raw,
                    "phi": phi,
                    "gain": gain,
                    "kappa": kappa,
                    "k": k,
                    "out_of_plane": kappa * math.sin(phi),
                }
            )
        return out

    # -------------------------------------------------------------- per frame
    @staticmethod
    def _spline(x, y):
        """Not-a-knot spline (MATLAB `spline`), extended; one node gives a constant."""
        if len(x) == 1:
            from scipy.interpolate import PPoly

            c = np.array([[y[0]]])
            return PPoly(c, np.array([x[0] - 1.0, x[0] + 1.0]), extrapolate=True)
        return CubicSpline(x, y, bc_type="not-a-knot", extrapolate=True)

    def reconstruct(self, frame):
        """Steps 1-13 for one frame of wavelengths (nm)."""
        states = self.node_states(frame)
        k = np.array([st["k"] for st in states])
        d = self.offset
        # step 8: sensor profile
        k_ss = self._spline(self.s, k)
        # step 9 (D3): s_cm,j = int_0^{s_j} (1 + d k_ss) ds, exactly
        s_cm = np.array([sj + d * float(k_ss.integrate(0.0, sj, extrapolate=True)) for sj in self.s])
        s_prime = self.length - s_cm
        # step 10
        den = 1.0 + d * k
        if np.any(den <= 0.0):
            bad = [self.nodes[j]["id"] for j in np.flatnonzero(den <= 0.0)]
            raise FrameRejected(f"1 + d*k <= 0 at {bad}: the channel would fold")
        kappa_cm = k / den
        # step 11: CDM profile through (s'_j, kappa_cm_j) sorted by s'
        order = np.argsort(s_prime, kind="stable")
        prof = self._spline(s_prime[order], kappa_cm[order])
        anti = prof.antiderivative(1)
        theta0 = float(anti(0.0))

        def theta(s):
            return anti(s) - theta0

        # step 12: x = int sin(theta), y = int cos(theta); Gauss-Legendre per 0.1 mm
        # interval, each split at the spline breakpoints that fall inside it.
        grid = self.grid
        knots = np.asarray(prof.x)
        inner = knots[(knots > grid[0]) & (knots < grid[-1])]
        edges = np.union1d(grid, inner)
        h = np.diff(edges)
        pts = edges[:-1, None] + h[:, None] * _GL8_X[None, :]
        th = theta(pts.ravel()).reshape(pts.shape)
        dx = h * (np.sin(th) @ _GL8_W)
        dy = h * (np.cos(th) @ _GL8_W)
        cx = np.concatenate(([0.0], np.cumsum(dx)))
        cy = np.concatenate(([0.0], np.cumsum(dy)))
        idx = np.searchsorted(edges, grid)
        x = cx[idx]
        y = cy[idx]
        # step 13
        tip_angle = float(theta(self.length))
        return {
            "nodes": states,
            "k": k,
            "s_cm": s_cm,
            "s_prime": s_prime,
            "kappa_cm": kappa_cm,
            "s_grid": grid,
            "theta": theta(grid),
            "x": x,
            "y": y,
            "tip": (float(x[-1]), float(y[-1])),
            "tip_angle": tip_angle,
            "theta_fn": theta,
        }

    # ------------------------------------------------------------------ batched
    def reconstruct_batch(self, frames):
        """Steps 1-13 for an (F, channels) array of wavelengths, vectorised across frames.

        Returns a dict of arrays: kappa, phi, k, s_prime, kappa_cm (F, nodes); x, y, theta
        (F, samples); tip_x, tip_y, tip_angle (F,); rejected (F,) bool (rejected frames
        carry NaN). Three nodes only use the closed form; others loop over frames.
        """
        frames = np.atleast_2d(np.asarray(frames, dtype=float))
        if len(self.nodes) != 3:
            return self._batch_by_loop(frames)
        nf = frames.shape[0]
        ratio = (frames - self.lam0) / self.lam0
        d = self.offset
        kappa = np.empty((nf, 3))
        phi = np.empty((nf, 3))
        k = np.empty((nf, 3))
        for j, n in enumerate(self.nodes):
            b = ratio[:, n["cols"]] @ n["pinv"].T
            kr = np.hypot(b[:, 0], b[:, 1])
            ph = wrap_pi(np.arctan2(b[:, 0], b[:, 1]) - n["twist"])
            g = np.where(np.cos(ph) >= 0.0, n["c_p"], n["c_n"])
            kappa[:, j] = g * kr
            phi[:, j] = ph
            k[:, j] = kappa[:, j] * np.cos(ph)
        # steps 8-9: the sensor profile is the parabola through (s_j, k_j)
        s_cm = self.s[None, :] + d * (k @ self._w_sensor.T)
        s_prime = self.length - s_cm
        den = 1.0 + d * k
        rejected = np.any(den <= 0.0, axis=1)
        kappa_cm = k / np.where(den > 0.0, den, np.nan)
        # step 11: parabola through (s'_j, kappa_cm_j) in Newton form, re-expanded about
        # the middle node: p(s) = y1 + c1 u + c2 u^2, u = s - x1.
        order = np.argsort(s_prime, axis=1, kind="stable")
        xs = np.take_along_axis(s_prime, order, axis=1)
        ys = np.take_along_axis(kappa_cm, order, axis=1)
        x0, x1, x2 = xs[:, 0], xs[:, 1], xs[:, 2]
        y0, y1, y2 = ys[:, 0], ys[:, 1], ys[:, 2]
        f01 = (y1 - y0) / (x1 - x0)
        f12 = (y2 - y1) / (x2 - x1)
        c2 = (f12 - f01) / (x2 - x0)
        c1 = f01 + c2 * (x1 - x0)
        c0 = y1

        def antider(u):
            # integral of p from the middle node: Q(u) = c0 u + c1 u^2/2 + c2 u^3/3
            return ((c2[:, None] / 3.0 * u + c1[:, None] / 2.0) * u + c0[:, None]) * u

        q0 = antider(-x1[:, None])

        def theta(s):  # s: (S,) -> (F, S)
            return antider(s[None, :] - x1[:, None]) - q0

        grid = self.grid
        h = np.diff(grid)
        pts = (grid[:-1, None] + h[:, None] * _GL4_X[None, :]).ravel()
        x = np.zeros((nf, len(grid)))
        y = np.zeros((nf, len(grid)))
        chunk = 64
        for a in range(0, nf, chunk):
            sl = slice(a, min(nf, a + chunk))
            u = pts[None, :] - x1[sl, None]
            th = (
                ((c2[sl, None] / 3.0 * u + c1[sl, None] / 2.0) * u + c0[sl, None]) * u - q0[sl]
            ).reshape(-1, len(h), 4)
            np.cumsum(h * (np.sin(th) @ _GL4_W), axis=1, out=x[sl, 1:])
            np.cumsum(h * (np.cos(th) @ _GL4_W), axis=1, out=y[sl, 1:])
        th_grid = theta(grid)
        x[rejected] = np.nan
        y[rejected] = np.nan
        return {
            "kappa": kappa,
            "phi": phi,
            "k": k,
            "s_prime": s_prime,
            "kappa_cm": kappa_cm,
            "theta": th_grid,
            "x": x,
            "y": y,
            "tip_x": x[:, -1],
            "tip_y": y[:, -1],
            "tip_angle": th_grid[:, -1],
            "rejected": rejected,
        }

    def _batch_by_loop(self, frames):
        nf, nn, ns = frames.shape[0], len(self.nodes), self.samples
        out = {key: np.full((nf, nn), np.nan) for key in ("kappa", "phi", "k", "s_prime", "kappa_cm")}
        out.update({key: np.full((nf, ns), np.nan) for key in ("theta", "x", "y")})
        out["rejected"] = np.zeros(nf, dtype=bool)
        for i, fr in enumerate(frames):
            try:
                r = self.reconstruct(fr)
            except FrameRejected:
                out["rejected"][i] = True
                continue
            out["kappa"][i] = [st["kappa"] for st in r["nodes"]]
            out["phi"][i] = [st["phi"] for st in r["nodes"]]
            out["k"][i] = r["k"]
            out["s_prime"][i] = r["s_prime"]
            out["kappa_cm"][i] = r["kappa_cm"]
            out["theta"][i] = r["theta"]
            out["x"][i] = r["x"]
            out["y"][i] = r["y"]
        out["tip_x"] = out["x"][:, -1]
        out["tip_y"] = out["y"][:, -1]
        out["tip_angle"] = out["theta"][:, -1]
        return out


# ---------------------------------------------------------------------- forward model
def forward_wavelengths(pipe, kappa_raw, phi_raw, delta_t=0.0):
    """Wavelengths (nm) from the strain law, per node raw curvature and direction.

    d(lambda)/lambda0 = K_eps * kappa' * (lx cos phi' - lz sin phi') + K_T * dT per core.
    kappa_raw, phi_raw, delta_t: scalars or one value per node.
    """
    nn = len(pipe.nodes)
    kappa_raw = np.broadcast_to(np.asarray(kappa_raw, dtype=float), (nn,))
    phi_raw = np.broadcast_to(np.asarray(phi_raw, dtype=float), (nn,))
    delta_t = np.broadcast_to(np.asarray(delta_t, dtype=float), (nn,))
    lam = np.empty(len(pipe.columns))
    for j, n in enumerate(pipe.nodes):
        for col, (lx, lz) in zip(n["cols"], n["lever"]):
            strain = pipe.k_eps * kappa_raw[j] * (lx * math.cos(phi_raw[j]) - lz * math.sin(phi_raw[j]))
            lam[col] = pipe.lam0[col] * (1.0 + strain + pipe.k_t * delta_t[j])
    return lam


def in_plane_raw(pipe, k):
    """Raw (kappa', phi') per node that read as the signed sensor curvature k_j."""
    kr, pr = [], []
    for kj, n in zip(np.broadcast_to(np.asarray(k, dtype=float), (len(pipe.nodes),)), pipe.nodes):
        if kj >= 0.0:
            kr.append(kj / n["c_p"])
            pr.append(0.0 + n["twist"])
        else:
            kr.append(-kj / n["c_n"])
            pr.append(math.pi + n["twist"])
    return np.array(kr), np.array(pr)


def cdm_bend(pipe, tip_angle_deg, delta_t=0.0):
    """A constant-curvature CDM bend: kappa_cm = angle / L, k = kappa_cm / (1 - d kappa_cm)."""
    kcm = math.radians(tip_angle_deg) / pipe.length
    k = kcm / (1.0 - pipe.offset * kcm)
    kr, pr = in_plane_raw(pipe, np.full(len(pipe.nodes), k))
    return forward_wavelengths(pipe, kr, pr, delta_t)


# ------------------------------------------------------------------------ self-checks
def self_check(sensor_paths, verbose=True):
    """Closed form vs CubicSpline, quadrature vs quad and vs the constant-curvature arc."""
    from scipy.integrate import quad

    rng = np.random.default_rng(12345)
    worst = {}

    def note(key, val):
        worst[key] = max(worst.get(key, 0.0), float(val))

    for path in sensor_paths:
        pipe = Pipeline(path)
        frames = [cdm_bend(pipe, a) for a in (-90.0, -45.0, 0.0, 30.0, 90.0)]
        for _ in range(40):
            kr = rng.uniform(0.0, 0.04, len(pipe.nodes))
            pr = rng.uniform(-math.pi, math.pi, len(pipe.nodes))
            dt = rng.uniform(-10.0, 10.0, len(pipe.nodes))
            frames.append(forward_wavelengths(pipe, kr, pr, dt))
        frames = np.array(frames)
        batch = pipe.reconstruct_batch(frames)
        for i, fr in enumerate(frames):
            r = pipe.reconstruct(fr)
            note("batch vs per-frame: node k", np.max(np.abs(batch["k"][i] - r["k"])))
            note("batch vs per-frame: s'", np.max(np.abs(batch["s_prime"][i] - r["s_prime"])))
            note("batch vs per-frame: kappa_cm", np.max(np.abs(batch["kappa_cm"][i] - r["kappa_cm"])))
            note("batch vs per-frame: theta (rad)", np.max(np.abs(batch["theta"][i] - r["theta"])))
            note(
                "batch vs per-frame: centreline (mm)",
                np.max(np.hypot(batch["x"][i] - r["x"], batch["y"][i] - r["y"])),
            )
            if i < 8:
                # adaptive quadrature on each 0.1 mm interval, independent of the GL rule
                th = r["theta_fn"]
                g = pipe.grid

                def q(fn):
                    parts = [quad(lambda s: fn(th(s)), a, b, epsabs=1e-14, epsrel=1e-13)[0] for a, b in zip(g[:-1], g[1:])]
                    return np.concatenate(([0.0], np.cumsum(parts)))

                qx, qy = q(math.sin), q(math.cos)
                note("GL vs scipy quad: centreline (mm)", np.max(np.hypot(qx - r["x"], qy - r["y"])))
        # constant curvature: closed-form arc
        for a in (-90.0, 30.0, 90.0):
            kcm = math.radians(a) / pipe.length
            s = pipe.grid
            ex = (1.0 - np.cos(kcm * s)) / kcm
            ey = np.sin(kcm * s) / kcm
            # feed exact curvature through steps 11-12 by a frame whose nodes all read k
            r = pipe.reconstruct(cdm_bend(pipe, a))
            # the minimum-norm projection perturbs AA2 of the calibrated sensor (RM
            # "Known limits"); compare the quadrature alone on the exact constant profile:
            pts = s[:-1, None] + np.diff(s)[:, None] * _GL8_X[None, :]
            dx = np.diff(s) * (np.sin(kcm * pts) @ _GL8_W)
            dy = np.diff(s) * (np.cos(kcm * pts) @ _GL8_W)
            gx = np.concatenate(([0.0], np.cumsum(dx)))
            gy = np.concatenate(([0.0], np.cumsum(dy)))
            note("GL vs closed-form arc (mm)", np.max(np.hypot(gx - ex, gy - ey)))
            if pipe.sensor["nodes"][0]["compensation"]["friction"]["kind"] == "none":
                note("design sensor: bend vs arc (mm)", np.max(np.hypot(r["x"] - ex, r["y"] - ey)))

    # closed-form parabola vs CubicSpline, directly
    xs = np.array([3.0, 11.0, 29.0])
    ys = rng.normal(size=3)
    cs = CubicSpline(xs, ys, bc_type="not-a-knot")
    w = _parabola_integral_weights(xs, np.array([0.0, 7.0, 35.0]))
    exact = np.array([cs.integrate(0.0, t) for t in (0.0, 7.0, 35.0)])
    note("parabola weights vs CubicSpline.integrate", np.max(np.abs(w @ ys - exact)))
    t = np.linspace(-5.0, 40.0, 91)
    par = np.polyval(np.polyfit(xs, ys, 2), t)
    note("CubicSpline(3 points) vs interpolating parabola", np.max(np.abs(cs(t) - par)))

    if verbose:
        for key, val in worst.items():
            print(f"  {key:52s} {val:.3e}")
    return worst


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    paths = [root / "sensors" / n for n in ("reference-cdm.yaml", "reference-cdm-design.yaml", "two-fiber-five-node.yaml")]
    print("self-checks:")
    worst = self_check(paths)
    limits = {
        "GL vs scipy quad: centreline (mm)": 1e-11,
        "GL vs closed-form arc (mm)": 1e-11,
        "batch vs per-frame: centreline (mm)": 1e-11,
        "batch vs per-frame: node k": 1e-15,
        "parabola weights vs CubicSpline.integrate": 1e-12,
        "CubicSpline(3 points) vs interpolating parabola": 1e-12,
    }
    bad = [k for k, lim in limits.items() if worst.get(k, 0.0) > lim]
    if bad:
        print("FAILED:", bad)
        sys.exit(1)
    print("ok")
