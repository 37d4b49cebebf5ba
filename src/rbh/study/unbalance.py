"""The ``unbalance`` output of a sweep: the synchronous response of every design at every speed.

The residual unbalance is the configuration's ``[unbalance]`` section (the
:class:`rbh.analysis.unbalance_spec.UnbalanceSpec` of ``rbh unbalance``),
per design: a varied rotor mass changes U = m e of an eccentricity or a grade.
For constant real designs the forward rotating force U Omega^2 (F_x = U Omega^2
e^{i phi}, F_y = -i F_x) is solved at all speeds of all designs at once
(:func:`rbh.analysis.batch.synchronous_response`, the stacked D(Omega) of
eq. 5), and the critical speeds of every design are refined together
(:func:`rbh.analysis.criticals.batch_criticals`).  Other designs
(frequency-dependent or hysteretic layers) go through the one-design
:func:`rbh.analysis.unbalance.unbalance_response`, design by design.

Forces.  The links attached to a DOF carry away from it ((K + i Omega C) Q)_j
= (F + Omega^2 M Q)_j (its equation of motion): for the unbalance node that is
the force through the bearing, and summed over the x (and the y) DOFs of every
free node it is the force into the foundation, since the internal links'
forces cancel in pairs (Newton's third law) and leave the ground links'.
Both are reported like ``rbh unbalance`` as the semi-major axis of the
rotating force vector.  The orbit semi-major axes are those of
:func:`rbh.analysis.synchronous.orbit_axes`.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MISSING, InputError

__all__ = [
    "PATHS",
    "add_to_dataset",
    "allocate",
    "attributes",
    "batched",
    "bytes_per_design",
    "check",
    "moments",
    "nodes_of",
    "one_design",
    "result_bytes_per_design",
]


def max_criticals(p) -> int:
    """Critical speeds kept per design (the ``critical`` dimension: one per DOF); ``n_criticals`` counts all."""
    return max(1, p.n_dofs)


_MISSING = "an [unbalance] section with grade (e.g. 'G6.3'), eccentricity or moment"


def nodes_of(dofs) -> tuple[str, ...]:
    """The free nodes of a DOF list (``x_i, y_i, x_o, y_o`` -> ``i, o``)."""
    return tuple(dict.fromkeys(d.split("_", 1)[1] for d in dofs))


def check(machine, system, speeds_hz, operating):
    """Validate the unbalance inputs of a sweep on its base design: (speeds (ns,), operating or None).

    The same rules as :func:`rbh.analysis.unbalance.unbalance_response`: at least 3 increasing
    finite speeds >= 0 (rev/s), at most its ``MAX_POINTS``; an operating band 0 < min <= max; an
    ``[unbalance]`` section whose node is a free node; a grade needs its service speed.
    """
    from ..analysis.unbalance import MAX_POINTS

    spec = machine.extras.get("unbalance")
    if spec is None:
        raise InputError("unbalance", MISSING, _MISSING)
    if speeds_hz is None:
        raise InputError("speeds_hz", MISSING, "the shaft speeds of the unbalance output, rev/s")
    try:
        speeds = np.atleast_1d(np.asarray(speeds_hz, dtype=float))
    except (TypeError, ValueError):
        raise InputError("speeds_hz", speeds_hz, "at least 3 increasing speeds >= 0, rev/s") from None
    if speeds.size > MAX_POINTS:
        raise InputError("speeds_hz", f"{speeds.size} speeds", f"at most {MAX_POINTS} speeds")
    if (
        speeds.ndim != 1
        or speeds.size < 3
        or not np.all(np.isfinite(speeds))
        or speeds[0] < 0
        or np.any(np.diff(speeds) <= 0)
    ):
        raise InputError("speeds_hz", _short(speeds), "at least 3 increasing finite speeds >= 0, rev/s")
    from ..checks import check_frequency

    check_frequency(float(speeds[-1]), system, "speeds_hz")  # Omega^2 M would overflow: a range error, not a resonance
    if operating is not None:
        try:
            lo, hi = (float(v) for v in operating)
        except (TypeError, ValueError):
            raise InputError("operating", operating, "a band (min, max) of speeds, rev/s") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise InputError("operating", operating, "a band of speeds 0 < min <= max, e.g. '1450:1550 rpm'")
        operating = (lo, hi)
    free = [n for n in system.nodes if n not in system.fixed]
    if spec.node not in free:
        raise InputError("unbalance.node", spec.node, "a free node of the model, one of " + ", ".join(free))
    spec.moment_kg_m(machine.masses, None if operating is None else operating[1])  # a grade without its speed fails
    return speeds, operating


def _short(speeds: np.ndarray) -> str:
    if speeds.size <= 6:
        return ", ".join(f"{v:g}" for v in speeds.ravel())
    return f"{speeds.size} speeds from {speeds.ravel()[0]:g}"


#: Values of the ``unbalance_path`` variable: how a design's response was computed, and why.
PATHS = (
    "batched: stacked D(Omega) of constant real designs",
    "one design: unbalance_response (coefficients depend on frequency)",
    "one design: unbalance_response (complex, hysteretic, coefficients)",
)


def allocate(p, N: int, out: dict) -> None:
    """Add the unbalance arrays of N designs to ``out`` (NaN where nothing is found)."""
    ns, n, nn = p.speeds_hz.size, p.n_dofs, len(nodes_of(p.dofs))
    out["unbalance_amplitude_m"] = np.full((N, ns, n), np.nan)
    out["unbalance_major_m"] = np.full((N, ns, nn), np.nan)
    out["unbalance_force_foundation_n"] = np.full((N, ns), np.nan)
    out["unbalance_force_bearing_n"] = np.full((N, ns), np.nan)
    for k in ("unbalance_moment_kg_m", "unbalance_max_major_m", "unbalance_max_speed_rpm"):
        out[k] = np.full(N, np.nan)
    out["unbalance_max_force_foundation_n"] = np.full(N, np.nan)
    out["n_criticals"] = np.zeros(N, dtype=np.int64)
    out["unbalance_path"] = np.zeros(N, dtype=np.int8)  # PATHS: how each design was solved
    names = ["critical_speed_rpm", "critical_amplification_factor", "critical_peak_major_m"]
    if p.operating is not None:
        names += ["critical_separation_margin", "critical_required_margin", "critical_ok"]
        out["unbalance_band_max_major_m"] = np.full(N, np.nan)
        out["unbalance_band_max_force_foundation_n"] = np.full(N, np.nan)
    for k in names:
        out[k] = np.full((N, max_criticals(p)), np.nan)


def bytes_per_design(p) -> int:
    """Working memory of one design's unbalance output in a chunk, bytes (the stacked D is bounded apart)."""
    ns, n, nn = p.speeds_hz.size, p.n_dofs, len(nodes_of(p.dofs))
    # the response to the force pattern and its scaled copy (complex), the stored amplitudes, orbits and
    # forces, and the orbit temporaries
    return ns * (2 * 16 * n + 8 * (n + nn + 2) + 4 * 8 * nn)


