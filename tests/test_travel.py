"""Results that travel: every result type, system and machine pickles and round-trips through to_json/from_json.

The result classes are found by walking the package (every subclass of
rbh.results.Result); each needs a factory here.  A new result type without
one fails ``test_every_result_type_has_a_factory``: add a small instance
below.
"""

from __future__ import annotations

import importlib
import inspect
import json
import pickle
import pkgutil
import warnings

import numpy as np
import pytest

import rbh
from rbh.results import Result
from rbh.state import dumps, loads


def _result_classes() -> dict[str, type]:
    found = {}
    for info in pkgutil.walk_packages(rbh.__path__, "rbh."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, Result) and cls is not Result and cls.__module__ == info.name:
                found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return found


RESULT_CLASSES = _result_classes()


# ----- one small instance of each result type -------------------------------------------------------------
def _paper():
    return rbh.load_machine("paper")


def _measured_frfs(duration=60.0):
    from rbh.identify.estimate import estimate_frf
    from rbh.testrig import simulate_test

    test = simulate_test(_paper(), measured=["y_o", "y_i"], excitation="random", duration=duration, seed=3)
    return estimate_frf(
        test.force,
        {f"a_{d}": a for d, a in test.accelerations.items()},
        test.fs,
        df=0.5,
        outputs={"a_y_o": "y_o", "a_y_i": "y_i"},
        input_dof="y_i",
    )


def _nonlinear_model():
    from rbh.nonlinear.model import build_model

    return build_model(
        rbh.load_machine(
            "paper",
            {
                "nonlinear.Z": 8,
                "nonlinear.K_n": "from-k_b",
                "nonlinear.clearance": "0 um",
                "forcing": [{"dof": "y_i", "amplitude": "1 N"}],
            },
        )
    )


def _frf():
    from rbh.analysis.frf import frf

    return frf(_paper().system(), "y_i", ["y_i", "y_o"], np.linspace(0, 200, 201))


def _response():
    from rbh.analysis.frf import harmonic_response

    return harmonic_response(_paper().system(), {"y_i": 100.0 + 0j}, np.linspace(1, 200, 50))


def _modal():
    from rbh.analysis.modal import modal

    return modal(_paper().system())


def _static():
    from rbh.analysis.static import static

    return static(rbh.load_machine("bearing_6312").system())


def _layer():
    from rbh.analysis.layer import layer_report

    return layer_report(rbh.load_machine("compression_pad"))


def _speed():
    from rbh.analysis.speed import speed_check

    m = rbh.load_machine("bearing_6312")
    return speed_check(m.system(), 25.0, bearing=m.bearing)


def _bearing():
    m = rbh.load_machine("bearing_6312")
    return m.bearing.analyse(m.bearing.bearing_load(m))


def _estimate():
    return _measured_frfs()


def _modal_fit():
    from rbh.identify.modal_fit import modal_fit

    return modal_fit(_measured_frfs(120.0).frfs, (5, 400))


def _fit():
    from rbh.identify.fit import fit_frfs

    start = rbh.load_machine("paper", {"support.thickness": "3.3 mm"})
    return fit_frfs(start, _measured_frfs().frfs, ["k_pu"], band=(5, 400), show_progress=False)


def _thermal():
    from rbh.analysis.thermal import self_heating

    return self_heating(rbh.load_machine("paper_running"), 50.0)


def _unbalance():
    from rbh.analysis.unbalance import unbalance_response

    m = rbh.load_machine("paper_running")
    # with one orbit: the plot's third panel is exercised too
    return unbalance_response(
        m.system(), m.extras["unbalance"], np.linspace(1, 100, 60), operating=(45.0, 50.0), orbit_speeds=(50.0,)
    )


def _design():
    from rbh.design import parse_constraint, parse_vary, run_design

    raw = {
        "masses": {"m_i": 140.0, "m_o": 115.0},
        "bearing": {"model": "linear", "k": 1.0833e8, "c": 0.0},
        "support": {
            "type": "shear-pad",
            "E": 60e6,
            "nu": 0.49,
            "eta": 0.05,
            "damping": "hysteretic",
            "thickness": 2e-3,
            "area": 5.408e-3,
        },
        "load": {"Q": 9000.0},
        "unbalance": {"eccentricity": "10 um"},
    }
    return run_design(
        rbh.machine_from_dict(raw),
        (3000 / 60, 3200 / 60),
        [parse_vary("support.thickness=3 mm:10 mm")],
        [parse_constraint("margin>=0.2")],
        ["static_deflection"],
        grid=7,
        refine=2,
        progress=False,
    )


