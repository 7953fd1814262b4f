"""An independent NumPy/SciPy implementation of Bragg's reference reconstruction.

Written only from docs/reference-model.md ("The per-frame pipeline", steps 1-13, and
deviations D1-D3) and the sensor description files, without reference to the Rust
engine, so that the two implementations can be checked against each other to round-off.

Supported description features (what reference-cdm.yaml, reference-cdm-design.yaml and
two-fiber-five-node.yaml use):

- optics: photo_elastic strain response, temperature_compensation common_mode | none;
- cross_section: circles (solid | hole | core | multicore, the last counted as one solid
  circle of its cladding); the neutral axis is the modulus-weighted centroid, a hole
  subtracting its host's modulus;
- fibers: single-core, or multicore (`multicore:` element, `cores:` with gratings;
  columns `<fiber>.<core>.<node>`), optics overridden per fiber and per core,
  `temperature_reference` cores (rows [0, 0, K_T,k/K_T]);
- optics: temperature_compensation common_mode | none | reference_core;
- lever arms: polar (calibrated form: lx = r sin a, lz = z_c + r cos a), cartesian and
  cross_section (core centre minus the modulus-weighted centroid; a helical core's
  position averaged over its grating, sinc(omega l/2) r (cos theta(s_j), sin theta(s_j)));
- friction: per_sign | none; twist offsets;
- twist of helically wound fibers (reconstruction.twist auto | zero | estimate): a
  column K_eps r^2 w/(1 + r^2 w^2) per helical core about the neutral axis, the exact
  helix inversion, the bend corrected for the helix wound at w + tau under a grating,
  the nodes' CDM curvature vectors turned back by psi_j = -int_0^{s'_j} tau;
- manipulator: planar | spatial, mount tip_fixed_sliding | bonded;
- reconstruction: not_a_knot | natural | linear interpolation, extend | constant
  extrapolation, any sample count.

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
from scipy.interpolate import CubicSpline, PPoly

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


# Gauss-Legendre collocation for the spatial walk: 5 stages, order 10.
_GAUSS_STAGES = 5


def _gauss_tableau(stages):
    """Butcher tableau (c, A, b) of the Gauss-Legendre collocation method on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(stages)
    c = 0.5 * (x + 1.0)
    b = 0.5 * w
    a = np.empty((stages, stages))
    for j in range(stages):
        # Lagrange basis l_j on the nodes c, integrated from 0 to c_i
        others = np.delete(c, j)
        poly = np.polynomial.Polynomial.fromroots(others) / np.prod(c[j] - others)
        anti = poly.integ()
        a[:, j] = anti(c) - anti(0.0)
    return c, a, b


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
        # a multicore fiber counts as one solid circle of its cladding (like a core)
        if e["kind"] in ("solid", "core", "multicore"):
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


def _merge_optics(k_eps, k_t, override):
    """(K_eps, K_T) with a fiber's or core's `optics` override applied."""
    if override:
        k_eps = float(override.get("strain_coefficient", k_eps))
        k_t = float(override.get("temperature_coefficient_per_k", k_t))
    return k_eps, k_t


def _fiber_channels(fib, nid, by_id, k_eps, k_t):
    """The channels (one per grating) that fiber `fib` has at node `nid`.

    Single-core fiber: its `core` element; multicore fiber: each entry of `cores` of its
    `multicore` element that has a grating at the node. Optics: global, overridden by the
    fiber's `optics`, overridden by the core's. Geometry (for design lever arms): the
    single core's centre, or the multicore fiber's centre plus the core's offset, with
    its helix if wound.
    """
    fe, ft = _merge_optics(k_eps, k_t, fib.get("optics"))
    out = []
    if fib.get("multicore") is not None:
        elem = by_id[fib["multicore"]]
        cores = {c["id"]: c for c in elem["cores"]}
        centre = (float(elem["center"]["x_mm"]), float(elem["center"]["z_mm"]))
        for fc in fib["cores"]:
            ce, ct = _merge_optics(fe, ft, fc.get("optics"))
            core = cores[fc["core"]]
            if core["kind"] == "polar":
                r = float(core["radius_mm"])
                theta0 = math.radians(float(core["angle_deg"]))
            elif core["kind"] == "cartesian":
                x, z = float(core["x_mm"]), float(core["z_mm"])
                r, theta0 = math.hypot(x, z), math.atan2(z, x)
            else:
                raise NotImplementedError(f"multicore core kind {core['kind']!r}")
            helix = core.get("helix")
            for g in fc["gratings"]:
                if g["node"] != nid:
                    continue
                out.append(
                    {
                        "column_prefix": f"{fib['id']}.{fc['core']}",
                        "arm_key": f"{fib['id']}.{fc['core']}",
                        "lam0": float(g["reference_wavelength_nm"]),
                        "length": float(g["length_mm"]),
                        "k_eps": ce,
                        "k_t": ct,
                        "reference": bool(fc.get("temperature_reference", False)),
                        "centre": centre,
                        "radius": r,
                        "theta0": theta0,
                        "helix": helix,
                        "polar": core["kind"] == "polar",
                        "offset": (float(core["x_mm"]), float(core["z_mm"])) if core["kind"] == "cartesian" else None,
                    }
                )
    else:
        elem = by_id[fib["core"]]
        for g in fib["gratings"]:
            if g["node"] != nid:
                continue
            out.append(
                {
                    "column_prefix": fib["id"],
                    "arm_key": fib["id"],
                    "lam0": float(g["reference_wavelength_nm"]),
                    "length": float(g["length_mm"]),
                    "k_eps": fe,
                    "k_t": ft,
                    "reference": bool(fib.get("temperature_reference", False)),
                    "centre": (float(elem["center"]["x_mm"]), float(elem["center"]["z_mm"])),
                    "radius": 0.0,
                    "theta0": 0.0,
                    "helix": None,
                    "polar": True,
                    "offset": None,
                }
            )
    return out


def helix_rate(helix):
    """d(theta)/ds of a helical core, rad/mm: +2 pi/pitch right-handed, -2 pi/pitch left."""
    w = 2.0 * math.pi / float(helix["pitch_mm"])
    return w if helix["handedness"] == "right" else -w


def helix_angle(ch, s):
    """theta(s) = theta0 + phase + rate * s of a helical core (s from the sensor tip)."""
    h = ch["helix"]
    return ch["theta0"] + math.radians(float(h.get("phase_deg", 0.0))) + helix_rate(h) * s


def _design_lever_arm(ch, s_j, xc, zc):
    """Design lever arm: core position minus the modulus-weighted centroid.

    A helical core's position is averaged over its grating [s_j - l/2, s_j + l/2]: the
    mean of r (cos theta(s), sin theta(s)) is sinc(omega l / 2) r (cos theta(s_j),
    sin theta(s_j)), sinc(u) = sin(u)/u, omega = |d theta/ds|.
    """
    cx, cz = ch["centre"]
    if ch["helix"] is not None:
        u = 0.5 * abs(helix_rate(ch["helix"])) * ch["length"]
        sinc = math.sin(u) / u
        th = helix_angle(ch, s_j)
        ox, oz = sinc * ch["radius"] * math.cos(th), sinc * ch["radius"] * math.sin(th)
    elif ch["offset"] is not None:
        ox, oz = ch["offset"]
    else:
        ox, oz = ch["radius"] * math.cos(ch["theta0"]), ch["radius"] * math.sin(ch["theta0"])
    return (cx + ox - xc, cz + oz - zc)