def result_bytes_per_design(p) -> int:
    """Bytes of one design's unbalance output in the result."""
    ns, n, nn = p.speeds_hz.size, p.n_dofs, len(nodes_of(p.dofs))
    return 8 * (ns * (n + nn + 2) + 6 + 6 * max_criticals(p))


def _unit_force(p, spec) -> np.ndarray:
    """(n,) complex: the force pattern e^{i phi} (1, -i) on the unbalance node's x, y."""
    f = np.zeros(p.n_dofs, dtype=complex)
    f[p.dofs.index(f"x_{spec.node}")] = np.exp(1j * spec.phase)
    f[p.dofs.index(f"y_{spec.node}")] = -1j * np.exp(1j * spec.phase)
    return f


def moments(p, spec, m_node: np.ndarray) -> np.ndarray:
    """U (kg m) of designs whose unbalance node has the masses ``m_node`` (N,): the spec's own rule."""
    service = None if p.operating is None else p.operating[1]
    m_node = np.asarray(m_node, dtype=float)
    if spec.moment is not None or spec.mass is not None:
        return np.full(m_node.shape, spec.moment_kg_m({spec.node: 1.0}, service))
    # U = m e (eccentricity) or m G / Omega_max (grade): linear in the rotor mass
    return m_node * spec.moment_kg_m({spec.node: 1.0}, service)