def _hbm():
    from rbh.nonlinear.response import frequency_response

    return frequency_response(_nonlinear_model(), 40, 60, 3, h_check=0, progress=False)


def _nonlinear_modes():
    from rbh.nonlinear.modes import nonlinear_modes

    return nonlinear_modes(_nonlinear_model(), 1, np.geomspace(1e-7, 1e-6, 3), 3, h_check=0, progress=False)


def _parameter():
    from rbh.nonlinear.parameter import parameter_response

    machine = rbh.load_machine(
        "paper",
        {
            "nonlinear.Z": 8,
            "nonlinear.K_n": "from-k_b",
            "nonlinear.clearance": "0 um",
            "forcing": [{"dof": "y_i", "amplitude": "1 N"}],
        },
    )
    return parameter_response(
        machine, "forcing.0.amplitude", 1.0, 2.0, "N", 50.0, 3, max_points=6, shooting=False, h_check=0, progress=False
    )


def _transient():
    from rbh.nonlinear.transient import simulate

    return simulate(_nonlinear_model(), 0.05, 0.0, forcing_frequency_hz=50.0)


FACTORIES = {
    "rbh.analysis.frf.FRFResult": _frf,
    "rbh.analysis.frf.ResponseResult": _response,
    "rbh.analysis.modal_result.ModalResult": _modal,
    "rbh.analysis.thermal.ThermalResult": _thermal,
    "rbh.analysis.unbalance.UnbalanceResult": _unbalance,
    "rbh.design.study.DesignResult": _design,
    "rbh.analysis.static.StaticResult": _static,
    "rbh.analysis.layer.LayerResult": _layer,
    "rbh.analysis.speed.SpeedResult": _speed,
    "rbh.bearing.distribution.BearingResult": _bearing,
    "rbh.identify.estimate.FRFEstimateResult": _estimate,
    "rbh.identify.modal_fit.ModalFitResult": _modal_fit,
    "rbh.identify.fit.FitResult": _fit,
    "rbh.nonlinear.response.HBMResult": _hbm,
    "rbh.nonlinear.modes.NonlinearModesResult": _nonlinear_modes,
    "rbh.nonlinear.parameter.ParameterResult": _parameter,
    "rbh.nonlinear.transient.TransientResult": _transient,
}


def test_every_result_type_has_a_factory():
    missing = sorted(set(RESULT_CLASSES) - set(FACTORIES))
    assert not missing, f"add a factory to tests/test_travel.py for: {', '.join(missing)}"
    assert len(RESULT_CLASSES) >= 15


def test_result_names_end_in_result():
    odd = [name for name in RESULT_CLASSES if not name.endswith("Result")]
    assert not odd, odd


def _state_of(obj) -> dict:
    """What an object pickles (its ``__getstate__``; derived caches it leaves out are not compared)."""
    state = obj.__getstate__()
    return state if isinstance(state, dict) else vars(obj)


def _same(a, b, path="") -> None:
    """Deep equality of two object graphs (arrays exactly, floats exactly: the round trip is lossless)."""
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, path
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), path
        return
    if isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b), path
        return
    if isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), path
        for j, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{path}[{j}]")
        return
    if isinstance(a, dict):
        assert type(a) is type(b) and list(a) == list(b), path
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
        return
    if callable(a) and not hasattr(a, "__dict__"):
        assert type(a) is type(b), path
        return
    if hasattr(a, "__dict__") and not isinstance(a, type):
        assert type(a) is type(b), path
        _same(
            {k: v for k, v in _state_of(a).items() if k not in ("_constant_mck", "cache")},
            {k: v for k, v in _state_of(b).items() if k not in ("_constant_mck", "cache")},
            path,
        )
        return
    assert a == b, f"{path}: {a!r} != {b!r}"


@pytest.fixture(scope="module", params=sorted(FACTORIES))
def made(request):
    if request.param not in RESULT_CLASSES:
        pytest.fail(f"{request.param} is not a result class of the package any more")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # validity notes of the example models are not the subject here
        return FACTORIES[request.param]()


