"""The nonlinear rotor-bearing-housing model: linear support + Hertzian bearing contacts.

.. math::

    M \\ddot q + C \\dot q + K q + B^T F_c(B q, \\theta_c(t)) = f_s + f(t)

``M, C, K`` are those of the core :class:`rbh.system.System` with the
bearing's *stiffness* removed (the bearing's viscous damping C_b and the
polyurethane layer K_pu, C_pu stay linear), ``B`` maps the DOFs to the
relative displacement ``d = q_i - q_o`` of the rings, ``F_c`` is the contact
force of :class:`rbh.nonlinear.contact.HertzContact`, ``f_s`` the static load
Q and ``f(t)`` the unbalance (m_u e Omega^2 rotating with the shaft) and the
``[[forcing]]`` harmonic forces.

With ``[model] dofs = "extended"`` (:mod:`rbh.extended`: the ball set r and
the cage c are their own masses) the bearing's contacts are where that model
puts the bearing stiffness: the ``inner-contact`` link i-r and the
``outer-contact`` link r-o become two sets of Z Hertzian contacts
(:class:`ContactLink`), the inner raceway contacts and the outer raceway
contacts of the same elements, in series through the ball set:

.. math::

    M \\ddot q + C \\dot q + K q + \\sum_l B_l^T F_l(B_l q, \\theta_c(t)) = f_s + f(t) ,

with ``F_l`` the contact law of the bearing scaled to the link's share s_l
of the bearing's compliance (s for the inner contacts, 1 - s for the outer
ones): ``K_n,l = K_n / s_l^n`` and clearance ``s_l c_r``.  For a massless ball
set the two sets in series are exactly the bearing's law ``F(q_i - q_o)``
(each element carries the same load through both contacts, deflected in
the ratio s : 1 - s), which is how the linear extended model splits K_b.  The
cage coupling r-c, the contacts' damping C_b / s, C_b / (1 - s) and the
support stay linear.  See ``docs/nonlinear.md``.

How the cage angle ``theta_c`` enters is the *contact mode*:

``frozen``
    ``theta_c`` fixed (default: an element under the load).  The bearing is
    an autonomous nonlinear spring; forced responses are periodic at the
    excitation frequency.
``cage-averaged``
    the contact force averaged over one ball pass (valid when the ball-pass
    frequency is far above the response frequencies); periodic at the
    excitation frequency.
``rotating-cage``
    ``theta_c = theta_0 + r Omega t`` with the cage speed ratio r: varying
    compliance at the ball-pass frequency Z r Omega.  Periodic (with that
    fundamental) only for a balanced rotor without other forcing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Callable

import numpy as np

from .. import newton
from ..errors import InputError
from ..system import Coefficient2x2, Link, System, dof_names
from .contact import HertzContact
from .settings import MODES, NonlinearSettings

__all__ = ["ContactLink", "NonlinearModel", "build_model"]


@dataclass(frozen=True)
class ContactLink:
    """One set of the bearing's Z Hertzian contacts between two nodes.

    Attributes
    ----------
    name : str
        The link of the linear System whose stiffness these contacts replace
        (``"bearing"``; ``"inner-contact"``, ``"outer-contact"`` in the
        extended model).
    B : ndarray (2, n)
        The link's deflection ``d_l = B q`` (m): node a minus node b.
    share : float
        Share s_l of the bearing's compliance at this link (1: the whole
        bearing).  The links of a bearing are in series and their shares sum
        to 1.
    nodes : tuple of str
        (a, b), for reports.
    """

    name: str
    B: np.ndarray
    share: float = 1.0
    nodes: tuple = ()

    def contact(self, bearing: HertzContact) -> HertzContact:
        """The link's contact law: the bearing's ``bearing`` scaled to the share s_l.

        ``K_n / s_l^n`` and clearance ``s_l c_r``: at a deflection ``s_l d``
        the link carries exactly the force the whole bearing carries at ``d``,
        and its tangent stiffness is the bearing's over s_l (the linear
        extended model's K_b / s).
        """
        s = self.share
        if s == 1.0:
            return bearing
        return replace(
            bearing,
            K_n=bearing.K_n / s**bearing.exponent,
            radial_clearance=s * bearing.radial_clearance,
            source=f"{self.name}: share {s:.6g} of the bearing's compliance ({bearing.source})",
        )


@dataclass(frozen=True)
class NonlinearModel:
    """The nonlinear system in SI, with named DOFs.

    Attributes
    ----------
    dofs : tuple of str
        Active DOF names (matrix order).
    M, C, K : ndarray (n, n)
        Linear mass (kg), viscous damping (N s/m) and stiffness (N/m) of
        everything except the bearing contacts.
    B : ndarray (2, n)
        Relative ring displacement ``d = B q = q_i - q_o`` (m): the
        deflection of the whole bearing (the contacts see it directly in the
        4-DOF model; in the extended model it is the sum of the deflections
        of the contact links in series).
    contact : HertzContact
        The bearing's contact law (inner and outer contacts in series).
    static_force : ndarray (n,)
        The static load (N).
    unbalance : ndarray (n,) complex
        ``P2``: the unbalance force at shaft speed Omega is
        ``Re(P2 Omega^2 e^{i Omega t})`` (N per (rad/s)^2).
    forcing : ndarray (n,) complex
        ``P0``: the ``[[forcing]]`` forces ``Re(P0 e^{i omega t})`` (N).
    mode : str
        Contact mode (one of :data:`rbh.nonlinear.settings.MODES`).
    cage_angle : float
        theta_0, rad: the frozen cage angle, or the cage angle at t = 0.
    settings : NonlinearSettings
    linear_system : System
        The core system without the bearing stiffness (provenance).
    info : dict
    contact_links : tuple of ContactLink
        Where the contacts act.  Empty: one set at ``B`` (the 4-DOF model).
    """

    dofs: tuple
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    contact: HertzContact
    static_force: np.ndarray
    unbalance: np.ndarray
    forcing: np.ndarray
    mode: str = "cage-averaged"
    cage_angle: float = math.pi / 2
    settings: NonlinearSettings = field(default_factory=NonlinearSettings)
    linear_system: System | None = field(default=None, repr=False)
    bearing_damping: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    info: dict = field(default_factory=dict)
    contact_links: tuple = ()

    @property
    def n(self) -> int:
        return len(self.dofs)

    @property
    def links(self) -> tuple:
        """The :class:`ContactLink` s of the model (one, the bearing, in the 4-DOF model)."""
        return self.contact_links or (ContactLink("bearing", self.B, 1.0),)

    @cached_property
    def link_contacts(self) -> tuple:
        """(B_l, contact law of link l) per link; derived from :attr:`contact`, so that ``replace(model,
        contact=...)`` changes every link."""
        return tuple((link.B, link.contact(self.contact)) for link in self.links)

    def with_mode(self, mode: str) -> "NonlinearModel":
        if mode not in MODES:
            raise InputError("mode", mode, "one of " + ", ".join(MODES))
        return replace(self, mode=mode)

    def index(self, dof: str, what: str = "dof") -> int:
        if dof not in self.dofs:
            raise InputError(what, dof, "a free DOF, one of " + ", ".join(self.dofs))
        return self.dofs.index(dof)

    # ----- contact forces in the model's DOFs ------------------------------
    def bearing(self, q, cage_angle=None, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Contact force on the DOFs (..., n) in N and its tangent stiffness (..., n, n) in N/m.

        ``mode`` defaults to the model's; ``cage_angle`` (rad, broadcast with
        ``q[..., 0]``) is used by the frozen and rotating modes and defaults
        to :attr:`cage_angle`.
        """
        mode = mode or self.mode
        q = np.asarray(q, dtype=float)
        theta = self.cage_angle if cage_angle is None else cage_angle
        f = K = 0.0
        n = len(self.dofs)
        for (B, c), BB in zip(self.link_contacts, self._link_outer):
            F, Kb = self._law(c, q @ B.T, mode, theta)
            f = f + F @ B
            # B^T Kb B as one (N, 4) x (4, n^2) product: a batched matmul of tiny matrices costs 4x more
            K = K + (Kb.reshape(-1, 4) @ BB).reshape(Kb.shape[:-2] + (n, n))
        return f, K

    @cached_property
    def _link_outer(self) -> tuple:
        """Per link, the outer products B[a]^T B[b] of its rows as a (4, n^2) matrix (see :meth:`bearing`)."""
        return tuple(np.einsum("ai,bj->abij", B, B).reshape(4, -1) for B, _ in self.link_contacts)

    @staticmethod
    def _law(c: HertzContact, d, mode: str, theta):
        """Force (..., 2) and tangent stiffness (..., 2, 2) of the contact set ``c`` at deflections ``d``."""
        if mode == "cage-averaged":  # the average over a ball pass does not depend on the cage angle
            return c.averaged_force_and_stiffness(d[..., 0], d[..., 1])
        return c.force_and_stiffness(d[..., 0], d[..., 1], theta)

    def link_tangents(self, q0, mode: str | None = None) -> dict:
        """Tangent stiffness (2, 2) in N/m of each contact link at ``q0``, by link name."""
        mode = mode or self.mode
        if mode == "rotating-cage":
            mode = "cage-averaged"
        q0 = np.asarray(q0, dtype=float)
        return {
            link.name: self._law(c, B @ q0, mode, self.cage_angle)[1]
            for link, (B, c) in zip(self.links, self.link_contacts)
        }

    def loaded_elements(self, q, cage_angle=None) -> np.ndarray:
        """Elements (...,) in contact in every contact link: those through which the load passes."""
        q = np.asarray(q, dtype=float)
        theta = np.asarray(self.cage_angle if cage_angle is None else cage_angle, dtype=float)
        loaded = None
        for B, c in self.link_contacts:
            d = q @ B.T
            th = theta[..., None] + c.element_offsets
            on = d[..., 0:1] * np.cos(th) + d[..., 1:2] * np.sin(th) > c.radial_clearance
            loaded = on if loaded is None else loaded & on
        return np.sum(loaded, axis=-1)

    def cage_speed_ratio(self, field_name: str = "nonlinear.cage_speed_ratio") -> float:
        r = self.contact.cage_speed_ratio
        if r is None:
            raise InputError(
                field_name,
                None,
                "a cage speed ratio (cage / shaft speed, e.g. 0.4) for a rotating "
                "cage: give [nonlinear] cage_speed_ratio",
            )
        return r

    # ----- static equilibrium ----------------------------------------------
    def static_equilibrium(self, mode: str | None = None, tol: float = 1e-12, maxiter: int = 100) -> np.ndarray:
        """Static displacements q_0 (n,) in m: K q + B^T F_c(B q) = f_s (Newton with line search).

        The rotating cage uses the cage-averaged contact force (its static
        state varies with the cage angle; this is the mean state the harmonic
        balance starts from).

        Raises
        ------
        InputError
            When the equilibrium is not unique: no load carried by a bearing
            with clearance (or without preload).
        """
        mode = mode or self.mode
        if mode == "rotating-cage":
            mode = "cage-averaged"
        fs = self.static_force
        J0 = self.K + self.bearing(np.zeros(self.n), mode=mode)[1]
        if np.linalg.cond(J0) < 1e12:
            q = np.linalg.solve(J0, fs)  # preloaded bearing: linear start
        else:
            q = self._loaded_guess(mode)

        def residual(q):
            f, Kt = self.bearing(q, mode=mode)
            return self.K @ q + f - fs, self.K + Kt

        result = newton.solve(
            residual,
            q,
            rtol=tol,
            scale=max(np.linalg.norm(fs), 1.0),
            max_iter=maxiter,
            max_halvings=30,
            sufficient=1e-4,
        )
        if not result.converged:
            raise InputError(
                "nonlinear",
                "static equilibrium",
                "a bearing that carries the static load (Newton did not converge: is the load on the shaft node?)",
            )
        q = result.x
        J = self.K + self.bearing(q, mode=mode)[1]
        if np.linalg.cond(J) > 1e12:
            self._refuse_single_element(q, mode)
            raise InputError(
                "load.Q",
                float(np.linalg.norm(fs)),
                "a static load on the shaft that the bearing carries: with clearance (or without "
                "preload) and no load the rings' rest position is not unique",
            )
        return q

    def _refuse_single_element(self, q: np.ndarray, mode: str) -> None:
        """Name the cause of a singular static stiffness when it is the contacts' geometry.

        With a frozen cage and a large clearance the static load may rest on a
        single element (or on elements along one line): the contacts are then
        stiff along that line and have no stiffness across it, and nothing
        else holds the rings sideways.
        """
        if mode != "frozen":
            return
        c = self.contact
        d = self.B @ q
        th = self.cage_angle + c.element_offsets
        loaded = (d[0] * np.cos(th) + d[1] * np.sin(th)) > c.radial_clearance
        dirs = np.stack([np.cos(th[loaded]), np.sin(th[loaded])], axis=-1)
        if loaded.sum() == 0 or np.linalg.matrix_rank(dirs.T @ dirs, tol=1e-9) >= 2:
            return
        raise InputError(
            "nonlinear.clearance",
            c.radial_clearance,
            f"a clearance at which more than one element carries the load: with this clearance "
            f"{int(loaded.sum())} loaded element{'s' if loaded.sum() > 1 else ''} along one line "
            f"carr{'y' if loaded.sum() > 1 else 'ies'} the static load and the contacts have no lateral "
            f"stiffness, so the rings' rest position is not unique sideways (smaller clearance, more "
            f"load, mode = 'cage-averaged', or a lateral support)",
        )

    def _loaded_guess(self, mode: str) -> np.ndarray:
        """First guess: the relative displacement along the load that carries it, then one linearised solve."""
        fs = self.static_force
        # force on the "a" side of the contact (the shaft) by superposition: B selects it with sign +1
        a_side = np.clip(self.B, 0, None)
        load = a_side @ fs
        mag = float(np.hypot(*load))
        if mag == 0.0:
            raise InputError(
                "load.Q",
                0.0,
                "a static load on the shaft node > 0: with clearance (or without "
                "preload) an unloaded bearing has no unique rest position",
            )
        e = load / mag
        c = self.contact

        def along(s):
            d = s * e
            if mode == "cage-averaged":
                F, _ = c.averaged_force_and_stiffness(d[0], d[1])
            else:
                F, _ = c.force_and_stiffness(d[0], d[1], self.cage_angle)
            return float(F @ e) - mag

        lo = max(c.radial_clearance, 0.0)
        hi = lo + (mag / c.K_n) ** (1.0 / c.exponent) + 1e-9
        while along(hi) < 0:
            hi = lo + 2 * (hi - lo)
            if hi > 1.0:
                raise InputError("nonlinear.K_n", c.K_n, "a contact stiffness that carries the load within 1 m")
        from scipy.optimize import brentq

        s = brentq(along, lo, hi, xtol=1e-15, rtol=1e-13)
        d0 = s * e
        # every contact link at its share of the bearing's deflection carries the bearing's force there
        # (exact for links in series with the clearance split like the compliance): one linearised solve
        J, rhs = self.K.copy(), fs.copy()
        mode_ = "cage-averaged" if mode == "cage-averaged" else "frozen"
        for link, (B, cl) in zip(self.links, self.link_contacts):
            dl = link.share * d0
            Fl, Kl = self._law(cl, dl, mode_, self.cage_angle)
            J += B.T @ Kl @ B
            rhs += -B.T @ Fl + B.T @ Kl @ dl
        return np.linalg.lstsq(J, rhs, rcond=None)[0]

    def tangent_stiffness(self, q0=None, mode: str | None = None) -> np.ndarray:
        """Bearing tangent stiffness dF_c/dd (2, 2) in N/m at ``q0`` (default: static equilibrium).

        ``d = B q`` is the rings' relative displacement.  With several contact
        links in series (the extended model) it is their series stiffness:
        the contacts' stiffness condensed onto the rings' DOFs with the inner
        nodes (the ball set) free of inertia — what the 4-DOF model's K_b is.
        """
        mode = mode or self.mode
        if mode == "rotating-cage":
            mode = "cage-averaged"
        q0 = self.static_equilibrium(mode) if q0 is None else np.asarray(q0, dtype=float)
        if len(self.links) == 1 and self.links[0].share == 1.0:
            B, c = self.link_contacts[0]
            return self._law(c, B @ q0, mode, self.cage_angle)[1]
        Kc = self.bearing(q0, mode=mode)[1]
        ring = np.flatnonzero(np.any(self.B != 0, axis=0))
        inner = np.setdiff1d(np.flatnonzero(sum(np.any(B != 0, axis=0) for B, _ in self.link_contacts)), ring)
        Kaa = Kc[np.ix_(ring, ring)]
        if inner.size:
            Kab, Kbb = Kc[np.ix_(ring, inner)], Kc[np.ix_(inner, inner)]
            Kaa = Kaa - Kab @ np.linalg.pinv(Kbb) @ Kab.T
        Ba = self.B[:, ring]
        G = np.linalg.inv(Ba @ Ba.T)  # B_a^T K_t B_a = K_aa: K_t = G B_a K_aa B_a^T G
        return G @ Ba @ Kaa @ Ba.T @ G

    def linearized_system(self, q0=None, mode: str | None = None) -> System:
        """The core linear :class:`System` with each contact link's stiffness = its tangent stiffness at ``q0``.

        The 4-DOF model: K_b = the contacts' tangent stiffness; the extended
        model: K_ir and K_ro = the tangent stiffnesses of the inner and the
        outer contacts.
        """
        if self.linear_system is None:
            raise ValueError("this model was not built from a core System")
        mode_ = mode or self.mode
        q0 = self.static_equilibrium(mode_) if q0 is None else np.asarray(q0, dtype=float)
        tangents = self.link_tangents(q0, mode_)
        base = self.linear_system
        links = []
        for link in base.links:
            if link.name in tangents:
                # replace(), not Link(...): the bearing's static law, report and info stay with the link
                link = replace(
                    link,
                    stiffness=Coefficient2x2(
                        constant=tangents[link.name], description="tangent stiffness of the contacts"
                    ),
                    info={**link.info, "linearised": "tangent stiffness of the Hertz contacts"},
                )
            links.append(link)
        return System(dict(base.masses), links, base.fixed, dict(base.static_load), dict(base.info))

    # ----- excitation -------------------------------------------------------
    def speed_for(self, omega: float, mode: str | None = None) -> float:
        """Shaft speed (rad/s) for the fundamental excitation frequency ``omega`` (rad/s)."""
        mode = mode or self.mode
        if mode == "rotating-cage":
            return omega / (self.contact.Z * self.cage_speed_ratio())
        return omega

    def periodic_nonlinearity(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``g(q (N, n), tau (N,)) -> (f (N, n), K (N, n, n))`` for the harmonic balance.

        ``tau = omega_0 t`` is the phase of the fundamental omega_0 =
        omega / subharmonic.  In the rotating-cage mode the excitation omega
        is the ball-pass frequency, so theta_c = theta_0 + subharmonic tau / Z.
        """
        mode = mode or self.mode
        if mode == "rotating-cage":
            self.cage_speed_ratio()
            Z = self.contact.Z

            def g(q, tau):
                return self.bearing(q, self.cage_angle + subharmonic * np.asarray(tau) / Z, mode="frozen")
        else:

            def g(q, tau):
                return self.bearing(q, mode=mode)

        return g

    def periodic_force(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``g(q (N, n), tau (N,)) -> f (N, n)``: the force of :meth:`periodic_nonlinearity` alone.

        For the residual-only evaluations of the harmonic balance (line
        search, checks), which do not need the tangent stiffness.
        """
        mode = mode or self.mode
        contacts = self.link_contacts
        if mode == "rotating-cage":
            self.cage_speed_ratio()
        Z = self.contact.Z

        def g(q, tau):
            q = np.asarray(q, dtype=float)
            f = 0.0
            for B, c in contacts:
                d = q @ B.T
                if mode == "cage-averaged":
                    F = c.averaged_force(d[..., 0], d[..., 1])
                else:
                    theta = self.cage_angle
                    if mode == "rotating-cage":
                        theta = theta + subharmonic * np.asarray(tau, dtype=float) / Z
                    F = c.force(d[..., 0], d[..., 1], theta)
                f = f + F @ B
            return f

        return g

    def pointwise_nonlinearity(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``g1(q (n,), tau) -> (f (n,), K (n, n))``: :meth:`periodic_nonlinearity` for one state, lean.

        The same law for a single state without the batching machinery, for
        integrators that call it thousands of times (the shooting).
        """
        mode = mode or self.mode
        contacts = self.link_contacts
        if len(contacts) == 1:
            return self._pointwise_link(*contacts[0], mode, subharmonic)
        if mode == "cage-averaged":
            parts = [self._pointwise_link(B, c, mode, subharmonic) for B, c in contacts]

            def g1(q, tau):
                f, K = parts[0](q, tau)
                for part in parts[1:]:
                    f2, K2 = part(q, tau)
                    f, K = f + f2, K + K2
                return f, K

            return g1
        return self._pointwise_links(mode, subharmonic)

    def pointwise_force(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``f1(q (n,), tau) -> f (n,)``: the force of :meth:`pointwise_nonlinearity` without its stiffness.

        For the state integration of the shooting, whose right-hand side
        needs the force alone: the stiffness is half of the cage-averaged
        quadrature and most of the frozen law's arithmetic.
        """
        mode = mode or self.mode
        contacts = self.link_contacts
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
        return self._pointwise_links(mode, subharmonic, force_only=True)

    def _pointwise_links(self, mode: str, subharmonic: int, force_only: bool = False) -> Callable:
        """The lean law of several contact links at one cage angle, evaluated together (L links x Z elements).

        The links share the elements (the same angles, exponent and contact
        angle) and differ in K_n and clearance.  The approach of element j in
        link l is ``u = P q`` with ``P = cos(theta_j) B_l[0] + sin(theta_j)
        B_l[1]`` (L Z, n), so the force is ``P^T Q(u)`` and the stiffness
        ``P^T diag(k(u)) P``: a few array operations for all L Z contacts,
        since the per-call overhead, not the arithmetic, is what the
        shooting pays for.
        """
        contacts = self.link_contacts
        c0 = self.contact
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

        P0 = projection(self.cage_angle)

        def g1(q, tau):
            P = projection(self.cage_angle + subharmonic * tau / Z) if mode == "rotating-cage" else P0
            u = P @ q
            raw = u - cr
            eps = 1e-12 * np.max(np.abs(u)) + tol  # round-off of a touching element is not a contact
            delta = np.where(raw > eps, raw, 0.0) * ca
            p = np.sqrt(delta) if n == 1.5 else (np.where(delta > 0, 1.0, 0.0) if n == 1.0 else delta ** (n - 1.0))
            return (kf * delta * p) @ P, (P.T * (kk * p)) @ P

        if force_only:

            def f1(q, tau):
                P = projection(self.cage_angle + subharmonic * tau / Z) if mode == "rotating-cage" else P0
                u = P @ q
                raw = u - cr
                eps = 1e-12 * np.max(np.abs(u)) + tol
                delta = np.where(raw > eps, raw, 0.0) * ca
                q_el = delta * np.sqrt(delta) if n == 1.5 else (delta if n == 1.0 else delta**n)
                return (kf * q_el) @ P

            return f1
        return g1

    def _pointwise_link(self, B: np.ndarray, c: HertzContact, mode: str, subharmonic: int) -> Callable:
        """The lean law of one contact link (see :meth:`pointwise_nonlinearity`)."""
        BT = B.T
        if mode == "cage-averaged":

            def g1(q, tau):
                F, K = c.averaged_force_and_stiffness(*(B @ q))
                return BT @ F, BT @ K @ B

            return g1
        ca = math.cos(c.contact_angle)
        kf, kk, n, cr = c.K_n * ca, c.exponent * c.K_n * ca * ca, c.exponent, c.radial_clearance
        offsets = c.element_offsets
        cs0, sn0 = np.cos(self.cage_angle + offsets), np.sin(self.cage_angle + offsets)
        Z = c.Z

        def g1(q, tau):
            if mode == "rotating-cage":
                th = self.cage_angle + subharmonic * tau / Z + offsets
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

    def periodic_switching(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``gaps(q (N, n), tau (N,)) -> (N, k)``: the contact gaps (m) whose sign changes are contact changes.

        Frozen and rotating cage: the approach ``u_j - c_l`` of each element
        in each contact link (k = Z per link); cage-averaged: ``|d_l| - |c_l|``
        per link (contact onset with clearance, loss of full contact with
        preload; k = 1 per link).
        """
        mode = mode or self.mode
        contacts = self.link_contacts
        Z = self.contact.Z

        def gaps(q, tau):
            q = np.asarray(q)
            out = []
            for B, c in contacts:
                d = q @ B.T
                if mode == "cage-averaged":
                    out.append((np.hypot(d[..., 0], d[..., 1]) - abs(c.radial_clearance))[..., None])
                    continue
                theta = self.cage_angle
                if mode == "rotating-cage":
                    theta = theta + subharmonic * np.asarray(tau, dtype=float) / Z
                th = np.asarray(theta)[..., None] + c.element_offsets
                out.append(d[..., 0:1] * np.cos(th) + d[..., 1:2] * np.sin(th) - c.radial_clearance)
            return out[0] if len(out) == 1 else np.concatenate(out, axis=-1)

        return gaps

    def check_periodic(self, mode: str | None = None) -> None:
        """Refuse excitations the harmonic balance of ``mode`` cannot represent (quasi-periodic)."""
        mode = mode or self.mode
        if mode == "rotating-cage":
            if np.any(self.unbalance != 0) or np.any(self.forcing != 0):
                raise InputError(
                    "nonlinear.mode",
                    mode,
                    "a balanced rotor without [[forcing]] for the rotating-cage harmonic balance "
                    "(unbalance at the shaft speed and varying compliance at the ball-pass frequency "
                    "make the response quasi-periodic); use 'frozen' or 'cage-averaged', or "
                    "`rbh simulate`",
                )
        elif not (np.any(self.unbalance != 0) or np.any(self.forcing != 0)):
            raise InputError(
                "forcing",
                [],
                "a [[forcing]] entry or [nonlinear] unbalance: a forced-response sweep needs an excitation",
            )

    def describe(self) -> dict:
        d = {
            "model": "nonlinear: linear support + Hertzian bearing contacts",
            "mode": self.mode,
            "dofs": list(self.dofs),
            "contact": self.contact.describe(),
            "contact_links": [
                {
                    "link": link.name,
                    "nodes": list(link.nodes),
                    "compliance_share": link.share,
                    "K_n": c.K_n,
                    "K_n_unit": f"N/m^{c.exponent:g}",
                    "radial_clearance_m": c.radial_clearance,
                }
                for link, (_, c) in zip(self.links, self.link_contacts)
            ],
            "cage_angle_deg": math.degrees(self.cage_angle),
        }
        d.update(self.info)
        return d


# ----- assembly from a Machine ----------------------------------------------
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
            None,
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
            "nonlinear.Z", None, "the number of rolling elements (the [bearing] model gives no contact constants)"
        )
    if s.K_n is None:
        raise InputError("nonlinear.K_n", None, "a load-deflection constant (e.g. '8e9 N/m^1.5') or 'from-k_b'")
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