def batched(p, spec, M, C, K, U, idx, out: dict) -> None:
    """Unbalance response of the constant designs ``idx`` of a chunk (stacked M, C, K, moments U (N,))."""
    from ..analysis import batch
    from ..analysis.criticals import batch_criticals
    from ..analysis.synchronous import orbit_axes

    if not idx.size:
        return
    speeds = p.speeds_hz
    omega = 2 * np.pi * speeds
    unit = _unit_force(p, spec)
    # linear in the force: the response to the pattern, scaled by U omega^2 per design and speed
    amp = U[:, None] * omega[None, :] ** 2
    try:
        Q = batch.synchronous_response(M, C, K, omega, unit) * amp[:, :, None]
    except np.linalg.LinAlgError:
        Q = np.full((M.shape[0], speeds.size, p.n_dofs), np.nan + 0j)  # named below, with the design and speed
    bad = ~np.all(np.isfinite(Q), axis=2)
    if bad.any():
        d, k = np.argwhere(bad)[0]
        raise InputError(
            "speeds_hz",
            float(speeds[k]),
            f"speeds where D(Omega) is regular (design {int(idx[d])} has no finite response at "
            f"{60 * speeds[k]:.6g} rpm: an undamped resonance, or a free body at rest)",
        )
    out["unbalance_moment_kg_m"][idx] = U
    _store(p, spec, Q, amp, unit, M, omega, idx, out)

    jx, jy = p.dofs.index(f"x_{spec.node}"), p.dofs.index(f"y_{spec.node}")

    def evaluate(ci, s):
        w = 2 * np.pi * np.asarray(s, dtype=float)
        q = batch.synchronous_response(M[ci], C[ci], K[ci], w[:, None], unit)[:, 0] * (U[ci] * w**2)[:, None]
        return orbit_axes(q[:, jx], q[:, jy])[0]

    major = orbit_axes(Q[..., jx], Q[..., jy])[0]
    crit = batch_criticals(speeds, major, evaluate)
    _store_criticals(p, crit, idx, out)


def _store(p, spec, Q, amp, unit, M, omega, idx, out: dict) -> None:
    """Amplitudes, orbits and forces of response Q (N, ns, n) to the force amp (N, ns) x unit (n,)."""
    from ..analysis.synchronous import orbit_axes, vector_amplitude

    nodes = nodes_of(p.dofs)
    out["unbalance_amplitude_m"][idx] = np.abs(Q)
    for k, node in enumerate(nodes):
        jx, jy = p.dofs.index(f"x_{node}"), p.dofs.index(f"y_{node}")
        out["unbalance_major_m"][idx, :, k] = orbit_axes(Q[..., jx], Q[..., jy])[0]
    # what the links carry away from the DOFs: (K + i omega C) Q = F + omega^2 M Q (the equations of motion),
    # for the bearing the unbalance node's x and y, for the foundation the sums over the x and the y DOFs
    W = np.zeros((4, p.n_dofs))
    W[0, p.dofs.index(f"x_{spec.node}")] = W[1, p.dofs.index(f"y_{spec.node}")] = 1.0
    for node in nodes:
        W[2, p.dofs.index(f"x_{node}")] = W[3, p.dofs.index(f"y_{node}")] = 1.0
    WM = np.einsum("rk,dkj->djr", W, M)  # (N, n, 4)
    carried = amp[:, :, None] * (W @ unit) + omega[None, :, None] ** 2 * np.matmul(Q, WM)
    out["unbalance_force_bearing_n"][idx] = vector_amplitude(carried[..., 0:2])
    out["unbalance_force_foundation_n"][idx] = vector_amplitude(carried[..., 2:4])
    _headline(p, spec, idx, out)


