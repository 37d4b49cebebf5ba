"""rbh's warnings name the user's line, not rbh's internals (rbh.errors.user_stacklevel).

A warning raised several calls deep inside rbh (a reader calling the line
cleaner, a dataclass constructor calling its check, an estimator) must be
reported at the line of the caller's file that called into rbh: that is
where a user looks, and where a ``warnings.filterwarnings(module=...)``
written for their script applies.
"""

import inspect
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh.errors import DataWarning, NumericalWarning, user_stacklevel
from rbh.frfdata import COHERENCE_TOLERANCE, FRFData
from rbh.identify.estimate import estimate_frf
from rbh.io.frf_csv import read_frf_csv
from rbh.nonlinear.model import build_model
from rbh.nonlinear.response import frequency_response

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _here() -> int:
    """Line number of the caller's line (the call into rbh is written on the same line)."""
    return inspect.currentframe().f_back.f_lineno


def _only(record, category, text):
    hits = [w for w in record if issubclass(w.category, category) and text in str(w.message)]
    assert len(hits) == 1, [str(w.message) for w in record]
    return hits[0]


def test_reader_warning_names_the_callers_line(tmp_path):
    # read_frf_csv -> clean_lines -> warnings.warn: two rbh frames between the user and the warning
    (tmp_path / "m.csv").write_text("f_hz,re,im\n1,1,0\n2,nan,0\n3,1,0\n4,1,0\n")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        line, frfs = _here(), read_frf_csv(tmp_path / "m.csv", kind="receptance")
    assert frfs[0].f_hz.tolist() == [1.0, 3.0, 4.0]
    w = _only(record, DataWarning, "NaN, infinite or exactly zero dropped")
    assert (w.filename, w.lineno) == (__file__, line)


def test_constructor_warning_names_the_callers_line():
    # FRFData(...) -> dataclass __init__ -> __post_init__ -> warnings.warn
    f = np.arange(1.0, 6.0)
    coherence = np.full(f.size, 1.0 + COHERENCE_TOLERANCE / 2)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        line, frf = _here(), FRFData(f, np.ones(f.size, complex), coherence=coherence)
    np.testing.assert_array_equal(frf.coherence, 1.0)  # clipped, as the warning says
    w = _only(record, DataWarning, "clipped")
    assert (w.filename, w.lineno) == (__file__, line)


def test_estimator_warning_names_the_callers_line():
    rng = np.random.default_rng(1)
    x = rng.standard_normal(2048)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        # 2048 samples at df = 2 Hz (512-sample Hann records, half overlap): 7 averages, fewer than 10
        line, est = _here(), estimate_frf(x, {"a": np.convolve(x, [0.5, 0.3], "same")}, 1024.0, df=2.0)
    assert est.frfs[0].n_averages == 7
    w = _only(record, DataWarning, "only 7 averages")
    assert (w.filename, w.lineno) == (__file__, line)


def test_continuation_warnings_name_the_callers_line():
    # frequency_response -> continue_branch -> warnings.warn (two rbh modules deep), then frequency_response's
    # own warning.  A tangent may turn by 1e-9 degrees per step only, and no corner is accepted: the first
    # step fails at every size down to min_step, so the continuation stops at its start.
    model = build_model(rbh.load_machine(EXAMPLES / "hbm_forced_clearance.toml"))
    kw = {"h_check": 0, "progress": False, "max_angle_deg": 1e-9, "kinks": False, "step": 0.01, "min_step": 0.01}
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        line, r = _here(), frequency_response(model, 20.0, 200.0, 3, **kw)
    assert r.f_hz.tolist() == [20.0]
    stopped = _only(record, NumericalWarning, "continuation stopped at 20 Hz")
    short = _only(record, NumericalWarning, "did not reach 200 Hz")
    assert [(w.filename, w.lineno) for w in (stopped, short)] == [(__file__, line)] * 2


def _as_rbh_code(source: str, name: str) -> dict:
    """Functions compiled as if they were a file of the rbh package (frames user_stacklevel counts as rbh's)."""
    namespace = {"warnings": warnings, "user_stacklevel": user_stacklevel}
    exec(compile(source, os.path.join(os.path.dirname(rbh.__file__), name), "exec"), namespace)
    return namespace


def test_warning_inside_a_callback_through_foreign_code_names_the_call_into_rbh():
    # rbh -> a foreign library (here: this file's `foreign`, as scipy's optimisers are) -> rbh -> warn.
    # Python 3.12's skip_file_prefixes would stop at `foreign`; the user's line is the call into rbh.
    def foreign(callback):
        return callback()

    ns = _as_rbh_code(
        "def inner():\n"
        "    warnings.warn('deep', UserWarning, stacklevel=user_stacklevel())\n"
        "    return 1\n"
        "def outer(foreign):\n"
        "    return foreign(inner)\n",
        "_fake_module_for_a_test.py",
    )
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        line, value = _here(), ns["outer"](foreign)
    assert value == 1
    w = _only(record, UserWarning, "deep")
    assert (w.filename, w.lineno) == (__file__, line)


@pytest.mark.parametrize("depth", [1, 3])
def test_user_stacklevel_counts_the_rbh_frames(depth):
    # the returned level is the number of rbh frames above the warning's function, plus one
    body = "def f0():\n    return user_stacklevel()\n" + "".join(
        f"def f{k}():\n    return f{k - 1}()\n" for k in range(1, depth)
    )
    ns = _as_rbh_code(body, "_fake_levels_for_a_test.py")
    assert ns[f"f{depth - 1}"]() == depth + 1
