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

The model is built from a :class:`rbh.machine.Machine` by
:func:`rbh.nonlinear.builder.build_model`; its contact law as functions of
the phase, for the harmonic balance and the shooting, is in
:mod:`rbh.nonlinear.contact_laws`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Callable

import numpy as np

from .. import newton
from ..errors import MISSING, InputError
from ..system import Coefficient2x2, System
from . import contact_laws
from .contact import HertzContact
from .settings import MODES, NonlinearSettings

#: ``build_model`` (:mod:`rbh.nonlinear.builder`) is importable from here too (see :func:`__getattr__`)
__all__ = ["ContactLink", "NonlinearModel"]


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
        for (B, c), BB in zip(self.link_contacts, self._link_outer, strict=True):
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
            for link, (B, c) in zip(self.links, self.link_contacts, strict=True)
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
                MISSING,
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
        for link, (B, cl) in zip(self.links, self.link_contacts, strict=True):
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

        See :func:`rbh.nonlinear.contact_laws.periodic_nonlinearity`.
        """
        return contact_laws.periodic_nonlinearity(self, mode, subharmonic)

    def periodic_force(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``g(q (N, n), tau (N,)) -> f (N, n)``: the force of :meth:`periodic_nonlinearity` alone.

        See :func:`rbh.nonlinear.contact_laws.periodic_force`.
        """
        return contact_laws.periodic_force(self, mode, subharmonic)

    def pointwise_nonlinearity(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``g1(q (n,), tau) -> (f (n,), K (n, n))``: :meth:`periodic_nonlinearity` for one state, lean.

        See :func:`rbh.nonlinear.contact_laws.pointwise_nonlinearity`.
        """
        return contact_laws.pointwise_nonlinearity(self, mode, subharmonic)

    def pointwise_force(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``f1(q (n,), tau) -> f (n,)``: the force of :meth:`pointwise_nonlinearity` without its stiffness.

        See :func:`rbh.nonlinear.contact_laws.pointwise_force`.
        """
        return contact_laws.pointwise_force(self, mode, subharmonic)

    def _pointwise_links(self, mode: str, subharmonic: int, force_only: bool = False) -> Callable:
        """The lean law of several contact links at one cage angle: :func:`rbh.nonlinear.contact_laws._pointwise_links`."""
        return contact_laws._pointwise_links(self, mode, subharmonic, force_only)

    def _pointwise_link(self, B: np.ndarray, c: HertzContact, mode: str, subharmonic: int) -> Callable:
        """The lean law of one contact link: :func:`rbh.nonlinear.contact_laws._pointwise_link`."""
        return contact_laws._pointwise_link(self, B, c, mode, subharmonic)

    def periodic_switching(self, mode: str | None = None, subharmonic: int = 1) -> Callable:
        """``gaps(q (N, n), tau (N,)) -> (N, k)``: the contact gaps (m) whose sign changes are contact changes.

        See :func:`rbh.nonlinear.contact_laws.periodic_switching`.
        """
        return contact_laws.periodic_switching(self, mode, subharmonic)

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
                for link, (_, c) in zip(self.links, self.link_contacts, strict=True)
            ],
            "cage_angle_deg": math.degrees(self.cage_angle),
        }
        d.update(self.info)
        return d


def __getattr__(name: str):
    """``build_model`` from :mod:`rbh.nonlinear.builder`, which builds on this module (imported when asked for)."""
    if name == "build_model":
        from .builder import build_model

        return build_model
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