def _node_map(a_mat, reference, compensation):
    """The linear map M_j with B_j = M_j Lambda_j (step 3).

    common_mode / none: the Moore-Penrose pseudo-inverse of A_j. reference_core: the
    temperature term from the reference cores R alone, B3 = sum_R w_r L_r / sum_R w_r^2
    (w their temperature-column entries), and the other unknowns U (the bending, and the
    twist where estimated: every column but the temperature's) from the other cores O,
    B_U = pinv(A_O[:, U]) (L_O - w_O B3). Written as one matrix.
    """
    if compensation != "reference_core":
        return np.linalg.pinv(a_mat)
    ref = np.flatnonzero(reference)
    oth = np.flatnonzero(~reference)
    unknowns = [c for c in range(a_mat.shape[1]) if c != 2]
    w_r = a_mat[ref, 2]
    w_o = a_mat[oth, 2]
    t_row = w_r / np.dot(w_r, w_r)
    p = np.linalg.pinv(a_mat[np.ix_(oth, unknowns)])  # (|U|, |O|)
    m = np.zeros((a_mat.shape[1], a_mat.shape[0]))
    m[2, ref] = t_row
    m[np.ix_(unknowns, oth)] = p
    m[np.ix_(unknowns, ref)] = -np.outer(p @ w_o, t_row)
    return m


def helix_twist_coefficient(k_eps, radius, rate):
    """The twist column entry of a helical core about the neutral axis: a twist tau winds
    it at w + tau and stretches it by sqrt(1 + r^2 (w + tau)^2)/sqrt(1 + r^2 w^2) - 1,
    whose derivative at tau = 0 is r^2 w/(1 + r^2 w^2); times K_eps."""
    rw = radius * rate
    return k_eps * radius * rw / (1.0 + rw * rw)


def helix_twist_exact(linear, radius, rate):
    """The twist rate whose helix stretch the linear column reads as `linear`: the solve
    gives the stretch e = linear r^2 w/(1 + r^2 w^2), and (w + tau)^2 =
    ((1 + e)^2 (1 + r^2 w^2) - 1)/r^2; tau = sgn(w) (|w + tau| - |w|) written as a
    quotient so that a small tau keeps its digits."""
    r2 = radius * radius
    a = r2 * rate * rate
    e = linear * r2 * rate / (1.0 + a)
    q = ((1.0 + e) ** 2 * (1.0 + a) - 1.0) / r2
    # |w + tau| - |w| = (q - w^2)/(sqrt(q) + |w|), q - w^2 = (2e + e^2)(1 + a)/r^2
    return math.copysign(1.0, rate) * (2.0 * e + e * e) * (1.0 + a) / (r2 * (math.sqrt(q) + abs(rate)))


