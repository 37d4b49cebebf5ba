"""More variant kinds built over arrays (rbh.study.variants): compression pads, bushings, Hertz bearings.

Every kind is checked against the one-design build (``machine_and_system`` per design): M, C, K to
1e-10 relative over a grid of designs including edge values, the static link checks against
``rbh.static``, the errors (same text, same field, the first bad design) and the warnings.
"""

import copy
import warnings

import numpy as np
import pytest

import rbh
from rbh.config import machine_and_system, read_config
from rbh.errors import InputError
from rbh.study import variants
from rbh.study.sweep import sweep

PAD, _ = read_config("compression_pad")
BUSH, _ = read_config("bushing")


def _viscous(raw, **support):
    """``raw`` with a viscous damping law (the array path needs real M, C, K) and inline material keys."""
    raw = copy.deepcopy(raw)
    s = raw["support"]
    s.pop("material", None)
    s.pop("temperature", None)
    s.update({"E": "60 MPa", "nu": 0.49, "eta": 0.12, "damping": "paper"})
    s.update(support)
    return raw


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def _builder(raw, keys):
    machine, system = machine_and_system(raw)
    why = variants.ArrayBuilder.reason(machine, keys)
    assert why is None, why
    return variants.ArrayBuilder(machine, system, keys, lambda ov: machine_and_system(raw, ov))


def _grid(vary):
    """Every combination of the values of ``vary``: {key: (N,)} and the per-design override lists."""
    keys = list(vary)
    mesh = np.meshgrid(*[np.asarray(vary[k], float) for k in keys], indexing="ij")
    values = {k: m.ravel() for k, m in zip(keys, mesh)}
    N = mesh[0].size
    return values, [[(k, float(values[k][j])) for k in keys] for j in range(N)]


def _compare(raw, vary):
    values, overrides = _grid(vary)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        b = _builder(raw, list(vary))
        M, C, K = b.matrices(values, lambda j: overrides[j])
        ref = [machine_and_system(raw, ov)[1].constant_matrices() for ov in overrides]
    for i, got in enumerate((M, C, K)):
        want = np.stack([r[i] for r in ref])
        assert got.shape == want.shape
        assert not np.iscomplexobj(got)
        assert _rel(got, want) <= 1e-10, ("M", "C", "K")[i]


PAD_DISC = _viscous(PAD, shape="disc", diameter="80 mm")
for _k in ("width", "length"):
    PAD_DISC["support"].pop(_k)
PAD_SQUARE = _viscous(PAD)
PAD_SQUARE["support"].pop("length")  # the length follows the width (a square)
PAD_BULK = _viscous(PAD, law="gent-lindley", pads_x=1, pads_y=2, damping="equivalent-viscous", omega_n="assembly")
PAD_BULK["support"].pop("nu")
PAD_BULK["support"]["bulk_modulus"] = "2.5 GPa"

LAYER_CASES = [
    # the shipped rectangle (thin-layer law), thin to thick, near-incompressible to compressible
    (_viscous(PAD), {"support.thickness": [0.5e-3, 2e-3, 9e-3], "support.width": [0.02, 0.07354, 0.3]}),
    (_viscous(PAD), {"support.length": [0.01, 0.07354, 1.0], "support.nu": [-0.5, 0.3, 0.4999]}),
    (_viscous(PAD), {"support.E": [1e6, 60e6, 2e9], "support.eta": [0.0, 0.12, 1.5]}),
    (PAD_SQUARE, {"support.width": [0.03, 0.1], "masses.m_o": [50.0, 400.0]}),
    (PAD_DISC, {"support.diameter": [0.01, 0.08, 0.4], "support.thickness": [1e-3, 5e-3], "support.nu": [0.45, 0.499]}),
    (_viscous(PAD_DISC, law="gent-lindley"), {"support.diameter": [0.01, 0.4], "support.E": [20e6, 90e6]}),
    (PAD_BULK, {"support.bulk_modulus": [0.1e9, 2.5e9, 50e9], "support.width": [0.03, 0.2], "masses.m_i": [90.0, 200.0]}),
    (_viscous(PAD, omega_n="40 Hz"), {"support.thickness": [1e-3, 4e-3], "bearing.k": [5e7, 3e8]}),
    (_viscous(BUSH), {"support.thickness": [0.5e-3, 2e-3, 20e-3], "support.length": [5e-3, 0.03863, 0.5]}),
    (_viscous(BUSH), {"support.inner_radius": [5e-3, 0.07, 0.5], "support.nu": [0.0, 0.49, 0.4999]}),
    (_viscous(BUSH, law="long"), {"support.thickness": [1e-5, 1e-4, 2e-3, 0.05], "support.E": [10e6, 200e6]}),
    (
        _viscous(BUSH, law="long", inner_diameter="140 mm", bulk_modulus="3 GPa", nu=None),
        {"support.inner_diameter": [0.01, 0.14, 1.0], "support.eta": [0.0, 0.3]},
    ),
]
for _raw, _ in LAYER_CASES:
    if _raw["support"].get("nu", 0) is None:
        del _raw["support"]["nu"]
    if "inner_diameter" in _raw["support"]:
        _raw["support"].pop("inner_radius", None)


