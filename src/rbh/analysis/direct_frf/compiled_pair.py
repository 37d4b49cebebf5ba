"""The direct solve of two free nodes with the layer law evaluated by the compiled kernels.

A fractional Zener shear pad or thin-layer bushing, the other links
constant, solved in :mod:`rbh.analysis._numba_laws` with D's constant parts
from the two-node plan (:func:`rbh.analysis.direct_frf.pair_plan._pair_plan`).
"""

from __future__ import annotations

import math

import numpy as np

from ...system import System
from .entries import _LateEntries
from .pair_plan import _KEYS, _pair_plan


def _compiled_pair(
    kernel, system: System, omega: np.ndarray, pos, in_idx, out_idx, *, cache_points, block
) -> "np.ndarray | None":
    """The direct solve by the compiled law kernel (:mod:`rbh.analysis._numba_laws`), or None where it does
    not apply: two free nodes, constant diagonal links but one, a shear pad or thin-layer bushing of a
    fractional Zener material without damping coefficient.

    ``cache_points``: the (inclusive) range of grid sizes whose link values are kept on the system;
    ``block``: frequencies per block of the kernels.
    """
    from ...material_laws import FractionalZener, _fractional_power

    # the constant links' parts of D from the two-node plan (Python numbers, made once per system)
    plan = _pair_plan(system, pos)
    if plan is None or len(plan.varying) != 1:
        return None  # the usual refusal first: x and y coupled, no or a second frequency-dependent link
    link = plan.varying[0]
    spec = getattr(link.stiffness._function, "law_kernel", None)
    if spec is None or link.damping._constant is None:
        return None  # a table, a sum, a frequency-dependent damping
    if any(v for row in link.damping.constant_list[0] for v in row):
        return None
    spec = spec()
    if spec is None:
        return None
    geometry, geo, m = spec
    if type(m) is not FractionalZener:
        return None
    geo = np.array(geo, dtype=float)
    nf = omega.size
    w = np.ascontiguousarray(omega, dtype=float)
    X = np.zeros((nf, len(out_idx), len(in_idx)), dtype=complex)
    plans = []
    for axis in (0, 1):
        cols = [c for c, j in enumerate(in_idx) if j % 2 == axis]
        rows = [r for r, j in enumerate(out_idx) if j % 2 == axis]
        if not cols or not rows:
            continue
        # D's entries: the plan keeps the off-diagonal ones negated (e = 1, 2); the layer enters where its
        # index is among an entry's terms
        kappa, gamma, mu, sign = [], [], [], []
        for e, (k, c, m_e, terms) in enumerate(plan.specs[axis]):
            sg = 1.0 if e in (0, 3) else -1.0
            kappa.append(sg * k)
            gamma.append(sg * c)
            mu.append(m_e)
            sign.append(sg * len(terms))
        pairs = [(r, col, _KEYS.index((out_idx[r] // 2, in_idx[col] // 2))) for r in rows for col in cols]
        wanted = sorted({e for _, _, e in pairs})
        column = {e: j for j, e in enumerate(wanted)}
        kg, ms = np.array([kappa, gamma]), np.array([mu, sign])  # rows of C arrays: contiguous, as the kernel wants
        consts = (kg[0], kg[1], ms[0], ms[1], np.array(wanted, dtype=np.int64))
        plans.append((consts, [(r, col, column[e]) for r, col, e in pairs]))
    # r = (omega tau)^alpha by numpy's vectorised square roots, or log and exp (as
    # FractionalZener.shear_modulus), the rest compiled
    r = np.abs(w)
    r *= m.tau * 10.0 ** m.log10_shift()
    r = _fractional_power(r, m.alpha)
    law = np.array([m.E_0, m.E_inf, math.cos(0.5 * math.pi * m.alpha), math.sin(0.5 * math.pi * m.alpha)])
    elastic, nu_or_k = (0, float(m.nu)) if m.nu is not None else (1, float(m.bulk_modulus))
    nb = min(nf, block)
    G, GK, mu2, y = np.empty((4, nb), dtype=complex)  # contiguous rows
    keep = cache_points[0] <= nf <= cache_points[1] and bool(plans)
    z = np.empty(nf if keep else nb, dtype=complex)  # the layer's k*: kept with the grid's entries
    direct_out = nb == nf and len(plans) == 1 and X.shape[1:] == (1, 1)  # one pair: written straight into X
    outs = [X.reshape(nf, 1) if direct_out else np.empty((nb, plan[0][4].size), dtype=complex) for plan in plans]
    for a in range(0, nf, nb):
        n = min(nb, nf - a)
        if not kernel.moduli_mu(r[a : a + n], law, elastic, nu_or_k, geometry, geo, G, GK, mu2, y):
            return None  # an argument outside the compiled formulas: the numpy path
        for ((kappa, gamma, mu, sign, wanted), pairs), out in zip(plans, outs, strict=True):
            zs = z[a : a + n] if keep else z[:n]
            kernel.layer_pair(
                w[a : a + n], geometry, geo, G[:n], GK[:n], mu2[:n], y[:n], zs, kappa, gamma, mu, sign, wanted, out
            )
            if not direct_out:
                for rr, col, j in pairs:
                    X[a : a + n, rr, col] = out[:n, j]
    if keep:
        # as the numpy path: the grid's link values kept, so that another output, kind or a transmissibility
        # on this grid does not evaluate the law again
        # (the constant links' values are made when the entries are first read: most calls never do)
        values = [(lk, pos.get(lk.a), pos.get(lk.b), (z, z) if lk is link else None) for lk in system.links]
        system.cache["frf-direction-entries"] = (w.tobytes(), _LateEntries(system, w, pos, values))
    return X
