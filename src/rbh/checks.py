"""The assembled model checked once: finite, and within the range floating point can carry.

Every entry of a configuration may pass its own check (a positive area, a
positive mass) and the model derived from them still be unusable:
``support.area = 1e300`` gives an infinite stiffness, ``masses.m_o =
"1e-300 kg"`` a stiffness-to-mass ratio that overflows, ``load.Q = 1e308`` a
layer stress beyond the largest double.  :func:`check_system` looks at the
assembled matrices and the static load once, where the system is built
(:meth:`rbh.machine.Machine.system`), and refuses such a model with the
configuration field that made it so.

The bounds are about representability, not about physics: a squared
natural frequency k/m up to :data:`MAX_RATE2` (rad/s)^2 (about 1e50 Hz)
leaves every product the analyses form (omega^2 M, omega^4, determinants of
4x4 matrices) finite; a static force up to :data:`MAX_FORCE` keeps every
stress and strain finite.  A soft link lost in round-off against a stiff one
is *not* refused: that is a legitimate limit case (a free-floating housing).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .errors import InputError
from .units import si_magnitude

__all__ = ["MAX_FORCE", "MAX_RATE2", "check_frequency", "check_system", "ensure_checked", "responsible_field"]

#: Largest k/m or (c/m)^2 accepted, (rad/s)^2.
MAX_RATE2 = 1e100
#: Largest static force accepted, N.
MAX_FORCE = 1e100

#: link name -> the configuration section it comes from
_SECTION = {
    "bearing": "bearing",
    "support": "support",
    "inner-contact": "bearing",
    "outer-contact": "bearing",
    "cage": "extended.cage",
}


def responsible_field(raw: Mapping[str, Any] | None, section: str | None) -> str:
    """The entry of ``section`` (None: of any section) farthest from 1 in SI, on a log scale.

    The likeliest cause of an overflow in what was derived from the section.
    """
    if section is None:
        sections = [k for k, v in (raw or {}).items() if isinstance(v, Mapping)]
    else:
        sections = [section]
    best, name = -1.0, section or "config"
    for sec in sections:
        node: Any = raw or {}
        for part in sec.split("."):
            node = node.get(part, {}) if isinstance(node, Mapping) else {}
        if not isinstance(node, Mapping):
            continue
        for key, value in node.items():
            mag = si_magnitude(value)
            if mag is None or mag == 0 or not math.isfinite(mag):
                continue
            score = abs(math.log10(mag))
            if score > best:
                best, name = score, f"{sec}.{key}"
    return name


def _mass_field(node: str) -> str:
    return f"masses.m_{node}" if node in ("i", "o") else f"extended.m_{node}"


def _omegas(system, machine) -> np.ndarray:
    """0 Hz and the top of the machine's FRF band: where frequency-dependent links are looked at."""
    fmax = getattr(getattr(machine, "frf", None), "fmax", 0.0) or 0.0
    return np.array([0.0, 2 * np.pi * fmax]) if fmax > 0 else np.array([0.0])