@pytest.mark.parametrize("raw,vary", LAYER_CASES, ids=[f"{r['support']['type']}:{','.join(v)}" for r, v in LAYER_CASES])
def test_layer_matrices_match_the_one_design_build(raw, vary):
    _compare(raw, vary)


def test_array_stiffness_laws_equal_the_one_pad_laws():
    """The added array helpers against the scalar laws (their own definitions) pad by pad."""
    from rbh.materials import ConstantMaterial
    from rbh.support import bushing, compression_pad as cp

    rng = np.random.default_rng(3)
    N = 40
    E = rng.uniform(5e6, 500e6, N) * (1 + 1j * rng.uniform(0, 1, N))
    nu = rng.uniform(0.3, 0.4999, N)
    G = E * (0.5 / (1 + nu))
    Kc = 3 * (1 - 2 * nu) / E
    t = rng.uniform(0.5e-3, 10e-3, N)
    w = rng.uniform(0.01, 0.3, N)
    L = rng.uniform(0.01, 0.6, N)
    for shape in ("rectangle", "disc"):
        for law in ("thin-layer", "gent-lindley"):
            got = cp.stiffness_array(
                E, G, Kc, shape=shape, law=law, width=w, length=None if shape == "disc" else L, thickness=t,
                pads_x=1, pads_y=2,
            )
            for j in range(0, N, 7):
                mat = ConstantMaterial(float(E[j].real), float(E[j].imag / E[j].real), nu=float(nu[j]))
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", rbh.errors.RbhWarning)
                    pad = cp.CompressionPad(
                        mat, float(t[j]), float(w[j]), shape=shape, length=None if shape == "disc" else float(L[j]),
                        pads_x=1, pads_y=2, law=law,
                    )
                want = pad.directional_stiffness(0.0)[0]
                assert np.max(np.abs(got[j] - want)) <= 1e-12 * np.max(np.abs(want))
    for law in ("thin-layer", "long"):
        got = bushing.stiffness_array(G, Kc, law=law, inner_radius=w, thickness=t * np.geomspace(1e-3, 1, N), length=L)
        for j in range(0, N, 7):
            mat = ConstantMaterial(float(E[j].real), float(E[j].imag / E[j].real), nu=float(nu[j]))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", rbh.errors.RbhWarning)
                bush = bushing.Bushing(mat, float(w[j]), float(t[j] * np.geomspace(1e-3, 1, N)[j]), float(L[j]), law=law)
            want = bush.directional_stiffness(0.0)[0]
            assert np.max(np.abs(got[j] - want)) <= 1e-12 * np.max(np.abs(want))


def test_rectangle_series_is_independent_of_the_other_designs():
    """A design's pressure does not depend on which designs share its block (each keeps its own series length)."""
    from rbh.support import compression_pad as cp

    G = np.array([20e6, 20e6 * (1 + 0.3j), 1e5])
    Kc = np.array([1 / 2.5e9, 3 * (1 - 2 * 0.4999) / 60e6, 1 / 1e6])
    w, L, t = np.array([0.3, 0.07, 0.05]), np.array([0.3, 0.2, 0.05]), np.array([0.5e-3, 2e-3, 5e-3])
    together = cp.pressure_rectangle_array(G, Kc, w, L, t)
    for j in range(3):
        alone = cp.pressure_rectangle_array(G[j], Kc[j], w[j], L[j], t[j])
        assert abs(alone[0] - together[j]) <= 1e-14 * abs(together[j])
        # the one-pad series (independent code path: far terms by an expansion when they are many)
        ref = cp.pressure_rectangle(G[j], Kc[j], w[j], L[j], t[j])[0]
        assert abs(ref - together[j]) <= 1e-12 * abs(ref)


