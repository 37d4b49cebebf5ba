"""One meaning per option spelling, former spellings for one release, warning kinds and the plot() convention."""

from __future__ import annotations

import argparse
import ast
import functools
import inspect
import warnings
from pathlib import Path

import numpy as np
import pytest

import rbh
from rbh import cli
from rbh.errors import DataWarning, InputError, NumericalWarning, RbhWarning

SRC = Path(__file__).resolve().parents[1] / "src" / "rbh"


@functools.lru_cache(maxsize=None)
def _modules() -> tuple:
    """(path relative to the package, parsed module) of every module of rbh, parsed once for the scans below."""
    return tuple(
        (path.relative_to(SRC).as_posix(), ast.parse(path.read_text(encoding="utf-8")))
        for path in sorted(SRC.rglob("*.py"))
    )


def _subparsers():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen, out = set(), {}
    for name, p in sub.choices.items():
        if id(p) not in seen:  # an alias shares its command's parser
            seen.add(id(p))
            out[name] = p
    return parser, out


# ----------------------------------------------------------------- former spellings
FORMER = [
    # command line with the former spelling, with the new one, the destination
    (["equations", "paper", "--output", "eq.txt"], ["equations", "paper", "--out", "eq.txt"], "out"),
    (
        ["estimate-frf", "t.csv", "--force", "F", "--response", "a"],
        ["estimate-frf", "t.csv", "--force-channel", "F", "--response", "a"],
        "force_channel",
    ),
    (["modal-fit", "m.csv", "--orders", "2:30"], ["modal-fit", "m.csv", "--model-orders", "2:30"], "model_orders"),
    (
        ["transient", "paper", "--t-end", "1", "--mode", "frozen"],
        ["transient", "paper", "--t-end", "1", "--contact-mode", "frozen"],
        "contact_mode",
    ),
    (["hbm", "paper", "--mode", "frozen"], ["hbm", "paper", "--contact-mode", "frozen"], "contact_mode"),
    (
        ["sweep", "paper", "--vary", "support.thickness=2e-3,3e-3", "--mode", "paired"],
        ["sweep", "paper", "--vary", "support.thickness=2e-3,3e-3", "--combine", "paired"],
        "combine",
    ),
    (
        ["uncertainty", "paper_uncertainty", "--method", "lhs"],
        ["uncertainty", "paper_uncertainty", "--sampling", "lhs"],
        "sampling",
    ),
]


@pytest.mark.parametrize("old, new, dest", FORMER, ids=[f[0][0] for f in FORMER])
def test_a_former_spelling_does_what_the_new_one_does_and_says_so_once(old, new, dest, capsys):
    parser = cli.build_parser()
    a = parser.parse_args(new)
    assert capsys.readouterr().err == ""
    b = parser.parse_args(old)
    err = capsys.readouterr().err
    assert getattr(a, dest) == getattr(b, dest) and a.func is b.func
    flag = next(t for t in old if t not in new)
    assert err.count("\n") == 1 and err.startswith(f"rbh: warning: rbh {old[0]}: {flag} is deprecated")
    assert next(t for t in new if t not in old) in err  # says what to write instead


def test_former_spellings_are_not_in_the_help_and_keep_their_checks(capsys):
    _, commands = _subparsers()
    assert "--output" not in commands["equations"].format_help()
    assert "--orders" not in commands["modal-fit"].format_help().replace("--model-orders", "")
    with pytest.raises(SystemExit) as exc:  # the choices of the new spelling hold for the old one
        cli.build_parser().parse_args(["transient", "paper", "--t-end", "1", "--mode", "bogus"])
    assert exc.value.code == 2
    # an error about the option is reported under its new spelling
    assert cli.option_field("model_orders", commands["modal-fit"]) == "--model-orders"
    assert cli.option_field("out", commands["equations"]) == "--out"


