"""A Hertz bearing over arrays of designs: its tangent stiffness under each design's load, its rules and checks.

The mixin :class:`HertzBearingArrays` of
:class:`~rbh.study.variants.builder.ArrayBuilder` solves the ring equilibrium of
every design at once (:func:`rbh.bearing.arrays.pass_stiffness`), with the
contact constants computed once per distinct geometry, and gives the static
state, the reader's rules between the bearing's fields and the static checks
of the one-design bearing (:meth:`rbh.bearing.hertz.HertzBearing._static_report`).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError
from .fields import _CONTACT_KEYS, _ENTRY, _MATRIX_KEYS


class HertzBearingArrays:
    """The Hertz bearing of an :class:`~rbh.study.variants.builder.ArrayBuilder` (reads its ``machine``, ``system``,
    ``keys`` and ``_base``)."""

    def _hertz_blocks(self, vals, N: int, overrides_of):
        """(K_b, C_b, pressure, state) of a Hertz bearing's designs: K_b, C_b (N, 2, 2) (the pass-mean tangent
        stiffness under each design's load, or at the cage angle), the designs (N,) above the ISO 76 contact
        pressure, and the static state (load, deflection by the bearing's law, Q_max, p_max, C0) for
        :meth:`static_displacements` and :meth:`link_checks`."""
        from dataclasses import replace

        from ...bearing.arrays import pass_stiffness

        bearing = self.machine.bearing
        rolling = bearing.rolling
        dkey = f"bearing.{rolling.element}_diameter"

        varied = ("load.Q", "load.angle", "bearing.Z", dkey, "bearing.clearance") + tuple(
            f"bearing.{k}" for k in _CONTACT_KEYS
        )
        if N > 1 and not any(k in vals for k in varied):
            # only C_b (or other sections) varied: the base bearing's state for every design
            K1, _, p1, st1 = self._hertz_blocks({}, 1, overrides_of)
            state = {k: (v if np.isscalar(v) else np.broadcast_to(v, (N,) + np.shape(v)[1:])) for k, v in st1.items()}
            return np.broadcast_to(K1, (N, 2, 2)), self._hertz_damping(vals, N), np.broadcast_to(p1, (N,)), state

        def get(key):
            return np.broadcast_to(vals.get(key, self._base[key]), (N,))

        Z, D, clearance = get("bearing.Z"), get(dkey), get("bearing.clearance")
        load = self.carried_loads(vals, N)
        dm, fi, fo = (get(f"bearing.{k}") for k in _CONTACT_KEYS)  # the rules between them: checked in build
        # K_n depends on the element diameter, pitch diameter and groove factors among the varied fields:
        # computed once per distinct combination (the contact constants' elliptic integrals)
        geometry = np.stack([D, dm, fi, fo], axis=-1)
        uniq, inverse = np.unique(geometry, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        base_geometry = (rolling.element_diameter, rolling.pitch_diameter, rolling.f_inner, rolling.f_outer)
        bearings = [
            rolling
            if tuple(g) == base_geometry
            else replace(
                rolling,
                element_diameter=float(g[0]),
                pitch_diameter=float(g[1]),
                f_inner=float(g[2]),
                f_outer=float(g[3]),
            )
            for g in uniq
        ]
        K_n = np.array([b.K_n for b in bearings])[inverse]
        res = pass_stiffness(
            load,
            Z.astype(np.int64),
            K_n,
            rolling.exponent,
            0.5 * clearance,
            rolling.contact_angle,
            D,
            cage_angle=bearing.cage_angle,
            samples=bearing.cage_samples,
            basis="mean" if bearing.cage_angle is None else "cage_angle",
        )
        if not res["converged"].all():
            j = int(np.flatnonzero(~res["converged"])[0])
            ov = dict(overrides_of(j))
            field = next((k for k in self.keys if k.startswith(("load.", "bearing."))), "load.Q")
            raise InputError(
                field,
                ov.get(field, float(get(field)[j]) if field in self._base else None),
                f"a value at which the Hertz contact equilibrium converges (design {j} of the chunk, {ov}, "
                f"did not in 200 Newton steps: a load far below or above the bearing's range)",
            )
        # the contact-pressure check of the one-design link: a mask of the designs above the ISO 76 limit
        q_max = res["q_max"].max(axis=1)
        p_max = np.empty(N)
        q_limit = np.empty(N)  # the element load at the ISO 76 pressure (RollingBearing.static_load_rating)
        power = 3.0 if rolling.element == "ball" else 2.0
        for g, b in enumerate(bearings):
            sel = inverse == g
            p_max[sel] = b.max_pressure(q_max[sel])
            q_limit[sel] = (b.pressure_limit / float(b.max_pressure(1.0))) ** power
        from ...bearing.distribution import drop_round_off
        from ...bearing.rolling import ISO76_LOAD_FACTOR

        d = res["displacement"]
        state = {
            "load": load,
            "K_b": res["K_b"],
            # the static law (HertzBearing.static_deflection): the pass mean, or the equilibrium at the cage angle
            "deflection": drop_round_off(d.mean(axis=1)) if bearing.cage_angle is None else d[:, 0],
            "reference": d[:, 0],
            "q_max": q_max,
            "p_max": p_max,
            "C0": Z * math.cos(rolling.contact_angle) * q_limit / ISO76_LOAD_FACTOR,
            "power": power,
        }
        return res["K_b"], self._hertz_damping(vals, N), p_max > rolling.pressure_limit, state

    def _hertz_damping(self, vals, N: int) -> np.ndarray:
        """C_b (N, 2, 2) of a Hertz bearing: the given damping with the designs' c keys."""
        C = np.broadcast_to(self.machine.bearing.damping.constant.real, (N, 2, 2)).copy()
        for key, v in vals.items():
            sec, _, name = key.partition(".")
            if sec == "bearing" and name in _MATRIX_KEYS:
                for i, j in _ENTRY[name[1:]]:
                    C[:, i, j] = v
        return C

    def carried_loads(self, vals, N: int) -> np.ndarray:
        """The static load each design's bearing carries, (N, 2) N (:meth:`rbh.machine.Machine.point`)."""
        Q = np.broadcast_to(vals.get("load.Q", self._base["load.Q"]), (N,))
        angle = np.broadcast_to(vals.get("load.angle", self._base["load.angle"]), (N,))
        if self.machine.load.node != "i":
            return np.zeros((N, 2))
        return self._load_vectors(Q, angle)

    @staticmethod
    def _load_vectors(Q, angle) -> np.ndarray:
        fx, fy = Q * np.cos(angle), Q * np.sin(angle)
        # rbh.machine.StaticLoad.vector: round-off of cos(pi/2) is not a load
        fx = np.where(np.abs(fx) < 1e-12 * Q, 0.0, fx)
        fy = np.where(np.abs(fy) < 1e-12 * Q, 0.0, fy)
        return np.stack([fx, fy], axis=-1)

    def _hertz_state(self, links, N: int) -> dict:
        """The Hertz bearing's static state of a :meth:`build`'s designs (the base's, broadcast, when neither
        the bearing nor the load is varied)."""
        state = links["blocks"].get("hertz")
        if state is None:
            state = self._hertz_blocks({}, 1, lambda j: [])[3]
            state = {k: (v if np.isscalar(v) else np.broadcast_to(v, (N,) + np.shape(v)[1:])) for k, v in state.items()}
        return state

    def _hertz_checks(self, links, N: int) -> dict:
        """:meth:`rbh.bearing.hertz.HertzBearing._static_report` of every design (NaN where it has no value)."""
        st = self._hertz_state(links, N)
        rolling = self.machine.bearing.rolling
        Q = st["load"]
        W = np.hypot(Q[:, 0], Q[:, 1])
        tangent = np.linalg.solve(st["K_b"], Q[:, :, None])[:, :, 0]
        loaded = W != 0
        with np.errstate(divide="ignore", invalid="ignore"):
            out = {
                "hertz_dx_m": st["reference"][:, 0],
                "hertz_dy_m": st["reference"][:, 1],
                "tangent_deflection_m": np.hypot(tangent[:, 0], tangent[:, 1]),
                "q_max_n": st["q_max"],
                "p_max_pa": st["p_max"],
                "static_safety_s0": np.where(loaded, st["C0"] / W, np.nan),
                "static_load_rating_c0_n": np.where(loaded, st["C0"], np.nan),
                "static_equivalent_load_p0_n": np.where(loaded, W, np.nan),
                "contact_stress_safety": np.where(
                    loaded & (st["p_max"] != 0), (rolling.pressure_limit / st["p_max"]) ** st["power"], np.nan
                ),
            }
        return {k: np.broadcast_to(v, (N,)).astype(float) for k, v in out.items()}

    def _hertz_rules(self, vals, N: int) -> np.ndarray:
        """The reader's rules between a Hertz bearing's fields (rbh.bearing.rolling.RollingBearing._validate, and
        no load without a preload): designs (N,) that break one."""
        rolling = self.machine.bearing.rolling

        def get(key):
            return np.broadcast_to(vals.get(key, self._base[key]), (N,))

        Z, D, clearance = get("bearing.Z"), get(f"bearing.{rolling.element}_diameter"), get("bearing.clearance")
        dm, fi, fo = (get(f"bearing.{k}") for k in _CONTACT_KEYS)
        load = self.carried_loads(vals, N)
        with np.errstate(invalid="ignore"):
            bad = (D >= dm) | (D >= dm * np.sin(np.pi / Z))
            if rolling.element == "ball":
                bad |= np.abs(clearance) >= 2 * (fi + fo - 1) * D
            else:
                bad |= np.abs(clearance) >= 0.1 * D
            bad |= (np.hypot(load[:, 0], load[:, 1]) == 0) & (clearance >= 0)  # no loaded element: K_b undefined
        return bad

    def _hertz_chain(self) -> bool:
        """True for the 4-DOF chain i -(bearing)- o -(support)- foundation with the load on i (statically determinate)."""
        s = self.system
        ends = {link.name: (link.a, link.b) for link in s.links}
        return (
            ends == {"bearing": ("i", "o"), "support": ("o", None)}
            and self.machine.load.node == "i"
            and not s.fixed
            and set(s.dofs) == {"x_i", "y_i", "x_o", "y_o"}
        )
