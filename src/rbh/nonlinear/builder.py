"""The nonlinear model of a :class:`rbh.machine.Machine`: :func:`build_model`.

The machine's core :class:`rbh.system.System` less the stiffness of the
links that carry the bearing (the ``bearing`` link of the 4-DOF model, the
``inner-contact`` and ``outer-contact`` links of the extended model), with
Hertzian contacts in their place: the bearing model's own constants, or the
``[nonlinear]`` section's (``K_n = "from-k_b"``: matched to the linear
bearing's stiffness along the load).  The model itself is
:class:`rbh.nonlinear.model.NonlinearModel`.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import MISSING, InputError
from ..system import Coefficient2x2, Link, System, dof_names
from .contact import HertzContact
from .model import ContactLink, NonlinearModel
from .settings import MODES, NonlinearSettings

__all__ = ["build_model"]

_BEARING_ATTRS = ("Z", "exponent", "K_n", "radial_clearance")


def _contact_from_bearing(bearing) -> HertzContact | None:
    if not all(hasattr(bearing, a) for a in _BEARING_ATTRS):
        return None
    return HertzContact(
        int(bearing.Z),
        float(bearing.K_n),
        float(bearing.exponent),
        float(bearing.radial_clearance),
        float(getattr(bearing, "contact_angle", 0.0) or 0.0),
        getattr(bearing, "cage_speed_ratio", None),
        source=f"[bearing] model = {_bearing_model_name(bearing)!r}",
    )


def _bearing_model_name(bearing) -> str:
    name = getattr(bearing, "model", None)
    if not isinstance(name, str) and hasattr(bearing, "describe"):
        name = bearing.describe().get("model")
    return name if isinstance(name, str) else type(bearing).__name__


def _constant_matrices(system: System, settings: NonlinearSettings):
    """Real constant K, C of the linear part; evaluated at ``linearize_at`` when they depend on frequency."""
    K0 = system.K(0.0)[0]
    if system.is_constant and np.all(K0.imag == 0) and np.all(system.C(0.0)[0].imag == 0):
        return K0.real, system.C(0.0)[0].real, None
    if settings.linearize_at_hz is None:
        raise InputError(
            "nonlinear.linearize_at",
            MISSING,
            "a frequency at which to evaluate the frequency-dependent or hysteretic support "
            "coefficients (the time-domain model needs constant viscous ones), e.g. '68 Hz', or a "
            "viscous damping law (support.damping = 'paper' or 'equivalent-viscous')",
        )
    w = 2 * np.pi * settings.linearize_at_hz
    Kw, Cw = system.K(w)[0], system.C(w)[0]
    # the loss stiffness Im K(w) dissipates per cycle at w what a dashpot Im K(w)/w does
    return Kw.real, Cw.real + Kw.imag / w, settings.linearize_at_hz


#: links of the extended model (:mod:`rbh.extended`) that split the bearing, and their share of its
#: compliance as a function of the inner share s (their info ``inner_share``)
_SPLIT_LINKS = {"inner-contact": lambda s: s, "outer-contact": lambda s: 1.0 - s}


def _bearing_links(system: System, machine) -> list[tuple[Link, float]]:
    """The links of the linear System that carry the bearing stiffness, with their compliance shares.

    The 4-DOF model: the ``bearing`` link (share 1).  The extended model:
    ``inner-contact`` i-r (share s) and ``outer-contact`` r-o (1 - s), in
    series through the ball set.  Any other assembly is refused.
    """
    names = {link.name: link for link in system.links}
    if "bearing" in names:
        return [(names["bearing"], 1.0)]
    if all(k in names for k in _SPLIT_LINKS):
        out = []
        for name, share in _SPLIT_LINKS.items():
            link = names[name]
            s = link.info.get("inner_share")
            if not (isinstance(s, float | int) and 0.0 < s < 1.0):
                raise ValueError(f"the {name} link carries no inner_share in (0, 1): {s!r}")
            out.append((link, float(share(s))))
        return out
    raise InputError(
        "model.dofs",
        machine.dofs,
        "a model whose bearing stiffness sits in a 'bearing' link between the shaft and the housing "
        "(dofs = 4) or in the extended model's inner-contact / outer-contact links (dofs = 'extended'): "
        "the nonlinear model replaces those by the Hertzian contacts",
    )


def _deflection(a, b, system: System, dofs) -> np.ndarray:
    """``B`` (2, n) of the deflection node a minus node b (a fixed node contributes nothing)."""
    B = np.zeros((2, len(dofs)))
    for sign, node in ((1.0, a), (-1.0, b)):
        if node is not None and node not in system.fixed:
            x, y = dof_names(node)
            B[0, dofs.index(x)] = sign
            B[1, dofs.index(y)] = sign
    return B


def build_model(machine, settings: NonlinearSettings | None = None, mode: str | None = None) -> NonlinearModel:
    """The nonlinear model of a :class:`rbh.machine.Machine`, for every ``[model] dofs`` rbh assembles.

    The Hertzian contacts replace the stiffness of the links that carry the
    bearing: the ``bearing`` link of the 4-DOF model, the ``inner-contact``
    and ``outer-contact`` links of the extended model (each its share of the
    bearing's law, :class:`ContactLink`).  Their damping and every other
    link stay linear.

    Parameters
    ----------
    machine : Machine
        Its ``[nonlinear]`` section (``machine.extras["nonlinear"]``) gives
        the mode, the excitation and — when the bearing model does not carry
        them — the contact constants.
    settings : NonlinearSettings, optional
        Overrides the machine's section.
    mode : str, optional
        Overrides the contact mode.
    """
    settings = settings or machine.extras.get("nonlinear") or NonlinearSettings()
    system = machine.system()
    blinks = _bearing_links(system, machine)
    if len(blinks) > 1 and _contact_from_bearing(machine.bearing) is not None:
        ext = machine.extras.get("extended")
        if ext is not None and ext.inner_share is not None:
            raise InputError(
                "extended.inner_share",
                ext.inner_share,
                "no value here: with the [bearing] model's Hertz constants the nonlinear model splits the "
                "contacts by those of the inner and the outer raceway (equal element loads)",
            )

    contact = _contact_from_bearing(machine.bearing)
    if contact is not None:
        given = settings.contact_keys_given()
        if given:
            raise InputError(
                f"nonlinear.{given[0]}",
                getattr(settings, given[0]),
                "no value here: the [bearing] model gives the contact constants",
            )
    else:
        contact = _contact_from_settings(settings)

    # the linear part: the contacts' stiffness goes, their damping (C_b, or C_b / s and C_b / (1 - s)) stays
    # (replace(), not Link(...): every other field is kept; the static law and the report go with the
    # stiffness, since the contacts F_c carry the static load in this model)
    split = {link.name for link, _ in blinks}
    links = [
        replace(link, name=f"{link.name} damping", stiffness=Coefficient2x2.zero(), static_deflection=None, report=None)
        if link.name in split
        else link
        for link in system.links
    ]
    reduced = System(dict(system.masses), links, system.fixed, dict(system.static_load), dict(system.info))
    K, C, lin_at = _constant_matrices(reduced, settings)
    dofs = system.dofs
    n = len(dofs)
    # the rings' relative displacement: the shaft end of the first link minus the housing end of the last
    B = _deflection(blinks[0][0].a, blinks[-1][0].b, system, dofs)
    contact_links = tuple(
        ContactLink(link.name, _deflection(link.a, link.b, system, dofs), share, (link.a, link.b))
        for link, share in blinks
    )

    unb = np.zeros(n, dtype=complex)
    if settings.unbalance > 0:
        x, y = dof_names(settings.unbalance_node)
        if x not in dofs:
            raise InputError("nonlinear.unbalance_node", settings.unbalance_node, "a free node (it is fixed)")
        a = settings.unbalance * np.exp(1j * settings.unbalance_phase)
        unb[dofs.index(x)] += a
        unb[dofs.index(y)] += -1j * a  # sin(theta) = Re(-i e^{i theta})
    forcing = np.zeros(n, dtype=complex)
    for j, h in enumerate(machine.forcing):
        if h.dof not in dofs:
            raise InputError(f"forcing.{j}.dof", h.dof, "a free DOF, one of " + ", ".join(dofs))
        forcing[dofs.index(h.dof)] += h.amplitude * np.exp(1j * h.phase)

    cage_angle = settings.cage_angle if settings.cage_angle is not None else machine.load.angle
    # the bearing's damping C_b: the first link's times its share (the split keeps c / k equal at both contacts)
    bd = blinks[0][0].damping(0.0)[0].real * blinks[0][1]
    Kb = blinks[0][0].stiffness(0.0)[0].real * blinks[0][1]
    if len(blinks) == 1:
        part = "core System without the bearing stiffness (C_b kept)"
    else:
        part = "core System without the stiffness of the " + " and ".join(sorted(split)) + " links (their damping kept)"
    info = {"linear part": part, "support": system.info.get("support", {})}
    if "extended" in system.info:
        info["extended"] = system.info["extended"]
    if lin_at is not None:
        info["linear coefficients evaluated at"] = f"{lin_at} Hz (loss stiffness as equivalent viscous)"
    model = NonlinearModel(
        tuple(dofs),
        reduced.M,
        C,
        K,
        B,
        contact,
        reduced.static_force(),
        unb,
        forcing,
        mode or settings.mode,
        float(cage_angle),
        settings,
        reduced,
        bd,
        info,
        contact_links,
    )
    if mode is not None and mode not in MODES:
        raise InputError("mode", mode, "one of " + ", ".join(MODES))
    if settings.K_n == "from-k_b":
        model = _match_linear_stiffness(model, Kb)
    # the linear system used for linearisation keeps the original contact links (replaced by K_t there)
    return replace(
        model,
        linear_system=System(
            dict(system.masses), list(system.links), system.fixed, dict(system.static_load), dict(system.info)
        ),
    )


def _contact_from_settings(s: NonlinearSettings) -> HertzContact:
    if s.Z is None:
        raise InputError(
            "nonlinear.Z", MISSING, "the number of rolling elements (the [bearing] model gives no contact constants)"
        )
    if s.K_n is None:
        raise InputError("nonlinear.K_n", MISSING, "a load-deflection constant (e.g. '8e9 N/m^1.5') or 'from-k_b'")
    K_n = 1.0 if s.K_n == "from-k_b" else s.K_n  # placeholder until matched to K_b
    return HertzContact(
        int(s.Z),
        float(K_n),
        1.5 if s.exponent is None else s.exponent,
        0.0 if s.clearance is None else s.clearance,
        0.0 if s.contact_angle is None else s.contact_angle,
        s.cage_speed_ratio,
        source="[nonlinear] contact constants",
    )


def _match_linear_stiffness(model: NonlinearModel, Kb: np.ndarray) -> NonlinearModel:
    """K_n such that the bearing's tangent stiffness along the load equals the linear bearing's K_b (2, 2) there."""
    from scipy.optimize import brentq

    load = model.static_force
    a_side = np.clip(model.B, 0, None) @ load
    mag = float(np.hypot(*a_side))
    if mag == 0:
        raise InputError(
            "nonlinear.K_n", "from-k_b", "a static load on the shaft (K_n is matched to K_b at the static load)"
        )
    e = a_side / mag
    target = float(e @ Kb @ e)
    mode = "cage-averaged" if model.mode == "rotating-cage" else model.mode

    def mismatch(log_kn):
        m = replace(model, contact=replace(model.contact, K_n=float(np.exp(log_kn))))
        return math.log(float(e @ m.tangent_stiffness(mode=mode) @ e) / target)

    # the tangent stiffness grows monotonically with K_n.  Start from one element carrying the load
    # (k = n Q / delta) and bracket in log K_n by factors of 4, downwards first: softer contacts load more
    # elements, stiffer ones may leave a frozen cage with a single loaded element and no lateral stiffness.
    n_exp = model.contact.exponent
    delta = n_exp * mag / target
    x0 = math.log(mag / delta**n_exp)

    cause = []

    def safe(x):
        try:
            return mismatch(x)
        except InputError as exc:
            if exc.field == "nonlinear.clearance":
                cause.append(exc)
            return None
        except np.linalg.LinAlgError:
            return None

    m0 = safe(x0)
    if m0 is None and cause:
        raise cause[-1]
    if m0 is None:
        raise InputError(
            "nonlinear.K_n", "from-k_b", f"a K_b ({target:.4g} N/m) that the contacts can match at this load"
        )
    step = -math.log(4.0) if m0 > 0 else math.log(4.0)
    lo = hi = x0
    for _ in range(40):
        x1 = hi + step
        m1 = safe(x1)
        if m1 is None and cause:
            raise cause[-1]
        if m1 is None:
            raise InputError(
                "nonlinear.K_n", "from-k_b", f"a K_b ({target:.4g} N/m) that the contacts can match at this load"
            )
        if (m1 > 0) != (m0 > 0):
            lo, hi = sorted((hi, x1))
            break
        hi = x1
    else:
        raise InputError("nonlinear.K_n", "from-k_b", f"a K_b ({target:.4g} N/m) that Hertz contacts can match")
    kn = float(np.exp(brentq(mismatch, lo, hi, xtol=1e-12)))
    contact = replace(
        model.contact,
        K_n=kn,
        source=f"[nonlinear] with K_n matched to K_b = {target:.6g} N/m along the load (from-k_b)",
    )
    return replace(model, contact=contact)
