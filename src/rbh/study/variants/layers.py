"""Compression pads and bushings over arrays of designs: sizes, moduli, stiffness, and the warnings of their laws.

The mixin :class:`LayerArrays` of :class:`~rbh.study.variants.builder.ArrayBuilder`
evaluates a layer's laws (``stiffness_array`` of :mod:`rbh.support.compression_pad`
and :mod:`rbh.support.bushing`) for every design; :func:`_layer_blocks` turns a
layer's complex stiffness into its K and C blocks (hysteretic or viscous), and
:func:`_layer_warning_masks` finds the designs the one-design path would warn of.
"""

from __future__ import annotations

import numpy as np

from .fields import _MATERIAL_KEYS, _kinds


class LayerArrays:
    """The layer laws of an :class:`~rbh.study.variants.builder.ArrayBuilder` (reads its ``machine`` and ``_base``)."""

    def _layer(self, vals, N: int) -> dict:
        """The compression pad's or bushing's sizes (m) and 0 Hz moduli (E*, G*, 1/K*) of every design."""
        kind = _kinds(self.machine)["support"]
        support = self.machine.support
        base = self._base

        def get(name):
            return vals.get(f"support.{name}", base.get(f"support.{name}"))

        raw = self.machine.raw.get("support", {})
        if any(f"support.{k}" in vals for k in _MATERIAL_KEYS):
            # the inline material's moduli as rbh.material_laws.Material.moduli computes them
            E = get("E") * (1 + 1j * np.asarray(get("eta"), dtype=float))
            if "support.bulk_modulus" in base:
                K = np.asarray(get("bulk_modulus"), dtype=float)
                G = 3.0 * K * E / (9.0 * K - E)
                Kc = (1.0 / K) * np.ones_like(E)
            else:
                nu = np.asarray(get("nu"), dtype=float)
                G = E * (0.5 / (1.0 + nu))
                Kc = 3.0 * (1.0 - 2.0 * nu) / E
        else:
            m0 = support.material.moduli(0.0)
            E, G, Kc = m0.E[0], m0.G[0], m0.bulk_compliance[0]
        out = {"E": E, "G": G, "Kc": Kc, "thickness": get("thickness")}
        if kind == "compression-pad":
            width = vals.get("support.diameter", vals.get("support.width", base["support.width"]))
            if support.shape == "disc":
                length = None
            elif "support.length" in vals:
                length = vals["support.length"]
            elif "length" in raw:
                length = base["support.length"]
            else:
                length = width  # the reader's default: a square of side width
            out.update(width=width, length=length)
        else:
            a = vals["support.inner_diameter"] / 2 if "support.inner_diameter" in vals else get("inner_radius")
            out.update(inner_radius=a, length=get("length"))
        return {k: (v if v is None else np.broadcast_to(v, (N,))) for k, v in out.items()}

    def _layer_arguments(self, layer) -> dict:
        """Keyword arguments of the layer module's array laws (``stiffness_array``, ``strains_array``) after
        the moduli: the designs' geometry and the support's fixed settings."""
        support = self.machine.support
        if _kinds(self.machine)["support"] == "compression-pad":
            return dict(
                shape=support.shape,
                law=support.law,
                width=layer["width"],
                length=layer["length"],
                thickness=layer["thickness"],
                pads_x=support.pads_x,
                pads_y=support.pads_y,
            )
        return dict(
            law=support.law, inner_radius=layer["inner_radius"], thickness=layer["thickness"], length=layer["length"]
        )

    def _layer_stiffness(self, layer) -> np.ndarray:
        """Complex (k*_x, k*_y) (N, 2) of the designs' layers (their module's ``stiffness_array``)."""
        if _kinds(self.machine)["support"] == "compression-pad":
            from ...support.compression_pad import stiffness_array

            return stiffness_array(layer["E"], layer["G"], layer["Kc"], **self._layer_arguments(layer))
        from ...support.bushing import stiffness_array

        return stiffness_array(layer["G"], layer["Kc"], **self._layer_arguments(layer))

    def _layer_warnings(self, vals, N: int) -> list:
        return _layer_warning_masks(self, vals, N)


def _layer_warning_masks(builder, vals, N: int) -> list:
    """(mask, text) of the warnings a compression pad or bushing design gives (plausibility and validity)."""
    support = builder.machine.support
    kind = _kinds(builder.machine)["support"]
    raw = builder.machine.raw.get("support", {})
    layer = builder._layer(vals, N)
    t = layer["thickness"]
    out = []
    if "support.thickness" in vals or any(
        f"support.{k}" in vals for k in ("width", "length", "diameter", "inner_radius")
    ):
        # rbh.plausibility: a layer thicker than a size the configuration gives
        sizes = [
            layer[k]
            for k in ("width", "length", "inner_radius")
            if k in layer and layer[k] is not None and (k in raw or (k == "width" and "diameter" in raw))
        ]
        if kind == "bushing" and "inner_radius" not in raw:
            sizes = [layer["length"]] if "length" in raw else []
        if sizes:
            out.append((np.any([t > z for z in sizes], axis=0), "a layer thicker than its own size"))
    if "support.bulk_modulus" in vals or ("support.bulk_modulus" in builder._base and "support.E" in vals):
        K = np.broadcast_to(vals.get("support.bulk_modulus", builder._base["support.bulk_modulus"]), (N,))
        out.append((3.0 * K < np.real(layer["E"]), "negative Poisson's ratio"))
    if kind == "compression-pad":
        from ...support.compression_pad import LAW_TOLERANCE, apparent_modulus_array

        w, L = layer["width"], layer["length"]
        S = w / (4 * t) if support.shape == "disc" else w * L / (2 * (w + L) * t)
        args = (layer["E"], layer["G"], layer["Kc"], support.shape, w, L, t)
        gl = apparent_modulus_array("gent-lindley", *args).real
        tl = apparent_modulus_array("thin-layer", *args).real
        out.append((S < 1, "shape factor S"))
        out.append((np.abs(gl / tl - 1) > LAW_TOLERANCE, "Gent-Lindley modulus differs"))
    else:
        from ...support import bushing as bu

        a, L = layer["inner_radius"], layer["length"]
        if support.law == "long":
            fin = bu.thin_layer_bush_stiffness(layer["G"], layer["Kc"], a, t, L).real
            inf = bu.thin_layer_bush_stiffness(layer["G"], layer["Kc"], a, t, L, infinite=True).real
            out.append((1 - fin / inf > bu.END_TOLERANCE, "ignores the free ends"))
        else:
            out.append((t / a > bu.THIN_RADIUS_LIMIT, "not a thin layer"))
            out.append((t / L > bu.THIN_LENGTH_LIMIT, "too short for thin-layer theory"))
    return out


def _layer_blocks(k0, support, m_i, m_o):
    """(K, C) (N, 2, 2) of a layer from its complex (k*_x, k*_y) (N, 2): k* itself with C = 0 (``hysteretic``),
    or Re k* with the viscous law's C (:func:`rbh.support.layer.viscous_damping_array`)."""
    if support.damping_law == "hysteretic":
        return _diag(k0), np.zeros(k0.shape[:-1] + (2, 2))
    from ...support.layer import viscous_damping_array

    return _diag(k0.real), _diag(viscous_damping_array(k0, support.damping_law, support.omega_n, m_i, m_o))


def _diag(k: np.ndarray) -> np.ndarray:
    """(N, 2) -> (N, 2, 2) diagonal."""
    out = np.zeros(k.shape[:-1] + (2, 2), dtype=k.dtype)
    out[..., 0, 0], out[..., 1, 1] = k[..., 0], k[..., 1]
    return out
