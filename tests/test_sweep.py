"""Batched sweeps (rbh.study.sweep, rbh.analysis.batch) against the one-design analyses and closed forms."""

import warnings

import numpy as np
import pytest

import rbh
from rbh.analysis import batch
from rbh.analysis.frf import frequency_grid
from rbh.study.sweep import parse_values, sweep, write_dataset

xr = pytest.importorskip("xarray")

THICK = ["1.5 mm", "2 mm", "3.5 mm"]
E = ["45 MPa", "60 MPa"]


@pytest.fixture(scope="module")
def grid():
    # the 1.5 mm layers exceed their allowable strain: one summary warning, not one per design
    with pytest.warns(rbh.errors.RbhWarning, match="warnings like this one.*exceeds the allowable strain"):
        return sweep(
            "paper",
            {"support.thickness": THICK, "support.E": E},
            outputs=["modes", "peaks", "static", "frf"],
            progress=False,
        )


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))


def test_grid_matches_one_design_analyses(grid):
    f = grid["f_hz"].values
    for t in THICK:
        for e in E:
            system = rbh.load_machine("paper", {"support.thickness": t, "support.E": e}).system()
            sel = grid.isel({"support.thickness": THICK.index(t), "support.E": E.index(e)})
            m = rbh.modal(system)
            assert _rel(sel.f_n_hz.values, m.f_n_hz) < 1e-10
            assert _rel(sel.f_d_hz.values, m.f_d_hz) < 1e-10
            assert _rel(sel.zeta.values, m.zeta) < 1e-10
            h = rbh.frf(system, "y_i", "y_o", f)
            H = sel.receptance_re_m_per_n.values[0] + 1j * sel.receptance_im_m_per_n.values[0]
            assert np.max(np.abs(H - h.H[:, 0, 0])) <= 1e-10 * np.max(np.abs(h.H))
            peaks = h.peaks()
            assert int(sel.n_peaks.values[0]) == len(peaks)
            got_f = sel.peak_f_hz.values[0, : len(peaks)]
            got_a = sel.peak_amplitude_m_per_n.values[0, : len(peaks)]
            # rbh.frf refines with xatol = 1e-9 f: the frequencies agree to that; the amplitude (flat at the top) to 1e-10
            assert _rel(got_f, [p.f_hz for p in peaks]) < 1e-8
            assert _rel(got_a, [p.amplitude for p in peaks]) < 1e-10
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", rbh.errors.RbhWarning)  # the strain check, compared below
                st = rbh.static(system)
            assert _rel(sel.static_displacement_m.values[[1, 3]], [st["y_i"], st["y_o"]]) < 1e-10
            assert _rel(sel.support_strain.values, st.links["support"].checks["strain"]) < 1e-10


def test_dataset_layout_and_units(grid):
    assert grid["support.thickness"].attrs["units"] == "m"
    assert grid["support.E"].attrs["units"] == "Pa"
    np.testing.assert_allclose(grid["support.thickness"].values, [1.5e-3, 2e-3, 3.5e-3], rtol=1e-15)
    assert grid.f_n_hz.dims == ("support.thickness", "support.E", "mode")
    assert grid.f_n_hz.attrs["units"] == "Hz"
    assert grid.peak_amplitude_m_per_n.attrs["units"] == "m/N"
    assert grid.support_stress_pa.attrs["units"] == "Pa"
    # thinner layer -> stiffer support -> higher first frequency (k_pu = G A / t, eq. 6)
    f1 = grid.f_n_hz.isel(mode=0).values
    assert np.all(np.diff(f1, axis=0) < 0) and np.all(np.diff(f1, axis=1) > 0)


def test_rigid_support_closed_form():
    """Rigid support: one mode per direction, f = sqrt(k_b / m_i) / 2 pi, zeta = c / (2 sqrt(k m))."""
    k = np.array([5e7, 1e8, 2e8])
    ds = sweep("paper", {"bearing.k": k}, outputs=["modes"], overrides={"support.type": "rigid"}, progress=False)
    # the rigid support removes the outer DOFs: two modes (x, y)
    assert ds.sizes["mode"] == 2
    m, c = 140.0, 4926.0
    np.testing.assert_allclose(ds.f_n_hz.values, np.repeat(np.sqrt(k / m)[:, None] / (2 * np.pi), 2, 1), rtol=1e-12)
    np.testing.assert_allclose(ds.zeta.values, np.repeat((c / (2 * np.sqrt(k * m)))[:, None], 2, 1), rtol=1e-12)


