"""Batched evaluation of support-layer designs: designs are a leading array axis.

All designs of one *category* (one base machine: masses, bearing, layer type and
material) differ only in their layer.  The system without the layer (the
*rest*: masses, bearing) is assembled once; each design contributes its layer's
dynamic stiffness Z_d(omega) = k*_d(omega) + i omega c_d on the housing DOFs,
from a single call of its geometry's ``stiffness_from_moduli`` on every modulus it
needs (speed grid, operating band, temperature table), so that the only Python
work per design is that one call and its static strain check.  Everything else
is stacked arrays: D = D_rest + Z (designs, speeds, n, n), one batched solve.

Metrics per design (the names the constraints and objectives use):

``margin``
    smallest separation margin of a critical speed (refined peak of the
    unbalance response at the shaft node, :mod:`rbh.analysis.unbalance`) from
    the operating band; +inf without a critical in the sweep.
``api_margin``
    smallest (margin - margin API 684 requires for the critical's AF).
``foundation_force``
    largest force amplitude into the foundation over the operating band, N.
``amplitude``
    largest orbit semi-major axis of the shaft node over the band, m.
``static_deflection``
    deflection of the layer under the static load Q, m (the whole of Q passes
    through the layer, the only link to ground).
``strain``
    the layer's static design strain (its geometry's ``strains``).
``temperature``
    steady layer temperature (K; mean, or peak with ``[thermal] modulus_at = "peak"``) of the coupled
    self-heating fixed point
    (:mod:`rbh.analysis.thermal`) at the band speed of largest loss; +inf
    under thermal runaway.  Its modulus-temperature dependence is tabulated
    on ``temperatures`` points between the face temperature and the limit and
    interpolated linearly (its tolerance), the root refined by linear
    interpolation inside the first bracket.

Two evaluation paths, chosen per category (``method="auto"``):

* constant coefficients (a frequency-independent layer, hysteretic or
  viscous, on a frequency-independent rest): the designs' M, C, K are
  stacked as (N, n, n) and go through :mod:`rbh.analysis.batch` -- one
  batched eigen-decomposition and modal expansion (self-checked against a
  direct solve), evaluated on the speed grid and in the band, the critical
  speeds refined by bisection on the analytic slope of the orbit amplitude
  (exact between grid points); the static deflection is
  :func:`rbh.analysis.batch.static_deflection` of the stacked K(0).
* frequency-dependent layers (material laws, DMA tables; ``method="direct"``
  for any category): no constant state matrix exists, so the response is a
  batched direct solve of D = D_rest + Z over designs and speeds (written
  here: :mod:`rbh.analysis.batch` solves constant systems only), and between
  grid speeds (refinement of peaks and half-power points) the layer's Z_d is
  interpolated linearly in omega -- exact for frequency-independent layers,
  an approximation (the speed step) otherwise.  Designs whose modal expansion
  fails its self-check take this path too.

The modal path's response is :mod:`rbh.design.modal_response`, the temperature
metric :mod:`rbh.design.layer_temperature`.

Per design in Python on both paths: building the layer (``dataclasses.replace``),
its ``stiffness_from_moduli`` call and its strain law (``static_report``: each
layer type has its own strain definitions); and the self-heating fixed point
(``temperature``) is a direct solve at every tabulated temperature, since the
modulus changes with temperature and no one expansion serves them.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from ..analysis import batch
from ..analysis.thermal import DEFAULT_LIMIT_K
from ..analysis.unbalance import (
    batch_criticals,
    orbit_axes,
    required_margin,
    separation_margin,
    system_arrays,
    unbalance_force,
)
from ..errors import InputError, RbhWarning
from ..materials import Moduli, NoShift
from ..system import System
from .layer_temperature import _slab_temperature, layer_temperatures  # noqa: F401  (_slab_temperature: re-export)
from .modal_response import response_modal

__all__ = ["Category", "METHODS", "METRICS", "evaluate_designs"]

#: metric -> (unit, sense of "better" when used as an objective: +1 larger is better, -1 smaller)
METRICS = {
    "margin": ("-", +1),
    "api_margin": ("-", +1),
    "foundation_force": ("N", -1),
    "amplitude": ("m", -1),
    "static_deflection": ("m", -1),
    "strain": ("-", -1),
    "temperature": ("K", -1),
}

#: evaluation paths of :func:`evaluate_designs` (see the module notes)
METHODS = ("auto", "direct")

_CHUNK_POINTS = 80_000  # (designs x speeds) per batched solve: (chunk, speeds, n, n) complex stays ~tens of MB


def _mod_concat(parts):
    return Moduli(
        np.concatenate([p.E for p in parts]),
        np.concatenate([p.G for p in parts]),
        np.concatenate([p.bulk_compliance for p in parts]),
    )


class Category:
    """One base machine whose layer is varied: the rest system, forcing and modulus tables.

    Parameters
    ----------
    machine : rbh.machine.Machine
        Its support must be a layer (shear-pad, compression-pad, bushing).
    speeds_hz : ndarray
        Speed grid of the critical-speed search, rev/s.
    band_hz : ndarray
        Speeds of the operating band where forces, amplitudes and losses are taken, rev/s.
    U : float
        Residual unbalance, kg m; ``node``, ``phase`` of the unbalance.
    thermal : ThermalSettings or None
        None: no temperature metric.
    temperatures : int
        Points of the temperature table.
    """

    def __init__(self, machine, speeds_hz, band_hz, U, node="i", phase=0.0, thermal=None, temperatures=61, label=None):
        self.machine = machine
        self.label = label or {}
        support = machine.support
        if not hasattr(support, "stiffness_from_moduli") or getattr(support, "fixed", False):
            raise InputError(
                "support.type",
                getattr(support, "kind", type(support).__name__),
                "a layer (shear-pad, compression-pad, bushing) for rbh design",
            )
        system = machine.system()
        links = [lk for lk in system.links if lk.name != "support"]
        self.rest = System(dict(system.masses), links, system.fixed, dict(system.static_load), dict(system.info))
        self.n = self.rest.n
        self.jo = self.rest.dofs.index("x_o")
        self.ji = self.rest.index(f"x_{node}", "unbalance.node")
        self.speeds = np.asarray(speeds_hz, dtype=float)
        self.band = np.asarray(band_hz, dtype=float)
        self.omega = 2 * np.pi * self.speeds
        self.omega_band = 2 * np.pi * self.band
        self.U, self.node, self.phase = U, node, phase
        self.load = np.zeros(2)
        for dof, v in system.static_load.items():
            self.load[0 if dof.startswith("x_") else 1] += v
        support_link = next(lk for lk in system.links if lk.name == "support")
        #: constant coefficients: the designs go through rbh.analysis.batch's modal expansion
        self.modal = self.rest.is_constant and support_link.is_constant
        # static: K(0) of the rest (storage part) and the load vector, for the batched static solve
        self.K0_rest = np.array(self.rest.K(0.0)[0].real)
        self.f_static = self.rest.static_force()
        self.ju = self.rest.index(f"x_{node}", "unbalance.node")  # the unbalance node (also the response node)
        self._rest_constant = self.rest.is_constant
        comps = self.rest.components()
        #: groups of DOFs the direct solve decouples (None: one dense solve)
        self.blocks = comps if len(comps) > 1 else None
        self.D_rest = self._rest_dynamic(self.omega)
        self.D_band = self._rest_dynamic(self.omega_band)
        self.F = unbalance_force(self.rest, node, U, phase, self.omega)
        self.F_band = unbalance_force(self.rest, node, U, phase, self.omega_band)
        material = support.material
        self.material = material
        self.viscous = support.damping_law != "hysteretic"
        self.thermal = thermal
        parts = [material.moduli(np.array([0.0])), material.moduli(self.omega), material.moduli(self.omega_band)]
        self.T_table = None
        if thermal is not None:
            amb = thermal.ambient
            if amb is None:
                amb = material.service_temperature if material.service_temperature is not None else 293.15
            self.T1 = thermal.housing_temperature if thermal.housing_temperature is not None else amb
            self.T2 = thermal.foundation_temperature if thermal.foundation_temperature is not None else amb
            rng = getattr(material.shift, "valid_range", None)
            self.limit = thermal.limit if thermal.limit is not None else (rng[1] if rng else DEFAULT_LIMIT_K)
            self.T_table = np.linspace(min(self.T1, self.T2), self.limit, temperatures)
            shifts = not isinstance(material.shift, NoShift) and not self.viscous
            for T in self.T_table:
                m = material.at_temperature(T) if shifts else material
                parts.append(m.moduli(self.omega_band))
        self.moduli = _mod_concat(parts)
        self.n_speed, self.n_band = self.omega.size, self.omega_band.size

    def _rest_dynamic(self, omega):
        w = np.asarray(omega, dtype=float)[:, None, None]
        if self._rest_constant:  # assembled once: the refinement calls this at every iteration
            M, C, K = self._mck
            return K + 1j * w * C - w**2 * M
        a = system_arrays(self.rest, omega)
        return a["K"] + 1j * w * a["C"] - w**2 * self.rest.M

    def force(self, omega):
        """The unbalance force (P, n) at speeds ``omega`` (P,) rad/s (as :func:`unbalance_force`)."""
        F = np.zeros((omega.size, self.n), dtype=complex)
        amp = self.U * omega**2 * np.exp(1j * self.phase)
        F[:, self.ju] = amp
        F[:, self.ju + 1] = -1j * amp
        return F

    @property
    def _mck(self):
        if not hasattr(self, "_mck_cache"):
            self._mck_cache = self.rest.constant_matrices()
        return self._mck_cache

    def variant(self, values: dict):
        """The layer with continuous ``values`` (dataclass fields of the support, SI) replaced."""
        support = self.machine.support
        if not values:
            return support
        extra = {}
        if getattr(support, "kind", None) == "shear-pad" and support.material is not None:
            extra = {"E": None, "nu": None, "eta": None}  # the scalars are derived from the material again
        return dataclasses.replace(support, **values, **extra)

    def layer_arrays(self, supports):
        """Per design: Z over speeds (N, ns, 2), over the band (N, nb, 2), over T (N, nT, nb, 2); static k (N, 2);
        the layer's constant stiffness k* (N, 2) and viscous damping c (N, 2) (zero for the hysteretic law)."""
        N = len(supports)
        Zs = np.empty((N, self.n_speed, 2), dtype=complex)
        Zb = np.empty((N, self.n_band, 2), dtype=complex)
        nT = 0 if self.T_table is None else self.T_table.size
        ZT = np.empty((N, nT, self.n_band, 2), dtype=complex) if nT else None
        k0 = np.empty((N, 2))
        kc = np.empty((N, 2), dtype=complex)
        cv = np.zeros((N, 2))
        for d, s in enumerate(supports):
            k = s.stiffness_from_moduli(self.moduli)
            k0[d] = k[0].real
            kc[d] = k[0]  # at 0 Hz: the constant k* of a frequency-independent layer
            if self.viscous:
                c = s.viscous_damping(self.machine.masses)
                cv[d] = c
                kc[d] = k0[d]
                Zs[d] = k0[d] + 1j * self.omega[:, None] * c
                Zb[d] = k0[d] + 1j * self.omega_band[:, None] * c
                if nT:
                    ZT[d] = Zb[d][None]
            else:
                i0 = 1
                Zs[d] = k[i0 : i0 + self.n_speed]
                i0 += self.n_speed
                Zb[d] = k[i0 : i0 + self.n_band]
                i0 += self.n_band
                if nT:
                    ZT[d] = k[i0:].reshape(nT, self.n_band, 2)
        return Zs, Zb, ZT, k0, kc, cv

    def static_housing(self, k0):
        """Static deflection (N, 2) of the housing, i.e. of the layer, from K(0) q = f of every design (batched)."""
        K0 = np.repeat(self.K0_rest[None], k0.shape[0], axis=0)
        jo = self.jo
        K0[:, jo, jo] += k0[:, 0]
        K0[:, jo + 1, jo + 1] += k0[:, 1]
        q = batch.static_deflection(K0, self.f_static)
        return q[:, jo : jo + 2]

    def matrices(self, kc, cv):
        """Stacked (M, C, K), each (N, n, n), of designs with constant layers k* (N, 2), c (N, 2)."""
        M, C, K = self._mck
        N = kc.shape[0]
        hysteretic = not self.viscous
        K = np.repeat(np.asarray(K)[None], N, axis=0).astype(complex if hysteretic or np.iscomplexobj(K) else float)
        C = np.repeat(np.asarray(C)[None], N, axis=0)
        jo = self.jo
        for j in (0, 1):
            K[:, jo + j, jo + j] += kc[:, j] if np.iscomplexobj(K) else kc[:, j].real
            C[:, jo + j, jo + j] += cv[:, j]
        return np.broadcast_to(M, K.shape), C, K

    def _solve(self, D_rest, Z, F):
        """Q for D = D_rest (.., n, n) + diag(Z) on the housing DOFs; Z (.., 2), F (.., n).

        The layer adds to the diagonal only, so D decouples as D_rest does (:meth:`System.components`:
        x and y of an isotropic or orthotropic machine): blocks of two DOFs are solved in closed form
        (Cramer's rule, elementwise over designs and speeds), larger ones by LAPACK.
        """
        jo = self.jo
        if self.blocks is None:
            shape = np.broadcast_shapes(Z.shape[:-1], D_rest.shape[:-2], F.shape[:-1])
            D = np.array(np.broadcast_to(D_rest, shape + D_rest.shape[-2:]))
            D[..., jo, jo] += Z[..., 0]
            D[..., jo + 1, jo + 1] += Z[..., 1]
            Q = np.linalg.solve(D, np.broadcast_to(F, shape + F.shape[-1:])[..., None])[..., 0]
        else:
            parts = {}

            def entry(i, j):
                d = D_rest[..., i, j]
                return d + Z[..., i - jo] if i == j and jo <= i <= jo + 1 else d

            for block in self.blocks:
                if len(block) == 2:
                    p, q = block
                    a, b, c, d = entry(p, p), entry(p, q), entry(q, p), entry(q, q)
                    det = a * d - b * c
                    parts[p] = (d * F[..., p] - b * F[..., q]) / det
                    parts[q] = (a * F[..., q] - c * F[..., p]) / det
                else:
                    shape = np.broadcast_shapes(Z.shape[:-1], D_rest.shape[:-2], F.shape[:-1])
                    D = np.stack(
                        [np.stack([np.broadcast_to(entry(i, j), shape) for j in block], axis=-1) for i in block],
                        axis=-2,
                    )
                    Fb = np.broadcast_to(F[..., block], shape + (len(block),))
                    X = np.linalg.solve(D, Fb[..., None])[..., 0]
                    parts.update({k: X[..., r] for r, k in enumerate(block)})
            shape = np.broadcast_shapes(*(v.shape for v in parts.values()))
            Q = np.empty(shape + (self.n,), dtype=complex)
            for k, v in parts.items():
                Q[..., k] = v
        if not np.all(np.isfinite(Q)):
            raise InputError(
                "speed",
                "the speed grid",
                "speeds away from an undamped resonance of a design (D is singular there: add damping)",
            )
        return Q


