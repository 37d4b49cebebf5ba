"""The static checks and warnings of variants built over arrays, as the one-design path gives them.

The mixin :class:`StaticChecks` of :class:`~rbh.study.variants.builder.ArrayBuilder`:
static forces and displacements of every design, the static checks of its
links (strains, stresses, a Hertz bearing's safety), and the plausibility and
validity warnings of the one-design path, shown once per kind with the number
of designs concerned.
"""

from __future__ import annotations

import warnings
from typing import Mapping

import numpy as np

from ...errors import ValidityWarning
from .fields import _HERTZ_CHECKS, _LAYER_CHECKS, _LAYERS, _kinds


class StaticChecks:
    """Static checks and warnings of an :class:`~rbh.study.variants.builder.ArrayBuilder` (reads its ``machine``,
    ``system``, ``rebuild`` and ``_base``)."""

    def static_displacements(self, K, links) -> np.ndarray:
        """Static displacements (N, n) of the designs of a :meth:`build`, m: K(0) q = f, or with a Hertz bearing
        the chain i -> bearing -> o -> support carrying the load by the bearing's own law (its secant, as
        :func:`rbh.analysis.static.static` solves it: the first step of its Newton iteration is exact there)."""
        from ...analysis import batch

        f = self.static_forces(links)
        if _kinds(self.machine)["bearing"] != "hertz":
            return batch.static_deflection(np.real(K), f)  # a hysteretic layer: its storage stiffness at 0 Hz
        N = K.shape[0]
        s = self.system
        st = self._hertz_state(links, N)
        Ks = np.broadcast_to(np.real(links["blocks"]["support"][0]), (N, 2, 2))
        Q = st["load"]
        q = np.zeros((N, s.n))
        q_o = np.linalg.solve(Ks, Q[:, :, None])[:, :, 0]
        io = s.dofs.index("x_i"), s.dofs.index("x_o")
        q[:, io[1] : io[1] + 2] = q_o
        q[:, io[0] : io[0] + 2] = q_o + st["deflection"]
        return q

    def static_forces(self, links) -> np.ndarray:
        """Static load vectors (N, n) of the designs of a :meth:`build` on the system's DOFs, N."""
        vals = links["values"]
        s = self.system
        f = s.static_force()
        if not any(k.startswith("load.") for k in vals):
            return f
        N = len(next(iter(vals.values())))
        Q = np.broadcast_to(vals.get("load.Q", self._base["load.Q"]), (N,))
        angle = np.broadcast_to(vals.get("load.angle", self._base["load.angle"]), (N,))
        out = np.zeros((N, s.n))
        node = self.machine.load.node
        xy = self._load_vectors(Q, angle)
        for c, axis in enumerate("xy"):
            dof = f"{axis}_{node}"
            if dof in s.dofs:
                out[:, s.dofs.index(dof)] += xy[:, c]
        return out

    def covers(self, link_checks) -> bool:
        """True when :meth:`link_checks` evaluates every (link, check) of ``link_checks``."""
        if _kinds(self.machine)["bearing"] == "hertz" and not self._hertz_chain():
            return False  # the static deflection of a Hertz bearing is its nonlinear law (rbh.static)
        return all(c in self._check_names() for c in link_checks)

    def _check_names(self) -> set:
        hertz = set()
        if _kinds(self.machine)["bearing"] == "hertz":
            hertz = {("bearing", k) for k in _HERTZ_CHECKS}
        return hertz | self._support_check_names()

    def _support_check_names(self) -> set:
        kind = _kinds(self.machine).get("support")
        if kind == "shear-pad":
            return {("support", "strain"), ("support", "stress_pa"), ("support", "allowable_strain")}
        if kind == "explicit" and self.machine.support.thickness is not None:
            return {("support", "strain")}
        if kind in _LAYERS:
            return {("support", name) for name in _LAYER_CHECKS[kind] + ("allowable_strain",)}
        return set()

    def link_checks(self, deflection: Mapping[str, np.ndarray], links: Mapping) -> dict:
        """The static checks of the links (:meth:`rbh.support.layer.Layer.static_report`) of the designs of a
        :meth:`build` (``links``, its fourth value), from each link's deflection (N, 2) in m; warns (once, with a
        count) where the design strain exceeds the allowable strain."""
        kind = _kinds(self.machine).get("support")
        out = {}
        if _kinds(self.machine)["bearing"] == "hertz" and "bearing" in deflection:
            N = deflection["bearing"].shape[0]
            out.update({("bearing", k): v for k, v in self._hertz_checks(links, N).items()})
        if "support" not in deflection:
            return out
        d = deflection["support"]
        mag = np.hypot(d[:, 0], d[:, 1])
        N = d.shape[0]

        def get(key):
            return np.broadcast_to(links["values"].get(key, self._base.get(key, np.nan)), (N,))

        if kind == "shear-pad":
            Kb = np.broadcast_to(np.real(links["blocks"]["support"][0]), (N, 2, 2))
            F = np.einsum("nij,nj->ni", Kb, d)
            strain = mag / get("support.thickness")
            allowable = float(self.machine.support.allowable_strain)
            out[("support", "strain")] = strain
            out[("support", "stress_pa")] = np.hypot(F[:, 0], F[:, 1]) / get("support.area")
            out[("support", "allowable_strain")] = np.full(N, allowable)
            self._warn_strain(strain, allowable, kind, N)
        elif kind == "explicit" and self.machine.support.thickness is not None:
            out[("support", "strain")] = mag / get("support.thickness")
        elif kind in _LAYERS:
            support = self.machine.support
            layer = links["blocks"].get("layer") or self._layer({}, N)
            Kb = np.broadcast_to(np.real(links["blocks"]["support"][0]), (N, 2, 2))
            if kind == "compression-pad":
                from ...support.compression_pad import strains_array

                checks = strains_array(d, layer["E"], layer["G"], layer["Kc"], **self._layer_arguments(layer))
            else:
                from ...support.bushing import strains_array

                F = np.einsum("nij,nj->ni", Kb, d)
                checks = strains_array(d, F, layer["G"], layer["Kc"], **self._layer_arguments(layer))
            allowable = float(support.allowable_strain)
            out.update({("support", k): v for k, v in checks.items()})
            out[("support", "allowable_strain")] = np.full(N, allowable)
            self._warn_strain(checks["strain"], allowable, kind, N)
        return out

    def _warn_strain(self, strain, allowable: float, kind: str, N: int) -> None:
        over = strain > allowable
        if np.any(over):
            j = int(np.flatnonzero(over)[0])
            count = int(over.sum())
            warnings.warn(
                (f"{count} warnings like this one in {N} designs: " if count > 1 else "")
                + f"support ({kind}): static design strain {strain[j]:.4g} exceeds the allowable strain "
                f"{allowable:g} (polyurethane creeps under sustained strain and heats under vibration; set "
                "support.allowable_strain to change the limit)",
                ValidityWarning,
                stacklevel=4,
            )

    def _warn(self, vals, N: int, overrides_of, more=()) -> None:
        """The one-design path's warnings, shown once per kind: its text for the first design, and a count."""
        from ...plausibility import PLAUSIBLE

        dims = {"thickness": "length", "m_i": "mass", "m_o": "mass", "E": "pressure", "area": "area"}
        masks = []
        for key, v in vals.items():
            name = key.rsplit(".", 1)[-1]
            rule = PLAUSIBLE.get((name, dims.get(name, "")))
            if rule is not None and (key.startswith("support.") or key.startswith("masses.")):
                if (
                    key.startswith("support.")
                    and _kinds(self.machine).get("support") == "explicit"
                    and name != "thickness"
                ):
                    continue
                masks.append(~((rule[0] <= v) & (v <= rule[1])))
            if key == "support.nu":
                masks.append(v < 0)  # ConstantMaterial: an auxetic layer warns
        if _kinds(self.machine).get("support") == "shear-pad" and (
            "support.thickness" in vals or "support.area" in vals
        ):
            t = vals.get("support.thickness", self._base["support.thickness"])
            a = vals.get("support.area", self._base["support.area"])
            masks.append(np.broadcast_to(t > np.sqrt(a), (N,)))
        # (mask, text): a design of the mask is rebuilt and only its warnings containing the text are shown
        masks = [(m, None) for m in masks] + list(more)
        if "bearing.clearance" in vals or ("bearing.ball_diameter" in vals or "bearing.roller_diameter" in vals):
            from ...plausibility import CLEARANCE_SHARE

            rolling = self.machine.bearing.rolling
            c = np.broadcast_to(vals.get("bearing.clearance", self._base["bearing.clearance"]), (N,))
            D = vals.get(f"bearing.{rolling.element}_diameter", rolling.element_diameter)
            low, high, _ = PLAUSIBLE[("clearance", "length")]
            if "bearing.clearance" in vals:
                masks.append((~((low <= c) & (c <= high)), "outside the plausible range"))
            masks.append((np.abs(c) > CLEARANCE_SHARE * D, "of the rolling element's diameter"))
        if _kinds(self.machine).get("support") in _LAYERS and any(k.startswith("support.") for k in vals):
            masks += self._layer_warnings(vals, N)
        for mask, match in masks:
            mask = np.broadcast_to(mask, (N,))
            count = int(np.count_nonzero(mask))
            if not count:
                continue
            j = int(np.flatnonzero(mask)[0])
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                self.rebuild(overrides_of(j))
            for w in caught:
                text = str(w.message)
                if match is not None and match not in text:
                    continue
                if count > 1:
                    text = f"{count} warnings like this one in {N} designs: {text}"
                warnings.warn(text, w.category, stacklevel=3)