def _sinc(x):
    return 1.0 if x == 0.0 else math.sin(x) / x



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
        if response["kind"] == "photo_elastic":
            self.k_eps = 1.0 - float(response["photo_elastic_coefficient"])
        elif response["kind"] == "strain_coefficient":
            self.k_eps = float(response["strain_coefficient"])
        else:
            raise NotImplementedError(f"strain response {response['kind']!r}")
        self.k_t = float(optics["temperature_coefficient_per_k"])
        comp = optics.get("temperature_compensation", "none")
        if comp not in ("common_mode", "none", "reference_core"):
            raise NotImplementedError(f"temperature compensation {comp!r}")
        self.compensation = comp
        # the temperature column is in A_j for common_mode and reference_core
        self.common_mode = comp != "none"

        elements = sensor["cross_section"]["elements"]
        self.centroid = modulus_weighted_centroid(elements)
        by_id = {e["id"]: e for e in elements}

        man = sensor["manipulator"]
        if man["kind"] not in ("planar", "spatial"):
            raise NotImplementedError(f"manipulator {man['kind']!r}")
        self.spatial = man["kind"] == "spatial"
        # the channel's direction as a bending direction in the sensor frame: planar
        # channels lie on the +x side (phi_c = 0)
        self.channel_dir = math.radians(float(man["channel_direction_deg"])) if self.spatial else 0.0
        if man["mount"] not in ("tip_fixed_sliding", "bonded"):
            raise NotImplementedError(f"mount {man['mount']!r}")
        self.bonded = man["mount"] == "bonded"
        self.length = float(man["flexible_length_mm"])
        self.offset = float(man["channel_offset_mm"])

        rec = sensor.get("reconstruction", {}) or {}
        self.interpolation = rec.get("interpolation", "not_a_knot")
        if self.interpolation not in ("not_a_knot", "natural", "linear"):
            raise NotImplementedError(f"interpolation {self.interpolation!r}")
        self.extrapolation = rec.get("extrapolation", "extend")
        if self.extrapolation not in ("extend", "constant"):
            raise NotImplementedError(f"extrapolation {self.extrapolation!r}")
        self.samples = int(rec.get("samples", 351))
        self.twist_mode = rec.get("twist", "auto")
        if self.twist_mode not in ("auto", "zero", "estimate"):
            raise NotImplementedError(f"twist {self.twist_mode!r}")

        fibers = sensor["fibers"]
        self.nodes = []
        self.columns = []
        lam0 = []
        for node in sensor["nodes"]:
            nid = node["id"]
            s_j = float(node["arc_position_mm"])
            # the cores read at this node: fibers in declaration order, a multicore
            # fiber's cores in its declaration order
            channels = [ch for fib in fibers for ch in _fiber_channels(fib, nid, by_id, self.k_eps, self.k_t)]
            arms = node["lever_arms"]
            lever = []
            if arms["kind"] == "cross_section":
                xc, zc = self.centroid
                for ch in channels:
                    lever.append(_design_lever_arm(ch, s_j, xc, zc))
            elif arms["kind"] == "cartesian":
                cart = {c["fiber"]: c for c in arms["cores"]}
                for ch in channels:
                    c = cart[ch["arm_key"]]
                    lever.append((float(c["lever_x_mm"]), float(c["lever_z_mm"])))
            elif arms["kind"] == "polar":
                zc = self.centroid[1]
                polar = {c["fiber"]: c for c in arms["cores"]}
                for ch in channels:
                    c = polar[ch["arm_key"]]
                    r = float(c["radius_mm"])
                    a = math.radians(float(c["angle_deg"]))
                    lever.append((r * math.sin(a), zc + r * math.cos(a)))
            else:
                raise NotImplementedError(f"lever arms {arms['kind']!r}")
            rows = []
            for ch, (lx, lz) in zip(channels, lever):
                # row k: [-K_eps,k lz, K_eps,k lx, K_T,k / K_T]; a temperature-reference
                # core sees temperature only: [0, 0, K_T,k / K_T]
                if ch["reference"]:
                    row = [0.0, 0.0]
                else:
                    row = [-ch["k_eps"] * lz, ch["k_eps"] * lx]
                if self.common_mode:
                    row.append(ch["k_t"] / self.k_t)
                rows.append(row)
            # the twist column: helical cores wound about the neutral axis
            xc, zc = self.centroid
            twist_col = []
            helices = set()
            for ch in channels:
                c = 0.0
                if ch["helix"] is not None and not ch["reference"] and math.hypot(ch["centre"][0] - xc, ch["centre"][1] - zc) <= 1e-9:
                    w = helix_rate(ch["helix"])
                    c = helix_twist_coefficient(ch["k_eps"], ch["radius"], w)
                    helices.add((ch["radius"], w, ch["length"]))
                twist_col.append(c)
            estimates_twist = False
            if any(c != 0.0 for c in twist_col) and self.twist_mode != "zero" and self.spatial and self.offset == 0.0:
                trial = np.column_stack([np.array(rows, dtype=float), twist_col])
                keep = [i for i, ch in enumerate(channels) if not (comp == "reference_core" and ch["reference"])]
                cols = [c for c in range(trial.shape[1]) if not (comp == "reference_core" and c == 2)]
                sub = trial[np.ix_(keep, cols)]
                estimates_twist = np.linalg.matrix_rank(sub) == sub.shape[1]
            if self.twist_mode == "estimate" and not estimates_twist:
                raise ValueError(f"node {nid}: twist: estimate, but the twist cannot be estimated there")
            if estimates_twist:
                assert len(helices) == 1, f"node {nid}: helical cores of different helices"
                rows = [r + [c] for r, c in zip(rows, twist_col)]
            a_mat = np.array(rows, dtype=float)
            fr = node["compensation"]["friction"]
            if fr["kind"] == "per_sign":
                c_p, c_n = float(fr["positive"]), float(fr["negative"])
            elif fr["kind"] == "none":
                c_p = c_n = 1.0
            else:
                raise NotImplementedError(f"friction {fr['kind']!r}")
            reference = np.array([ch["reference"] for ch in channels], dtype=bool)
            self.nodes.append(
                {
                    "id": nid,
                    "s": s_j,
                    "lever": lever,
                    "lever_kind": arms["kind"],
                    "channels": channels,
                    "reference": reference,
                    "A": a_mat,
                    "pinv": _node_map(a_mat, reference, comp),
                    "c_p": c_p,
                    "c_n": c_n,
                    "twist": math.radians(float(node["compensation"].get("twist_offset_deg", 0.0))),
                    "estimates_twist": estimates_twist,
                    "helix": next(iter(helices)) if estimates_twist else None,
                    "cols": list(range(len(self.columns), len(self.columns) + len(channels))),
                }
            )
            for ch in channels:
                self.columns.append(f"{ch['column_prefix']}.{nid}")
                lam0.append(ch["lam0"])
        self.lam0 = np.array(lam0)
        self.s = np.array([n["s"] for n in self.nodes])
        self.twist = any(n["estimates_twist"] for n in self.nodes)
        self.grid = self.length * np.arange(self.samples) / (self.samples - 1)

        # batched closed form (three nodes, the reference model's choices): integral
        # weights of the sensor parabola
        self._closed_form = (
            len(self.nodes) == 3
            and not self.spatial
            and not self.bonded
            and self.interpolation == "not_a_knot"
            and self.extrapolation == "extend"
        )
        if self._closed_form:
            self._w_sensor = _parabola_integral_weights(self.s, self.s)

    # ----------------------------------------------------------------- steps 1-7
    def node_states(self, frame):
        """Steps 1-7 for one frame: per node kappa', phi', phi, gain, kappa, k."""
        lam = np.asarray(frame, dtype=float)
        ratio = (lam - self.lam0) / self.lam0  # step 1
        out = []
        for n in self.nodes:
            b = n["pinv"] @ ratio[n["cols"]]  # steps 2-3
            tau = 0.0
            if n["estimates_twist"]:
                # the exact rate of the helix stretch read by the last column, and the
                # bend the gratings averaged over the helix wound at w + tau
                r, w, length = n["helix"]
                tau = helix_twist_exact(float(b[-1]), r, w)
                f = _sinc(0.5 * w * length) / _sinc(0.5 * (w + tau) * length)
                b = np.array(b, dtype=float)
                b[:2] *= f
            kappa_raw = math.hypot(b[0], b[1])  # step 4
            phi_raw = math.atan2(b[0], b[1])
            phi = float(wrap_pi(phi_raw - n["twist"]))  # step 5
            gain = n["c_p"] if math.cos(phi) >= 0.0 else n["c_n"]  # step 6
            kappa = gain * kappa_raw
            k = kappa * math.cos(phi)  # step 7 (D2)
            k2 = kappa * math.sin(phi)
            out.append(
                {
                    "k_vec": (k, k2),
                    # the component along the channel direction (planar: phi_c = 0)
                    "k_channel": k * math.cos(self.channel_dir) + k2 * math.sin(self.channel_dir),
                    "B": b,
                    "kappa_raw": kappa_raw,
                    "phi_raw": phi_raw,
                    "phi": phi,
                    "gain": gain,
                    "kappa": kappa,
                    "k": k,
                    "out_of_plane": k2,
                    # B3 = K_T dT (global K_T); 0 without the temperature column
                    "temperature_term": float(b[2]) if self.common_mode else 0.0,
                    "twist_rate": tau,
                }
            )
        return out

    # -------------------------------------------------------------- per frame
    def _profile(self, x, y, lo, hi):
        """Steps 8 and 11: the profile through (x_j, y_j), x increasing, as a SciPy PPoly.

        not_a_knot: CubicSpline(bc_type="not-a-knot") (MATLAB `spline`; SciPy gives the
        parabola for three points and the line for two); natural: CubicSpline(bc_type=
        "natural"); linear: the broken line. One node gives a constant. Extrapolation
        extend: the end pieces continue (PPoly extrapolate=True); constant: a constant
        piece holding the end node's value is added on each side, reaching past [lo, hi].
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        left, right = min(lo, x[0]) - 1.0, max(hi, x[-1]) + 1.0
        if len(x) == 1:
            return PPoly(np.array([[y[0]]]), np.array([left, right]), extrapolate=True)
        if self.interpolation == "linear":
            c = np.vstack([np.diff(y) / np.diff(x), y[:-1]])
            pp = PPoly(c, x, extrapolate=True)
        else:
            bc = "not-a-knot" if self.interpolation == "not_a_knot" else "natural"
            pp = CubicSpline(x, y, bc_type=bc, extrapolate=True)
        if self.extrapolation == "extend":
            return pp
        c = np.zeros((pp.c.shape[0], pp.c.shape[1] + 2))
        c[:, 1:-1] = pp.c
        c[-1, 0] = y[0]
        c[-1, -1] = y[-1]
        return PPoly(c, np.concatenate(([left], x, [right])), extrapolate=True)

    def _node_arcs(self, kc):
        """Step 9: s_cm,j and s'_j from the channel component of the node curvatures.

        tip_fixed_sliding (D3): s_cm,j = int_0^{s_j} (1 + d k_ss) ds, exactly, over the
        sensor profile of step 8; bonded: s_cm,j = s_j (sensor and manipulator arcs are
        the same length, no offset stretching).
        """
        if self.bonded:
            s_cm = self.s.copy()
        else:
            order = np.argsort(self.s, kind="stable")
            k_ss = self._profile(self.s[order], kc[order], 0.0, float(np.max(self.s)))
            d = self.offset
            s_cm = np.array([sj + d * float(k_ss.integrate(0.0, sj, extrapolate=True)) for sj in self.s])
        return s_cm, self.length - s_cm

    def reconstruct(self, frame):
        """Steps 1-13 for one frame of wavelengths (nm); spatial manipulators too."""
        states = self.node_states(frame)
        k = np.array([st["k_vec"][0] for st in states])
        k2 = np.array([st["k_vec"][1] for st in states])
        kc = np.array([st["k_channel"] for st in states])
        d = self.offset
        s_cm, s_prime = self._node_arcs(kc)  # steps 8-9
        # step 10: the offset acts through the channel component (both mounts)
        den = 1.0 + d * kc
        if np.any(den <= 0.0):
            bad = [self.nodes[j]["id"] for j in np.flatnonzero(den <= 0.0)]
            raise FrameRejected(f"1 + d*k <= 0 at {bad}: the channel would fold")
        order = np.argsort(s_prime, kind="stable")
        if self.spatial:
            kcm = np.column_stack([k / den, k2 / den])
            psi = np.zeros(len(self.nodes))
            if self.twist:
                # the nodes read their bends in the fiber's own frame, turned by
                # psi_j = -int_0^{s'_j} tau from the base; turn them back
                tau = np.array([st["twist_rate"] for st in states])
                pt = self._profile(s_prime[order], tau[order], 0.0, self.length)
                psi = np.array([-float(pt.integrate(0.0, sp, extrapolate=True)) for sp in s_prime])
                c, sn = np.cos(psi), np.sin(psi)
                kcm = np.column_stack([kcm[:, 0] * c + kcm[:, 1] * sn, kcm[:, 1] * c - kcm[:, 0] * sn])
            p1 = self._profile(s_prime[order], kcm[order, 0], 0.0, self.length)  # step 11
            p2 = self._profile(s_prime[order], kcm[order, 1], 0.0, self.length)
            w = self.bishop_walk(p1, p2, np.union1d(p1.x, p2.x))  # step 12
            t_tip = w["T"][-1]
            return {
                "nodes": states,
                "k": k,
                "k2": k2,
                "k_channel": kc,
                "s_cm": s_cm,
                "s_prime": s_prime,
                "kappa_cm": kcm[:, 0],
                "kappa_cm_vec": kcm,
                "twist_angle": psi,
                "s_grid": self.grid,
                "x": w["P"][:, 0],
                "y": w["P"][:, 1],
                "z": w["P"][:, 2],
                "tangent": w["T"],
                "tip": tuple(float(v) for v in w["P"][-1]),
                "tip_tangent": tuple(float(v) for v in t_tip),
                # the angle between the tip tangent and the base tangent +y
                "tip_angle": math.atan2(math.hypot(t_tip[0], t_tip[2]), t_tip[1]),
                "profiles": (p1, p2),
            }
        kappa_cm = k / den
        # step 11: CDM profile through (s'_j, kappa_cm_j) sorted by s'
        prof = self._profile(s_prime[order], kappa_cm[order], 0.0, self.length)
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
            "k2": k2,
            "k_channel": kc,
            "s_cm": s_cm,
            "s_prime": s_prime,
            "kappa_cm": kappa_cm,
            "kappa_cm_vec": np.column_stack([kappa_cm, np.zeros_like(kappa_cm)]),
            "s_grid": grid,
            "theta": theta(grid),
            "x": x,
            "y": y,
            "z": np.zeros_like(x),
            "tip": (float(x[-1]), float(y[-1])),
            "tip_tangent": (math.sin(tip_angle), math.cos(tip_angle), 0.0),
            "tip_angle": tip_angle,
            "theta_fn": theta,
            "profiles": (prof,),
        }

    # ------------------------------------------------------------ spatial walk
    def bishop_walk(self, k1, k2, knots, substeps=1, stages=_GAUSS_STAGES):
        """Step 12 for spatial manipulators: the rotation-minimising (Bishop) frame.

        T' = k1 N1 + k2 N2, N1' = -k1 T, N2' = -k2 T, P' = T from T = +y, N1 = +x,
        N2 = +z, P = 0 at s' = 0; k1, k2 callables of s'. Gauss-Legendre collocation
        (an implicit Runge-Kutta method of order 2*stages that keeps the frame exactly
        orthonormal up to round-off) on every output-grid interval, split at the knots
        that fall inside it and into `substeps` equal steps. The ODE is linear, so each
        step's propagator Y -> Phi Y (Y the 3x3 frame, rows T, N1, N2) and position
        increment G Y are found for all steps at once by a batched linear solve, then
        chained.
        """
        c, a_mat, b = _gauss_tableau(stages)
        grid = self.grid
        inner = knots[(knots > grid[0]) & (knots < grid[-1])]
        edges = np.union1d(grid, inner)
        if substeps > 1:
            f = np.arange(substeps) / substeps
            edges = np.concatenate([(edges[:-1, None] + np.diff(edges)[:, None] * f[None, :]).ravel(), edges[-1:]])
        h = np.diff(edges)
        t = edges[:-1, None] + h[:, None] * c[None, :]  # (N, s)
        a1 = k1(t.ravel()).reshape(t.shape)
        a2 = k2(t.ravel()).reshape(t.shape)
        n, st = t.shape
        kmat = np.zeros((n, st, 3, 3))
        kmat[:, :, 0, 1] = a1
        kmat[:, :, 0, 2] = a2
        kmat[:, :, 1, 0] = -a1
        kmat[:, :, 2, 0] = -a2
        # M[(i, :), (j, :)] = delta_ij I - h a_ij K_j
        m = -h[:, None, None, None, None] * a_mat[None, :, :, None, None] * kmat[:, None, :, :, :]
        m = m.transpose(0, 1, 3, 2, 4).reshape(n, 3 * st, 3 * st)
        m += np.eye(3 * st)[None]
        e = np.tile(np.eye(3), (st, 1))
        wz = np.linalg.solve(m, np.broadcast_to(e, (n, 3 * st, 3))).reshape(n, st, 3, 3)  # Z_i = W_i Y
        phi = np.eye(3)[None] + h[:, None, None] * np.einsum("i,nipq,niqr->npr", b, kmat, wz)
        g = h[:, None] * np.einsum("i,nir->nr", b, wz[:, :, 0, :])
        y = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        p = np.zeros(3)
        ps = np.empty((n + 1, 3))
        ts = np.empty((n + 1, 3))
        ps[0], ts[0] = p, y[0]
        for i in range(n):
            p = p + g[i] @ y
            y = phi[i] @ y
            ps[i + 1], ts[i + 1] = p, y[0]
        idx = np.searchsorted(edges, grid)
        return {"P": ps[idx], "T": ts[idx], "frame_end": y}

    def bishop_walk_dop853(self, k1, k2, knots, tol=1e-13):
        """The same ODE by scipy's DOP853, restarted on every grid interval (split at the
        knots), for the self-checks: a method independent of the collocation."""
        from scipy.integrate import solve_ivp

        def rhs(s, u):
            a1, a2 = float(k1(s)), float(k2(s))
            tt, n1, n2 = u[0:3], u[3:6], u[6:9]
            return np.concatenate([a1 * n1 + a2 * n2, -a1 * tt, -a2 * tt, tt])

        grid = self.grid
        inner = knots[(knots > grid[0]) & (knots < grid[-1])]
        edges = np.union1d(grid, inner)
        u = np.array([0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        ps = [u[9:].copy()]
        for a, bb in zip(edges[:-1], edges[1:]):
            sol = solve_ivp(rhs, (a, bb), u, method="DOP853", rtol=tol, atol=tol)
            u = sol.y[:, -1]
            ps.append(u[9:].copy())
        ps = np.array(ps)
        return ps[np.searchsorted(edges, grid)]

    # ------------------------------------------------------------------ batched
    def reconstruct_batch(self, frames):
        """Steps 1-13 for an (F, channels) array of wavelengths, vectorised across frames.

        Returns a dict of arrays: kappa, phi, k, s_prime, kappa_cm (F, nodes); x, y, theta
        (F, samples); tip_x, tip_y, tip_angle (F,); rejected (F,) bool (rejected frames
        carry NaN). Three nodes only use the closed form; others loop over frames.
        """
        frames = np.atleast_2d(np.asarray(frames, dtype=float))
        if not self._closed_form:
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

    d(lambda)/lambda0 = K_eps,k * kappa' * (lx cos phi' - lz sin phi') + K_T,k * dT per
    core, each core with its own optics; a temperature-reference core carries no strain.
    A helical core with design lever arms reads the mean strain over its grating at
    constant curvature, i.e. at its lever arm averaged over the grating: computed here
    by 48-point Gauss-Legendre quadrature of the wound position (not the sinc formula the
    reconstruction uses; `self_check_multicore` compares the two).
    kappa_raw, phi_raw, delta_t: scalars or one value per node.
    """
    nn = len(pipe.nodes)
    kappa_raw = np.broadcast_to(np.asarray(kappa_raw, dtype=float), (nn,))
    phi_raw = np.broadcast_to(np.asarray(phi_raw, dtype=float), (nn,))
    delta_t = np.broadcast_to(np.asarray(delta_t, dtype=float), (nn,))
    lam = np.empty(len(pipe.columns))
    for j, n in enumerate(pipe.nodes):
        for col, ch, arm in zip(n["cols"], n["channels"], n["lever"]):
            if n["lever_kind"] == "cross_section" and ch["helix"] is not None:
                lx, lz = helix_mean_lever_arm(pipe, ch, n["s"])
            else:
                lx, lz = arm
            if ch["reference"]:
                strain = 0.0
            else:
                strain = ch["k_eps"] * kappa_raw[j] * (lx * math.cos(phi_raw[j]) - lz * math.sin(phi_raw[j]))
            lam[col] = pipe.lam0[col] * (1.0 + strain + ch["k_t"] * delta_t[j])
    return lam


