"""The plots of sweeps and samplings draw into the caller's axes (``ax=``), like every other plot in rbh."""

import numpy as np
import pytest

import rbh
from rbh.errors import InputError

pytest.importorskip("xarray")
Figure = pytest.importorskip("matplotlib.figure").Figure


@pytest.fixture(scope="module")
def line_sweep():
    from rbh.study.sweep import sweep

    return sweep("paper", {"support.thickness": ["2 mm", "2.5 mm", "3 mm"]}, outputs=["modes", "peaks"], progress=False)


def test_plot_sweep_draws_into_given_axes(line_sweep, tmp_path):
    from rbh.study.plots import plot_sweep, variable_2d

    own = plot_sweep(line_sweep, path=tmp_path / "own.png")
    assert isinstance(own, Figure) and len(own.axes) == 2
    fig = Figure()
    given = list(fig.subplots(1, 2))
    back = plot_sweep(line_sweep, path=tmp_path / "given.png", ax=given)
    assert list(np.ravel(np.asarray(back, dtype=object))) == given and fig.axes == given
    assert (tmp_path / "given.png").read_bytes()[:4] == b"\x89PNG"
    # the panels hold the dataset's numbers, drawn in readable units: thickness in mm against f1 in Hz,
    # then the peak amplitude in um/N
    for ax, name, scale, unit in zip(
        given, ["f_n_hz", "peak_amplitude_m_per_n"], [1.0, 1e6], ["[Hz]", "[um/N]"], strict=True
    ):
        (line,) = ax.lines
        np.testing.assert_allclose(line.get_xdata(), [2.0, 2.5, 3.0], rtol=1e-15)
        np.testing.assert_allclose(line.get_ydata(), variable_2d(line_sweep, name).values * scale, rtol=1e-15)
        assert ax.get_xlabel() == "support.thickness [mm]" and ax.get_ylabel().endswith(unit)
    # f1 of the 2 mm layer is the one-design modal analysis (an independent path)
    f1 = rbh.modal(rbh.load_machine("paper", {"support.thickness": 2e-3}).system()).f_n_hz[0]
    assert given[0].lines[0].get_ydata()[0] == pytest.approx(f1, rel=1e-9)
    with pytest.raises(InputError, match="2 matplotlib axes"):
        plot_sweep(line_sweep, ax=given[0])


def test_plot_sweep_contour_into_given_axes():
    from rbh.study.plots import plot_sweep
    from rbh.study.sweep import sweep

    ds = sweep("paper", {"support.thickness": ["2 mm", "3 mm"], "support.E": ["50 MPa", "60 MPa"]}, outputs=["modes"])
    fig = Figure()
    ax = fig.subplots()
    back = plot_sweep(ds, ax=ax)
    assert list(np.ravel(np.asarray(back, dtype=object))) == [ax]
    assert ax.collections and len(fig.axes) == 2  # the filled contour and its colorbar, in the caller's figure


def test_uncertainty_plot_draws_into_given_axes(tmp_path):
    from rbh.study.uncertainty import propagate

    raw = dict(rbh.config.read_config("paper")[0])
    raw["uncertainty"] = {"support.thickness": {"dist": "uniform", "low": "1.9 mm", "high": "2.1 mm"}, "sobol_base": 8}
    res = propagate(raw, samples=16, method="lhs", seed=3, outputs=("modes",), progress=False)
    own = res.plot()
    n = len(own.axes)
    assert n >= 2  # the f1 histogram and the Sobol bars
    fig = Figure()
    given = list(fig.subplots(1, n))
    back = res.plot(tmp_path / "u.png", ax=given)
    assert list(np.ravel(np.asarray(back, dtype=object))) == given and fig.axes == given
    assert (tmp_path / "u.png").stat().st_size > 1000
    # the histogram counts every finite sample once, and the median line is the sample median
    counts = sum(p.get_height() for p in given[0].patches)
    f1 = res.values["f1_hz"]
    assert counts == np.isfinite(f1).sum() == 16
    assert any(np.allclose(line.get_xdata(), np.median(f1)) for line in given[0].lines)
    with pytest.raises(InputError, match=f"{n} matplotlib axes"):
        res.plot(ax=given[:-1])


@pytest.mark.parametrize(
    "unit, values, factor, shown",
    [
        ("m", [0.0015, 0.004], 1e3, "mm"),
        ("m", [2e-6, 9e-5], 1e6, "um"),
        ("m", [0.2, 1.5], 1.0, "m"),
        ("Pa", [4e7, 8e7], 1e-6, "MPa"),
        ("Pa", [100.0, 900.0], 1.0, "Pa"),
        ("N", [2000.0, 6000.0], 1e-3, "kN"),
        ("N/m", [5e7, 1e8], 1e-6, "MN/m"),
        ("Hz", [50.0, 68.0], 1.0, "Hz"),
        ("m", [np.nan, 0.0], 1.0, "m"),
    ],
)
def test_display_scale(unit, values, factor, shown):
    from rbh.study.plots import display_scale

    assert display_scale(unit, values) == (factor, shown)