def test_equations_output_still_writes_the_file_with_exit_0(tmp_path, capsys):
    # the former spelling stores what --out stores (checked above); here the whole run: file, exit code, one line
    old = tmp_path / "old.md"
    assert cli.main(["equations", "paper", "--markdown", "--output", str(old)]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "use --out" in captured.err
    assert "$$" in old.read_text() and "M" in old.read_text()


def test_speed_margin_is_a_fraction_or_a_percentage_and_a_bare_percent_is_deprecated(capsys):
    from rbh.commands.common import parse_margin

    assert parse_margin("0.15") == parse_margin("15 %") == pytest.approx(0.15)
    assert capsys.readouterr().err == ""
    assert parse_margin("15", bare_percent=True) == pytest.approx(0.15)  # rbh speed's former reading
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'15 %' or 0.15" in err
    for bad in ("1.5", "150 %", "-0.1", "fast", "2 mm"):
        with pytest.raises(InputError, match="--margin"):
            parse_margin(bad)
    # rbh speed: the former bare percentage and the explicit one give the same report (the margin as a fraction)
    import json

    reports = []
    for margin in ("15", "15 %", "0.15 %"):
        assert cli.main(["speed", "paper", "--speed", "1500 rpm", "--margin", margin, "--json"]) == 0
        out = capsys.readouterr()
        reports.append(json.loads(out.out))
        assert ("a bare number is read as a percentage" in out.err) == (margin == "15")
    assert reports[0] == reports[1] and reports[0]["required_margin"] == pytest.approx(0.15)
    assert reports[2]["required_margin"] == pytest.approx(0.0015)


def test_speed_margin_band_of_the_plot_is_the_margin_of_the_table():
    """The shaded band of a mode holds exactly the excitations that the table calls too close."""
    from rbh.analysis.speed import speed_check

    res = speed_check(rbh.load_machine("paper").system(), 25.0, orders=(1, 2), margin=0.2)
    ax = res.plot().axes[0]

    def band(p):  # (low, high) frequency of a horizontal span (a Rectangle, or a Polygon before matplotlib 3.9)
        if hasattr(p, "get_height"):
            return p.get_y(), p.get_y() + p.get_height()
        y = np.asarray(p.get_xy())[:, 1]
        return y.min(), y.max()

    bands = sorted(band(p) for p in ax.patches)
    assert len(bands) == len(res.modes)
    for m, (lo, hi) in zip(sorted(res.modes, key=lambda m: m.f_n_hz), bands, strict=True):
        # an excitation at a band edge is exactly at the margin: |f_n - f| = 0.2 f
        for edge in (lo, hi):
            assert abs(m.f_n_hz - edge) / edge == pytest.approx(0.2, rel=1e-12)
        inside = [p for p in res.pairs() if lo < p["f_excitation_hz"] < hi and p["f_n_hz"] == m.f_n_hz]
        assert all(p["too_close"] for p in inside)


# ----------------------------------------------------------------- one meaning per spelling
#: what the help text of an option shared by several commands says in every one of them
MEANINGS = {
    "--output": "DOF",
    "--input": "DOF",
    "--orders": "multiples of the speed",
    "--margin": "separation margin",
    "--kind": "kind",
    "--contact-mode": "contact mode",
    "--band": "FMIN:FMAX",
    "--fs": "sampling rate",
    "--h-check": "harmonics",
    "--harmonics": "harmonics",
    "--operating": "band",
    "--frequency": "frequency",
    "--speed": "speed",
    "--points": "",  # a number of points of the command's own grid
    "--seed": "seed",
    "--scheduler": "dask cluster",
    "--scheduler-file": "dask cluster",
    "--workers": "dask cluster",
    "--map": "DOF",
    "--vary": "varied key",
}

#: shared options defined once (commands/common.py) or checked on their own below
SAME_EVERYWHERE = {"--json", "--csv", "--plot", "--set", "--out", "--fmin", "--fmax", "--df", "--binary", "--force"}

#: spellings that still mean different things, in commands another change rewrites now (see docs/cli.md)
STILL_AMBIGUOUS: set[str] = set()


def test_a_shared_option_means_one_thing():
    _, commands = _subparsers()
    uses: dict[str, list] = {}
    for name, p in commands.items():
        for a in p._actions:
            if a.help == argparse.SUPPRESS:  # a former spelling (checked above)
                continue
            for o in a.option_strings:
                if o not in ("-h", "--help"):
                    uses.setdefault(o, []).append((name, a))
    wrong = []
    for option, where in uses.items():
        if len(where) < 2 or option in STILL_AMBIGUOUS:
            continue
        takes_value = {a.nargs != 0 for _, a in where}
        if len(takes_value) > 1:
            wrong.append(f"{option}: a flag in some commands, a value in others")
        if option not in MEANINGS and option not in SAME_EVERYWHERE:
            wrong.append(f"{option}: shared by {[n for n, _ in where]}, meaning not recorded in MEANINGS")
        word = MEANINGS.get(option, "")
        wrong += [f"{option} in {n}: help does not say {word!r}" for n, a in where if word not in (a.help or "")]
    # --out is a file or a directory per command, never a DOF or a flag; --force is a flag wherever it is given
    for n, a in uses["--out"]:
        if a.metavar not in ("DIR", "FILE", "FILE.html"):
            wrong.append(f"--out in {n}: metavar {a.metavar}")
    assert all(a.nargs == 0 for _, a in uses["--force"])
    assert not wrong, wrong


# ----------------------------------------------------------------- library text names parameters
def test_option_text_spells_backquoted_parameters_as_options():
    from rbh.commands.common import option_text

    _, commands = _subparsers()
    assert option_text("with `force`, or another `out`", commands["paper"]) == "with --force, or another --out"
    assert option_text("give `clip_run` 0", commands["estimate-frf"]) == "give --clip-run 0"
    assert option_text("give `start` k_pu=1", commands["fit"]) == "give --start k_pu=1"
    assert option_text("`mapping`", commands["fit"]) == "--map"
    assert option_text("a frequency `omega`", commands["equations"]) == "a frequency omega"  # no such option
    assert option_text("no quotes --here", None) == "no quotes --here"
    assert option_text("`params[k_pu]`", commands["fit"]) == "--params k_pu"
    assert option_text("`force`", commands["estimate-frf"]) == "force"  # its former spelling is not printed


def test_paper_output_errors_name_parameters_and_the_cli_prints_options(tmp_path, capsys, monkeypatch):
    from rbh.paper.output import check_out_dir

    out = tmp_path / "full"
    out.mkdir()
    (out / "mine.txt").write_text("not rbh's")
    with pytest.raises(InputError) as exc:
        check_out_dir(out, force=False)
    assert exc.value.field == "out" and "--" not in str(exc.value) and "`force`" in exc.value.expected
    monkeypatch.chdir(tmp_path)
    assert cli.main(["paper", "--out", "full", "--quiet"]) == 2  # refused before any work
    err = capsys.readouterr().err
    assert err.startswith("rbh: error: --out: ") and "--force replaces" in err and "`" not in err
    assert err.count("\n") == 1 and (out / "mine.txt").read_text() == "not rbh's"


def test_thermal_without_unbalance_points_to_the_amplitude(capsys):
    from rbh.analysis.thermal import self_heating

    machine = rbh.load_machine("paper")
    if machine.extras.get("unbalance") is not None:
        pytest.skip("the paper example has an [unbalance] section")
    with pytest.raises(InputError, match="`amplitude`"):
        self_heating(machine, 25.0)
    assert cli.main(["thermal", "paper", "--speed", "1500 rpm"]) == 2
    err = capsys.readouterr().err
    assert "or --amplitude for the vibration" in err and err.count("\n") == 1


# ----------------------------------------------------------------- warning kinds
#: modules another change owns now; their warnings still use the base class (listed in the report)
WARN_ELSEWHERE: tuple[str, ...] = ()


def _warn_categories():
    found = []
    for rel, tree in _modules():
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "warn"
                and getattr(node.func.value, "id", None) == "warnings"
            ):
                cat = (
                    node.args[1]
                    if len(node.args) > 1
                    else next((k.value for k in node.keywords if k.arg == "category"), None)
                )
                found.append((rel, node.lineno, None if cat is None else ast.unparse(cat)))
    return found