_GL48_X, _GL48_W = np.polynomial.legendre.leggauss(48)


def helix_mean_lever_arm(pipe, ch, s_j):
    """Mean over [s_j - l/2, s_j + l/2] of a helical core's position minus the centroid,
    by Gauss-Legendre quadrature of the wound position r (cos theta(s), sin theta(s))."""
    half = 0.5 * ch["length"]
    s = s_j + half * _GL48_X
    th = np.array([helix_angle(ch, v) for v in s])
    mx = 0.5 * float(_GL48_W @ np.cos(th)) * ch["radius"]
    mz = 0.5 * float(_GL48_W @ np.sin(th)) * ch["radius"]
    cx, cz = ch["centre"]
    return (cx + mx - pipe.centroid[0], cz + mz - pipe.centroid[1])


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


def spatial_bend(pipe, kcm_vec, delta_t=0.0):
    """Wavelengths for a manipulator with the CDM curvature vector kcm_vec = (k1, k2) at
    every node (one vector, or one per node).

    The sensor at offset d in the channel direction e_c reads k = kcm / (1 - d kcm.e_c)
    (the offset curve's tangent is the manipulator's, its arc shorter by 1 - d kcm.e_c);
    then phi = atan2(k2, k1), the gain by the sign of cos phi, kappa' = |k| / C and
    phi' = phi + phi_t.
    """
    nn = len(pipe.nodes)
    kv = np.broadcast_to(np.asarray(kcm_vec, dtype=float), (nn, 2))
    ec = np.array([math.cos(pipe.channel_dir), math.sin(pipe.channel_dir)])
    kr, pr = [], []
    for (a1, a2), n in zip(kv, pipe.nodes):
        f = 1.0 - pipe.offset * (a1 * ec[0] + a2 * ec[1])
        k1, k2 = a1 / f, a2 / f
        phi = math.atan2(k2, k1)
        gain = n["c_p"] if math.cos(phi) >= 0.0 else n["c_n"]
        kr.append(math.hypot(k1, k2) / gain)
        pr.append(phi + n["twist"])
    return forward_wavelengths(pipe, kr, pr, delta_t)