@pytest.mark.parametrize(
    "raw,vary",
    [
        (_viscous(PAD), {"support.thickness": [1e-3, 2e-3, 6e-3], "support.E": [30e6, 90e6]}),
        (_viscous(PAD, pads_x=1, pads_y=1), {"support.width": [0.04, 0.1], "masses.m_i": [100.0, 180.0]}),
        (PAD_DISC, {"support.diameter": [0.04, 0.12], "support.nu": [0.45, 0.4999]}),
        (_viscous(BUSH), {"support.thickness": [1e-3, 3e-3], "support.length": [0.02, 0.06]}),
        (_viscous(BUSH, law="long"), {"support.inner_radius": [0.03, 0.09], "support.E": [30e6, 90e6]}),
    ],
)
def test_layer_sweeps_match_the_one_design_analyses(monkeypatch, raw, vary):
    """Whole sweeps (modes, peaks, static with the layer's strain checks) built over arrays and one by one."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        plan_machine = machine_and_system(raw)[0]
        assert variants.ArrayBuilder.reason(plan_machine, list(vary)) is None
        called = []
        real = variants.builder_for

        def spy(p):
            b = real(p)
            called.append(b)
            return b

        monkeypatch.setattr(variants, "builder_for", spy)
        fast = sweep(raw, vary, outputs=["modes", "peaks", "static"], progress=False)
        assert called and all(b is not None for b in called)
        monkeypatch.setattr(variants, "builder_for", lambda p: None)
        slow = sweep(raw, vary, outputs=["modes", "peaks", "static"], progress=False)
    names = [n for n in slow.data_vars if n.startswith("support_")]
    assert "support_strain" in names and len(names) >= 6
    for name in ["f_n_hz", "zeta", "peak_amplitude_m_per_n", "static_displacement_m"] + names:
        a, b = fast[name].values, slow[name].values
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        assert _rel(a[ok], b[ok]) < 1e-10, name
    # and one design against rbh.static directly (an independent path: the layer's own strains())
    ov = {k: float(np.asarray(v)[-1]) for k, v in vary.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        st = rbh.static(machine_and_system(raw, list(ov.items()))[1])
    last = fast.isel({k: -1 for k in vary})
    for key, value in st.links["support"].checks.items():
        assert abs(float(last[f"support_{key}"]) - value) <= 1e-10 * max(abs(value), 1e-300), key


@pytest.mark.parametrize(
    "raw,key,good,bad",
    [
        (_viscous(PAD), "support.thickness", 2e-3, -1e-3),
        (_viscous(PAD), "support.width", 0.05, 0.0),
        (_viscous(PAD), "support.length", 0.05, float("nan")),
        (PAD_DISC, "support.diameter", 0.05, -0.1),
        (_viscous(PAD), "support.nu", 0.4, 0.5),
        (_viscous(PAD), "support.E", 60e6, -1.0),
        (_viscous(BUSH), "support.eta", 0.1, -0.2),
        (_viscous(BUSH), "support.inner_radius", 0.05, 0.0),
        (PAD_BULK, "support.bulk_modulus", 2e9, 1e6),  # the cross rule 9 K > E (1 + eta^2)
        (PAD_BULK, "support.E", 60e6, 30e9),
    ],
)
def test_a_bad_layer_value_fails_as_in_the_one_design_path(raw, key, good, bad):
    with pytest.raises(InputError) as ref:
        machine_and_system(raw, [(key, bad)])
    values = np.array([good, good, bad, good, bad])  # the first bad design is the third
    seen = []

    def overrides_of(j):
        seen.append(j)
        return [(key, float(values[j]))]

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        b = _builder(raw, [key])
        with pytest.raises(InputError) as got:
            b.matrices({key: values}, overrides_of)
    assert str(got.value) == str(ref.value)
    assert got.value.field == ref.value.field
    assert seen[-1] == 2


def test_layer_validity_warnings_are_counted():
    raw = _viscous(PAD)
    # S = w / (4 t) for the square: S < 1 for the two thickest of the four designs
    thick = np.array([2e-3, 5e-3, 30e-3, 40e-3])
    with pytest.warns(rbh.errors.RbhWarning, match=r"2 warnings like this one in 4 designs: compression-pad: shape factor"):
        b = _builder(raw, ["support.thickness"])
        b.matrices({"support.thickness": thick}, lambda j: [("support.thickness", float(thick[j]))])
    raw = _viscous(BUSH)
    t = np.array([2e-3, 9e-3, 10e-3])  # t / L > 0.2 for t > 7.7 mm
    with pytest.warns(rbh.errors.RbhWarning, match=r"2 warnings like this one in 3 designs: bushing: t / L"):
        b = _builder(raw, ["support.thickness"])
        b.matrices({"support.thickness": t}, lambda j: [("support.thickness", float(t[j]))])


@pytest.mark.parametrize(
    "raw,keys",
    [
        (PAD, ["support.thickness"]),  # hysteretic: a complex K
        (BUSH, ["support.thickness"]),  # a frequency-dependent material at 40 degC (hysteretic)
    ],
)
def test_layers_that_stay_design_by_design_say_why(raw, keys):
    machine = machine_and_system(raw)[0]
    why = variants.ArrayBuilder.reason(machine, keys)
    assert isinstance(why, str) and "hysteretic" in why


def test_a_material_table_allows_geometry_keys_only():
    raw = copy.deepcopy(PAD)
    raw["support"]["damping"] = "paper"  # its [support.material] table is constant
    machine = machine_and_system(raw)[0]
    assert variants.ArrayBuilder.reason(machine, ["support.thickness"]) is None
    assert "inline" in variants.ArrayBuilder.reason(machine, ["support.E"])
    _compare(raw, {"support.thickness": [1e-3, 3e-3], "support.width": [0.05, 0.1]})