def test_paired_mode_and_chunking_identical():
    vary = {"support.thickness": np.linspace(1.5e-3, 4e-3, 9), "support.E": np.linspace(40e6, 80e6, 9)}
    a = sweep("paper", vary, mode="paired", outputs=["modes", "peaks"], chunk_size=2, progress=False)
    b = sweep("paper", vary, mode="paired", outputs=["modes", "peaks"], chunk_size=100, progress=False)
    assert a.f_n_hz.dims == ("design", "mode")
    xr.testing.assert_identical(a, b)
    system = rbh.load_machine("paper", {"support.thickness": 4e-3, "support.E": 80e6}).system()
    assert _rel(a.f_n_hz.values[-1], rbh.modal(system).f_n_hz) < 1e-10


def test_hysteretic_layer_modes_iterated_and_peaks_by_the_one_design_path():
    """A complex (hysteretic) K has no real state matrix: modes by the batched per-mode iteration, peaks by
    rbh.frf per design."""
    ds = sweep("compression_pad", {"support.thickness": ["2 mm", "4 mm"]}, outputs=["modes", "peaks"], progress=False)
    for j, t in enumerate(["2 mm", "4 mm"]):
        system = rbh.load_machine("compression_pad", {"support.thickness": t}).system()
        assert not np.isrealobj(system.constant_matrices()[2])
        m = rbh.modal(system)
        # both iterate each mode at its own frequency; rbh.modal stops at steps below 1e-10 of it
        for k in ("f_n_hz", "f_d_hz", "zeta"):
            assert _rel(ds[k].values[j], getattr(m, k)) < 1e-9
        s = rbh.load_machine("compression_pad").frf
        f = frequency_grid(s.fmin, s.fmax, s.df)
        peaks = rbh.frf(system, s.input, s.output, f).peaks()
        assert _rel(ds.peak_amplitude_m_per_n.values[j, 0, : len(peaks)], [p.amplitude for p in peaks]) < 1e-12


def test_batch_kernel_n1_and_self_check():
    system = rbh.load_machine("paper").system()
    M, C, K = system.constant_matrices()
    exp = batch.expansion(M, C, K, [1], [3])
    assert exp.ok.shape == (1,) and exp.ok[0]
    w = 2 * np.pi * np.array([10.0, 68.0, 150.0])
    direct = batch.direct_receptance(M, C, K, w, [1], [3])
    np.testing.assert_allclose(exp(w), direct, rtol=1e-10)
    # an expansion that disagrees with the direct solve is not used: force it and see the direct values
    exp.ok[0] = False
    exp.R[:] = 0
    np.testing.assert_allclose(exp(w), direct, rtol=0, atol=0)


def test_parse_values_ranges():
    c, o, u = parse_values("support.thickness", "1 mm:10 mm:10")
    np.testing.assert_allclose(c, np.linspace(1e-3, 1e-2, 10), rtol=1e-14)
    assert u == "m" and o[0] == pytest.approx(1e-3)
    c, _, _ = parse_values("support.E", "10 MPa:1000 MPa:3:log")
    np.testing.assert_allclose(c, [1e7, 1e8, 1e9], rtol=1e-12)
    c, o, u = parse_values("support.temperature", ["20 degC", "40 degC"])
    np.testing.assert_allclose(c, [293.15, 313.15])
    assert o == ["20 degC", "40 degC"] and u == "K"