def _interp_Z(speeds, Zs, idx, s):
    """Z of designs ``idx`` at speeds ``s``, linear in speed between the grid points."""
    j = np.minimum(np.maximum(speeds.searchsorted(s) - 1, 0), speeds.size - 2)
    w = ((s - speeds[j]) / (speeds[j + 1] - speeds[j]))[:, None]
    return (1 - w) * Zs[idx, j] + w * Zs[idx, j + 1]


def _response_direct(cat: Category, Zs, Zb, idx=None):
    """Grid amplitude, criticals, band response by the batched direct solve of D_rest + Z (any layer)."""
    if idx is not None:
        Zs, Zb = Zs[idx], Zb[idx]
    Q = cat._solve(cat.D_rest[None], Zs, cat.F[None])
    amp = orbit_axes(Q[..., cat.ji], Q[..., cat.ji + 1])[0]

    def evaluate(j, s):
        s = np.asarray(s, dtype=float)
        w = 2 * np.pi * s
        q = cat._solve(cat._rest_dynamic(w), _interp_Z(cat.speeds, Zs, j, s), cat.force(w))
        return orbit_axes(q[:, cat.ji], q[:, cat.ji + 1])[0]

    crit = batch_criticals(cat.speeds, amp, evaluate)
    Qb = cat._solve(cat.D_band[None], Zb, cat.F_band[None])
    return amp, crit, Qb[..., cat.ji : cat.ji + 2], Qb[..., cat.jo : cat.jo + 2]