def twisted_bend(pipe, kcm_vec, tau0, tau1=0.0, delta_t=0.0):
    """Wavelengths for a bonded manipulator without channel offset (s' = L - s) bent
    with the CDM curvature vector kcm_vec (one, or one per node) while its fiber twists
    at tau(s') = tau0 + tau1 s' (rad/mm, d psi/ds = tau).

    The section at sensor arc s has turned by psi(s) = -int_0^{L - s} tau (held at the
    base), so a helical core sits at theta(s) = theta_design(s) + psi(s), wound at
    w + tau(s); every core's position is followed through its grating by 48-point
    Gauss-Legendre quadrature (no sinc), and a helical core about the neutral axis is
    stretched by the mean over its grating of sqrt(1 + r^2 (w + tau)^2)/sqrt(1 + r^2 w^2)
    - 1. Strain = K_eps (lx k1 - lz k2 + stretch) + K_T dT with k = kcm / gain along
    the bend (per-sign friction gains by the sign of k1; no twist offsets).
    """
    assert pipe.bonded and pipe.offset == 0.0
    nn = len(pipe.nodes)
    kv = np.broadcast_to(np.asarray(kcm_vec, dtype=float), (nn, 2))
    delta_t = np.broadcast_to(np.asarray(delta_t, dtype=float), (nn,))
    xc, zc = pipe.centroid
    lam = np.empty(len(pipe.columns))

    def psi(s):
        sp = pipe.length - s
        return -(tau0 * sp + 0.5 * tau1 * sp * sp)

    def tau(s):
        return tau0 + tau1 * (pipe.length - s)

    for j, n in enumerate(pipe.nodes):
        assert n["twist"] == 0.0
        k1, k2 = kv[j]
        g = n["c_p"] if k1 >= 0.0 else n["c_n"]
        k1, k2 = k1 / g, k2 / g
        half = 0.5
        for col, ch, arm in zip(n["cols"], n["channels"], n["lever"]):
            if ch["reference"]:
                strain = 0.0
            else:
                s = n["s"] + 0.5 * ch["length"] * _GL48_X
                # the design position minus the centroid along the grating, turned by psi
                if ch["helix"] is not None:
                    th = np.array([helix_angle(ch, v) for v in s])
                    ox, oz = ch["radius"] * np.cos(th), ch["radius"] * np.sin(th)
                elif ch["offset"] is not None:
                    ox, oz = np.full_like(s, ch["offset"][0]), np.full_like(s, ch["offset"][1])
                else:
                    ox = np.full_like(s, ch["radius"] * math.cos(ch["theta0"]))
                    oz = np.full_like(s, ch["radius"] * math.sin(ch["theta0"]))
                dx, dz = ch["centre"][0] + ox - xc, ch["centre"][1] + oz - zc
                ps = psi(s)
                px = dx * np.cos(ps) - dz * np.sin(ps)
                pz = dx * np.sin(ps) + dz * np.cos(ps)
                lx = half * float(_GL48_W @ px)
                lz = half * float(_GL48_W @ pz)
                r = ch["radius"]
                stretch = 0.0
                if ch["helix"] is not None and math.hypot(ch["centre"][0] - xc, ch["centre"][1] - zc) <= 1e-9:
                    w = helix_rate(ch["helix"])
                    # sqrt(A)/sqrt(B) - 1 = (A - B)/(sqrt(B)(sqrt(A) + sqrt(B))), A - B = r^2 t (2w + t)
                    t = tau(s)
                    a_, b_ = np.sqrt(1.0 + (r * (w + t)) ** 2), math.sqrt(1.0 + (r * w) ** 2)
                    st = r * r * t * (2.0 * w + t) / (b_ * (a_ + b_))
                    stretch = half * float(_GL48_W @ st)
                strain = ch["k_eps"] * (lx * k1 - lz * k2 + stretch)
            lam[col] = pipe.lam0[col] * (1.0 + strain + ch["k_t"] * delta_t[j])
    return lam


def variant_yaml(text, **changes):
    """A sensor description changed by text replacement (the fixture variants).

    changes: interpolation=..., extrapolation=..., mount=..., temperature=...,
    reference_temperature=..., c0_optics=...; each replaces a text of the base file that
    must occur exactly once: `interpolation: not_a_knot`, `extrapolation: extend`,
    `mount: tip_fixed_sliding` or `temperature_compensation: common_mode` (-> `key: value`),
    `temperature_compensation: reference_core` (-> `temperature_compensation: value`), or
    `- core: c0` followed by a newline (-> the same line and `        optics: value`, the
    centre core of the multicore sensors gaining a per-core optics override).
    """
    keys = {
        "interpolation": ("interpolation: not_a_knot", "interpolation: {}"),
        "extrapolation": ("extrapolation: extend", "extrapolation: {}"),
        "mount": ("mount: tip_fixed_sliding", "mount: {}"),
        "temperature": ("temperature_compensation: common_mode", "temperature_compensation: {}"),
        "reference_temperature": ("temperature_compensation: reference_core", "temperature_compensation: {}"),
        "c0_optics": ("- core: c0\n", "- core: c0\n        optics: {}\n"),
        "twist": ("samples: 801 }", "samples: 801, twist: {} }}"),
    }
    for key, value in changes.items():
        old, new = keys[key]
        if text.count(old) != 1:
            raise ValueError(f"{old!r} occurs {text.count(old)} times")
        text = text.replace(old, new.format(value))
    return text


# The variants of the multicore fixtures (sensors/mcf-4core-catheter.yaml): the same
# frames with common-mode temperature compensation instead of the reference core, and
# with the centre (reference) core's own optics. Its K_T matters (B3 = K_T dT is read
# from it); its K_eps enters no row (a reference core's row is [0, 0, K_T,k/K_T]).
# The helical sensor (sensors/mcf-7core-helical.yaml) read with the twist assumed zero:
# the same frames, the twisting ones misread alike by both implementations.
MCF7_VARIANTS = {
    "mcf7-twist-zero": {"twist": "zero"},
}