@pytest.mark.parametrize(
    "vary, field",
    [
        ({"support.thicknes": ["2 mm"]}, "support.thicknes"),
        ({"support.thickness": "1 mm:2 MPa:3"}, "support.thickness"),
        ({"support.thickness": "1 mm:2 mm:0"}, "support.thickness"),
        ({"support.thickness": ["-1 mm"]}, "support.thickness"),
        ({"support.thickness": ["2 mm", "3 kg"]}, "support.thickness"),
    ],
)
def test_bad_input(vary, field):
    with pytest.raises(rbh.InputError) as exc:
        sweep("paper", vary, progress=False)
    assert exc.value.field.startswith(field)


def test_paired_lengths_must_agree():
    with pytest.raises(rbh.InputError):
        sweep("paper", {"support.thickness": ["2 mm", "3 mm"], "support.E": ["60 MPa"]}, mode="paired", progress=False)


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_write_round_trip(tmp_path, grid, suffix):
    path = write_dataset(grid, tmp_path / f"s{suffix}")
    back = xr.open_zarr(path) if suffix == ".zarr" else xr.open_dataset(path, engine="h5netcdf")
    np.testing.assert_array_equal(back.f_n_hz.values, grid.f_n_hz.values)
    assert back["support.E"].attrs["units"] == "Pa"
    back.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"s{suffix}"]  # no temporary left behind
    write_dataset(grid, path)  # overwriting works too
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"s{suffix}"]


def test_write_rejects_bad_suffix(tmp_path, grid):
    with pytest.raises(rbh.InputError):
        write_dataset(grid, tmp_path / "s.csv")
    assert list(tmp_path.iterdir()) == []


def test_coupled_xy_model_matches_modal_and_frf():
    """A cross-coupled bearing (k_xy) joins x and y into one block: still the one-design numbers."""
    over = {"bearing.kxy": "2e7 N/m", "bearing.kyx": "2e7 N/m"}
    ds = sweep(
        "paper",
        {"support.thickness": ["2 mm", "3 mm"]},
        outputs=["modes", "frf"],
        overrides=over,
        pairs=[("x_o", "y_i"), ("y_o", "y_i")],
        progress=False,
    )
    for j, t in enumerate(["2 mm", "3 mm"]):
        system = rbh.load_machine("paper", {**over, "support.thickness": t}).system()
        assert len(batch.blocks(*(a[None] for a in system.constant_matrices()))) == 1
        assert _rel(ds.f_n_hz.values[j], rbh.modal(system).f_n_hz) < 1e-10
        h = rbh.frf(system, "y_i", ["x_o", "y_o"], ds.f_hz.values)
        H = ds.receptance_re_m_per_n.values[j] + 1j * ds.receptance_im_m_per_n.values[j]  # (pair, f)
        assert np.max(np.abs(H.T - h.H[:, :, 0])) <= 1e-10 * np.max(np.abs(h.H))
        assert np.max(np.abs(h.H[:, 0, 0])) > 1e-3 * np.max(np.abs(h.H))  # the cross term is not trivially 0


def test_frequency_dependent_bushing_modes_iterated_and_peaks_by_the_one_design_path():
    """K(omega) of a viscoelastic bushing: modes by the batched per-mode iteration (= rbh.modal), peaks by
    rbh.frf per design."""
    ds = sweep("bushing", {"support.thickness": ["2 mm", "3 mm"]}, outputs=["modes", "peaks"], progress=False)
    s = rbh.load_machine("bushing").frf
    f = frequency_grid(s.fmin, s.fmax, s.df)
    for j, t in enumerate(["2 mm", "3 mm"]):
        system = rbh.load_machine("bushing", {"support.thickness": t}).system()
        assert not system.is_constant
        m = rbh.modal(system)
        for k in ("f_n_hz", "f_d_hz", "zeta"):
            assert _rel(ds[k].values[j], getattr(m, k)) < 1e-9
        peaks = rbh.frf(system, s.input, s.output, f).peaks()
        assert _rel(ds.peak_f_hz.values[j, 0, : len(peaks)], [p.f_hz for p in peaks]) < 1e-12
    assert ds.f_n_hz.values[0, 0] > ds.f_n_hz.values[1, 0]  # thicker rubber, softer support


