"""The nonlinear model's contact law as functions of the state and the phase, for the harmonic balance and the shooting.

:class:`rbh.nonlinear.model.NonlinearModel` gives its contact force by
:meth:`~rbh.nonlinear.model.NonlinearModel.bearing` (batched over states,
at a cage angle).  The harmonic balance, its stability analysis and the
shooting need it as a function of the phase ``tau = omega_0 t`` of the
fundamental instead, in the model's contact mode:

``periodic_nonlinearity``, ``periodic_force``
    ``g(q (N, n), tau (N,))``: batched over the AFT samples (force and
    tangent stiffness, or the force alone for residual-only evaluations);
``pointwise_nonlinearity``, ``pointwise_force``
    ``g1(q (n,), tau)``: one state, without the batching machinery, for
    integrators that call it thousands of times;
``periodic_switching``
    the contact gaps whose sign changes are contact changes (the events of
    the shooting's integration).

Each takes the model and returns the function; the model's methods of the
same names call them.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable

import numpy as np

from .contact import HertzContact

if TYPE_CHECKING:
    from .model import NonlinearModel

__all__ = [
    "periodic_force",
    "periodic_nonlinearity",
    "periodic_switching",
    "pointwise_force",
    "pointwise_nonlinearity",
]


def periodic_nonlinearity(model: NonlinearModel, mode: str | None = None, subharmonic: int = 1) -> Callable:
    """``g(q (N, n), tau (N,)) -> (f (N, n), K (N, n, n))`` for the harmonic balance.

    ``tau = omega_0 t`` is the phase of the fundamental omega_0 =
    omega / subharmonic.  In the rotating-cage mode the excitation omega
    is the ball-pass frequency, so theta_c = theta_0 + subharmonic tau / Z.
    """
    mode = mode or model.mode
    if mode == "rotating-cage":
        model.cage_speed_ratio()
        Z = model.contact.Z

        def g(q, tau):
            return model.bearing(q, model.cage_angle + subharmonic * np.asarray(tau) / Z, mode="frozen")
    else:

        def g(q, tau):
            return model.bearing(q, mode=mode)

    return g


def periodic_force(model: NonlinearModel, mode: str | None = None, subharmonic: int = 1) -> Callable:
    """``g(q (N, n), tau (N,)) -> f (N, n)``: the force of :func:`periodic_nonlinearity` alone.

    For the residual-only evaluations of the harmonic balance (line
    search, checks), which do not need the tangent stiffness.
    """
    mode = mode or model.mode
    contacts = model.link_contacts
    if mode == "rotating-cage":
        model.cage_speed_ratio()
    Z = model.contact.Z

    def g(q, tau):
        q = np.asarray(q, dtype=float)
        f = 0.0
        for B, c in contacts:
            d = q @ B.T
            if mode == "cage-averaged":
                F = c.averaged_force(d[..., 0], d[..., 1])
            else:
                theta = model.cage_angle
                if mode == "rotating-cage":
                    theta = theta + subharmonic * np.asarray(tau, dtype=float) / Z
                F = c.force(d[..., 0], d[..., 1], theta)
            f = f + F @ B
        return f

    return g


def pointwise_nonlinearity(model: NonlinearModel, mode: str | None = None, subharmonic: int = 1) -> Callable:
    """``g1(q (n,), tau) -> (f (n,), K (n, n))``: :func:`periodic_nonlinearity` for one state, lean.

    The same law for a single state without the batching machinery, for
    integrators that call it thousands of times (the shooting).
    """
    mode = mode or model.mode
    contacts = model.link_contacts
    if len(contacts) == 1:
        return _pointwise_link(model, *contacts[0], mode, subharmonic)
    if mode == "cage-averaged":
        parts = [_pointwise_link(model, B, c, mode, subharmonic) for B, c in contacts]

        def g1(q, tau):
            f, K = parts[0](q, tau)
            for part in parts[1:]:
                f2, K2 = part(q, tau)
                f, K = f + f2, K + K2
            return f, K

        return g1
    return _pointwise_links(model, mode, subharmonic)


def pointwise_force(model: NonlinearModel, mode: str | None = None, subharmonic: int = 1) -> Callable:
    """``f1(q (n,), tau) -> f (n,)``: the force of :func:`pointwise_nonlinearity` without its stiffness.

    For the state integration of the shooting, whose right-hand side
    needs the force alone: the stiffness is half of the cage-averaged
    quadrature and most of the frozen law's arithmetic.
    """
    mode = mode or model.mode
    contacts = model.link_contacts
    if mode == "cage-averaged":
        rows = [(B[0].copy(), B[1].copy(), c) for B, c in contacts]

        def f1(q, tau):
            f = None
            for bx, by, c in rows:
                fx, fy = c.averaged_force_one(float(bx @ q), float(by @ q))
                part = fx * bx + fy * by
                f = part if f is None else f + part
            return f

        return f1
    return _pointwise_links(model, mode, subharmonic, force_only=True)


def _pointwise_links(model: NonlinearModel, mode: str, subharmonic: int, force_only: bool = False) -> Callable:
    """The lean law of several contact links at one cage angle, evaluated together (L links x Z elements).

    The links share the elements (the same angles, exponent and contact
    angle) and differ in K_n and clearance.  The approach of element j in
    link l is ``u = P q`` with ``P = cos(theta_j) B_l[0] + sin(theta_j)
    B_l[1]`` (L Z, n), so the force is ``P^T Q(u)`` and the stiffness
    ``P^T diag(k(u)) P``: a few array operations for all L Z contacts,
    since the per-call overhead, not the arithmetic, is what the
    shooting pays for.
    """
    contacts = model.link_contacts
    c0 = model.contact
    Bs = np.stack([B for B, _ in contacts])  # (L, 2, n)
    L, _, n_dof = Bs.shape
    Z = c0.Z
    ca = math.cos(c0.contact_angle)
    n = c0.exponent
    kf = np.repeat([c.K_n * ca for _, c in contacts], Z)
    kk = n * kf * ca
    cr = np.repeat([c.radial_clearance for _, c in contacts], Z)
    tol = 1e-12 * np.max(np.abs(cr))
    offsets = c0.element_offsets

    def projection(theta):
        cs, sn = np.cos(theta + offsets), np.sin(theta + offsets)
        return (cs[None, :, None] * Bs[:, None, 0, :] + sn[None, :, None] * Bs[:, None, 1, :]).reshape(L * Z, n_dof)

    P0 = projection(model.cage_angle)

    def g1(q, tau):
        P = projection(model.cage_angle + subharmonic * tau / Z) if mode == "rotating-cage" else P0
        u = P @ q
        raw = u - cr
        eps = 1e-12 * np.max(np.abs(u)) + tol  # round-off of a touching element is not a contact
        delta = np.where(raw > eps, raw, 0.0) * ca
        p = np.sqrt(delta) if n == 1.5 else (np.where(delta > 0, 1.0, 0.0) if n == 1.0 else delta ** (n - 1.0))
        return (kf * delta * p) @ P, (P.T * (kk * p)) @ P

    if force_only:

        def f1(q, tau):
            P = projection(model.cage_angle + subharmonic * tau / Z) if mode == "rotating-cage" else P0
            u = P @ q
            raw = u - cr
            eps = 1e-12 * np.max(np.abs(u)) + tol
            delta = np.where(raw > eps, raw, 0.0) * ca
            q_el = delta * np.sqrt(delta) if n == 1.5 else (delta if n == 1.0 else delta**n)
            return (kf * q_el) @ P

        return f1
    return g1


def _pointwise_link(model: NonlinearModel, B: np.ndarray, c: HertzContact, mode: str, subharmonic: int) -> Callable:
    """The lean law of one contact link (see :func:`pointwise_nonlinearity`)."""
    BT = B.T
    if mode == "cage-averaged":

        def g1(q, tau):
            F, K = c.averaged_force_and_stiffness(*(B @ q))
            return BT @ F, BT @ K @ B

        return g1
    ca = math.cos(c.contact_angle)
    kf, kk, n, cr = c.K_n * ca, c.exponent * c.K_n * ca * ca, c.exponent, c.radial_clearance
    offsets = c.element_offsets
    cs0, sn0 = np.cos(model.cage_angle + offsets), np.sin(model.cage_angle + offsets)
    Z = c.Z

    def g1(q, tau):
        if mode == "rotating-cage":
            th = model.cage_angle + subharmonic * tau / Z + offsets
            cs, sn = np.cos(th), np.sin(th)
        else:
            cs, sn = cs0, sn0
        d = B @ q
        raw = d[0] * cs + d[1] * sn - cr
        eps = 1e-12 * (math.hypot(d[0], d[1]) + abs(cr))
        delta = np.where(raw > eps, raw, 0.0) * ca
        p = np.sqrt(delta) if n == 1.5 else (np.where(delta > 0, 1.0, 0.0) if n == 1.0 else delta ** (n - 1.0))
        qe = kf * delta * p
        ke = kk * p
        F = np.array([qe @ cs, qe @ sn])
        kxy = ke @ (cs * sn)
        K = np.array([[ke @ (cs * cs), kxy], [kxy, ke @ (sn * sn)]])
        return BT @ F, BT @ K @ B

    return g1


def periodic_switching(model: NonlinearModel, mode: str | None = None, subharmonic: int = 1) -> Callable:
    """``gaps(q (N, n), tau (N,)) -> (N, k)``: the contact gaps (m) whose sign changes are contact changes.

    Frozen and rotating cage: the approach ``u_j - c_l`` of each element
    in each contact link (k = Z per link); cage-averaged: ``|d_l| - |c_l|``
    per link (contact onset with clearance, loss of full contact with
    preload; k = 1 per link).
    """
    mode = mode or model.mode
    contacts = model.link_contacts
    Z = model.contact.Z

    def gaps(q, tau):
        q = np.asarray(q)
        out = []
        for B, c in contacts:
            d = q @ B.T
            if mode == "cage-averaged":
                out.append((np.hypot(d[..., 0], d[..., 1]) - abs(c.radial_clearance))[..., None])
                continue
            theta = model.cage_angle
            if mode == "rotating-cage":
                theta = theta + subharmonic * np.asarray(tau, dtype=float) / Z
            th = np.asarray(theta)[..., None] + c.element_offsets
            out.append(d[..., 0:1] * np.cos(th) + d[..., 1:2] * np.sin(th) - c.radial_clearance)
        return out[0] if len(out) == 1 else np.concatenate(out, axis=-1)

    return gaps
