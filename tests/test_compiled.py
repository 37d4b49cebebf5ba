"""The optional compiled (numba) kernels against the numpy kernels and a direct solve (issue 12).

Each kernel of rbh.analysis._numba_kernels is compared with its numpy counterpart on the same data, to
1e-12 relative to the largest |H| (undamped, underdamped, overdamped, hysteretic, decoupled and coupled
blocks), and with numpy.linalg.solve of D(omega) as the independent route.  Also: the choice of path
(RBH_COMPILED, the work threshold, numba already imported) and a failing compile or cache giving the numpy
path with a warning, never an error.
"""

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from rbh.analysis import batch, compiled, modal_expansion
from rbh.errors import NumericalWarning

numba = pytest.importorskip("numba")  # the optional extra: without it there is nothing compiled to compare

RTOL = 1e-12


def _close(a, b, rtol=RTOL):
    a, b = np.asarray(a), np.asarray(b)
    scale = np.max(np.abs(b))
    assert np.all(np.isfinite(a)) and scale > 0
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


def _numpy(monkeypatch, fn):
    monkeypatch.setenv("RBH_COMPILED", "0")
    try:
        return fn()
    finally:
        monkeypatch.setenv("RBH_COMPILED", "1")


@pytest.fixture(autouse=True)
def _forced(monkeypatch):
    monkeypatch.setenv("RBH_COMPILED", "1")
    assert compiled.kernels(0) is not None, compiled.load_error()


def _model(kind: str):
    """M, C, K (4 DOFs x_i, y_i, x_o, y_o) of the paper's two masses, in several damping variants."""
    m = np.diag([140.0, 140.0, 115.0, 115.0])
    kb, ks, cb, cs = 1.0833e8, 5.444e7, 4926.0, 18990.0

    def chain(k1, k2):
        return np.array([[k1, -k1], [-k1, k1 + k2]])

    K = np.zeros((4, 4), dtype=complex if kind == "hysteretic" else float)
    C = np.zeros((4, 4))
    for d in (0, 1):
        ix = np.ix_([d, d + 2], [d, d + 2])
        K[ix] = chain(kb, ks * (1.0 + 0.1 * d))
        C[ix] = chain(cb, cs)
    if kind == "undamped":
        C[:] = 0.0
    elif kind == "overdamped":
        C *= 400.0  # every root real
    elif kind == "hysteretic":
        K = K * (1 + 0.12j)
    elif kind == "coupled":  # cross-coupled bearing stiffness and damping: x and y in one group
        K[0, 1], K[1, 0] = 2.0e7, -1.5e7
        K[2, 3], K[3, 2] = -1.0e7, 1.0e7
        C[0, 1] = C[1, 0] = 800.0
    return m, C, K


KINDS = ["viscous", "undamped", "overdamped", "hysteretic", "coupled"]


@pytest.mark.parametrize("kind", KINDS)
def test_modal_sum_matches_the_numpy_kernel_and_a_direct_solve(kind, monkeypatch):
    M, C, K = _model(kind)
    groups = [[0, 2], [1, 3]] if kind != "coupled" else [[0, 1, 2, 3]]
    ins, outs = [1, 3], [0, 1, 2, 3]
    exp = modal_expansion.ModalExpansion(M, C, K, groups, ins, outs)
    assert exp.ok
    # off the undamped poles (exactly on one H is unbounded), a long grid over several numpy blocks
    omega = 2 * np.pi * np.linspace(0.37, 2000.0, 9001)
    H_fast = exp(omega)
    H_numpy = _numpy(monkeypatch, lambda: exp(omega))
    _close(H_fast, H_numpy)
    # the independent route, per point
    D = K[None] + 1j * omega[:, None, None] * C[None] - omega[:, None, None] ** 2 * M[None]
    X = np.linalg.solve(D, np.broadcast_to(np.eye(4)[:, ins], (omega.size, 4, 2)))[:, outs]
    scale = np.max(np.abs(X), axis=(1, 2))
    assert np.max(np.abs(H_fast - X), axis=(1, 2)).max() <= 1e-9 * scale.max()