MCF_VARIANTS = {
    "mcf4-common-mode": {"reference_temperature": "common_mode"},
    "mcf4-core-optics": {"c0_optics": "{ strain_coefficient: 0.8, temperature_coefficient_per_k: 8.1e-6 }"},
}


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


# The planar variants of the fixtures: reference-model choices changed one at a time.
VARIANTS = {
    "natural": {"interpolation": "natural"},
    "linear": {"interpolation": "linear"},
    "constant": {"extrapolation": "constant"},
    "linear-constant": {"interpolation": "linear", "extrapolation": "constant"},
    "bonded": {"mount": "bonded"},
    "no-temperature": {"temperature": "none"},
}


def _natural_by_hand(x, y, t, extrapolation):
    """A natural cubic spline from its second-derivative system, evaluated at t."""
    n = len(x)
    h = np.diff(x)
    m = np.zeros(n)
    if n > 2:
        a = np.zeros((n - 2, n - 2))
        r = np.empty(n - 2)
        for i in range(1, n - 1):
            a[i - 1, i - 1] = (h[i - 1] + h[i]) / 3.0
            if i > 1:
                a[i - 1, i - 2] = h[i - 1] / 6.0
            if i < n - 2:
                a[i - 1, i] = h[i] / 6.0
            r[i - 1] = (y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]
        m[1:-1] = np.linalg.solve(a, r)
    if extrapolation == "constant":
        t = np.clip(t, x[0], x[-1])
    i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, n - 2)
    hi, u, v = h[i], x[i + 1] - t, t - x[i]
    return (
        m[i] * u**3 / (6 * hi)
        + m[i + 1] * v**3 / (6 * hi)
        + (y[i] / hi - m[i] * hi / 6) * u
        + (y[i + 1] / hi - m[i + 1] * hi / 6) * v
    )


def self_check_extensions(root, verbose=True):
    """Self-checks of what goes beyond the planar sliding not-a-knot/extend pipeline."""
    import warnings

    from scipy.integrate import IntegrationWarning, quad

    warnings.simplefilter("ignore", IntegrationWarning)  # quad at 1e-15 is the checked side
    rng = np.random.default_rng(2468)
    worst = {}

    def note(key, val):
        worst[key] = max(worst.get(key, 0.0), float(val))

    ref_text = (root / "sensors" / "reference-cdm-design.yaml").read_text(encoding="utf-8")
    base = Pipeline(yaml.safe_load(ref_text))

    # --- profiles: every interpolation x extrapolation against an independent evaluation
    for n in range(1, 7):
        for _ in range(4):
            x = np.sort(rng.uniform(2.0, 30.0, n))
            if n > 1 and np.min(np.diff(x)) < 0.5:
                continue
            y = rng.normal(scale=0.02, size=n)
            t = np.linspace(-5.0, 40.0, 181)
            for interp in ("not_a_knot", "natural", "linear"):
                for extrap in ("extend", "constant"):
                    base.interpolation, base.extrapolation = interp, extrap
                    pp = base._profile(x, y, 0.0, 35.0)
                    key = f"{interp}/{extrap}"
                    if n == 1:
                        note("profile, 1 node: constant", np.max(np.abs(pp(t) - y[0])))
                    elif interp == "linear":
                        if extrap == "constant":
                            want = np.interp(t, x, y)  # holds the end values
                        else:
                            want = np.interp(t, x, y)
                            lo, hi = t < x[0], t > x[-1]
                            want[lo] = y[0] + (t[lo] - x[0]) * (y[1] - y[0]) / (x[1] - x[0])
                            want[hi] = y[-1] + (t[hi] - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])
                        note("profile linear vs np.interp (+ end lines)", np.max(np.abs(pp(t) - want)))
                    elif interp == "natural":
                        want = _natural_by_hand(x, y, t, extrap)
                        # relative: the end cubics are extended up to 28 mm past the nodes
                        note("profile natural vs 2nd-derivative system (relative)", np.max(np.abs(pp(t) - want)) / np.max(np.abs(want)))
                    elif extrap == "constant":
                        inside = (t >= x[0]) & (t <= x[-1])
                        cs = CubicSpline(x, y, bc_type="not-a-knot")
                        note("profile not_a_knot/constant vs CubicSpline + held ends", np.max(np.abs(np.where(inside, cs(t), np.where(t < x[0], y[0], y[-1])) - pp(t))))
                    # exact integrals against adaptive quadrature, split at the nodes
                    for up in (0.0, x[0], 0.5 * (x[0] + x[-1]), x[-1], 35.0):
                        q = quad(lambda u: float(pp(u)), 0.0, up, points=list(x[(x > 0) & (x < up)]) or None, epsabs=1e-15, epsrel=1e-14, limit=200)[0]
                        note(f"profile integral vs quad ({key})", abs(float(pp.integrate(0.0, up)) - q))
    base.interpolation, base.extrapolation = "not_a_knot", "extend"

    # --- planar variants of the design sensor: a constant CDM bend must come back as the arc
    for name, changes in VARIANTS.items():
        pipe = Pipeline(yaml.safe_load(variant_yaml(ref_text, **changes)))
        for a in (-90.0, -30.0, 45.0, 90.0):
            kcm = math.radians(a) / pipe.length
            r = pipe.reconstruct(cdm_bend(pipe, a))
            s = pipe.grid
            ex, ey = (1.0 - np.cos(kcm * s)) / kcm, np.sin(kcm * s) / kcm
            note("planar variants: constant bend in, arc out (mm)", np.max(np.hypot(r["x"] - ex, r["y"] - ey)))
            if pipe.bonded:
                note("bonded: s' - (L - s)", np.max(np.abs(r["s_prime"] - (pipe.length - pipe.s))))

    # --- spatial walk
    needle = Pipeline(root / "sensors" / "needle-three-fiber.yaml")
    s = needle.grid
    for kap in (1e-4, 0.002, 0.005, 0.02):
        for psi in np.radians([0.0, 37.0, 90.0, 180.0, -120.0]):
            a1, a2 = kap * math.cos(psi), kap * math.sin(psi)
            w = needle.bishop_walk(lambda u: np.full_like(u, a1), lambda u: np.full_like(u, a2), np.array([]))
            u = np.array([math.cos(psi), 0.0, math.sin(psi)])
            circle = np.outer((1.0 - np.cos(kap * s)) / kap, u) + np.outer(np.sin(kap * s) / kap, [0.0, 1.0, 0.0])
            note("Bishop walk vs circle, constant curvature vector (mm)", np.max(np.linalg.norm(w["P"] - circle, axis=1)))
            y = w["frame_end"]
            note("Bishop walk: |Y Y^T - I| at the tip", np.max(np.abs(y @ y.T - np.eye(3))))
    # whole needle pipeline: constant bends in several directions, with temperature
    for kap, psi_deg, dt in ((0.004, 0.0, 0.0), (0.003, 37.0, 12.0), (0.005, 90.0, -20.0), (0.0025, 180.0, 5.0), (0.0045, -120.0, 30.0)):
        psi = math.radians(psi_deg)
        r = needle.reconstruct(spatial_bend(needle, (kap * math.cos(psi), kap * math.sin(psi)), dt))
        u = np.array([math.cos(psi), 0.0, math.sin(psi)])
        circle = np.outer((1.0 - np.cos(kap * s)) / kap, u) + np.outer(np.sin(kap * s) / kap, [0.0, 1.0, 0.0])
        p = np.column_stack([r["x"], r["y"], r["z"]])
        note("needle: constant bend in, circle out (mm)", np.max(np.linalg.norm(p - circle, axis=1)))
        note("needle: tip angle vs kappa L (rad)", abs(r["tip_angle"] - kap * needle.length))
    # random bends: convergence (halved steps), and DOP853 as a second method
    for i in range(6):
        fr = forward_wavelengths(needle, rng.uniform(0.0, 0.005, 4), rng.uniform(-math.pi, math.pi, 4), rng.uniform(-20, 20, 4))
        r = needle.reconstruct(fr)
        p1, p2 = r["profiles"]
        knots = np.union1d(p1.x, p2.x)
        w1 = needle.bishop_walk(p1, p2, knots)
        w2 = needle.bishop_walk(p1, p2, knots, substeps=2)
        note("Bishop walk: step halved (mm)", np.max(np.linalg.norm(w1["P"] - w2["P"], axis=1)))
        if i < 2:
            d13 = needle.bishop_walk_dop853(p1, p2, knots, 1e-13)
            d14 = needle.bishop_walk_dop853(p1, p2, knots, 5e-14)
            note("DOP853 rtol=atol 1e-13 vs 5e-14 (mm)", np.max(np.linalg.norm(d13 - d14, axis=1)))
            note("Bishop walk (Gauss) vs DOP853 5e-14 (mm)", np.max(np.linalg.norm(w1["P"] - d14, axis=1)))
    # the spatial walk on planar profiles reproduces the planar quadrature
    planar = Pipeline(root / "sensors" / "reference-cdm.yaml")
    for _ in range(6):
        fr = forward_wavelengths(planar, rng.uniform(0.0, 0.04, 3), rng.uniform(-math.pi, math.pi, 3), rng.uniform(-10, 10, 3))
        r = planar.reconstruct(fr)
        (prof,) = r["profiles"]
        w = planar.bishop_walk(prof, lambda u: np.zeros_like(u), np.asarray(prof.x))
        note("Bishop walk on a planar profile vs planar quadrature (mm)", np.max(np.hypot(w["P"][:, 0] - r["x"], w["P"][:, 1] - r["y"])))
        note("Bishop walk on a planar profile: |z| (mm)", np.max(np.abs(w["P"][:, 2])))

    if verbose:
        for key, val in worst.items():
            print(f"  {key:60s} {val:.3e}")
    return worst


