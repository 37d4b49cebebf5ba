"""The unbalance output of rbh.sweep against the one-design unbalance_response and closed forms."""

import json
import math
import pickle
import warnings

import numpy as np
import pytest

import rbh
from rbh.analysis import batch
from rbh.analysis.unbalance import unbalance_response
from rbh.study import unbalance as study_unbalance
from rbh.study.chunk import evaluate_chunk
from rbh.study.sweep import CHUNK_BYTES, chunk_bytes_per_design, chunks, plan, sweep

xr = pytest.importorskip("xarray")

GRADE = {"unbalance.grade": "G6.3", "unbalance.service_speed": "3000 rpm"}
SPEEDS = np.linspace(2.0, 100.0, 197)  # rev/s, 120..6000 rpm: both support modes and the bearing mode's flank
THICK = ["1.8 mm", "2 mm", "3 mm"]
MASS = ["120 kg", "140 kg"]


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300))


def _compare(sel, machine, operating=None, crit_rtol=1e-6):
    """One design of a sweep against rbh.analysis.unbalance.unbalance_response of the same machine."""
    system = machine.system()
    res = unbalance_response(system, machine.extras["unbalance"], sel.speed_hz.values, operating, masses=machine.masses)
    for j, dof in enumerate(sel.dof.values):
        axis, node = dof.split("_", 1)
        want = np.abs((res.X if axis == "x" else res.Y)[node])
        assert _rel(sel.unbalance_amplitude_m.values[:, j], want) < 1e-10, dof
    for k, node in enumerate(sel.node.values):
        assert _rel(sel.unbalance_major_m.values[:, k], res.orbit(node)[0]) < 1e-10, node
    assert _rel(sel.unbalance_force_foundation_n.values, res.force_foundation_n) < 1e-10
    assert _rel(sel.unbalance_force_bearing_n.values, res.force_bearing_n) < 1e-10
    assert _rel(sel.unbalance_moment_kg_m.values, res.moment_kg_m) < 1e-12
    # the headline numbers of rbh unbalance's summary: the largest orbit on the grid, where, and the largest force
    d = res.to_dict()
    major = np.array([pt["orbit"][res.response_node]["major_m"] for pt in d["points"]])
    k = int(np.argmax(major))
    assert _rel(sel.unbalance_max_major_m.values, major[k]) < 1e-10
    assert float(sel.unbalance_max_speed_rpm) == pytest.approx(d["points"][k]["speed_rpm"], rel=1e-14)
    assert _rel(sel.unbalance_max_force_foundation_n.values, res.force_foundation_n.max()) < 1e-10
    crit = d["critical_speeds"]
    assert int(sel.n_criticals) == len(crit) >= 1
    n = len(crit)
    # both refine the peaks by the same golden-section search, which compares nearly equal values at the top:
    # the located speed agrees to ~sqrt(eps) of the bracket, the peak value and AF (flat there) closer
    assert _rel(sel.critical_speed_rpm.values[:n], [c["speed_rpm"] for c in crit]) < crit_rtol
    assert _rel(sel.critical_peak_major_m.values[:n], [c["peak_major_m"] for c in crit]) < 1e-9
    af = [np.nan if c["amplification_factor"] is None else c["amplification_factor"] for c in crit]
    np.testing.assert_allclose(sel.critical_amplification_factor.values[:n], af, rtol=crit_rtol)
    assert np.all(np.isnan(sel.critical_speed_rpm.values[n:]))
    if operating is not None:
        np.testing.assert_allclose(
            sel.critical_separation_margin.values[:n], [c["separation_margin"] for c in crit], rtol=crit_rtol
        )
        np.testing.assert_allclose(
            sel.critical_required_margin.values[:n], [c["required_margin"] for c in crit], rtol=crit_rtol, atol=1e-9
        )
        assert list(sel.critical_ok.values[:n]) == [float(c["ok"]) for c in crit]


@pytest.fixture(scope="module")
def grid():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)  # the thin layers' strain warnings
        return sweep(
            "paper",
            {"support.thickness": THICK, "masses.m_i": MASS},
            outputs=["modes", "unbalance"],
            overrides=GRADE,
            speeds_hz=SPEEDS,
            operating=(24.0, 26.0),
            progress=False,
        )