def test_modal_sum_on_the_imaginary_axis_is_unbounded_as_with_numpy(monkeypatch):
    M, C, K = _model("undamped")
    exp = modal_expansion.ModalExpansion(M, C, K, [[0, 2], [1, 3]], [1], [1])
    w_pole = float(np.max(np.abs(exp.poles)))
    omega = np.array([0.5 * w_pole, w_pole])
    fast = exp(omega)
    with np.errstate(divide="ignore", invalid="ignore"):
        ref = _numpy(monkeypatch, lambda: exp(omega))
    # at the pole both paths divide the same round-off (or by exactly zero): the same large value, or inf/nan
    assert np.array_equal(np.isfinite(fast), np.isfinite(ref))
    np.testing.assert_allclose(fast[np.isfinite(fast)], ref[np.isfinite(ref)], rtol=1e-9)
    assert np.abs(fast[1]).max() > 1e6 * np.abs(fast[0]).max()


def _designs(n=40, seed=3, undamped=0):
    rng = np.random.default_rng(seed)
    Ms, Cs, Ks = [], [], []
    for d in range(n):
        M, C, K = _model("viscous")
        f = rng.uniform(0.5, 2.0, size=3)
        Ms.append(M * f[0])
        Ks.append(K * f[1])
        Cs.append(C * f[2] * (0.0 if d < undamped else 1.0))
    return np.array(Ms), np.array(Cs), np.array(Ks)


@pytest.mark.parametrize("pair", [(1, 1), (1, 3), (3, 1), (0, 1)])
def test_block_inverse_grid_and_squared_match_numpy(pair, monkeypatch):
    M, C, K = _designs(undamped=3)
    omega = 2 * np.pi * np.linspace(0.37, 1500.0, 3001)
    b = batch.block_inverse(M, C, K, *pair)
    H = b(omega)
    S = b.squared(omega)
    H_np = _numpy(monkeypatch, lambda: b(omega))
    S_np = _numpy(monkeypatch, lambda: b.squared(omega))
    if pair == (0, 1):  # x and y decoupled: exactly zero on both paths
        assert not np.any(H) and not np.any(H_np)
        return
    for d in range(M.shape[0]):  # per design: the undamped ones peak far above the others
        _close(H[d], H_np[d])
        _close(S[d], S_np[d])
    # into a strided output (a column of the sweep's result array)
    out = np.zeros((M.shape[0], 2, omega.size), dtype=complex)
    b(omega, out=out[:, 1])
    np.testing.assert_array_equal(out[:, 1], H)
    # the independent route
    ref = batch.direct_receptance(M[:4], C[:4], K[:4], omega[::50], [pair[0]], [pair[1]])[:, :, 0, 0]
    _close(H[3, ::50], ref[3], 1e-9)


@pytest.mark.parametrize("kind", ["coupled", "viscous"])
def test_batched_pair_sum_matches_numpy(kind, monkeypatch):
    rng = np.random.default_rng(5)
    M0, C0, K0 = _model(kind)
    f = rng.uniform(0.7, 1.4, size=(30, 1, 1))
    M, C, K = M0[None] * f, C0[None] * f[::-1], K0[None] * np.ones_like(f)
    omega = 2 * np.pi * np.linspace(0.37, 1500.0, 2001)
    exp = batch.expansion(M, C, K, [1, 3], [1, 3])
    assert exp._pairs() is not None and np.all(exp._pairs()[0])
    H = exp(omega)
    H_np = _numpy(monkeypatch, lambda: exp(omega))
    for d in range(M.shape[0]):
        _close(H[d], H_np[d])
    # one grid per design
    W = omega[None, :] * np.linspace(0.9, 1.1, M.shape[0])[:, None]
    _close(exp(W)[7], _numpy(monkeypatch, lambda: exp(W))[7])


def test_squared_peaks_finds_the_numpy_maxima(monkeypatch):
    from rbh.analysis import _numba_kernels as k

    M, C, K = _designs()
    omega = 2 * np.pi * np.linspace(0.37, 1500.0, 3001)
    b = batch.block_inverse(M, C, K, 1, 3)
    mag = _numpy(monkeypatch, lambda: b.squared(omega))
    interior = (mag[:, 1:-1] > mag[:, :-2]) & (mag[:, 1:-1] >= mag[:, 2:])
    row, kk = np.nonzero(interior)
    cap = 4 * M.shape[0]
    r, i, v = np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64), np.zeros(cap)
    n = k.squared_peaks(b.num, b.det, omega, r, i, v)
    assert n == row.size > M.shape[0]  # two modes per design
    np.testing.assert_array_equal(r[:n], row)
    np.testing.assert_array_equal(i[:n], kk + 1)
    _close(v[:n], mag[row, kk + 1])
    # too many for the arrays: refused, not truncated
    assert k.squared_peaks(b.num, b.det, omega, r[:3], i[:3], v[:3]) == -1