def test_every_warning_has_a_kind():
    kinds = {"ValidityWarning", "ModelWarning", "NumericalWarning", "DataWarning"}
    found = _warn_categories()
    assert len(found) > 20  # the scan sees the package's warnings
    bad = [
        f"{rel}:{line} {cat}"
        for rel, line, cat in found
        if cat not in kinds
        and not rel.startswith(WARN_ELSEWHERE)
        # a sweep re-issues the warnings it caught in its designs, each with its own kind
        and not (rel.startswith("study/") and cat in ("category", "w.category"))
    ]
    assert not bad, bad


def test_a_data_warning_filters_apart_from_a_numerical_one():
    from rbh.frfdata import clean_lines

    f = np.linspace(1.0, 10.0, 10)
    H = 1.0 / (1.0 + 1j * f)
    H[3] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumericalWarning)
        warnings.simplefilter("ignore", DataWarning)
        kept, _, _ = clean_lines(f, H, None, "m.csv")  # a dropped line is a matter of the data, not of numerics
    assert kept.size == 9
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        with pytest.raises(DataWarning, match="NaN"):
            clean_lines(f, H, None, "m.csv")
    assert issubclass(DataWarning, RbhWarning)


# ----------------------------------------------------------------- plot()
#: plot functions of modules another change owns now, not yet of the convention (listed in the report)
PLOT_ELSEWHERE = {"study/plots.py", "study/uncertainty.py"}


def _plot_defs():
    for rel, tree in _modules():
        if rel.startswith("commands/"):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and (node.name == "plot" or node.name.startswith("plot_")):
                if node.name == "plot_axes" and rel == "results.py":
                    continue
                yield rel, node


def test_every_plot_takes_path_and_ax_and_nothing_shows():
    bad, n = [], 0
    for rel, node in _plot_defs():
        n += 1
        args = node.args
        names = [a.arg for a in args.args + args.kwonlyargs]
        defaults = dict(
            zip([a.arg for a in args.args][::-1], args.defaults[::-1], strict=False)
        )  # the last parameters have the defaults
        defaults.update({a.arg: d for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True)})
        ok = all(
            k in names and isinstance(defaults.get(k), ast.Constant) and defaults[k].value is None
            for k in ("path", "ax")
        )
        if not ok and rel not in PLOT_ELSEWHERE:
            bad.append(f"{rel}:{node.lineno} {node.name}({', '.join(names)})")
    assert n >= 15 and not bad, bad
    for path in SRC.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "pyplot" not in text.replace("pyplot state", "") and ".show()" not in text, path


def test_plot_returns_its_figure_or_the_callers_axes_and_saves_only_when_asked(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from rbh.analysis.layer import layer_report

    monkeypatch.chdir(tmp_path)
    res = layer_report(rbh.load_machine("paper"))
    fig = res.plot()
    assert isinstance(fig, Figure) and list(tmp_path.iterdir()) == []  # nothing written without a path
    given = list(Figure().subplots(2, 1))
    assert list(res.plot(ax=given)) == given
    res.plot(tmp_path / "layer.png")
    assert (tmp_path / "layer.png").read_bytes()[:4] == b"\x89PNG"
    assert "ax" in inspect.signature(type(res).plot).parameters