def check_system(system, machine=None) -> None:
    """Refuse a system whose matrices or load are not finite or overflow-prone.

    Parameters
    ----------
    system : rbh.system.System
    machine : rbh.machine.Machine, optional
        Where the system came from: its raw configuration names the field.

    Raises
    ------
    InputError
        Naming the configuration field responsible.
    """
    raw = getattr(machine, "raw", None)
    omega = _omegas(system, machine)
    for link in system.links:
        section = _SECTION.get(link.name, link.name)
        for what, coef in (("stiffness", link.stiffness), ("damping", link.damping)):
            with np.errstate(all="ignore"):
                # a constant coefficient is the same at every omega: look at it once
                values = coef.constant if coef.is_constant else np.asarray(coef(omega))
            if not np.all(np.isfinite(values)):
                field = responsible_field(raw, section)
                raise InputError(
                    field,
                    _given(raw, field),
                    f"a value giving a finite {link.name} {what} (the derived {what} is not finite)",
                )
    M = system.M
    with np.errstate(all="ignore"):
        if system.is_constant:  # assembled once, and kept for the analyses (System.constant_matrices)
            _, C, K = (np.abs(a) for a in system.constant_matrices())
        else:
            K = np.abs(system.K(omega)).max(axis=0)
            C = np.abs(system.C(omega)).max(axis=0)
        m = np.diag(M)
        rate2 = np.maximum(np.diag(K) / m, (np.diag(C) / m) ** 2)
    ok = np.isfinite(rate2) & (rate2 <= MAX_RATE2)
    for j, dof in enumerate(system.dofs if not ok.all() else ()):  # the names only when one fails
        if not ok[j]:
            node = dof.split("_", 1)[1]
            # the term that overflowed: k/m, or (c/m)^2 (then the damping is to blame, not the stiffness)
            with np.errstate(all="ignore"):
                by_damping = not (K[j, j] / m[j] >= (C[j, j] / m[j]) ** 2)
            coef = C[j, j] if by_damping else K[j, j]
            # a tiny mass or a huge link: blame whichever is farther from its usual scale (c enters squared)
            m_score = abs(math.log10(m[j]))
            c_score = abs(math.log10(coef)) if np.isfinite(coef) and coef > 0 else math.inf
            if m_score >= (c_score if by_damping else c_score / 2):
                field = _mass_field(node)
                value = system.masses[node]
            else:
                what = "damping" if by_damping else "stiffness"
                link = max(
                    (lk for lk in system.links if node in (lk.a, lk.b)),
                    key=lambda lk: np.abs(getattr(lk, what)(omega)).max(),
                )
                field = responsible_field(raw, _SECTION.get(link.name, link.name))
                value = _given(raw, field)
            raise InputError(
                field,
                value,
                f"a value giving k/m and (c/m)^2 below {MAX_RATE2:.0e} (rad/s)^2 at "
                f"{dof} (got {rate2[j]:.3g}): the model would overflow floating point",
            )
    load = np.array(list(system.static_load.values()), dtype=float)
    if load.size and not (np.all(np.isfinite(load)) and np.abs(load).max() <= MAX_FORCE):
        raise InputError(
            "load.Q",
            _given(raw, "load.Q"),
            f"a static load of at most {MAX_FORCE:.0e} N "
            "(larger forces overflow the stresses and strains derived from them)",
        )


#: key in a system's cache: :func:`check_system` passed for it
CHECKED = "check-system-passed"


def ensure_checked(system, machine=None) -> None:
    """:func:`check_system`, once per system (its cache remembers a pass).

    For the analyses of a system built by hand (a :class:`~rbh.system.System`
    from the Python API): :meth:`rbh.machine.Machine.system` checks its own
    and marks them, so that they are not looked at twice.
    """
    if CHECKED not in system.cache:
        check_system(system, machine)
        system.cache[CHECKED] = True


def constant_systems_ok(M, C, K):
    """Which stacked constant systems (N, n, n) :func:`check_system` would pass, without building messages.

    For constant coefficients the check reduces to finite matrices (a
    non-finite link coefficient leaves its entries non-finite) and the
    per-DOF rate bound; the static load is not looked at (the caller's
    variants share it).  A False entry is to be rebuilt with the check, which
    names the field.
    """
    with np.errstate(all="ignore"):
        finite = np.isfinite(K).all(axis=(1, 2)) & np.isfinite(C).all(axis=(1, 2)) & np.isfinite(M).all(axis=(1, 2))
        m = np.diagonal(M, axis1=1, axis2=2)
        rate2 = np.maximum(
            np.abs(np.diagonal(K, axis1=1, axis2=2)) / m, (np.abs(np.diagonal(C, axis1=1, axis2=2)) / m) ** 2
        )
        return finite & (np.isfinite(rate2) & (rate2 <= MAX_RATE2)).all(axis=1)


def check_frequency(f_hz: float, system, field: str) -> None:
    """Refuse an analysis frequency at which omega^2 M or omega C overflows (``--frequency "1e308 Hz"``)."""
    w = 2 * math.pi * float(f_hz)
    m = max(system.masses.values())
    if not (math.isfinite(w) and w * w <= MAX_RATE2):
        raise InputError(
            field,
            f_hz,
            f"a frequency below {math.sqrt(MAX_RATE2) / (2 * math.pi):.1e} Hz (omega^2 m overflows beyond it)",
        )
    if not math.isfinite(w * w * m):
        raise InputError(field, f_hz, "a frequency at which omega^2 m is finite")


def _given(raw, field: str):
    node: Any = raw or {}
    for part in field.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return "(derived)"
        node = node[part]
    return node