def evaluate_designs(cat: Category, values_list: list[dict], operating, need_temperature: bool, method: str = "auto"):
    """Metrics (dict of arrays over designs) of the layers ``cat.variant(v)`` for v in ``values_list``.

    ``method``: ``"auto"`` (the modal expansion of :mod:`rbh.analysis.batch` for constant-coefficient
    categories, the direct solve otherwise) or ``"direct"`` (the direct solve for every category; the
    reference of the benchmark).  Also ``"path"``: per design, ``"modal"`` or ``"direct"``.
    """
    if method not in METHODS:
        raise InputError("method", method, "one of " + ", ".join(METHODS))
    N = len(values_list)
    out = {k: np.full(N, np.nan) for k in METRICS}
    out["critical_rpm"] = [None] * N
    path = np.full(N, "direct", dtype=object)
    lo, hi = operating
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RbhWarning)  # validity warnings of thousands of trial layers
        supports = [cat.variant(v) for v in values_list]
    strains = np.empty(N)
    modal = cat.modal and method == "auto"
    chunk = max(1, _CHUNK_POINTS // (cat.n_speed * max(1, cat.n // 4) ** 2))
    if modal or (cat.blocks is not None and max(map(len, cat.blocks)) <= 2):
        # their largest temporaries are (designs, speeds, 2n) complex (modal) or a few (designs, speeds) per
        # 2x2 block (closed-form solve), a quarter of the dense solve's (.., n, n) with LAPACK's copies:
        # four times the designs per chunk, in the same memory
        chunk *= 4
    for start in range(0, N, chunk):
        sl = slice(start, min(N, start + chunk))
        sup = supports[sl]
        Zs, Zb, ZT, k0, kc, cv = cat.layer_arrays(sup)
        qs = cat.static_housing(k0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RbhWarning)  # strain above the allowable: a constraint, not a warning
            strains[sl] = [s.static_report(q, k * q)["strain"] for s, q, k in zip(sup, qs, k0, strict=True)]
        out["static_deflection"][sl] = np.hypot(qs[:, 0], qs[:, 1])
        if modal:
            amp, crit, qu, qo, ok = response_modal(cat, kc, cv)
            bad = np.flatnonzero(~ok)
            if bad.size:
                _, crit_d, qu_d, qo_d = _response_direct(cat, Zs, Zb, bad)
                qu[bad], qo[bad] = qu_d, qo_d
                for j, d in enumerate(bad):
                    crit[d] = crit_d[j]
            path[sl] = np.where(ok, "modal", "direct")
        else:
            amp, crit, qu, qo = _response_direct(cat, Zs, Zb)
        fo = Zb * qo
        out["foundation_force"][sl] = orbit_axes(fo[..., 0], fo[..., 1])[0].max(axis=1)
        out["amplitude"][sl] = orbit_axes(qu[..., 0], qu[..., 1])[0].max(axis=1)
        _margins(crit, start, lo, hi, out)
        if need_temperature and cat.T_table is not None:
            out["temperature"][sl] = layer_temperatures(cat, sup, Zb, ZT, qo)
    out["strain"] = strains
    out["path"] = path
    return out


def _margins(crit, start: int, lo: float, hi: float, out: dict) -> None:
    """Smallest separation margin and smallest margin over the API requirement of every design, all at once."""
    n_per = np.array([len(cs) for cs in crit])
    for d in np.flatnonzero(n_per == 0):
        out["margin"][start + d] = math.inf  # no critical in the sweep
        out["api_margin"][start + d] = math.inf
    for d, cs in enumerate(crit):
        out["critical_rpm"][start + d] = [60 * c["speed_hz"] for c in cs]
    has = np.flatnonzero(n_per)
    if not has.size:
        return
    flat = [c for cs in crit for c in cs]
    nc = np.array([c["speed_hz"] for c in flat])
    sm = separation_margin(nc, lo, hi)
    req = np.array([required_margin(c["amplification_factor"], c["speed_hz"] < lo) for c in flat])
    first = np.r_[0, np.cumsum(n_per)[:-1]][has]  # each design's first critical in the flat list
    out["margin"][start + has] = np.minimum.reduceat(sm, first)
    out["api_margin"][start + has] = np.minimum.reduceat(sm - req, first)