def test_result_pickles(made):
    back = pickle.loads(pickle.dumps(made))
    _same(vars(made), vars(back))
    assert back.to_json() == made.to_json()


def test_result_round_trips_through_json(made, tmp_path):
    text = made.to_json(tmp_path / "state.json", state=True)
    back = type(made).from_json(tmp_path / "state.json")
    assert type(back) is type(made)
    _same(vars(made), vars(back))
    assert back.to_json() == made.to_json()  # the report of the copy is the report of the original
    assert Result.from_json(text).to_json() == made.to_json()


def test_system_and_machine_travel():
    for name in ("paper", "bearing_6312", "compression_pad", "paper_extended"):
        m = rbh.load_machine(name)
        s = m.system()
        for obj in (m, s):
            for back in (pickle.loads(pickle.dumps(obj)), type(obj).from_json(obj.to_json())):
                assert type(back) is type(obj)
        s2 = type(s).from_json(s.to_json())
        w = 2 * np.pi * np.linspace(0, 300, 7)
        assert np.array_equal(s2.K(w), s.K(w)) and np.array_equal(s2.C(w), s.C(w)) and np.array_equal(s2.M, s.M)
        m2 = type(m).from_json(m.to_json())
        assert np.array_equal(m2.system().K(w), s.K(w))


def test_state_documents_name_only_rbh_types():
    doc = json.loads(dumps(_paper()))
    doc["state"]["reduce"] = {"__global__": "os:system"}
    with pytest.raises(ValueError, match="rbh's own types"):
        loads(json.dumps(doc))
    doc = json.loads(dumps(_paper()))
    doc["state"]["reduce"] = {"__global__": "rbh.results:atomic_write"}  # an rbh function, not a class
    with pytest.raises(ValueError, match="only construct"):
        loads(json.dumps(doc))
    with pytest.raises(ValueError, match="not an rbh state document"):
        Result.from_json(_frf().to_json())  # the report view is not read back


def test_result_plots_into_given_axes(made, tmp_path):
    from matplotlib.figure import Figure

    from rbh.errors import InputError

    if not hasattr(made, "plot"):
        pytest.skip(f"{type(made).__name__} has no plot")
    own = made.plot(tmp_path / "own.png")
    assert isinstance(own, Figure) and (tmp_path / "own.png").stat().st_size > 0
    # panels: axes at distinct places (a twin axes shares its panel's place)
    n = len({tuple(np.round(a.get_position().bounds, 6)) for a in own.axes})
    fig = Figure()
    given = list(fig.subplots(n, 1, squeeze=False)[:, 0])
    back = made.plot(tmp_path / "given.png", ax=given if n > 1 else given[0])
    flat = list(np.asarray(back, dtype=object).ravel())
    assert flat == given  # the caller's axes, in order
    drawn = sum(len(a.lines) + len(a.patches) + len(a.texts) + len(a.collections) for a in given)
    assert drawn > 0 and fig.axes[:n] == given  # drawn into them (a twin axes of a panel may be added)
    with pytest.raises(InputError, match="matplotlib axes"):
        made.plot(ax=given + [object()])


def _unitless_numbers(doc) -> list[str]:
    """Paths of numbers in a report whose unit is named neither by a key suffix on the way nor by the units map."""
    from rbh.results import unit_of_key

    units = doc.get("units", {})
    bad = []

    def walk(x, path, covered):
        if isinstance(x, dict):
            # an object's own "unit" string names the unit of its plain numbers (a fit parameter, an FRF peak)
            own = isinstance(x.get("unit"), str)
            for k, v in x.items():
                if path == "" and k == "units":
                    continue
                plain = isinstance(v, (int, float)) or (
                    isinstance(v, list) and all(isinstance(e, (int, float)) for e in v)
                )
                walk(v, f"{path}.{k}", covered or unit_of_key(k) is not None or k in units or (own and plain))
        elif isinstance(x, list):
            for v in x:
                walk(v, f"{path}[]", covered)
        elif isinstance(x, (int, float)) and not isinstance(x, bool) and not covered:
            bad.append(path)

    walk(doc, "", False)
    return sorted(set(bad))


def test_every_number_of_a_report_has_its_unit(made):
    doc = json.loads(made.to_json())
    assert isinstance(doc.get("units"), dict)
    bad = _unitless_numbers(doc)
    assert not bad, f"{type(made).__name__}: numbers without a unit: {bad[:20]}"