def self_check_multicore(root, verbose=True):
    """Self-checks of multicore fibers, reference-core temperature, per-core optics and
    helical cores, against closed forms and independent evaluations."""
    import warnings

    from scipy.integrate import IntegrationWarning, quad

    warnings.simplefilter("ignore", IntegrationWarning)  # quad at 1e-17 is the checked side
    worst = {}

    def note(key, val):
        worst[key] = max(worst.get(key, 0.0), float(val))

    texts = {
        "mcf-4core-catheter": (root / "sensors" / "mcf-4core-catheter.yaml").read_text(encoding="utf-8"),
        "mcf-7core-helical": (root / "sensors" / "mcf-7core-helical.yaml").read_text(encoding="utf-8"),
        "multicore-reference-core": (root / "tests" / "fixtures" / "valid" / "multicore-reference-core.yaml").read_text(encoding="utf-8"),
    }
    sensors = {name: yaml.safe_load(text) for name, text in texts.items()}
    for vname, changes in MCF_VARIANTS.items():
        sensors[vname] = yaml.safe_load(variant_yaml(texts["mcf-4core-catheter"], **changes))
    # a left-handed, phased copy of the helical sensor (by text: every helix)
    lh = texts["mcf-7core-helical"].replace("handedness: right }", "handedness: left, phase_deg: 25.0 }")
    assert lh.count("handedness: left, phase_deg: 25.0") == 6
    sensors["mcf-7core-helical, left-handed, phase 25 deg"] = yaml.safe_load(lh)

    for name, sensor in sensors.items():
        pipe = Pipeline(sensor)
        comp = pipe.compensation
        for n in pipe.nodes:
            m, a = n["pinv"], n["A"]
            # the node map is a left inverse of A_j (3 unknowns, >= 3 independent rows)
            # with the twist column (entries ~1e-3 of the bending columns') the map's twist
            # row is ~1e3 larger: its round-off is checked apart
            key = f"{comp}{' with twist' if n['estimates_twist'] else ''}: |M A - I|"
            note(key, np.max(np.abs(m @ a - np.eye(a.shape[1]))))
            if comp == "reference_core":
                # B3 from the reference cores alone: M has no weight of the others in row 3
                note("reference_core: row 3 of M on non-reference cores", np.max(np.abs(m[2, ~n["reference"]])))
        # heated constant bends in several directions: circle and temperature out
        s = pipe.grid
        scale = 200.0 / pipe.length
        for kap, psi_deg, dt in ((0.004, 0.0, 10.0), (0.003, 37.0, 12.0), (0.005, 90.0, -20.0), (0.0025, 180.0, 5.0), (0.0045, -120.0, 30.0)):
            kap *= scale
            psi = math.radians(psi_deg)
            r = pipe.reconstruct(spatial_bend(pipe, (kap * math.cos(psi), kap * math.sin(psi)), dt))
            u = np.array([math.cos(psi), 0.0, math.sin(psi)])
            circle = np.outer((1.0 - np.cos(kap * s)) / kap, u) + np.outer(np.sin(kap * s) / kap, [0.0, 1.0, 0.0])
            p = np.column_stack([r["x"], r["y"], r["z"]])
            key = "multicore (twist estimated)" if pipe.twist else "multicore"
            note(f"{key}: heated constant bend in, circle out (mm)", np.max(np.linalg.norm(p - circle, axis=1)))
            note("multicore: temperature B3/K_T vs dT (K)", max(abs(st["temperature_term"] / pipe.k_t - dt) for st in r["nodes"]))
            note("multicore: tip angle vs kappa L (rad)", abs(r["tip_angle"] - kap * pipe.length))

    # sinc mean of a helical core vs numerical means of the wound position
    rng = np.random.default_rng(97531)
    for _ in range(40):
        pitch = rng.uniform(2.0, 40.0)
        length = rng.uniform(0.5, 12.0)
        ch = {
            "helix": {"pitch_mm": pitch, "handedness": str(rng.choice(["right", "left"])), "phase_deg": rng.uniform(-180, 180)},
            "radius": rng.uniform(0.01, 0.05),
            "theta0": rng.uniform(-math.pi, math.pi),
            "centre": (rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)),
            "length": length,
            "offset": None,
        }
        xc, zc = rng.uniform(-0.05, 0.05, 2)
        s_j = rng.uniform(5.0, 300.0)
        sinc = _design_lever_arm(ch, s_j, xc, zc)

        class _P:  # the two attributes helix_mean_lever_arm reads
            centroid = (xc, zc)

        gl = helix_mean_lever_arm(_P, ch, s_j)
        qx = quad(lambda v: ch["radius"] * math.cos(helix_angle(ch, v)), s_j - length / 2, s_j + length / 2, epsabs=1e-17, epsrel=1e-14)[0] / length
        qz = quad(lambda v: ch["radius"] * math.sin(helix_angle(ch, v)), s_j - length / 2, s_j + length / 2, epsabs=1e-17, epsrel=1e-14)[0] / length
        q = (ch["centre"][0] + qx - xc, ch["centre"][1] + qz - zc)
        note("helix: sinc mean vs 48-point Gauss-Legendre mean (mm)", math.hypot(sinc[0] - gl[0], sinc[1] - gl[1]))
        note("helix: sinc mean vs scipy quad mean (mm)", math.hypot(sinc[0] - q[0], sinc[1] - q[1]))
    # the shipped helical sensor: 5 mm gratings on a 15 mm pitch shrink every outer arm by
    # sinc(pi/3) = (3 sqrt 3)/(2 pi)
    hel = Pipeline(sensors["mcf-7core-helical"])
    want = 0.035 * 3.0 * math.sqrt(3.0) / (2.0 * math.pi)
    for n in hel.nodes:
        for ch, (lx, lz) in zip(n["channels"], n["lever"]):
            if ch["helix"] is not None:
                note("helix: |lever arm| vs 0.035 sinc(pi/3) (mm)", abs(math.hypot(lx, lz) - want))
                # the arm points along theta(s_j) = theta0 + 2 pi s_j / 15
                th = ch["theta0"] + 2.0 * math.pi * n["s"] / 15.0
                note("helix: lever arm direction vs theta(s_j) (rad)", abs(wrap_pi(math.atan2(lz, lx) - th)))

    # twist: a fiber twisting uniformly at tau reads tau at every node, and the bend comes
    # back as the circle it is, whatever the handedness
    for name in ("mcf-7core-helical", "mcf-7core-helical, left-handed, phase 25 deg"):
        pipe = Pipeline(sensors[name])
        assert pipe.twist and all(n["estimates_twist"] for n in pipe.nodes)
        s = pipe.grid
        for kap, psi_deg, tau0, dt in ((0.004, 0.0, 0.005, 0.0), (0.003, 37.0, -0.003, 12.0), (0.0025, -120.0, 0.01, -8.0), (0.0, 0.0, 0.004, 5.0)):
            psi = math.radians(psi_deg)
            kv = (kap * math.cos(psi), kap * math.sin(psi))
            r = pipe.reconstruct(twisted_bend(pipe, kv, tau0, 0.0, dt))
            note("twist: tau per node vs tau (relative)", max(abs(st["twist_rate"] - tau0) for st in r["nodes"]) / abs(tau0))
            note("twist: node psi vs -tau s' (rad)", float(np.max(np.abs(r["twist_angle"] + tau0 * r["s_prime"]))))
            note("twist: temperature B3/K_T vs dT (K)", max(abs(st["temperature_term"] / pipe.k_t - dt) for st in r["nodes"]))
            p = np.column_stack([r["x"], r["y"], r["z"]])
            if kap == 0.0:
                circle = np.outer(s, [0.0, 1.0, 0.0])
            else:
                u = np.array([math.cos(psi), 0.0, math.sin(psi)])
                circle = np.outer((1.0 - np.cos(kap * s)) / kap, u) + np.outer(np.sin(kap * s) / kap, [0.0, 1.0, 0.0])
            note("twist: constant bend in a twisting fiber, circle out (mm)", np.max(np.linalg.norm(p - circle, axis=1)))
            # the same frames read with the twist assumed zero miss by far
            if name == "mcf-7core-helical" and kap > 0.0:
                zero = dict(sensors[name])
                zero["reconstruction"] = {**zero["reconstruction"], "twist": "zero"}
                rz = Pipeline(zero).reconstruct(twisted_bend(pipe, kv, tau0, 0.0, dt))
                pz = np.column_stack([rz["x"], rz["y"], rz["z"]])
                worst["twist: zero reading of a twisting fiber, smallest tip miss (mm)"] = min(
                    worst.get("twist: zero reading of a twisting fiber, smallest tip miss (mm)", np.inf),
                    float(np.linalg.norm(pz[-1] - circle[-1])),
                )

    # per-core optics: the centre core's K_T sets the temperature column entry
    opt = Pipeline(sensors["mcf4-core-optics"])
    for n in opt.nodes:
        note("core optics: reference row vs [0, 0, 8.1e-6/6.45e-6]", np.max(np.abs(n["A"][0] - [0.0, 0.0, 8.1e-6 / 6.45e-6])))

    if verbose:
        for key, val in worst.items():
            print(f"  {key:60s} {val:.3e}")
    return worst


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    paths = [root / "sensors" / n for n in ("reference-cdm.yaml", "reference-cdm-design.yaml", "two-fiber-five-node.yaml")]
    print("self-checks, planar sliding not-a-knot/extend:")
    worst = self_check(paths)
    print("self-checks, variants and spatial:")
    worst.update(self_check_extensions(root))
    print("self-checks, multicore fibers:")
    worst.update(self_check_multicore(root))
    limits = {
        "GL vs scipy quad: centreline (mm)": 1e-11,
        "GL vs closed-form arc (mm)": 1e-11,
        "batch vs per-frame: centreline (mm)": 1e-11,
        "batch vs per-frame: node k": 1e-15,
        "parabola weights vs CubicSpline.integrate": 1e-12,
        "CubicSpline(3 points) vs interpolating parabola": 1e-12,
        "profile, 1 node: constant": 0.0,
        "profile linear vs np.interp (+ end lines)": 1e-15,
        "profile natural vs 2nd-derivative system (relative)": 1e-12,
        "profile not_a_knot/constant vs CubicSpline + held ends": 0.0,
        "planar variants: constant bend in, arc out (mm)": 1e-11,
        "bonded: s' - (L - s)": 0.0,
        "Bishop walk vs circle, constant curvature vector (mm)": 1e-12,
        "Bishop walk: |Y Y^T - I| at the tip": 1e-13,
        # not the walk: the wavelengths are rounded to f64 (an ulp of 1540 nm is 2.3e-13 nm,
        # 1.5e-16 of it against strains ~1e-3: ~1e-13 relative in kappa), and a relative
        # curvature error e moves the tip by about e * kappa L^2 / 2 = e * 68 mm.
        "needle: constant bend in, circle out (mm)": 5e-11,
        "Bishop walk: step halved (mm)": 1e-12,
        "Bishop walk (Gauss) vs DOP853 5e-14 (mm)": 1e-11,
        "Bishop walk on a planar profile vs planar quadrature (mm)": 1e-12,
        "Bishop walk on a planar profile: |z| (mm)": 0.0,
        "reference_core: |M A - I|": 1e-13,
        "common_mode: |M A - I|": 1e-13,
        "reference_core: row 3 of M on non-reference cores": 0.0,
        # wavelength round-off again: lever arms of 0.02-0.035 mm give strains ~1e-4, so an
        # ulp of the wavelength is ~1e-12 of kappa, times kappa L^2/2 = 80-240 mm
        "multicore: heated constant bend in, circle out (mm)": 2e-9,
        "multicore: temperature B3/K_T vs dT (K)": 1e-9,
        # the twist's round-off (an ulp of the wavelength against helix stretches ~1e-6:
        # ~1e-10 of tau) turns the bends by psi ~ 1e-10 rad, ~1e-9 of the 400 mm tip
        "multicore (twist estimated): heated constant bend in, circle out (mm)": 1e-8,
        "reference_core with twist: |M A - I|": 1e-11,
        "multicore: tip angle vs kappa L (rad)": 1e-11,
        # arms of 0.01-0.05 mm at angles theta(s) of up to ~1000 rad: round-off of theta
        "helix: sinc mean vs 48-point Gauss-Legendre mean (mm)": 1e-15,
        "helix: sinc mean vs scipy quad mean (mm)": 1e-15,
        "helix: |lever arm| vs 0.035 sinc(pi/3) (mm)": 1e-17,
        "helix: lever arm direction vs theta(s_j) (rad)": 1e-12,
        "core optics: reference row vs [0, 0, 8.1e-6/6.45e-6]": 0.0,
        # wavelength round-off (~1e-16 relative) against helix stretches of ~1e-6
        "twist: tau per node vs tau (relative)": 1e-8,
        "twist: node psi vs -tau s' (rad)": 1e-8,
        "twist: temperature B3/K_T vs dT (K)": 1e-8,
        "twist: constant bend in a twisting fiber, circle out (mm)": 1e-8,
    }
    limits.update({k: 1e-13 for k in worst if k.startswith("profile integral vs quad")})
    bad = [k for k, lim in limits.items() if worst.get(k, 0.0) > lim]
    # a twisting fiber read as untwisted must miss: the estimate is needed
    if worst.get("twist: zero reading of a twisting fiber, smallest tip miss (mm)", 0.0) < 1.0:
        bad.append("twist: zero reading of a twisting fiber, smallest tip miss (mm)")
    if bad:
        print("FAILED:", bad)
        sys.exit(1)
    print("ok")
