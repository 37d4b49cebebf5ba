"""Sweeps on dask.distributed give the serial numbers: a LocalCluster, and a scheduler + workers started by hand."""

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rbh

pytest.importorskip("dask.distributed")
xr = pytest.importorskip("xarray")

from rbh.study.cluster import client_for  # noqa: E402
from rbh.study.sweep import sweep  # noqa: E402

VARY = {"support.thickness": "1.5 mm:4 mm:5", "support.E": "40 MPa:80 MPa:3"}


@pytest.fixture(scope="module")
def serial():
    return sweep("paper", VARY, outputs=["modes", "peaks", "static"], chunk_size=4, progress=False)


def _same(a, b):
    for name in a.data_vars:
        x, y = np.asarray(a[name].values, float), np.asarray(b[name].values, float)
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y))
        ok = np.isfinite(x)
        assert np.all(np.abs(x[ok] - y[ok]) <= 1e-12 * np.abs(y[ok])), name


def _scheduler_address(scheduler_file: Path, proc, timeout: float = 60.0) -> str:
    """The address a scheduler started with ``--port 0`` bound, read back from its scheduler file.

    Port 0 lets the scheduler's own bind choose the port: choosing a free port here
    and handing it over would leave a window in which another process can take it.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the dask scheduler exited with code {proc.returncode}")
        try:
            return json.loads(scheduler_file.read_text())["address"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.1)  # not written yet, or written partly
    pytest.fail(f"no scheduler file {scheduler_file} after {timeout} s")


@pytest.mark.slow
def test_scheduler_and_two_workers_by_address(serial, tmp_path):
    scheduler_file = tmp_path / "scheduler.json"
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(rbh.__file__).resolve().parents[1]) + os.pathsep + env.get("PYTHONPATH", "")
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--no-dashboard",
                ],
                env=env,
                cwd=tmp_path,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        address = _scheduler_address(scheduler_file, procs[0])
        assert address.startswith("tcp://127.0.0.1:") and not address.endswith(":0")
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "distributed.cli.dask_worker",
                        address,  # as docs/scale.md starts them: by the scheduler's address
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                        "--host",
                        "127.0.0.1",
                    ],
                    env=env,
                    cwd=tmp_path,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        with client_for(scheduler=address) as client:
            client.wait_for_workers(2, timeout=60)
            assert len(client.scheduler_info()["workers"]) == 2
            ds = sweep("paper", VARY, outputs=["modes", "peaks", "static"], chunk_size=4, client=client, progress=False)
        _same(ds, serial)
        # the same cluster found through its scheduler file, from the command line (as on a batch queue)
        from rbh.cli import main

        out = tmp_path / "by-file.nc"
        argv = ["sweep", "paper", "--chunk", "4", "--scheduler-file", str(scheduler_file), "--out", str(out)]
        for key, text in VARY.items():
            argv += ["--vary", f"{key}={text}"]
        assert main(argv) == 0
        with xr.open_dataset(out, engine="h5netcdf") as by_file:
            _same(by_file.load(), serial)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_unreachable_scheduler_is_input_error():
    # a port held bound but not listening refuses connections, and nobody else can take it meanwhile
    with socket.socket() as held, pytest.raises(rbh.InputError) as exc:
        held.bind(("127.0.0.1", 0))
        port = held.getsockname()[1]
        # dask retries a refused connection until the timeout: a short one keeps the same refusal fast
        with client_for(scheduler=f"tcp://127.0.0.1:{port}", timeout="1s"):
            pass
    assert exc.value.field == "scheduler"


@pytest.mark.slow
def test_cli_workers_writes_the_serial_numbers(serial, tmp_path, capsys, monkeypatch):
    """A LocalCluster of two worker processes (through the CLI: one cluster start for both the
    --workers path and the API's client= path, which the scheduler test also drives) gives the serial numbers."""
    from rbh.cli import main

    monkeypatch.setenv("RBH_PROGRESS", "0")
    out = tmp_path / "s.nc"
    code = main(
        [
            "sweep",
            "paper",
            "--vary",
            f"support.thickness={VARY['support.thickness']}",
            "--vary",
            f"support.E={VARY['support.E']}",
            "--chunk",
            "4",
            "--workers",
            "2",
            "--out",
            str(out),
        ]
    )
    capsys.readouterr()
    assert code == 0
    ds = xr.open_dataset(out, engine="h5netcdf")
    _same(ds.load(), serial)
    ds.close()


@pytest.mark.slow
def test_two_local_clusters_at_once_take_no_fixed_port():
    """Each LocalCluster's scheduler binds port 0 for its TCP and its HTTP server: a second cluster
    beside the first (another sweep, another user) starts without a port-in-use warning."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with client_for(workers=1) as a, client_for(workers=1) as b:
            assert a.scheduler.address != b.scheduler.address
            assert a.submit(sum, [1, 2], pure=False).result() == b.submit(sum, [1, 2], pure=False).result() == 3
    ports = [str(w.message) for w in caught if "already in use" in str(w.message)]
    assert not ports, ports


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (None, "No such file"),
        ("not json {", "not JSON"),
        ('{"id": "Scheduler-1"}', "an address such as tcp://host:8786"),
        ('["tcp://127.0.0.1:8786"]', "an address such as tcp://host:8786"),
        ('{"address": "127.0.0.1:8786"}', "an address such as tcp://host:8786"),
        (b"\xff\xfe{", "not JSON"),
    ],
)
def test_a_bad_scheduler_file_is_one_line_naming_the_option(tmp_path, capsys, monkeypatch, content, expected):
    from rbh.cli import main

    monkeypatch.setenv("RBH_PROGRESS", "0")
    path = tmp_path / "scheduler.json"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    out = tmp_path / "s.nc"
    code = main(
        ["sweep", "paper", "--vary", "support.thickness=2 mm:3 mm:2", "--scheduler-file", str(path), "--out", str(out)]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("rbh: error: --scheduler-file:") and expected in err[0], err
    assert not out.exists() and list(tmp_path.iterdir()) == ([path] if content is not None else [])


def test_a_huge_scheduler_file_is_refused_before_reading(tmp_path):
    path = tmp_path / "scheduler.json"
    with path.open("wb") as f:
        f.truncate(64 << 20)  # sparse: no memory or disk used
    with pytest.raises(rbh.InputError, match="not a file of 67108864 bytes") as exc:
        with client_for(scheduler_file=path):
            pass
    assert exc.value.field == "scheduler_file"


def test_only_one_way_to_a_cluster(tmp_path):
    with pytest.raises(rbh.InputError, match="one of `workers`, `scheduler` and `scheduler_file`, not 2") as exc:
        with client_for(workers=2, scheduler_file=tmp_path / "scheduler.json"):
            pass
    assert exc.value.field == "workers"