def test_the_path_choice(monkeypatch):
    monkeypatch.setenv("RBH_COMPILED", "0")
    assert compiled.kernels(1e12) is None and not compiled.available()
    monkeypatch.delenv("RBH_COMPILED")
    # numba is imported in this process (by the fixture), yet small work stays on the numpy path: the path
    # depends on the evaluation, not on the process's history (the same command writes the same bytes)
    assert compiled.kernels(1) is None and compiled.available()
    assert compiled.kernels(compiled.THRESHOLD) is not None
    monkeypatch.setenv("RBH_COMPILED", "1")
    assert compiled.kernels(1) is not None


def test_a_fresh_process_takes_the_numpy_path_below_the_threshold_and_compiled_above():
    code = (
        "import sys, numpy as np\n"
        "from rbh.analysis import compiled\n"
        "print(compiled.kernels(1000) is None, 'numba' in sys.modules)\n"
        "print(compiled.kernels(compiled.THRESHOLD) is not None, 'numba' in sys.modules)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "RBH_COMPILED"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300, check=True)
    assert out.stdout.split() == ["True", "False", "True", "True"], out.stderr


def test_a_failing_compile_gives_the_numpy_path_with_a_warning(monkeypatch):
    monkeypatch.setitem(compiled._STATE, "module", None)
    monkeypatch.delitem(compiled._STATE, "module")
    monkeypatch.setitem(sys.modules, "rbh.analysis._numba_kernels", None)  # import fails, as a broken cache would
    import rbh.analysis as pkg

    saved = pkg.__dict__.pop("_numba_kernels", None)
    try:
        with pytest.warns(NumericalWarning, match="numpy kernels"):
            assert compiled.kernels(1e12) is None
        assert compiled.load_error() and compiled.kernels(1e12) is None  # said once, then numpy
        M, C, K = _model("viscous")
        exp = modal_expansion.ModalExpansion(M, C, K, [[0, 2], [1, 3]], [1], [1])
        omega = 2 * np.pi * np.linspace(1.0, 1000.0, 500)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            H = exp(omega)
        assert np.isfinite(H).all()
    finally:
        compiled._STATE.pop("error", None)
        if saved is not None:
            pkg._numba_kernels = saved


def test_an_unwritable_numba_cache_still_gives_the_answer(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    code = (
        "import warnings, numpy as np\n"
        "warnings.simplefilter('always')\n"
        "from rbh.analysis import modal_expansion, compiled\n"
        "M = np.diag([140.0, 115.0]); K = np.array([[1e8, -1e8], [-1e8, 1.5e8]]); C = K * 1e-4\n"
        "exp = modal_expansion.ModalExpansion(M, C, K, [[0, 1]], [1], [0, 1])\n"
        "w = np.linspace(1.0, 6000.0, 777)\n"
        "H = exp(w)\n"
        "D = K[None] + 1j * w[:, None, None] * C - w[:, None, None] ** 2 * M\n"
        "X = np.linalg.solve(D, np.broadcast_to(np.eye(2)[:, [1]], (w.size, 2, 1)))\n"
        "print(float(np.max(np.abs(H - X)) / np.max(np.abs(X))), compiled.load_error() is None)\n"
    )
    env = dict(os.environ, RBH_COMPILED="1", NUMBA_CACHE_DIR=str(blocker / "cache"))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    err, _loaded = out.stdout.split()
    assert float(err) < 1e-9


def test_peaks_from_the_grid_maxima_match_the_numpy_peaks(monkeypatch):
    M, C, K = _designs(undamped=2)
    f_hz = np.linspace(0.37, 1500.0, 3001)
    omega = 2 * np.pi * f_hz
    b = batch.block_inverse(M, C, K, 1, 3)
    grid = b.peak_input(omega)
    assert isinstance(grid, batch.GridMaxima)
    got = batch.peaks(b, f_hz, None, 3, squared=grid)
    monkeypatch.setenv("RBH_COMPILED", "0")
    plain = b.peak_input(omega)
    assert isinstance(plain, np.ndarray) and plain.shape == (M.shape[0], f_hz.size)
    ref = batch.peaks(b, f_hz, None, 3, squared=plain)
    np.testing.assert_array_equal(got["n_peaks"], ref["n_peaks"])
    assert np.all(got["n_peaks"] == 2)
    np.testing.assert_allclose(got["f_hz"], ref["f_hz"], rtol=1e-12, equal_nan=True)
    np.testing.assert_allclose(got["amplitude"], ref["amplitude"], rtol=1e-12, equal_nan=True)


@pytest.mark.parametrize("pair", [(1, 1), (1, 3)])
def test_compiled_peak_refinement_matches_numpy_and_the_closed_form(pair, monkeypatch):
    M, C, K = _designs(n=25, undamped=2)
    f_hz = np.linspace(0.37, 1500.0, 1501)  # coarse: the refinement moves the peaks well off the grid
    b = batch.block_inverse(M, C, K, *pair)
    got = batch.peaks(b, f_hz, None, 3, squared=b.peak_input(2 * np.pi * f_hz))
    monkeypatch.setenv("RBH_COMPILED", "0")
    assert b.refine(np.array([0]), np.array([1.0]), np.array([2.0]), 60) is None
    ref = batch.peaks(b, f_hz, None, 3, squared=b.peak_input(2 * np.pi * f_hz))
    np.testing.assert_array_equal(got["n_peaks"], ref["n_peaks"])
    np.testing.assert_allclose(got["f_hz"], ref["f_hz"], rtol=1e-12, equal_nan=True)
    np.testing.assert_allclose(got["amplitude"], ref["amplitude"], rtol=1e-12, equal_nan=True)
    # independent: |H| at the refined peak is a maximum of the closed form (a fine grid around it is not higher)
    d, r = 5, 0
    f0, a0 = got["f_hz"][d, 0, 0, r], got["amplitude"][d, 0, 0, r]
    fine = 2 * np.pi * f0 * (1 + np.linspace(-1e-3, 1e-3, 2001))
    direct = np.abs(batch.direct_receptance(M[d], C[d], K[d], fine, [pair[0]], [pair[1]])[0, :, 0, 0])
    assert a0 >= direct.max() * (1 - 1e-12)
    assert abs(a0 / direct.max() - 1) < 1e-9


def test_a_read_only_install_without_a_user_cache_gives_the_numpy_path(tmp_path):
    """The package on a read-only file system and HOME read-only too: numba cannot cache; no crash, a warning."""
    import shutil

    import rbh

    src, mnt = tmp_path / "src", tmp_path / "ro"
    shutil.copytree(Path(rbh.__file__).parent, src / "rbh", ignore=shutil.ignore_patterns("__pycache__"))
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "--bind", str(src), str(mnt)], capture_output=True).returncode:
        pytest.skip("needs a read-only bind mount (root)")
    try:
        if subprocess.run(["mount", "-o", "remount,ro,bind", str(mnt)], capture_output=True).returncode:
            pytest.skip("cannot remount read-only here")
        code = (
            "import numpy as np\n"
            "from rbh.analysis import compiled, modal_expansion\n"
            "M = np.diag([140.0, 115.0]); K = np.array([[1e8, -1e8], [-1e8, 1.5e8]]); C = K * 1e-4\n"
            "exp = modal_expansion.ModalExpansion(M, C, K, [[0, 1]], [1], [0, 1])\n"
            "w = np.linspace(1.0, 6000.0, 777)\n"
            "H = exp(w)\n"
            "D = K[None] + 1j * w[:, None, None] * C - w[:, None, None] ** 2 * M\n"
            "X = np.linalg.solve(D, np.broadcast_to(np.eye(2)[:, [1]], (w.size, 2, 1)))\n"
            "print(float(np.max(np.abs(H - X)) / np.max(np.abs(X))), compiled.load_error() is None)\n"
        )
        env = dict(os.environ, RBH_COMPILED="1", HOME=str(mnt), PYTHONPATH=str(mnt), PYTHONDONTWRITEBYTECODE="1")
        env.pop("NUMBA_CACHE_DIR", None)
        env.pop("XDG_CACHE_HOME", None)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    err, loaded = out.stdout.split()
    assert float(err) < 1e-9
    if loaded == "False":  # the numpy path, said once
        assert "using the numpy kernels" in out.stderr


@pytest.mark.parametrize("value", ["0", " 1 ", "", None])
def test_the_mode_follows_the_environment_at_every_call(monkeypatch, value):
    """RBH_COMPILED is read from os.environ's own store (not os.environ.get): a change at run time counts."""
    if value is None:
        monkeypatch.delenv("RBH_COMPILED", raising=False)
    else:
        monkeypatch.setenv("RBH_COMPILED", value)
    assert compiled._mode() == os.environ.get("RBH_COMPILED", "").strip()
    assert (compiled.kernels(0) is not None) == (compiled._mode() == "1")
    assert compiled.available() == (compiled._mode() != "0")