def test_free_body_is_solved_directly_and_unbounded_at_0_hz_is_input_error():
    """K(0) singular (a free 2-mass chain): the self-check cannot verify it; direct solve away from 0 Hz."""
    M = np.stack([np.eye(2)] * 2)
    C = np.stack([[[0.1, -0.1], [-0.1, 0.1]], [[0.2, -0.1], [-0.1, 0.1]]])
    K = np.stack([[[1.0, -1.0], [-1.0, 1.0]], [[2.0, -1.0], [-1.0, 1.0]]])
    exp = batch.expansion(M, C, K, [0], [1])
    assert list(exp.ok) == [False, True]
    w = np.linspace(0.5, 3.0, 7)
    # closed form of the free chain (m = 1, z = k + i w c): D = [[z - w^2, -z], [-z, z - w^2]],
    # x2/F1 = z / det D = z / (w^2 (w^2 - 2 z))
    z = 1.0 + 1j * w * 0.1
    np.testing.assert_allclose(exp(w)[0, :, 0, 0], z / (w**2 * (w**2 - 2 * z)), rtol=1e-12)
    with pytest.raises(rbh.InputError):
        exp(np.array([0.0, 1.0]))


def test_result_memory_is_bounded_before_work():
    with pytest.raises(rbh.InputError) as exc:
        sweep("paper", {"support.thickness": "1 mm:4 mm:10000", "support.E": "40 MPa:80 MPa:10000"}, progress=False)
    assert "GiB" in exc.value.expected


def test_one_design_frf_blocks_agree_with_one_block(monkeypatch):
    """rbh.frf evaluates long grids in frequency blocks; the values are those of one block."""
    from rbh.analysis import frf as frf_module

    system = rbh.load_machine("paper").system()
    f = np.linspace(0, 200, 10_001)
    a = rbh.frf(system, "y_i", ["y_o", "y_i"], f).H
    monkeypatch.setattr(frf_module._ModalExpansion, "BLOCK", 10**9)
    b = rbh.frf(rbh.load_machine("paper").system(), "y_i", ["y_o", "y_i"], f).H
    assert np.max(np.abs(a - b)) <= 1e-14 * np.max(np.abs(b))


def test_iterated_modes_closed_form_single_dof():
    """m x'' + k (1 + i eta) x = 0 with constant eta: omega = |lambda| where lambda solves
    m s^2 + (k eta / omega) s + k = 0, i.e. |lambda| = sqrt(k / m) exactly and zeta = eta / 2."""
    m, k, eta = 2.0, 8.0e4, np.array([0.05, 0.2, 0.6])
    M = np.full((3, 1, 1), m)

    def evaluate(omega):
        K = (k * (1 + 1j * eta))[:, None, None, None] * np.ones(omega.shape)[:, :, None, None]
        return K, np.zeros_like(K.real)

    res = batch.iterated_modes(M, evaluate)
    assert res["ok"].all()
    np.testing.assert_allclose(res["f_n_hz"][:, 0], np.sqrt(k / m) / (2 * np.pi), rtol=1e-13)
    np.testing.assert_allclose(res["zeta"][:, 0], eta / 2, rtol=1e-12)


@pytest.mark.parametrize(
    "values, unit",
    [
        (["5 kN", "6 kN"], "N"),
        (["2 mm"], "m"),
        (["60 MPa"], "Pa"),
        (["1e8 N/m"], "N/m"),
        (["1000 N*s/m"], "N*s/m"),
        (["1200 kg/m^3"], "kg/m^3"),
        (["5 mm^2"], "m^2"),
    ],
)
def test_the_si_unit_of_a_varied_key_is_named_whatever_order_pint_prints_dimensions_in(values, unit):
    """load.Q in kN used to be labelled "kg * m / s ** 2" (pint prints [mass] * [length] / [time] ** 2)."""
    from rbh.study.values import parse_values

    coords, _, got = parse_values("key", values)
    assert got == unit
    assert coords[0] == pytest.approx(
        float(values[0].split()[0])
        * {"kN": 1e3, "mm": 1e-3, "MPa": 1e6}.get(values[0].split()[1], 1e-6 if values[0].endswith("mm^2") else 1.0),
        rel=1e-15,
    )