def test_grid_matches_one_design_unbalance_response(grid):
    """The vectorised (array-built, batched) path: a grade, so U = m G / Omega_max follows the varied mass."""
    for t in THICK:
        for m in MASS:
            sel = grid.sel(
                {"support.thickness": rbh.units.parse_quantity(t, "t", "length"), "masses.m_i": float(m[:3])}
            )
            _compare(sel, rbh.load_machine("paper", {**GRADE, "support.thickness": t, "masses.m_i": m}), (24.0, 26.0))
    assert np.all(grid.unbalance_path.values == 0)
    u = grid.unbalance_moment_kg_m.values
    assert u[0, 0] / u[0, 1] == pytest.approx(120 / 140, rel=1e-14)


def test_dataset_layout_and_units(grid):
    a = grid.unbalance_amplitude_m
    assert a.dims == ("support.thickness", "masses.m_i", "speed_hz", "dof")
    assert a.attrs["units"] == "m"
    assert grid.speed_hz.attrs["units"] == "rev/s" and grid.speed_rpm.attrs["units"] == "rev/min"
    np.testing.assert_allclose(grid.speed_rpm.values, 60 * SPEEDS)
    assert grid.unbalance_force_foundation_n.attrs["units"] == "N"
    assert grid.unbalance_major_m.dims[-1] == "node"
    assert grid.critical_speed_rpm.dims[-1] == "critical"
    assert grid.attrs["unbalance"] == "G6.3" and grid.attrs["operating_max_rpm"] == pytest.approx(1560)
    for name, da in grid.data_vars.items():
        assert "units" in da.attrs, name