def _headline(p, spec, idx, out: dict) -> None:
    """The worst orbit of the unbalance node over the speeds (grid point, as ``rbh unbalance`` reports it)."""
    k_node = nodes_of(p.dofs).index(spec.node)
    major = out["unbalance_major_m"][idx, :, k_node]
    ff = out["unbalance_force_foundation_n"][idx]
    k = np.argmax(major, axis=1)
    out["unbalance_max_major_m"][idx] = np.take_along_axis(major, k[:, None], 1)[:, 0]
    out["unbalance_max_speed_rpm"][idx] = 60 * p.speeds_hz[k]
    out["unbalance_max_force_foundation_n"][idx] = ff.max(axis=1)
    if p.operating is not None:
        inband = (p.speeds_hz >= p.operating[0]) & (p.speeds_hz <= p.operating[1])
        if inband.any():
            out["unbalance_band_max_major_m"][idx] = major[:, inband].max(axis=1)
            out["unbalance_band_max_force_foundation_n"][idx] = ff[:, inband].max(axis=1)


def _store_criticals(p, crit, idx, out: dict) -> None:
    """Criticals (per design, lists of dicts of batch_criticals) with the margins of ``rbh unbalance``."""
    from ..analysis.criticals import required_margin, separation_margin

    for d, found in zip(idx, crit, strict=True):
        out["n_criticals"][d] = len(found)
        for r, c in enumerate(found[: max_criticals(p)]):
            af = c["amplification_factor"]
            out["critical_speed_rpm"][d, r] = 60 * c["speed_hz"]
            out["critical_amplification_factor"][d, r] = np.nan if af is None else af
            out["critical_peak_major_m"][d, r] = c["peak"]
            if p.operating is not None:
                lo, hi = p.operating
                s = c["speed_hz"]
                sm = float(separation_margin(s, lo, hi))
                req = required_margin(af, s < lo)
                inside = lo <= s <= hi
                ok = (not inside and sm >= req) or (inside and af is not None and af < 2.5)
                out["critical_separation_margin"][d, r] = sm
                out["critical_required_margin"][d, r] = req
                out["critical_ok"][d, r] = float(ok)


def one_design(p, machine, system, d: int, out: dict) -> None:
    """Design ``d`` of a chunk through the one-design :func:`rbh.analysis.unbalance.unbalance_response`."""
    from ..analysis.synchronous import vector_amplitude
    from ..analysis.unbalance import unbalance_response

    spec = machine.extras.get("unbalance")
    if spec is None:
        raise InputError("unbalance", MISSING, _MISSING)
    res = unbalance_response(system, spec, p.speeds_hz, p.operating, masses=machine.masses)
    out["unbalance_path"][d] = 1 if not system.is_constant else 2
    nodes = nodes_of(p.dofs)
    for j, dof in enumerate(p.dofs):
        axis, node = dof.split("_", 1)
        out["unbalance_amplitude_m"][d, :, j] = np.abs((res.X if axis == "x" else res.Y)[node])
    for k, node in enumerate(nodes):
        out["unbalance_major_m"][d, :, k] = res.orbit(node)[0]
    out["unbalance_force_foundation_n"][d] = res.force_foundation_n
    out["unbalance_force_bearing_n"][d] = vector_amplitude(res.forces["bearing_total"])
    out["unbalance_moment_kg_m"][d] = res.moment_kg_m
    idx = np.array([d])
    _headline(p, spec, idx, out)
    out["n_criticals"][d] = len(res.criticals)
    for r, c in enumerate(res.criticals[: max_criticals(p)]):
        af = c["amplification_factor"]
        out["critical_speed_rpm"][d, r] = c["speed_rpm"]
        out["critical_amplification_factor"][d, r] = np.nan if af is None else af
        out["critical_peak_major_m"][d, r] = c["peak"]
        if p.operating is not None:
            out["critical_separation_margin"][d, r] = c["separation_margin"]
            out["critical_required_margin"][d, r] = c["required_margin"]
            out["critical_ok"][d, r] = float(c["ok"])


