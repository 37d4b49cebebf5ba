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


def _rel_complex(a, b):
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
    values = {k: m.ravel() for k, m in zip(keys, mesh, strict=True)}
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
        assert np.iscomplexobj(got) == (np.iscomplexobj(want) and bool(np.any(want.imag))), ("M", "C", "K")[i]
        assert _rel_complex(got, want) <= 1e-10, ("M", "C", "K")[i]


def _paper_hysteretic():
    raw, _ = read_config("paper")
    raw["support"]["damping"] = "hysteretic"
    raw["support"].pop("omega_n", None)
    return raw


PAD_DISC = _viscous(PAD, shape="disc", diameter="80 mm")
for _k in ("width", "length"):
    PAD_DISC["support"].pop(_k)
PAD_SQUARE = _viscous(PAD)
PAD_SQUARE["support"].pop("length")  # the length follows the width (a square)
PAD_BULK = _viscous(PAD, law="gent-lindley", pads_x=1, pads_y=2, damping="equivalent-viscous", omega_n="assembly")
PAD_BULK["support"].pop("nu")
PAD_BULK["support"]["bulk_modulus"] = "2.5 GPa"

PAD_HYSTERETIC = _viscous(PAD, damping="hysteretic")
BUSH_HYSTERETIC = _viscous(BUSH, damping="hysteretic")


def _paper_pad_material(material, **support):
    """The paper's shear pad on another constant material (a shipped name or an inline bulk modulus)."""
    raw, _ = read_config("paper")
    for k in ("E", "nu", "eta"):
        raw["support"].pop(k, None)
    raw["support"].update(material)
    raw["support"].update(support)
    return raw


