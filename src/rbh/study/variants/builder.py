"""Stacked (M, C, K) of variants of one machine, built over arrays of designs.

:class:`ArrayBuilder` checks the varied values against the reader's rules
(:mod:`~rbh.study.variants.fields`), evaluates each component's law over the
designs (the shear pad's eq. (6) here, layers in
:mod:`~rbh.study.variants.layers`, a Hertz bearing in
:mod:`~rbh.study.variants.hertz`), assembles the links' 2x2 blocks on the base
system's DOFs, and gives the static checks and warnings of the one-design path
(:mod:`~rbh.study.variants.static_checks`).  A design that breaks a rule is rebuilt by
the one-design path, which raises its usual error.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import numpy as np

from ...errors import InputError
from .static_checks import StaticChecks
from .fields import (
    _ENTRY,
    _LAYERS,
    _MATERIAL_KEYS,
    _MATRIX_KEYS,
    VECTOR_FIELDS,
    _breaks,
    _inline_shear_pad,
    _kinds,
    _rule_text,
    why_not_vectorised,
)
from .hertz import HertzBearingArrays
from .layers import LayerArrays, _layer_blocks

__all__ = ["ArrayBuilder"]


class ArrayBuilder(HertzBearingArrays, LayerArrays, StaticChecks):
    """Stacked (M, C, K) of variants of one machine whose varied keys are all in :data:`VECTOR_FIELDS`.

    Parameters
    ----------
    machine : rbh.machine.Machine
        The validated base (its ``raw`` carries any base overrides).
    system : rbh.system.System
        The base's assembled system (its DOFs, links and static load are the variants').
    keys : sequence of str
        The varied dotted keys.
    rebuild : callable
        ``rebuild(overrides) -> (machine, system)``: the one-design path, used for a design
        that breaks a rule (it raises the user's error) or that warns (its warnings are shown).

    Use :meth:`reason` first: the builder refuses keys it cannot vectorise.
    """

    def __init__(self, machine, system, keys: Sequence[str], rebuild: Callable):
        why = self.reason(machine, keys)
        if why is not None:
            raise ValueError(f"not vectorised: {why}")
        self.machine, self.system, self.keys, self.rebuild = machine, system, tuple(keys), rebuild
        self._base = self._base_values(machine)

    #: None when every key is vectorised for this machine, else why not (one line).
    reason = staticmethod(why_not_vectorised)

    @staticmethod
    def _base_values(machine) -> dict[str, float]:
        """The validated base values (SI) the array laws read where a key is not varied."""
        out = {"masses.m_i": float(machine.masses["i"]), "masses.m_o": float(machine.masses["o"])}
        support = machine.support
        if _kinds(machine).get("support") == "shear-pad":
            out.update({"support.thickness": float(support.thickness), "support.area": float(support.area)})
            if _inline_shear_pad(machine):
                out.update({"support.E": float(support.material.E), "support.nu": float(support.material.nu)})
        if _kinds(machine).get("support") == "explicit" and support.thickness is not None:
            out["support.thickness"] = float(support.thickness)
        if _kinds(machine)["bearing"] == "hertz":
            rolling = machine.bearing.rolling
            out.update(
                {
                    "bearing.clearance": float(rolling.clearance),
                    "bearing.Z": float(rolling.Z),
                    f"bearing.{rolling.element}_diameter": float(rolling.element_diameter),
                    "bearing.pitch_diameter": float(rolling.pitch_diameter),
                    "bearing.f_inner": float(rolling.f_inner),
                    "bearing.f_outer": float(rolling.f_outer),
                }
            )
        out["load.Q"] = float(machine.load.magnitude)
        out["load.angle"] = float(machine.load.angle)
        kind = _kinds(machine).get("support")
        if kind in _LAYERS:
            out["support.thickness"] = float(support.thickness)
            if kind == "compression-pad":
                out["support.width"] = float(support.width)
                if support.length is not None:
                    out["support.length"] = float(support.length)
            else:
                out["support.inner_radius"] = float(support.inner_radius)
                out["support.length"] = float(support.length)
            mat = support.material
            for name in ("E", "eta", "nu", "bulk_modulus"):
                v = getattr(mat, name, None)
                if v is not None:
                    out[f"support.{name}"] = float(v)
        return out

    def matrices(self, values: Mapping[str, np.ndarray], overrides_of: Callable[[int], list]):
        """(M, C, K), each (N, n, n), of the designs whose varied values are ``values`` (SI, (N,)): real, except K
        complex (K* = k'(1 + i eta), C = 0) for a hysteretic layer (modes then by :meth:`iterated_modes`).

        ``overrides_of(j)`` gives design j's overrides (for the one-design path).  Emits the
        plausibility and validity warnings of the one-design path (one per kind, with a count).
        """
        return self.build(values, overrides_of)[:3]

    def build(self, values: Mapping[str, np.ndarray], overrides_of: Callable[[int], list]):
        """(M, C, K, links): :meth:`matrices` and the links' 2x2 blocks with the varied values, for
        :meth:`link_checks` of the same designs (no state is kept: a builder may serve several threads)."""
        N = len(next(iter(values.values())))
        vals = {k: np.asarray(values[k], dtype=float) for k in self.keys}
        # the first design that breaks any rule (a field's range, or a rule between fields) is the one reported
        first = None  # (design, key, rule)
        for key in self.keys:
            section, _, name = key.partition(".")
            rule = VECTOR_FIELDS[(section, _kinds(self.machine).get(section))][name]
            bad = _breaks(vals[key], rule)
            if key == "bearing.Z":
                with np.errstate(invalid="ignore"):
                    bad |= vals[key] != np.round(vals[key])
            if np.any(bad) and (first is None or int(np.flatnonzero(bad)[0]) < first[0]):
                first = (int(np.flatnonzero(bad)[0]), key, rule)
        cross = self._cross_rules(vals, N)
        if np.any(cross) and (first is None or int(np.flatnonzero(cross)[0]) < first[0]):
            first = (int(np.flatnonzero(cross)[0]), None, None)
        if first is not None:
            j, key, rule = first
            if key is not None:
                self._refuse(j, key, vals[key], rule, overrides_of)
            self.rebuild(overrides_of(j))  # the one-design path raises the user's error for this design
            raise InputError("vary", dict(overrides_of(j)), "a variant the configuration reader accepts")

        def get(key):
            return vals[key] if key in vals else self._base[key]

        m_i, m_o = get("masses.m_i"), get("masses.m_o")
        blocks = {}
        warn_also = []  # (mask, text) of warnings found while building (the bearing's contact pressure)
        for link in self.system.links:
            k = link.stiffness.constant  # complex only for a hysteretic layer: K* = k'(1 + i eta), C = 0
            blocks[link.name] = (k if np.iscomplexobj(k) and np.any(k.imag) else k.real, link.damping.constant.real)
        kinds = _kinds(self.machine)
        if kinds["bearing"] == "hertz":
            if any(k.startswith(("bearing.", "load.")) for k in self.keys):
                K_b, C_b, pressure, blocks["hertz"] = self._hertz_blocks(vals, N, overrides_of)
                blocks["bearing"] = (K_b, C_b)
                warn_also.append((pressure, "the ISO 76 static limit"))
        elif any(k.startswith("bearing.") for k in self.keys):
            blocks["bearing"] = self._matrix_blocks("bearing", vals, N)
        support = self.machine.support
        if kinds.get("support") == "shear-pad" and any(k.startswith(("support.", "masses.")) for k in self.keys):
            # the viscous laws tune to the masses (omega_n = sqrt(k / m)): a mass changes C_pu too
            from ...support.shear_pad import stiffness_array

            if _inline_shear_pad(self.machine):
                eta = vals.get("support.eta", float(support.material.eta))
                k0 = stiffness_array(
                    get("support.E"), get("support.nu"), eta, get("support.thickness"), get("support.area")
                )
            else:  # ShearPad.stiffness_from_moduli with the material's 0 Hz G*
                k = support.material.moduli(0.0).G[0] * (np.asarray(get("support.area")) / get("support.thickness"))
                k0 = np.stack([k, k], axis=-1)
            k0 = np.broadcast_to(k0, (N, 2))
            blocks["support"] = _layer_blocks(k0, support, m_i, m_o)
        elif kinds.get("support") == "explicit" and any(k.startswith("support.") for k in self.keys):
            blocks["support"] = self._matrix_blocks("support", vals, N)
        elif kinds.get("support") in _LAYERS and any(k.startswith(("support.", "masses.")) for k in self.keys):
            layer = self._layer(vals, N)
            k0 = self._layer_stiffness(layer)
            blocks["support"] = _layer_blocks(k0, support, m_i, m_o)
            blocks["layer"] = layer
        M, C, K = self._assemble(blocks, {"i": m_i, "o": m_o}, N)
        from ...checks import constant_systems_ok

        bad = np.flatnonzero(~constant_systems_ok(M, C, K))
        if bad.size:
            self.rebuild(overrides_of(int(bad[0])))  # raises the InputError naming the field
            raise InputError("vary", dict(overrides_of(int(bad[0]))), "a variant with finite, representable matrices")
        self._warn(vals, N, overrides_of, warn_also)
        return M, C, K, {"blocks": blocks, "values": vals}

    def iterated_modes(self, M, C, K, overrides_of) -> dict:
        """Modes (``f_n_hz``, ``f_d_hz``, ``zeta`` (N, n)) of designs with a hysteretic layer (a constant complex K).

        The batched per-mode iteration of the one-at-a-time path (:func:`rbh.analysis.batch.iterated_modes`:
        storage stiffness Re K, damping C + Im K / omega_r at each mode's own frequency), on the stacked
        matrices; a design it does not settle goes through :func:`rbh.modal` (rebuilt by the one-design path),
        as there.
        """
        from ...analysis import batch
        from ...analysis.modal import modal

        N, n = M.shape[:2]

        def evaluate(omega):
            shape = (N, omega.shape[1], n, n)
            return np.broadcast_to(K[:, None], shape), np.broadcast_to(C[:, None], shape)

        res = batch.iterated_modes(M, evaluate)
        out = {k: np.array(res[k]) for k in ("f_n_hz", "f_d_hz", "zeta")}
        for j in np.flatnonzero(~res["ok"]):
            r = modal(self.rebuild(overrides_of(int(j)))[1])
            k = min(len(r.modes), n)
            for name in out:
                out[name][j] = np.nan
                out[name][j, :k] = getattr(r, name)[:k]
        return out

    def _cross_rules(self, vals, N: int) -> np.ndarray:
        """Designs (N,) that break a rule between fields: a layer's inline 9 K > E (1 + eta^2) (a positive G'),
        a Hertz bearing's geometry (:meth:`_hertz_rules`)."""
        bad = np.zeros(N, dtype=bool)
        if "support.bulk_modulus" in self._base and any(f"support.{k}" in vals for k in _MATERIAL_KEYS):

            def get(name):
                return np.broadcast_to(vals.get(f"support.{name}", self._base.get(f"support.{name}", 0.0)), (N,))

            E, eta, K = get("E"), get("eta"), get("bulk_modulus")
            with np.errstate(invalid="ignore"):
                bad |= ~(9.0 * K > E * (1.0 + eta**2))
        if _kinds(self.machine)["bearing"] == "hertz" and any(k.startswith(("bearing.", "load.")) for k in vals):
            bad |= self._hertz_rules(vals, N)
        return bad

    def _matrix_blocks(self, section: str, vals, N: int):
        base = getattr(self.machine, section)
        K = np.broadcast_to(base.stiffness.constant.real, (N, 2, 2)).copy()
        C = np.broadcast_to(base.damping.constant.real, (N, 2, 2)).copy()
        for key, v in vals.items():
            sec, _, name = key.partition(".")
            if sec != section or name not in _MATRIX_KEYS:
                continue
            target = K if name[0] == "k" else C
            for i, j in _ENTRY[name[1:]]:
                target[:, i, j] = v
        return K, C

    def _assemble(self, blocks, masses, N: int):
        s = self.system
        n = s.n
        M = np.zeros((N, n, n))
        for j, dof in enumerate(s.dofs):
            M[:, j, j] = masses[dof.split("_", 1)[1]]
        C = np.zeros((N, n, n))
        K = np.zeros((N, n, n), dtype=complex if any(np.iscomplexobj(blocks[lk.name][0]) for lk in s.links) else float)
        for link in s.links:
            sa, sb = s._node_slice(link.a), s._node_slice(link.b)
            for out, blk in zip((K, C), blocks[link.name], strict=True):
                if sa is not None:
                    out[:, sa, sa] += blk
                if sb is not None:
                    out[:, sb, sb] += blk
                if sa is not None and sb is not None:
                    out[:, sa, sb] -= blk
                    out[:, sb, sa] -= blk
        return M, C, K

    def _refuse(self, j: int, key: str, values: np.ndarray, rule, overrides_of) -> None:
        self.rebuild(overrides_of(j))  # the one-design path raises the user's error for this design
        raise InputError(key, float(values[j]), _rule_text(rule))  # the same rule, should the reader not refuse