def test_frequency_dependent_layer_and_one_by_one_paths():
    """paper_running: a named PU material (E(omega), tan delta(omega)): design by design through
    unbalance_response; the same sweep on inline E (constant) designs built one by one (load.Q is not
    vectorised) goes through the batched solve."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        ds = sweep(
            "paper_running",
            {"support.thickness": ["2 mm", "3 mm"]},
            outputs=["unbalance"],
            speeds_hz=SPEEDS,
            progress=False,
        )
    assert list(ds.unbalance_path.values) == [1, 1]  # frequency-dependent: one design at a time, and said so
    assert "frequency" in ds.unbalance_path.attrs["note"]
    for j, t in enumerate(["2 mm", "3 mm"]):
        machine = rbh.load_machine("paper_running", {"support.thickness": t})
        assert not machine.system().is_constant
        _compare(ds.isel({"support.thickness": j}), machine, crit_rtol=1e-12)  # the same code: identical
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        one = sweep(
            "paper",
            {"load.Q": ["8 kN", "9 kN"], "unbalance.eccentricity": ["10 um", "25 um"]},
            outputs=["unbalance"],
            speeds_hz=SPEEDS,
            progress=False,
        )
    assert np.all(one.unbalance_path.values == 0)  # constant designs built one by one: batched all the same
    for i, q in enumerate(["8 kN", "9 kN"]):
        for j, e in enumerate(["10 um", "25 um"]):
            machine = rbh.load_machine("paper", {"load.Q": q, "unbalance.eccentricity": e})
            _compare(one.isel({"load.Q": i, "unbalance.eccentricity": j}), machine)
    # linear in U: 2.5 times the eccentricity, 2.5 times every amplitude and force
    r = one.unbalance_amplitude_m.isel({"unbalance.eccentricity": 1}) / one.unbalance_amplitude_m.isel(
        {"unbalance.eccentricity": 0}
    )
    np.testing.assert_allclose(r.values, 2.5, rtol=1e-12)


def test_single_mass_closed_form():
    """Rigid support: one mass on the bearing, |X| = e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2), the force into the
    foundation |k + i omega c| |X|, the critical r = 1 / sqrt(1 - 2 zeta^2)."""
    k = np.array([5e7, 1e8])
    m, c, e = 140.0, 4926.0, 20e-6
    speeds = np.linspace(1.0, 300.0, 600)
    ds = sweep(
        "paper",
        {"bearing.k": k},
        outputs=["unbalance"],
        speeds_hz=speeds,
        progress=False,
        overrides={"support.type": "rigid", "unbalance.eccentricity": "20 um"},
    )
    assert list(ds.dof.values) == ["x_i", "y_i"]
    for j, kk in enumerate(k):
        wn = math.sqrt(kk / m)
        zeta = c / (2 * math.sqrt(kk * m))
        w = 2 * np.pi * speeds
        r = w / wn
        exact = e * r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
        sel = ds.isel({"bearing.k": j})
        np.testing.assert_allclose(sel.unbalance_amplitude_m.values, np.stack([exact, exact], 1), rtol=1e-10)
        np.testing.assert_allclose(sel.unbalance_major_m.values[:, 0], exact, rtol=1e-10)  # a circle
        np.testing.assert_allclose(sel.unbalance_force_foundation_n.values, np.abs(kk + 1j * w * c) * exact, rtol=1e-9)
        np.testing.assert_allclose(sel.unbalance_force_bearing_n.values, np.abs(kk + 1j * w * c) * exact, rtol=1e-9)
        assert int(sel.n_criticals) == 1
        expected = 60 * wn / math.sqrt(1 - 2 * zeta**2) / (2 * math.pi)
        assert float(sel.critical_speed_rpm[0]) == pytest.approx(expected, rel=1e-7)
        assert float(sel.critical_amplification_factor[0]) == pytest.approx(1 / (2 * zeta), rel=0.02)


def test_two_mass_chain_closed_form():
    """An explicit (isotropic) support: the 2-DOF chain per direction, solved by hand (Cramer's rule)."""
    m1, m2, kb, cb = 140.0, 115.0, 1.0833e8, 4926.0
    ks = np.array([2e7, 4e7])
    cs = 3000.0
    U = 500e-6  # kg m
    speeds = np.linspace(1.0, 120.0, 240)
    machine = rbh.machine_from_dict(
        {
            "masses": {"m_i": m1, "m_o": m2},
            "bearing": {"model": "linear", "k": kb, "c": cb},
            "support": {"type": "explicit", "k": 3e7, "c": cs},
            "frf": {"input": "y_i", "output": "y_o"},
            "unbalance": {"moment": "500 g*mm"},
        }
    )
    ds = sweep(machine, {"support.k": ks}, outputs=["unbalance"], speeds_hz=speeds, progress=False)
    w = 2 * np.pi * speeds
    for j, k2 in enumerate(ks):
        z1, z2 = kb + 1j * w * cb, k2 + 1j * w * cs
        det = (z1 - w**2 * m1) * (z1 + z2 - w**2 * m2) - z1**2
        F = U * w**2
        X1 = (z1 + z2 - w**2 * m2) * F / det
        X2 = z1 * F / det
        sel = ds.isel({"support.k": j})
        amp = sel.unbalance_amplitude_m.values
        for col, want in zip(range(4), (X1, X1, X2, X2), strict=True):
            np.testing.assert_allclose(amp[:, col], np.abs(want), rtol=1e-10)
        np.testing.assert_allclose(sel.unbalance_force_foundation_n.values, np.abs(z2 * X2), rtol=1e-9)
        np.testing.assert_allclose(sel.unbalance_force_bearing_n.values, np.abs(z1 * (X1 - X2)), rtol=1e-9)


def test_batched_kernel_against_a_per_design_solve():
    """batch.synchronous_response in small slabs (its memory bound) = numpy.linalg.solve design by design."""
    rng = np.random.default_rng(3)
    N, n, ns = 7, 3, 5
    A = rng.normal(size=(N, n, n))
    K = A @ A.transpose(0, 2, 1) + n * np.eye(n)
    C = 0.01 * K
    M = np.broadcast_to(np.eye(n), (N, n, n))
    w = np.linspace(0.1, 3.0, ns)
    F = rng.normal(size=(N, ns, n)) + 1j * rng.normal(size=(N, ns, n))
    Q = batch.synchronous_response(M, C, K, w, F, max_bytes=1)  # one design per slab
    for d in range(N):
        for s in range(ns):
            D = K[d] + 1j * w[s] * C[d] - w[s] ** 2 * M[d]
            np.testing.assert_allclose(Q[d, s], np.linalg.solve(D, F[d, s]), rtol=1e-12)
    np.testing.assert_allclose(batch.synchronous_response(M, C, K, w, F), Q, rtol=1e-14)
    # speeds per design (N, ns), and a force pattern (n,) broadcast to every point
    W = w[None, :] * (1 + 0.1 * np.arange(N))[:, None]
    pattern = np.array([1.0, -1j, 0.0])
    Qd = batch.synchronous_response(M, C, K, W, pattern)
    for d in range(N):
        for s in range(ns):
            D = K[d] + 1j * W[d, s] * C[d] - W[d, s] ** 2 * M[d]
            np.testing.assert_allclose(Qd[d, s], np.linalg.solve(D, pattern), rtol=1e-12)
    # the 2-DOF closed form (x and y of an isotropic model uncoupled) = the full solve
    system = rbh.load_machine("paper").system()
    Mp, Cp, Kp = (np.stack([a] * 2) for a in system.constant_matrices())
    assert batch.blocks(Mp, Cp, Kp) == [[0, 2], [1, 3]]
    wp = 2 * np.pi * np.linspace(1.0, 150.0, 50)
    Fp = np.array([1.0, -1j, 0.0, 0.0])
    full = np.linalg.solve(
        Kp[:, None] + 1j * wp[None, :, None, None] * Cp[:, None] - wp[None, :, None, None] ** 2 * Mp[:, None],
        np.broadcast_to(Fp, (2, 50, 4))[..., None],
    )[..., 0]
    np.testing.assert_allclose(batch.synchronous_response(Mp, Cp, Kp, wp, Fp), full, rtol=1e-12)


def test_chunking_paired_and_pickled_plan_identical():
    vary = {"support.thickness": np.linspace(1.8e-3, 4e-3, 5), "support.E": np.linspace(40e6, 80e6, 5)}
    kw = dict(mode="paired", outputs=["unbalance"], speeds_hz=SPEEDS, overrides=GRADE, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        a = sweep("paper", vary, chunk_size=2, **kw)
        b = sweep("paper", vary, chunk_size=100, **kw)
        xr.testing.assert_identical(a, b)
        assert a.unbalance_amplitude_m.dims == ("design", "speed_hz", "dof")
        # a chunk on a worker gets the pickled plan (plain data): the same numbers
        p = plan("paper", vary, ["unbalance"], "paired", overrides=GRADE, speeds_hz=SPEEDS)
        q = pickle.loads(pickle.dumps(p))
        part = evaluate_chunk(q, 1, 4)
    np.testing.assert_array_equal(part["unbalance_amplitude_m"], a.unbalance_amplitude_m.values[1:4])


def test_memory_estimated_before_allocating():
    p1 = plan("paper", {"support.thickness": THICK}, ["unbalance"], overrides=GRADE, speeds_hz=SPEEDS[:10])
    p2 = plan(
        "paper", {"support.thickness": THICK}, ["unbalance"], overrides=GRADE, speeds_hz=np.linspace(0, 100, 20001)
    )
    per1, per2 = chunk_bytes_per_design(p1), chunk_bytes_per_design(p2)
    assert per2 > 1000 * per1 > 0
    assert per2 >= 20001 * 4 * 16  # at least the complex response of every DOF
    (start, stop), *_ = chunks(p2, 10**6)
    assert (stop - start) <= max(1, CHUNK_BYTES // per2)
    with pytest.raises(rbh.InputError) as exc:
        plan(
            "paper",
            {"support.thickness": "1 mm:4 mm:3000", "support.E": "40 MPa:80 MPa:300"},
            ["unbalance"],
            overrides=GRADE,
            speeds_hz=np.linspace(0, 100, 601),
        )
    assert "GiB" in exc.value.expected


@pytest.mark.parametrize(
    "speeds, field",
    [
        (np.array([-1.0, 10.0, 20.0]), "speeds_hz"),
        (np.array([0.0, np.nan, 20.0]), "speeds_hz"),
        (np.array([0.0, 20.0, 10.0]), "speeds_hz"),
        (np.array([0.0, 10.0]), "speeds_hz"),
        (np.linspace(0, 100, 50_001), "speeds_hz"),
        (np.array([0.0, 1e300, 2e300]), "speeds_hz"),  # omega^2 M overflows
        (None, "speeds_hz"),
    ],
)
def test_bad_speeds(speeds, field):
    with pytest.raises(rbh.InputError) as exc:
        sweep("paper", {"support.thickness": THICK}, outputs=["unbalance"], overrides=GRADE, speeds_hz=speeds)
    assert exc.value.field == field


def test_unbalance_missing_and_other_bad_input():
    with pytest.raises(rbh.InputError) as exc:
        sweep("paper", {"support.thickness": THICK}, outputs=["unbalance"], speeds_hz=SPEEDS)
    assert exc.value.field == "unbalance"
    with pytest.raises(rbh.InputError) as exc:  # a grade needs its service speed (or the operating band)
        sweep(
            "paper",
            {"support.thickness": THICK},
            outputs=["unbalance"],
            speeds_hz=SPEEDS,
            overrides={"unbalance.grade": "G6.3"},
        )
    assert exc.value.field == "unbalance.service_speed"
    with pytest.raises(rbh.InputError) as exc:
        sweep("paper", {"support.thickness": THICK}, outputs=["modes"], speeds_hz=SPEEDS)
    assert exc.value.field == "speeds_hz"
    with pytest.raises(rbh.InputError) as exc:
        sweep(
            "paper",
            {"support.thickness": THICK},
            outputs=["unbalance"],
            speeds_hz=SPEEDS,
            overrides=GRADE,
            operating=(30.0, 20.0),
        )
    assert exc.value.field == "operating"
    with pytest.raises(rbh.InputError) as exc:
        sweep(
            "paper",
            {"support.thickness": THICK},
            outputs=["unbalance"],
            speeds_hz=SPEEDS,
            overrides={**GRADE, "unbalance.node": "o", "support.type": "rigid"},
        )
    assert exc.value.field == "unbalance.node"


def test_cli_json_and_plot(cli, tmp_path):
    r = cli(
        "sweep",
        "paper",
        "--vary",
        "support.thickness=2 mm:3 mm:3",
        "--outputs",
        "unbalance",
        "--speed",
        "120:6000 rpm",
        "--points",
        "99",
        "--operating",
        "1450:1550 rpm",
        "--set",
        "unbalance.grade=G6.3",
        "--plot",
        "unb.png",
        "--out",
        "unb.nc",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["designs"] == 3
    assert info["outputs"]["unbalance_max_major_m"]["units"] == "m"
    assert info["outputs"]["unbalance_force_foundation_n"]["units"] == "N"
    assert (tmp_path / "unb.png").stat().st_size > 1000
    ds = xr.open_dataset(tmp_path / "unb.nc", engine="h5netcdf")
    try:
        assert ds.sizes["speed_hz"] == 99
        np.testing.assert_allclose(ds.speed_rpm.values[[0, -1]], [120, 6000])
        machine = rbh.load_machine("paper", {"support.thickness": "2.5 mm", "unbalance.grade": "G6.3"})
        _compare(ds.isel({"support.thickness": 1}).load(), machine, (1450 / 60, 1550 / 60))
    finally:
        ds.close()


GRADE_ARGS = ["--set", "unbalance.grade=G6.3", "--set", "unbalance.service_speed=3000 rpm"]


@pytest.mark.parametrize(
    "args",
    [
        ["--outputs", "unbalance", *GRADE_ARGS],  # no --speed
        ["--outputs", "unbalance", "--speed", "6000:0 rpm", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "-100:6000 rpm", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "0:nan rpm", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "0:1e308 rpm", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "0:6000 rpm", "--points", "2", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "0:6000 rpm", "--points", "60000", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "0:6000 rpm", "--operating", "1500 rpm", *GRADE_ARGS],
        ["--outputs", "modes", "--speed", "0:6000 rpm", *GRADE_ARGS],
        ["--outputs", "unbalance", "--speed", "0:6000 rpm"],  # no [unbalance]
        ["--outputs", "unbalance", "--speed", "0:6000 rpm", "--set", "unbalance.grade=G7"],
    ],
)
def test_cli_bad_input_one_line_exit_2(cli, tmp_path, args):
    r = cli("sweep", "paper", "--vary", "support.thickness=2 mm,3 mm", *args, "--plot", "b.png", "--out", "b.nc")
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "error" in r.stderr
    assert not (tmp_path / "b.png").exists() and not (tmp_path / "b.nc").exists()


def test_moments_follow_the_spec_rule():
    spec = rbh.load_machine("paper", GRADE).extras["unbalance"]
    p = plan("paper", {"masses.m_i": ["100 kg", "200 kg"]}, ["unbalance"], overrides=GRADE, speeds_hz=SPEEDS)
    U = study_unbalance.moments(p, spec, np.array([100.0, 200.0]))
    np.testing.assert_allclose(U, [spec.moment_kg_m({"i": 100.0}), spec.moment_kg_m({"i": 200.0})], rtol=1e-15)


def test_plot_shows_the_orbits_over_speed(grid):
    from rbh.study.plots import plot_sweep

    fig = plot_sweep(grid)
    ax = next(a for a in fig.axes if a.get_xlabel() == "shaft speed [rpm]")
    worst = grid.unbalance_max_major_m.values.ravel()
    major = grid.unbalance_major_m.sel(node="i").values.reshape(worst.size, -1)
    lines = {line.get_label(): line.get_ydata() for line in ax.get_lines()}
    np.testing.assert_allclose(lines["largest worst-case orbit"], 1e6 * major[np.argmax(worst)], rtol=1e-14)
    np.testing.assert_allclose(lines["least worst-case orbit"], 1e6 * major[np.argmin(worst)], rtol=1e-14)


@pytest.mark.slow
def test_dask_cluster_gives_the_serial_numbers(grid):
    """The chunks on a LocalCluster of one worker process (the plan pickled to it): the serial numbers."""
    pytest.importorskip("dask.distributed")
    from rbh.study.cluster import client_for

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with client_for(1) as client:
            ds = sweep(
                "paper",
                {"support.thickness": THICK, "masses.m_i": MASS},
                outputs=["modes", "unbalance"],
                overrides=GRADE,
                speeds_hz=SPEEDS,
                operating=(24.0, 26.0),
                chunk_size=2,
                client=client,
                progress=False,
            )
    for name in grid.data_vars:
        np.testing.assert_allclose(ds[name].values, grid[name].values, rtol=1e-12, atol=0, err_msg=name)


def test_singular_speed_is_an_input_error():
    """An undamped rigid-support rotor run exactly at its natural frequency: no finite response, one error."""
    fn = 135.0  # rev/s; k = (2 pi fn)^2 m in the kernel's own arithmetic: D(2 pi fn) = 0 exactly
    k = (2 * np.pi * fn) ** 2 * 140.0
    with pytest.raises(rbh.InputError) as exc:
        sweep(
            "paper",
            {"bearing.k": [k]},
            outputs=["unbalance"],
            speeds_hz=np.array([0.5 * fn, fn, 2 * fn]),
            progress=False,
            overrides={"support.type": "rigid", "bearing.c": 0.0, "unbalance.eccentricity": "20 um"},
        )
    assert exc.value.field == "speeds_hz" and "design 0" in exc.value.expected


def test_cli_singular_speed_names_the_speed_option(cli):
    fn = 135.0  # the second of 4 speeds from fn / 2 to 2 fn, exactly
    k = (2 * np.pi * fn) ** 2 * 140.0
    r = cli(
        "sweep",
        "paper",
        "--vary",
        f"bearing.k={k!r}",
        "--outputs",
        "unbalance",
        "--speed",
        f"{fn / 2!r}:{2 * fn!r}",
        "--points",
        "4",
        "--set",
        "support.type=rigid",
        "--set",
        "bearing.c=0",
        "--set",
        "unbalance.eccentricity=20 um",
    )
    assert r.returncode == 2
    assert r.stderr.startswith("rbh: error: --speed: ") and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_hysteretic_layer_by_the_one_design_path_and_outputs_independent():
    """A complex K (compression pad, hysteretic): design by design through unbalance_response.  Asking for
    other outputs beside it changes none of the unbalance numbers."""
    over = {"unbalance.eccentricity": "20 um"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        ds = sweep(
            "compression_pad",
            {"support.thickness": ["2 mm", "4 mm"]},
            outputs=["unbalance"],
            overrides=over,
            speeds_hz=SPEEDS,
            progress=False,
        )
        assert list(ds.unbalance_path.values) == [2, 2]
        for j, t in enumerate(["2 mm", "4 mm"]):
            machine = rbh.load_machine("compression_pad", {**over, "support.thickness": t})
            assert np.iscomplexobj(machine.system().constant_matrices()[2])
            _compare(ds.isel({"support.thickness": j}), machine, crit_rtol=1e-12)
        vary = {"support.thickness": THICK}
        alone = sweep("paper", vary, outputs=["unbalance"], overrides=GRADE, speeds_hz=SPEEDS, progress=False)
        every = sweep(
            "paper",
            vary,
            outputs=["modes", "peaks", "static", "frf", "unbalance"],
            overrides=GRADE,
            speeds_hz=SPEEDS,
            progress=False,
        )
    for name in alone.data_vars:
        xr.testing.assert_identical(alone[name], every[name])


def test_extended_model_batched_matches_one_design():
    """[model] dofs = "extended" (8 DOFs, groups of more than 2 coupled DOFs): the batched path, = unbalance_response."""
    over = {"unbalance.eccentricity": "20 um"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rbh.errors.RbhWarning)
        ds = sweep(
            "paper_extended",
            {"support.thickness": ["2 mm", "3 mm"]},
            outputs=["unbalance"],
            overrides=over,
            speeds_hz=SPEEDS,
            progress=False,
        )
        assert ds.sizes["dof"] == 8 and np.all(ds.unbalance_path.values == 0)
        for j, t in enumerate(["2 mm", "3 mm"]):
            _compare(
                ds.isel({"support.thickness": j}), rbh.load_machine("paper_extended", {**over, "support.thickness": t})
            )