LAYER_CASES = [
    (_paper_pad_material({"material": "pu-paper"}), {"support.thickness": [1e-3, 4e-3], "support.area": [3e-3, 9e-3]}),
    (
        _paper_pad_material({"E": "60 MPa", "bulk_modulus": "2.5 GPa", "eta": 0.2}, damping="hysteretic"),
        {"support.thickness": [1e-3, 4e-3], "masses.m_o": [80.0, 200.0]},
    ),
    # hysteretic layers on constant materials: a constant complex K* = k'(1 + i eta), C = 0
    (PAD_HYSTERETIC, {"support.thickness": [1e-3, 2e-3, 8e-3], "support.eta": [0.0, 0.12, 1.0]}),
    (copy.deepcopy(PAD), {"support.width": [0.03, 0.2], "masses.m_o": [60.0, 300.0]}),  # the shipped example
    (BUSH_HYSTERETIC, {"support.length": [0.01, 0.2], "support.E": [20e6, 200e6], "bearing.k": [5e7, 3e8]}),
    # the shipped rectangle (thin-layer law), thin to thick, near-incompressible to compressible
    (_viscous(PAD), {"support.thickness": [0.5e-3, 2e-3, 9e-3], "support.width": [0.02, 0.07354, 0.3]}),
    (_viscous(PAD), {"support.length": [0.01, 0.07354, 1.0], "support.nu": [-0.5, 0.3, 0.4999]}),
    (_viscous(PAD), {"support.E": [1e6, 60e6, 2e9], "support.eta": [0.0, 0.12, 1.5]}),
    (PAD_SQUARE, {"support.width": [0.03, 0.1], "masses.m_o": [50.0, 400.0]}),
    (PAD_DISC, {"support.diameter": [0.01, 0.08, 0.4], "support.thickness": [1e-3, 5e-3], "support.nu": [0.45, 0.499]}),
    (_viscous(PAD_DISC, law="gent-lindley"), {"support.diameter": [0.01, 0.4], "support.E": [20e6, 90e6]}),
    (
        PAD_BULK,
        {"support.bulk_modulus": [0.1e9, 2.5e9, 50e9], "support.width": [0.03, 0.2], "masses.m_i": [90.0, 200.0]},
    ),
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
                E,
                G,
                Kc,
                shape=shape,
                law=law,
                width=w,
                length=None if shape == "disc" else L,
                thickness=t,
                pads_x=1,
                pads_y=2,
            )
            for j in range(0, N, 7):
                mat = ConstantMaterial(float(E[j].real), float(E[j].imag / E[j].real), nu=float(nu[j]))
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", rbh.errors.RbhWarning)
                    pad = cp.CompressionPad(
                        mat,
                        float(t[j]),
                        float(w[j]),
                        shape=shape,
                        length=None if shape == "disc" else float(L[j]),
                        pads_x=1,
                        pads_y=2,
                        law=law,
                    )
                want = pad.directional_stiffness(0.0)[0]
                assert np.max(np.abs(got[j] - want)) <= 1e-12 * np.max(np.abs(want))
    for law in ("thin-layer", "long"):
        got = bushing.stiffness_array(G, Kc, law=law, inner_radius=w, thickness=t * np.geomspace(1e-3, 1, N), length=L)
        for j in range(0, N, 7):
            mat = ConstantMaterial(float(E[j].real), float(E[j].imag / E[j].real), nu=float(nu[j]))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", rbh.errors.RbhWarning)
                bush = bushing.Bushing(
                    mat, float(w[j]), float(t[j] * np.geomspace(1e-3, 1, N)[j]), float(L[j]), law=law
                )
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
        (copy.deepcopy(PAD), {"support.thickness": [1e-3, 2e-3, 6e-3], "support.width": [0.05, 0.1]}),  # hysteretic
        (BUSH_HYSTERETIC, {"support.thickness": [1e-3, 3e-3], "masses.m_i": [100.0, 180.0]}),
        (_paper_hysteretic(), {"support.thickness": [1.5e-3, 3e-3], "support.eta": [0.05, 0.3]}),
        (_paper_pad_material({"material": "pu-paper"}), {"support.area": [3e-3, 8e-3], "load.Q": [1e3, 2e4]}),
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
    assert "support_strain" in names and len(names) >= 3
    # hysteretic designs one at a time: peaks by rbh.frf's bounded search (xatol 1e-9 f), not the kernel's root
    hysteretic = raw["support"].get("damping", "hysteretic") == "hysteretic"
    for name in ["f_n_hz", "f_d_hz", "zeta", "peak_f_hz", "peak_amplitude_m_per_n", "static_displacement_m"] + names:
        a, b = fast[name].values, slow[name].values
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        tol = 1e-8 if hysteretic and name.startswith("peak") else 1e-10
        assert _rel(a[ok], b[ok]) < tol, name
    assert np.array_equal(fast.n_peaks.values, slow.n_peaks.values)
    # and one design against rbh.static directly (an independent path: the layer's own strains())
    ov = {k: float(np.asarray(v)[-1]) for k, v in vary.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        system = machine_and_system(raw, list(ov.items()))[1]
        st = rbh.static(system)
        md = rbh.modal(system)  # its own per-mode iteration for a hysteretic layer
    last = fast.isel({k: -1 for k in vary})
    assert _rel(last.f_n_hz.values, md.f_n_hz) < 1e-9
    assert _rel(last.zeta.values, md.zeta) < 1e-9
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
    with pytest.warns(
        rbh.errors.RbhWarning, match=r"2 warnings like this one in 4 designs: compression-pad: shape factor"
    ):
        b = _builder(raw, ["support.thickness"])
        b.matrices({"support.thickness": thick}, lambda j: [("support.thickness", float(thick[j]))])
    raw = _viscous(BUSH)
    t = np.array([2e-3, 9e-3, 10e-3])  # t / L > 0.2 for t > 7.7 mm
    with pytest.warns(rbh.errors.RbhWarning, match=r"2 warnings like this one in 3 designs: bushing: t / L"):
        b = _builder(raw, ["support.thickness"])
        b.matrices({"support.thickness": t}, lambda j: [("support.thickness", float(t[j]))])


def test_a_shear_pad_on_a_material_table_allows_geometry_keys_only():
    raw = _paper_pad_material({"material": "pu-paper"})
    machine = machine_and_system(raw)[0]
    assert variants.ArrayBuilder.reason(machine, ["support.area", "load.Q"]) is None
    assert "support.E" in variants.ArrayBuilder.reason(machine, ["support.E"])  # E is in the material table
    raw = _paper_pad_material({"material": "pu-shore-90a-typical"}, damping="hysteretic")
    assert "depends on frequency" in variants.ArrayBuilder.reason(machine_and_system(raw)[0], ["support.area"])


def test_layers_on_frequency_dependent_materials_stay_design_by_design():
    machine = machine_and_system(BUSH)[0]  # a fractional-Zener material at 40 degC
    why = variants.ArrayBuilder.reason(machine, ["support.thickness"])
    assert isinstance(why, str) and "depends on frequency" in why
    assert variants.ArrayBuilder.reason(machine_and_system(PAD)[0], ["support.thickness"]) is None


def test_groove_factors_of_a_roller_bearing_say_why():
    machine = machine_and_system(_roller())[0]
    assert "ball bearings only" in variants.ArrayBuilder.reason(machine, ["bearing.f_inner"])
    assert "roller_diameter" in variants.ArrayBuilder.reason(machine, ["bearing.ball_diameter"])


def test_a_material_table_allows_geometry_keys_only():
    raw = copy.deepcopy(PAD)
    raw["support"]["damping"] = "paper"  # its [support.material] table is constant
    machine = machine_and_system(raw)[0]
    assert variants.ArrayBuilder.reason(machine, ["support.thickness"]) is None
    assert "inline" in variants.ArrayBuilder.reason(machine, ["support.E"])
    assert "inline" in variants.ArrayBuilder.reason(machine, ["support.eta"])  # not the inline default 0
    assert variants.ArrayBuilder.reason(machine, ["load.Q", "support.width"]) is None
    _compare(raw, {"support.thickness": [1e-3, 3e-3], "support.width": [0.05, 0.1]})


# ----------------------------------------------------------------------------- Hertz bearings, load.Q
HERTZ, _ = read_config("bearing_6312")


def _roller():
    raw = copy.deepcopy(HERTZ)
    raw["bearing"] = {
        "model": "hertz",
        "type": "roller",
        "Z": 14,
        "roller_diameter": "14 mm",
        "roller_length": "14 mm",
        "pitch_diameter": "90 mm",
        "clearance": "10 um",
        "c": "8300 N*s/m",
    }
    return raw


def _hertz_with(**bearing):
    raw = copy.deepcopy(HERTZ)
    raw["bearing"].update(bearing)
    return raw


HERTZ_CASES = [
    # light to heavy loads (above the ISO 76 contact-pressure limit), preload to play
    (HERTZ, {"load.Q": [1.0, 900.0, 9000.0, 3e5], "bearing.clearance": [-30e-6, 0.0, 5e-6, 40e-6]}),
    (HERTZ, {"bearing.Z": [3, 7, 8, 9], "bearing.ball_diameter": [0.005, 0.015, 0.022225, 0.033]}),
    (HERTZ, {"load.Q": [0.0, 50.0], "bearing.clearance": [-20e-6, -1e-6]}),  # no load on a preloaded bearing
    (HERTZ, {"load.angle": [0.0, 0.3, np.pi / 2, 2.0, 3 * np.pi / 2], "load.Q": [2000.0, 20000.0]}),
    (_hertz_with(cage_angle="10 deg", cage_samples=5), {"load.Q": [500.0, 9000.0], "bearing.Z": [5, 8]}),
    (_hertz_with(cx="8000 N*s/m", cy="9000 N*s/m", c=None), {"bearing.cx": [0.0, 1e4], "load.Q": [100.0, 1e4]}),
    (_roller(), {"load.Q": [10.0, 9000.0, 1e5], "bearing.clearance": [-20e-6, 0.0, 50e-6]}),
    (_roller(), {"bearing.Z": [6, 14, 16], "bearing.roller_diameter": [0.008, 0.0175]}),
    (HERTZ, {"load.Q": [1000.0, 9000.0], "support.thickness": [1.5e-3, 4e-3], "masses.m_i": [100.0, 180.0]}),
    (HERTZ, {"bearing.c": [0.0, 5e3, 2e4], "masses.m_o": [80.0, 200.0]}),  # K_b of the base for every design
    (HERTZ, {"bearing.pitch_diameter": [0.06, 0.097, 0.2], "bearing.f_inner": [0.505, 0.52, 0.57]}),
    (HERTZ, {"bearing.f_outer": [0.51, 0.53], "bearing.ball_diameter": [0.015, 0.022225], "load.Q": [300.0, 3e4]}),
    (_roller(), {"bearing.pitch_diameter": [0.07, 0.12], "load.Q": [500.0, 9000.0]}),
]
for _raw, _ in HERTZ_CASES:
    if _raw["bearing"].get("c", 0) is None:
        del _raw["bearing"]["c"]


@pytest.mark.parametrize("raw,vary", HERTZ_CASES, ids=[",".join(v) for _, v in HERTZ_CASES])
def test_hertz_matrices_match_the_one_design_build(raw, vary):
    _compare(raw, vary)


def test_linear_bearing_load_sweep_static_matches_rbh_static():
    vary = {"load.Q": [0.0, 4000.0, 9000.0, 20000.0], "load.angle": [0.0, np.pi / 3, np.pi / 2]}
    machine = rbh.load_machine("paper")
    assert variants.ArrayBuilder.reason(machine, list(vary)) is None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        ds = sweep("paper", vary, outputs=["modes", "static"], progress=False)
        for a, Q in enumerate(vary["load.Q"]):
            for b, angle in enumerate(vary["load.angle"]):
                system = rbh.load_machine("paper", {"load.Q": Q, "load.angle": angle}).system()
                st = rbh.static(system)
                got = ds.static_displacement_m.values[a, b]
                want = np.array([st[d] for d in system.dofs])
                assert np.max(np.abs(got - want)) <= 1e-10 * max(np.max(np.abs(want)), 1e-300)
                assert (
                    _rel(ds.support_strain.values[a, b] + 1e-300, st.links["support"].checks["strain"] + 1e-300) < 1e-10
                )


def test_hertz_sweep_matches_the_one_design_analyses(monkeypatch):
    vary = {"load.Q": [800.0, 9000.0, 40000.0], "bearing.clearance": [-10e-6, 0.0, 20e-6]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        fast = sweep("bearing_6312", vary, outputs=["modes", "peaks"], progress=False)
        monkeypatch.setattr(variants, "builder_for", lambda p: None)
        slow = sweep("bearing_6312", vary, outputs=["modes", "peaks"], progress=False)
        # an independent check of one design: rbh.modal of the one-design system
        m = rbh.modal(rbh.load_machine("bearing_6312", {"load.Q": 40000.0, "bearing.clearance": 20e-6}).system())
    for name in ("f_n_hz", "zeta", "peak_f_hz", "peak_amplitude_m_per_n"):
        a, b = fast[name].values, slow[name].values
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        assert _rel(a[ok], b[ok]) < 1e-10, name
    assert _rel(fast.f_n_hz.values[2, 2], m.f_n_hz) < 1e-10


@pytest.mark.parametrize(
    "raw,vary",
    [
        (HERTZ, {"load.Q": [50.0, 800.0, 9000.0, 4e5], "bearing.clearance": [-10e-6, 0.0, 20e-6]}),
        (HERTZ, {"load.Q": [500.0, 0.0], "bearing.clearance": [-10e-6, -2e-6]}),  # no load: no ISO 76 s0 (NaN)
        (_hertz_with(cage_angle="10 deg", cage_samples=4), {"bearing.Z": [6, 8], "load.angle": [0.2, 1.0]}),
        (_roller(), {"bearing.roller_diameter": [0.01, 0.016], "load.Q": [100.0, 9000.0]}),
        (HERTZ, {"support.thickness": [1.5e-3, 3e-3]}),  # the bearing's state is the base's
    ],
)
def test_hertz_static_matches_rbh_static(monkeypatch, raw, vary):
    """The static deflection by the bearing's own (secant) law and its contact checks, against rbh.static per design."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        fast = sweep(raw, vary, outputs=["static"], progress=False)
        monkeypatch.setattr(variants, "builder_for", lambda p: None)
        slow = sweep(raw, vary, outputs=["static"], progress=False)
    names = [n for n in slow.data_vars if n.startswith("bearing_")]
    assert {"bearing_hertz_dx_m", "bearing_q_max_n", "bearing_p_max_pa", "bearing_static_safety_s0"} <= set(names)
    for name in ["static_displacement_m", "support_strain"] + names:
        a, b = fast[name].values, slow[name].values
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        scale = np.max(np.abs(b[ok])) if ok.any() else 0.0
        assert np.all(np.abs(a[ok] - b[ok]) <= 1e-9 * scale), name
    # the secant law, not the tangent: for balls at zero clearance |q_i - q_o| = 3/2 |K_b^-1 Q| (Hertz n = 3/2)
    if 0.0 in vary.get("bearing.clearance", []) and 9000.0 in vary.get("load.Q", []):
        row = fast.sel({"bearing.clearance": 0.0, "load.Q": 9000.0})
        ratio = float(row.bearing_deflection_m) / float(row.bearing_tangent_deflection_m)
        assert abs(ratio - 1.5) < 0.02  # the pass mean of an 8-ball bearing: close to n


@pytest.mark.parametrize(
    "raw,key,good,bad",
    [
        (HERTZ, "bearing.Z", 8, 2),
        (HERTZ, "bearing.Z", 8, 8.5),
        (HERTZ, "bearing.Z", 8, 40),  # 40 balls of 22 mm do not fit on the pitch circle
        (HERTZ, "bearing.ball_diameter", 0.02, 0.2),  # larger than the pitch diameter
        (HERTZ, "bearing.ball_diameter", 0.02, -0.01),
        (HERTZ, "bearing.clearance", 10e-6, 2e-3),  # beyond the grooves' play
        (HERTZ, "bearing.clearance", 10e-6, float("inf")),
        (HERTZ, "load.Q", 9000.0, -1.0),
        (HERTZ, "load.Q", 9000.0, 0.0),  # no load, no preload: K_b undefined
        (_roller(), "bearing.clearance", 10e-6, 2e-3),
        (_roller(), "bearing.roller_diameter", 0.014, 0.03),
        (HERTZ, "bearing.f_inner", 0.52, 0.5),
        (HERTZ, "bearing.pitch_diameter", 0.097, 0.02),  # smaller than the ball
        (_hertz_with(clearance="40 um", f_inner=0.5001), "bearing.f_outer", 0.52, 0.5001),  # grooves too close
    ],
)
def test_a_bad_hertz_value_fails_as_in_the_one_design_path(raw, key, good, bad):
    with pytest.raises(InputError) as ref:
        machine_and_system(raw, [(key, float(bad))])  # a sweep's overrides are floats
    values = np.array([good, good, bad, good, bad], dtype=float)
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


def test_a_hertz_design_that_does_not_converge_is_named(monkeypatch):
    from rbh.bearing import arrays

    real = arrays.equilibrium

    def one_step(*args, **kw):
        kw["max_iter"] = 1
        return real(*args, **kw)

    monkeypatch.setattr(arrays, "equilibrium", one_step)
    values = np.array([9000.0, 9000.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        b = _builder(HERTZ, ["load.Q"])
        with pytest.raises(InputError, match=r"design 0 of the chunk.*did not in 200 Newton steps") as got:
            b.matrices({"load.Q": values}, lambda j: [("load.Q", float(values[j]))])
    assert got.value.field == "load.Q"


def test_hertz_warnings_are_counted():
    Q = np.array([9000.0, 4e5, 5e5])  # the two heavy loads exceed the ISO 76 contact pressure
    with pytest.warns(
        rbh.errors.RbhWarning, match=r"2 warnings like this one in 3 designs: bearing: the largest contact"
    ):
        b = _builder(HERTZ, ["load.Q"])
        b.matrices({"load.Q": Q}, lambda j: [("load.Q", float(Q[j]))])
    c = np.array([0.0, 300e-6, 350e-6])  # above 1 % of the ball diameter: implausible
    with pytest.warns(
        rbh.errors.RbhWarning, match=r"2 warnings like this one in 3 designs: implausible value: bearing.clearance"
    ):
        b = _builder(HERTZ, ["bearing.clearance"])
        b.matrices({"bearing.clearance": c}, lambda j: [("bearing.clearance", float(c[j]))])


def test_pass_stiffness_is_the_one_bearing_analysis():
    """rbh.bearing.arrays against rbh.bearing.distribution.analyse bearing by bearing (mean and cage-angle bases)."""
    import dataclasses

    from rbh.bearing import arrays
    from rbh.bearing.distribution import analyse

    rolling = rbh.load_machine("bearing_6312").bearing.rolling
    Z = np.array([5, 8, 11, 8])
    D = np.array([0.015, 0.022225, 0.018, 0.022225])
    cr = np.array([-5e-6, 0.0, 8e-6, 15e-6])
    load = np.array([[0.0, 300.0], [1000.0, 8000.0], [-5e4, 0.0], [0.0, 9000.0]])
    bearings = [
        dataclasses.replace(rolling, Z=int(z), element_diameter=float(d), clearance=2 * float(c))
        for z, d, c in zip(Z, D, cr, strict=True)
    ]
    K_n = np.array([b.K_n for b in bearings])
    for basis, cage in (("mean", None), ("cage_angle", 0.4)):
        res = arrays.pass_stiffness(
            load, Z, K_n, rolling.exponent, cr, 0.0, D, cage_angle=cage, samples=12, basis=basis
        )
        assert res["converged"].all()
        for j, b in enumerate(bearings):
            ref = analyse(b, load[j], cage, 12, basis=basis)
            assert np.max(np.abs(res["K_b"][j] - ref.K_b)) <= 1e-10 * np.max(np.abs(ref.K_b))
            assert np.max(np.abs(res["displacement"][j] - ref.pass_displacement)) <= 1e-10 * np.max(
                np.abs(ref.pass_displacement)
            )
            assert abs(res["q_max"][j].max() - ref.pass_q_max.max()) <= 1e-10 * ref.pass_q_max.max()


def test_pass_stiffness_blocks_give_the_same_values(monkeypatch):
    """Memory is bounded by evaluating designs in blocks; a block's designs are independent of the others."""
    from rbh.bearing import arrays

    rolling = rbh.load_machine("bearing_6312").bearing.rolling
    N = 23
    load = np.stack([np.zeros(N), np.linspace(100.0, 5e4, N)], axis=-1)
    Z = np.arange(N) % 4 + 6
    cr = np.linspace(-5e-6, 20e-6, N)
    args = (load, Z, rolling.K_n, rolling.exponent, cr, 0.0, rolling.element_diameter)
    whole = arrays.pass_stiffness(*args, samples=8)
    monkeypatch.setattr(arrays, "_BLOCK", 8 * 9 * 5)  # blocks of 5 designs
    blocked = arrays.pass_stiffness(*args, samples=8)
    for key in whole:
        assert np.array_equal(whole[key], blocked[key]), key


@pytest.mark.parametrize(
    "raw,vary,first",
    [
        # a range rule of the second key breaks at an earlier design than that of the first key
        (_viscous(PAD), {"support.thickness": [2e-3, 3e-3, -1e-3], "support.width": [0.05, -0.1]}, 1),
        # a rule between fields (no load on a bearing with play) before a range rule
        (HERTZ, {"load.Q": [100.0, 0.0, 900.0], "bearing.Z": [8, 2]}, 1),
        (PAD_BULK, {"support.E": [60e6, 40e9], "support.thickness": [2e-3, -2e-3]}, 1),
    ],
)
def test_the_first_bad_design_of_a_grid_is_reported(raw, vary, first):
    values, overrides = _grid(vary)
    with pytest.raises(InputError) as ref:
        machine_and_system(raw, overrides[first])
    for j in range(first):  # the designs before it are fine
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rbh.errors.RbhWarning)
            machine_and_system(raw, overrides[j])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        b = _builder(raw, list(vary))
        with pytest.raises(InputError) as got:
            b.matrices(values, lambda j: overrides[j])
    assert str(got.value) == str(ref.value)


def test_hysteretic_frf_matches_the_one_design_frf(monkeypatch):
    """The full FRF of hysteretic pads over arrays (the complex modal expansion) against rbh.frf design by design."""
    vary = {"support.thickness": [1e-3, 2e-3, 5e-3], "support.eta": [0.0, 0.12, 0.6]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        fast = sweep(PAD_HYSTERETIC, vary, outputs=["frf"], progress=False)
        monkeypatch.setattr(variants, "builder_for", lambda p: None)
        slow = sweep(PAD_HYSTERETIC, vary, outputs=["frf"], progress=False)
    for name in ("receptance_re_m_per_n", "receptance_im_m_per_n"):
        a, b = fast[name].values, slow[name].values
        assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b)), name