#: Variables of the output: name -> (extra dims, attributes).
VARIABLES = {
    "unbalance_amplitude_m": (
        ["speed_hz", "dof"],
        {"units": "m", "long_name": "synchronous response amplitude |Q| of each DOF (half the peak-to-peak)"},
    ),
    "unbalance_major_m": (["speed_hz", "node"], {"units": "m", "long_name": "orbit semi-major axis of each node"}),
    "unbalance_force_foundation_n": (
        ["speed_hz"],
        {"units": "N", "long_name": "force into the foundation (amplitude, semi-major axis)"},
    ),
    "unbalance_force_bearing_n": (
        ["speed_hz"],
        {"units": "N", "long_name": "force through the links of the unbalance node (amplitude, semi-major axis)"},
    ),
    "unbalance_moment_kg_m": ([], {"units": "kg m", "long_name": "residual unbalance U = m e"}),
    "unbalance_max_major_m": ([], {"units": "m", "long_name": "largest orbit semi-major of the unbalance node"}),
    "unbalance_max_speed_rpm": (
        [],
        {"units": "rev/min", "long_name": "speed of the largest orbit (grid point)"},
    ),
    "unbalance_max_force_foundation_n": ([], {"units": "N", "long_name": "largest force into the foundation"}),
    "unbalance_band_max_major_m": (
        [],
        {"units": "m", "long_name": "largest orbit semi-major in the operating band (grid points)"},
    ),
    "unbalance_band_max_force_foundation_n": (
        [],
        {"units": "N", "long_name": "largest foundation force in the operating band (grid points)"},
    ),
    "n_criticals": ([], {"units": "1", "long_name": "critical speeds found in the speed range"}),
    "unbalance_path": (
        [],
        {
            "units": "1",
            "long_name": "how the design's unbalance response was computed",
            "flag_values": np.arange(len(PATHS), dtype=np.int8),
            "flag_meanings": "batched one_design_frequency_dependent one_design_complex",
            "note": "; ".join(f"{j}: {m}" for j, m in enumerate(PATHS)),
        },
    ),
    "critical_speed_rpm": (
        ["critical"],
        {"units": "rev/min", "long_name": "critical speed (refined peak of the orbit)", "note": "NaN: none"},
    ),
    "critical_amplification_factor": (
        ["critical"],
        {"units": "1", "long_name": "amplification factor N_c / (N_2 - N_1), half power (API 684)"},
    ),
    "critical_peak_major_m": (["critical"], {"units": "m", "long_name": "orbit semi-major at the critical"}),
    "critical_separation_margin": (
        ["critical"],
        {"units": "1", "long_name": "separation margin from the operating band (0.2 = 20 %)"},
    ),
    "critical_required_margin": (
        ["critical"],
        {"units": "1", "long_name": "separation margin API 684 asks for, given AF"},
    ),
    "critical_ok": (["critical"], {"units": "1", "long_name": "1: the critical clears the band, 0: too close"}),
}


def add_to_dataset(p, arrays, put, coords: dict) -> None:
    """Put the unbalance variables of a plan's arrays (``put(name, arr, extra_dims, attrs)``)."""
    coords["speed_hz"] = ("speed_hz", p.speeds_hz, {"units": "rev/s", "long_name": "shaft speed"})
    coords["speed_rpm"] = ("speed_hz", 60 * p.speeds_hz, {"units": "rev/min"})
    coords["node"] = ("node", list(nodes_of(p.dofs)))
    coords["critical"] = ("critical", np.arange(1, max_criticals(p) + 1))
    coords.setdefault("dof", ("dof", list(p.dofs)))
    for name, (dims, attrs) in VARIABLES.items():
        if name in arrays:
            put(name, arrays[name], dims, attrs)


def attributes(machine, keys, operating) -> tuple[tuple[str, object], ...]:
    """Dataset attributes of the unbalance output: the residual unbalance (of design 0) and the band."""
    spec = machine.extras["unbalance"]
    varied = [k for k in keys if k.startswith("unbalance.")]
    out = [
        ("unbalance", spec.describe() + (f" (design 0; varied: {', '.join(varied)})" if varied else "")),
        ("unbalance_node", spec.node),
        ("unbalance_phase_deg", math.degrees(spec.phase)),
    ]
    if operating is not None:
        out += [("operating_min_rpm", 60 * operating[0]), ("operating_max_rpm", 60 * operating[1])]
    return tuple(out)
