"""Variants built over arrays (rbh.study.variants) and the structured batch kernels, against the one-design path."""

import copy
import warnings

import numpy as np
import pytest

import rbh
from rbh.analysis import batch
from rbh.config import machine_and_system, read_config
from rbh.errors import InputError
from rbh.study import variants
from rbh.study.sweep import sweep

PAPER, _ = read_config("paper")


def _raw_explicit():
    """The paper's masses on an anisotropic linear bearing and an explicit (given K, C) support."""
    raw = copy.deepcopy(PAPER)
    raw["bearing"] = {
        "model": "linear",
        "kx": "1.0e8 N/m",
        "ky": "1.2e8 N/m",
        "kxy": "1e7 N/m",
        "kyx": "-5e6 N/m",
        "cx": "4000 N*s/m",
        "cy": "5000 N*s/m",
        "cxy": "300 N*s/m",
        "cyx": "200 N*s/m",
    }
    raw["support"] = {"type": "explicit", "kx": "5e7 N/m", "ky": "6e7 N/m", "cx": "8000 N*s/m", "cy": "9000 N*s/m"}
    raw["support"]["thickness"] = "2 mm"
    return raw


def _stacked_one_by_one(raw, overrides_list):
    mats = [machine_and_system(raw, ov)[1].constant_matrices() for ov in overrides_list]
    return [np.stack([m[j] for m in mats]) for j in range(3)]


def _builder(raw, keys):
    machine, system = machine_and_system(raw)
    assert variants.ArrayBuilder.reason(machine, keys) is None
    return variants.ArrayBuilder(machine, system, keys, lambda ov: machine_and_system(raw, ov))


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.maximum(np.max(np.abs(b)), 1e-300)
    return np.max(np.abs(a - b)) / scale


CASES = [
    (PAPER, "support.thickness", [1.5e-3, 2e-3, 3.7e-3]),
    (PAPER, "support.area", [3e-3, 5.408e-3, 8e-3]),
    (PAPER, "support.E", [30e6, 60e6, 95e6]),
    (PAPER, "support.nu", [0.3, 0.45, 0.4999]),
    (PAPER, "support.eta", [0.0, 0.12, 0.4]),
    (PAPER, "masses.m_i", [80.0, 140.0, 210.0]),
    (PAPER, "masses.m_o", [60.0, 115.0, 300.0]),
    (PAPER, "bearing.k", [5e7, 1.0833e8, 3e8]),
    (PAPER, "bearing.c", [0.0, 4926.0, 2e4]),
]
for _key in ("kx", "ky", "kxy", "kyx", "cx", "cy", "cxy", "cyx"):
    _v = {"k": [6e7, 1.5e8], "c": [100.0, 7000.0]}[_key[0]]
    CASES.append((_raw_explicit(), f"bearing.{_key}", _v if len(_key) == 2 else [-v / 10 for v in _v]))
for _key in ("kx", "ky", "cx", "cy", "thickness"):
    CASES.append((_raw_explicit(), f"support.{_key}", [1e-3, 4e-3] if _key == "thickness" else [3e7, 9e7]))


def _paper_with(**support):
    raw = copy.deepcopy(PAPER)
    raw["support"].update(support)
    return raw


# the damping laws and omega_n choices the viscous C_pu is tuned by, with the masses that tune it
for _law, _wn in (("equivalent-viscous", "assembly"), ("paper", "65 Hz"), ("equivalent-viscous", "outer")):
    for _key, _v in (("masses.m_i", [90.0, 200.0]), ("masses.m_o", [70.0, 250.0]), ("support.E", [40e6, 90e6])):
        CASES.append((_paper_with(damping=_law, omega_n=_wn), _key, _v))
_RIGID = copy.deepcopy(PAPER)
_RIGID["support"] = {"type": "rigid"}
CASES += [(_RIGID, "masses.m_i", [90.0, 200.0]), (_RIGID, "bearing.k", [5e7, 2e8]), (_RIGID, "bearing.c", [10.0, 9e3])]


@pytest.mark.parametrize(
    "raw,key,values",
    CASES,
    ids=[
        f"{c[0]['support'].get('type')}-{c[0]['support'].get('damping', '')}-{c[0]['support'].get('omega_n', '')}:{c[1]}"
        for c in CASES
    ],
)
def test_every_vectorised_field_matches_the_one_design_build(raw, key, values):
    b = _builder(raw, [key])
    M, C, K = b.matrices({key: np.array(values)}, lambda j: [(key, values[j])])
    Mr, Cr, Kr = _stacked_one_by_one(raw, [[(key, v)] for v in values])
    for got, ref in ((M, Mr), (C, Cr), (K, Kr)):
        assert got.shape == ref.shape
        assert _rel(got, ref) <= 1e-10


def test_mixed_sections_paired_sweep_matches_the_one_design_analyses():
    vary = {
        "support.thickness": np.linspace(1.5e-3, 4e-3, 5),
        "masses.m_o": np.linspace(80.0, 200.0, 5),
        "bearing.k": np.linspace(6e7, 2e8, 5),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)  # strain checks of the thin layers
        ds = sweep("paper", vary, mode="paired", outputs=["modes", "static"], progress=False)
        for d in range(5):
            ov = {k: float(v[d]) for k, v in vary.items()}
            system = rbh.load_machine("paper", ov).system()
            m = rbh.modal(system)
            assert _rel(ds.f_n_hz.values[d], m.f_n_hz) < 1e-10
            assert _rel(ds.zeta.values[d], m.zeta) < 1e-10
            st = rbh.static(system)
            assert _rel(ds.static_displacement_m.values[d], [st[dof] for dof in system.dofs]) < 1e-10
            assert _rel(ds.support_strain.values[d], st.links["support"].checks["strain"]) < 1e-10
            assert _rel(ds.support_stress_pa.values[d], st.links["support"].checks["stress_pa"]) < 1e-10


@pytest.mark.parametrize(
    "vary",
    [
        {"support.thickness": np.linspace(1.5e-3, 4e-3, 7), "support.E": [45e6, 60e6, 80e6]},
        {"masses.m_i": [100.0, 140.0, 180.0], "support.eta": [0.05, 0.12, 0.3]},
    ],
)
def test_array_build_equals_the_per_design_build(monkeypatch, vary):
    outputs = ["modes", "peaks", "static"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        fast = sweep("paper", vary, outputs=outputs, progress=False)
        monkeypatch.setattr(variants, "builder_for", lambda p: None)
        slow = sweep("paper", vary, outputs=outputs, progress=False)
    for name in ("f_n_hz", "f_d_hz", "zeta", "peak_amplitude_m_per_n", "static_displacement_m", "support_strain"):
        a, b = fast[name].values, slow[name].values
        assert np.array_equal(np.isnan(a), np.isnan(b))
        ok = ~np.isnan(b)
        assert _rel(a[ok], b[ok]) < 1e-10, name
    assert np.array_equal(fast.n_peaks.values, slow.n_peaks.values)
    ok = ~np.isnan(slow.peak_f_hz.values)
    assert _rel(fast.peak_f_hz.values[ok], slow.peak_f_hz.values[ok]) < 1e-10


@pytest.mark.parametrize(
    "key,bad",
    [
        ("support.thickness", -1e-3),
        ("support.thickness", float("nan")),
        ("support.nu", 0.5),
        ("support.nu", -1.0),
        ("support.eta", -0.1),
        ("support.E", 0.0),
        ("masses.m_o", 0.0),
        ("bearing.k", -1.0),
        ("bearing.c", -5.0),
    ],
)
def test_a_bad_value_fails_as_in_the_one_design_path(key, bad):
    with pytest.raises(InputError) as ref:
        machine_and_system(PAPER, [(key, bad)])
    values = np.array([2e-3 if "thickness" in key else 0.3 if "nu" in key else 1.0, bad, bad])
    b = _builder(PAPER, [key])
    with pytest.raises(InputError) as got:
        b.matrices({key: values}, lambda j: [(key, float(values[j]))])
    assert str(got.value) == str(ref.value)
    assert got.value.field == ref.value.field


def test_a_sweep_with_a_bad_value_names_the_field():
    with pytest.raises(InputError, match="support.thickness"):
        sweep("paper", {"support.thickness": np.array([2e-3, 3e-3, -1e-3])}, outputs=["modes"], progress=False)


def test_implausible_values_warn_once_with_a_count():
    with pytest.warns(rbh.errors.RbhWarning, match=r"3 warnings like this one in 5 designs: implausible value"):
        sweep(
            "paper", {"support.thickness": np.array([1e-5, 2e-5, 3e-5, 2e-3, 3e-3])}, outputs=["modes"], progress=False
        )


@pytest.mark.parametrize(
    "config,overrides,keys",
    [
        ("bushing", {}, ["support.thickness"]),  # a frequency-dependent material: K(omega)
        ("bearing_6312", {}, ["bearing.contact_angle"]),  # a Hertz bearing's contact angle: design by design
        ("paper_extended", {}, ["support.thickness"]),
        ("compression_pad", {}, ["support.pads_x"]),
        ("paper", {}, ["support.temperature"]),
        ("paper", {}, ["load.node"]),
        ("paper", {}, ["bearing.kx"]),  # not in the base: the reader's own rule (k or kx/ky) decides
    ],
)
def test_what_is_not_vectorised_says_why(config, overrides, keys):
    machine = rbh.load_machine(config, overrides)
    why = variants.ArrayBuilder.reason(machine, keys)
    assert isinstance(why, str) and why


def test_paper_keys_are_vectorised():
    machine = rbh.load_machine("paper")
    keys = ["support.thickness", "support.E", "support.nu", "support.eta", "support.area", "masses.m_i", "bearing.c"]
    assert variants.ArrayBuilder.reason(machine, keys) is None


# ----------------------------------------------------------------------------- structured kernels


def _random_blocks(rng, N, n=2):
    M = np.zeros((N, n, n))
    for j in range(n):
        M[:, j, j] = rng.uniform(1, 300, N)
    kb, kp = 10 ** rng.uniform(5, 9, N), 10 ** rng.uniform(5, 9, N)
    cb, cp = 10 ** rng.uniform(0, 4.5, N), 10 ** rng.uniform(0, 5, N)
    if n == 1:
        return M, (cb + cp)[:, None, None], (kb + kp)[:, None, None]
    K = np.stack([np.stack([kb, -kb], 1), np.stack([-kb, kb + kp], 1)], 1)
    C = np.stack([np.stack([cb, -cb], 1), np.stack([-cb, cb + cp], 1)], 1)
    return M, C, K


def _same_roots(lam, ref):
    """Largest distance from each root to the nearest reference root, relative to the largest |root|."""
    d = np.abs(lam[:, :, None] - ref[:, None, :]).min(axis=2).max(axis=1)
    return d / np.abs(ref).max(axis=1)


@pytest.mark.parametrize("n", [1, 2])
def test_block_poles_are_the_eigenvalues_of_the_state_matrix(n):
    rng = np.random.default_rng(12)
    M, C, K = _random_blocks(rng, 4000, n)  # light to heavy damping, overdamped designs included
    lam = batch.block_poles(M, C, K)
    ref = np.linalg.eig(batch.state_matrices(M, C, K))[0]
    assert np.max(_same_roots(lam, ref)) < 1e-12
    assert np.max(_same_roots(ref, lam)) < 1e-12  # and no root twice
    overdamped = np.sum(np.abs(ref.imag) < 1e-9 * np.abs(ref), axis=1) > 0
    assert overdamped.any() and (~overdamped).any()


def test_block_poles_double_root_falls_back_to_eig():
    # two identical uncoupled-in-mass 1-DOF systems joined by nothing: det = (m s^2 + c s + k)^2, double roots
    M = np.array([[[2.0, 0.0], [0.0, 2.0]]])
    K = np.array([[[8e6, 0.0], [0.0, 8e6]]])
    C = np.array([[[40.0, 0.0], [0.0, 40.0]]])
    lam = batch.block_poles(M, C, K)
    ref = np.linalg.eigvals(batch.state_matrices(M, C, K))
    assert np.max(_same_roots(lam, ref)) < 1e-12
    # the closed form: s = (-c +- sqrt(c^2 - 4 m k)) / 2m
    s = (-40 + np.sqrt(complex(40**2 - 4 * 2 * 8e6))) / 4
    assert np.min(np.abs(lam - s)) < 1e-9 * abs(s)


def test_modes_of_the_paper_model_match_modal():
    machine = rbh.load_machine("paper")
    system = machine.system()
    M, C, K = (a[None] for a in system.constant_matrices())
    m = batch.modes(M, C, K)
    ref = rbh.modal(system)
    assert _rel(m["f_n_hz"][0], ref.f_n_hz) < 1e-12
    assert _rel(m["zeta"][0], ref.zeta) < 1e-10


def test_receptance_squared_is_the_direct_solve():
    rng = np.random.default_rng(3)
    M2, C2, K2 = _random_blocks(rng, 30)
    # embed as the paper's DOF order: x block (0, 2) and y block (1, 3)
    M, C, K = (np.zeros((30, 4, 4)) for _ in range(3))
    for X, B in ((M, M2), (C, C2), (K, K2)):
        X[np.ix_(range(30), [0, 2], [0, 2])] = B
        X[np.ix_(range(30), [1, 3], [1, 3])] = 1.3 * B
    w = 2 * np.pi * np.linspace(0, 300, 700)
    for i, o in ((1, 3), (3, 1), (1, 1), (3, 3), (0, 2), (1, 2)):
        sq = batch.receptance_squared(M, C, K, w, i, o)
        ref = np.abs(batch.direct_receptance(M, C, K, w, [i], [o])[:, :, 0, 0]) ** 2
        if not ref.any():
            assert not sq.any()
            continue
        assert np.max(np.abs(sq - ref) / ref.max(axis=1, keepdims=True)) < 1e-10


def test_receptance_block_is_the_direct_solve():
    rng = np.random.default_rng(4)
    M, C, K = _random_blocks(rng, 20)
    w = 2 * np.pi * np.linspace(0, 300, 500)
    for i, o in ((0, 1), (1, 0), (0, 0), (1, 1)):
        H = batch.receptance_block(M, C, K, w, i, o)
        ref = batch.direct_receptance(M, C, K, w, [i], [o])[:, :, 0, 0]
        assert np.max(np.abs(H - ref) / np.abs(ref).max(axis=1, keepdims=True)) < 1e-10
    M1, C1, K1 = _random_blocks(rng, 20, n=1)
    H = batch.receptance_block(M1, C1, K1, w, 0, 0)
    ref = 1.0 / (K1[:, 0, 0, None] + 1j * w * C1[:, 0, 0, None] - w**2 * M1[:, 0, 0, None])
    assert np.max(np.abs(H - ref) / np.abs(ref).max(axis=1, keepdims=True)) < 1e-12


def test_peaks_alone_match_the_one_design_frf():
    thick = np.array([1.6e-3, 2.5e-3, 3.9e-3])
    f = np.linspace(0.0, 200.0, 1201)
    ds = sweep("paper", {"support.thickness": thick}, outputs=["peaks"], f_hz=f, progress=False)
    for d, t in enumerate(thick):
        h = rbh.frf(rbh.load_machine("paper", {"support.thickness": t}).system(), "y_i", "y_o", f)
        found = h.peaks()
        assert int(ds.n_peaks.values[d, 0]) == len(found)
        k = len(found)
        assert _rel(ds.peak_f_hz.values[d, 0, :k], [pk.f_hz for pk in found]) < 1e-8  # rbh.frf's xatol
        assert _rel(ds.peak_amplitude_m_per_n.values[d, 0, :k], [pk.amplitude for pk in found]) < 1e-10


def test_chunks_are_bounded_by_memory(monkeypatch):
    from rbh.study import sweep as sweep_module

    p = sweep_module.plan("paper", {"support.thickness": np.linspace(2e-3, 3e-3, 50)}, outputs=["peaks"])
    per = sweep_module.chunk_bytes_per_design(p)
    assert per >= p.f_hz.size * 8
    monkeypatch.setattr(sweep_module, "CHUNK_BYTES", 7 * per)
    parts = sweep_module.chunks(p, 2000)
    assert max(b - a for a, b in parts) == 7 and parts[-1][1] == 50
    whole = sweep_module.to_dataset(p, sweep_module.run(p, progress=False))
    monkeypatch.setattr(sweep_module, "CHUNK_BYTES", 2**40)
    one = sweep_module.to_dataset(p, sweep_module.run(p, progress=False))
    xr = pytest.importorskip("xarray")
    xr.testing.assert_identical(whole, one)


def test_undamped_peaks_are_the_grid_values():
    f = np.linspace(0.0, 200.0, 2001)
    ov = {"bearing.c": 0, "support.eta": 0}
    ds = sweep(
        "paper", {"support.thickness": np.array([2e-3, 3e-3])}, outputs=["peaks"], f_hz=f, overrides=ov, progress=False
    )
    for d, t in enumerate((2e-3, 3e-3)):
        system = rbh.load_machine("paper", {**ov, "support.thickness": t}).system()
        H = np.abs(batch.direct_receptance(*(a[None] for a in system.constant_matrices()), 2 * np.pi * f, [1], [3]))
        k = int(np.argmax(H[0, :, 0, 0]))
        assert ds.peak_f_hz.values[d, 0, 0] == f[k]  # on the grid, not refined onto the pole
        assert _rel(ds.peak_amplitude_m_per_n.values[d, 0, 0], H[0, k, 0, 0]) < 1e-10
