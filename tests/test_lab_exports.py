"""Real analyser exports (issue 13): the files as lab systems write them, and what rbh makes of them.

Fixtures are written here the way analysers write them: float32 / 6-decimal /
10-significant time columns, CRLF line ends, DC offsets, inverted sensors,
-Y directions, single-precision big-endian 58b, coherence round-off,
truncated files, NaN/zero lines, ordinate data type 0.
"""

import json
import re
import warnings

import numpy as np
import pytest

import rbh
from rbh.errors import InputError, RbhWarning
from rbh.frfdata import FRFData
from rbh.identify.estimate import estimate_frf
from rbh.io.frf_csv import printed_resolution, read_frf_csv, sampling_rate, write_frf_csv
from rbh.io.uff import read_uff, write_frf_uff, write_time_uff
from rbh.testrig import simulate_test

FS = 1024.0


@pytest.fixture(scope="module")
def paper():
    return rbh.load_machine("paper")


@pytest.fixture(scope="module")
def shaker(paper):
    """A 40 s random test at 1024 Hz: force at y_i, accelerometer at y_o."""
    return simulate_test(paper, measured=["y_o"], excitation="random", duration=40.0, seed=3)


def _cli(argv, capsys, monkeypatch):
    """Run the CLI in-process: (exit code, stdout, stderr); the warning hook it sets is undone afterwards."""
    from rbh import cli

    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)
    code = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def _one_line_error(code, err):
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("rbh: warning")]
    assert len(lines) == 1 and lines[0].startswith("rbh: error:"), err
    assert "Traceback" not in err


def _write_time_csv(path, t_cells, force, accel, crlf=True):
    rows = ["t [s],force [N],a_y_o [m/s^2]"]
    rows += [
        f"{tc},{float(np.float32(f)):.9g},{float(np.float32(a)):.9g}"
        for tc, f, a in zip(t_cells, force, accel, strict=True)
    ]
    path.write_bytes(("\r\n" if crlf else "\n").join(rows).encode() + b"\r\n")
    return path


# ---------------------------------------------------------------------------------------------
# 1. time columns uniform to their printed precision
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("style", ["float32", "6 decimals", "10 significant"])
def test_time_column_uniform_to_its_printed_precision(style, shaker, tmp_path, capsys, monkeypatch):
    n = shaker.t.size
    t = np.arange(n) / FS
    cells = {
        "float32": [f"{np.float32(v):.7g}" for v in t],  # float32 as printed: 7 digits, 40 s to 5e-6 s
        "6 decimals": [f"{v:.6f}" for v in t],
        "10 significant": [f"{v:.10g}" for v in t],
    }[style]
    # analysers' DC offsets on both channels (a random test detrends each segment)
    path = _write_time_csv(tmp_path / "rec.csv", cells, shaker.force + 3.0, shaker.accelerations["y_o"] + 0.2)
    # the float32 column is NOT uniform to 1e-6 of a step: the old check refused it
    tt = np.array([float(c) for c in cells])
    assert style != "float32" or np.max(np.abs(np.diff(tt) - 1 / FS)) > 1e-6 / FS
    code, out, err = _cli(
        [
            "estimate-frf",
            path,
            "--force-channel",
            "force",
            "--response",
            "a_y_o",
            "--df",
            "1",
            "--input-dof",
            "y_i",
            "--json",
        ],
        capsys,
        monkeypatch,
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["fs_hz"] == FS  # the rate inferred, reported, and the simplest one the column allows
    assert d["fs_from"] == "time column 't'" and d["time_resolution_s"] > 0
    # second method: the same estimate from the arrays and the known rate
    ref = estimate_frf(shaker.force + 3.0, {"a_y_o": shaker.accelerations["y_o"] + 0.2}, FS, df=1.0)
    assert d["frfs"][0]["peak_f_hz"] == pytest.approx(ref.to_dict()["frfs"][0]["peak_f_hz"])
    assert d["frfs"][0]["peak_abs"] == pytest.approx(ref.to_dict()["frfs"][0]["peak_abs"], rel=1e-5)


def test_non_uniform_time_column_is_refused_with_the_way_out(shaker, tmp_path, capsys, monkeypatch):
    t = np.arange(shaker.t.size) / FS
    t[500:] += 0.3 / FS  # a dropped-out stretch: a real gap, far beyond the printed precision
    path = _write_time_csv(tmp_path / "gap.csv", [f"{v:.6f}" for v in t], shaker.force, shaker.accelerations["y_o"])
    args = ["estimate-frf", path, "--force-channel", "force", "--response", "a_y_o", "--df", "1"]
    code, _, err = _cli(args, capsys, monkeypatch)
    _one_line_error(code, err)
    assert "--fs" in err and "--time-column none" in err and "row" in err
    code, out, err = _cli(args + ["--fs", "1024", "--time-column", "none", "--json"], capsys, monkeypatch)
    assert code == 0, err
    assert json.loads(out)["fs_hz"] == FS and json.loads(out)["fs_from"] == "--fs"


def test_sampling_rate_of_a_long_float32_column():
    """300 s at 1024 Hz as float32: the times are off a uniform grid by up to 3 % of a step, and accepted."""
    t32 = (np.arange(300 * 1024) / 1024.0).astype(np.float32)
    cells = [repr(float(v)) for v in t32[::97]]  # every 97th sample: still uniform (step 97/1024 s)
    fs, how = sampling_rate(np.array([float(c) for c in cells]), printed_resolution(cells), "t")
    assert fs == pytest.approx(1024.0 / 97, rel=1e-6)  # the simplest rate the printed times allow
    assert how["fs_least_squares_hz"] == pytest.approx(1024.0 / 97, rel=1e-8)
    assert printed_resolution(["0.001953", "1.5e-3", "12"]).tolist() == pytest.approx([5e-7, 5e-5, 0.5])


# ---------------------------------------------------------------------------------------------
# 2. coherence slightly above 1
# ---------------------------------------------------------------------------------------------


def _sdof(f, fn=200.0, zeta=0.01):
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    return 1.0 / (wn**2 - w**2 + 2j * zeta * wn * w)


def test_coherence_round_off_is_clipped_and_meaningless_values_refused_only_in_band(tmp_path):
    f = np.arange(50.0, 400.0, 0.25)
    H = _sdof(f)
    coh = np.full(f.size, 0.999)
    coh[::7] = 1.0002  # analyser round-off
    coh[f > 380] = 3.5  # junk far above 1, outside the band used
    rows = ["f_hz,re [m/N],im [m/N],coherence"] + [
        f"{a},{b.real:.10g},{b.imag:.10g},{c}" for a, b, c in zip(f, H, coh, strict=True)
    ]
    path = tmp_path / "coh.csv"
    path.write_bytes("\r\n".join(rows).encode())
    with pytest.warns(RbhWarning) as rec:
        [m] = read_frf_csv(path, output="y_o", input="y_i")
    text = " ".join(str(w.message) for w in rec)
    assert "clipped" in text and "0.01" in text and "meaningless" in text
    assert m.coherence[0] == 1.0 and np.max(m.coherence[f <= 380]) == 1.0
    assert m.band(100, 300).coherence.max() == 1.0  # usable in the band
    with pytest.raises(InputError, match="coherence"):
        m.band(100, 390)


# ---------------------------------------------------------------------------------------------
# 3., 5., 6.  UFF: -Y direction, truncated files, ordinate data type 0, single big-endian 58b
# ---------------------------------------------------------------------------------------------


def _uff_58(path, sets):
    import pyuff

    if path.exists():
        path.unlink()
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def _time_set(x, fs, node, direction, spec, label, unit):
    import pyuff

    return pyuff.prepare_58(
        func_type=1,
        rsp_node=node,
        rsp_dir=direction,
        ref_node=0,
        ref_dir=0,
        data=x,
        x=np.arange(x.size) / fs,
        id1=label,
        ordinate_spec_data_type=spec,
        abscissa_spec_data_type=17,
        ordinate_axis_units_lab=unit,
        abscissa_spacing=1,
        orddenom_spec_data_type=0,
        abscissa_axis_units_lab="s",
        orddenom_axis_units_lab="NONE",
    )


def test_uff_channel_at_minus_y_flips_the_sign(shaker, tmp_path):
    a = shaker.accelerations["y_o"]
    plus = _uff_58(
        tmp_path / "plus.uff",
        [_time_set(shaker.force, FS, 1, 2, 13, "force", "N"), _time_set(a, FS, 2, 2, 12, "acc", "m/s^2")],
    )
    # the same motion seen by an accelerometer pointing along -Y: it records -a
    minus = _uff_58(
        tmp_path / "minus.uff",
        [_time_set(shaker.force, FS, 1, 2, 13, "force", "N"), _time_set(-a, FS, 2, -2, 12, "acc", "m/s^2")],
    )
    _, cp = read_uff(plus)
    _, cm = read_uff(minus)
    assert cm[1].direction == 2 and cm[1].info["reversed"] == ["2-Y"]
    np.testing.assert_allclose(cm[1].data, cp[1].data, rtol=1e-12)
    # an FRF stored at -Y response: its sign flips on reading
    H = _sdof(np.arange(1.0, 300.0))
    frfs = [FRFData(np.arange(1.0, 300.0), H, "receptance", "y_o", "y_i")]
    p = write_frf_uff(tmp_path / "h.uff", frfs)
    text = p.read_text()
    # rewrite the response direction of record 6 (response node 2, direction 2) as -2 with the data negated
    [m] = read_uff(p)[0]
    np.testing.assert_allclose(m.H, H, rtol=1e-6)
    import pyuff

    ds = pyuff.UFF(str(p)).read_sets(1)
    ds["rsp_dir"] = -2
    ds["data"] = -ds["data"]
    [mm] = read_uff(_uff_58(tmp_path / "hm.uff", [ds]))[0]
    assert mm.response_dir == 2
    np.testing.assert_allclose(mm.H, m.H, rtol=1e-12)
    assert "58" in text


def _cut(path, fraction, out):
    data = path.read_bytes()
    out.write_bytes(data[: int(len(data) * fraction)])
    return out


@pytest.mark.parametrize("binary", [False, True])
def test_truncated_uff_is_refused_naming_the_record(binary, shaker, tmp_path):
    p = write_time_uff(
        tmp_path / "t.uff",
        {"force": shaker.force[:4096], "a_y_o": shaker.accelerations["y_o"][:4096]},
        FS,
        {"force": "force", "a_y_o": "acceleration"},
        {"force": "y_i", "a_y_o": "y_o"},
        binary=binary,
    )
    assert len(read_uff(p)[1]) == 2
    with pytest.raises(InputError, match=r"dataset 3.*(truncated)|truncated.*dataset 3|dataset 3") as exc:
        read_uff(_cut(p, 0.8, tmp_path / "cut.uff"))
    assert "truncated" in str(exc.value)


def test_uff_frf_with_ordinate_type_0_needs_and_takes_a_kind(tmp_path):
    import pyuff

    f = np.arange(10.0, 400.0, 0.5)
    H = _sdof(f)
    # pyuff's defaults: no ordinate data type (0), no unit labels
    ds = pyuff.prepare_58(
        func_type=4,
        rsp_node=2,
        rsp_dir=2,
        ref_node=1,
        ref_dir=2,
        data=H,
        x=f,
        id1="H",
        abscissa_spacing=1,
        abscissa_spec_data_type=18,
        orddenom_spec_data_type=0,
    )
    p = _uff_58(tmp_path / "t0.uff", [ds])
    with pytest.raises(InputError, match="give `kind`"):  # the parameter (the CLI prints --kind)
        read_uff(p)
    [m] = read_uff(p, kind="mobility")[0]
    assert m.kind == "mobility"
    np.testing.assert_allclose(m.H, H)
    ds["ordinate_axis_units_lab"], ds["orddenom_axis_units_lab"] = "m", "N"  # labels that tell
    [m] = read_uff(_uff_58(tmp_path / "t0l.uff", [ds]))[0]
    assert m.kind == "receptance"
    # the library names its parameter (the CLI prints it as --kind, cli.option_field)
    with pytest.raises(InputError, match=r"^kind: got 'accelerance'.*\(receptance\)"):
        read_uff(tmp_path / "t0l.uff", kind="accelerance")


def _big_endian_single_58b(path, ascii_path):
    """Rewrite an ASCII 58 (real time record) as an analyser's 58b: big-endian float32, CRLF header."""
    text = ascii_path.read_text()
    blocks = re.split(r"^\s*-1\s*$\n?", text, flags=re.M)
    out = b""
    for block in blocks:
        lines = block.splitlines()
        if not lines or lines[0].strip() != "58":
            if lines:
                out += b"    -1\r\n" + "\r\n".join(lines).encode() + b"\r\n    -1\r\n"
            continue
        head = lines[1:12]
        rec7 = head[6].split()
        assert rec7[0] in ("4", "2")  # real
        n = int(rec7[1])
        values = np.array([float(v) for ln in lines[12:] for v in ln.split()])
        assert values.size == n
        head[6] = re.sub(r"^\s*\d+", lambda m: " " * (len(m.group(0)) - 1) + "2", head[6])  # real single
        payload = values.astype(">f4").tobytes()
        out += (
            b"    -1\r\n"
            + f"{58:6d}b{2:6d}{2:6d}{11:12d}{len(payload):12d}{0:6d}{0:6d}{0:12d}{0:12d}".encode()
            + b"\r\n"
            + "\r\n".join(head).encode()
            + b"\r\n"
            + payload
            + b"\r\n    -1\r\n"
        )
    path.write_bytes(out)
    return path


def test_single_precision_big_endian_58b_with_labelled_units(shaker, tmp_path, capsys, monkeypatch):
    g = 9.80665
    a_g = shaker.accelerations["y_o"] / g  # the analyser stores g
    f_kn = shaker.force / 1000.0  # and kN
    asc = _uff_58(
        tmp_path / "a.uff", [_time_set(f_kn, FS, 1, 2, 13, "force", "kN"), _time_set(a_g, FS, 2, 2, 12, "acc", "g")]
    )
    p = _big_endian_single_58b(tmp_path / "b.uff", asc)
    _, ch = read_uff(p)
    np.testing.assert_allclose(ch[0].data, shaker.force, rtol=1e-6, atol=1e-6 * np.abs(shaker.force).max())
    np.testing.assert_allclose(
        ch[1].data, shaker.accelerations["y_o"], rtol=1e-6, atol=1e-6 * np.abs(shaker.accelerations["y_o"]).max()
    )
    base = ["estimate-frf", p, "--df", "1", "--json"]
    code, out, err = _cli(base, capsys, monkeypatch)
    assert code == 0, err
    peak = json.loads(out)["frfs"][0]["peak_abs"]
    # 4. the same units given again do not stack on the labelled ones
    code, out, err = _cli(base + ["--response-unit", "g", "--force-unit", "kN"], capsys, monkeypatch)
    assert code == 0, err
    assert json.loads(out)["frfs"][0]["peak_abs"] == pytest.approx(peak, rel=1e-9)
    # a different unit overrides the label, and says so
    code, out, err = _cli(base + ["--response-unit", "m/s^2"], capsys, monkeypatch)
    assert code == 0, err
    assert "overrides the unit the file gives acc (g)" in err
    assert json.loads(out)["frfs"][0]["peak_abs"] == pytest.approx(peak / g, rel=1e-9)


# ---------------------------------------------------------------------------------------------
# 7., 8. polarity, NaN / zero lines
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def exact_frfs(paper):
    from rbh.analysis.frf import frf

    f = np.arange(20.0, 400.0, 1.0)
    return frf(paper.system(), "y_i", ["y_o", "y_i"], f, "receptance").pairs()


def test_reversed_sensor_map_and_a_model_that_does_not_fit(paper, exact_frfs, tmp_path):
    from rbh.identify.fit import fit_frfs
    from rbh.identify.measured import apply_mapping, parse_mapping

    flipped = [
        FRFData(m.f_hz, -m.H, "receptance", response_label=m.output, reference_label="force") for m in exact_frfs
    ]
    with pytest.warns(RbhWarning, match="does not fit.*polarity"):
        res = fit_frfs(
            paper,
            [apply_mapping(flipped[0], parse_mapping(["y_o=y_o", "force=y_i"]))],
            ["k_pu", "eta"],
            show_progress=False,
            measured_modes=False,
        )
    assert any("polarity" in n for n in res.notes) and "polarity" in res.fit_report()
    for items in (["y_o=-y_o", "force=y_i"], ["y_o=y_o", "force=y_i", "-y_o"]):
        fixed = apply_mapping(flipped[0], parse_mapping(items))
        np.testing.assert_allclose(fixed.H, exact_frfs[0].H)
        with warnings.catch_warnings():
            warnings.simplefilter("error", RbhWarning)
            res = fit_frfs(paper, [fixed], ["k_pu", "eta"], show_progress=False, measured_modes=False)
        assert res.goodness["per_frf"]["y_o/y_i"]["nrmse"] < 1e-6 and not res.notes


def test_nan_and_zero_lines_are_dropped_with_a_message(paper, exact_frfs, tmp_path, capsys, monkeypatch):
    m = exact_frfs[0]
    path = write_frf_csv(tmp_path / "z.csv", [m])
    lines = path.read_text().splitlines()
    k = next(j for j, ln in enumerate(lines) if ln.startswith("f_hz"))
    cells = lines[k + 11].split(",")
    lines[k + 11] = ",".join([cells[0]] + ["0"] * 3 + cells[4:])  # pyuff writes NaN as 0
    cells = lines[k + 40].split(",")
    lines[k + 40] = ",".join([cells[0]] + ["nan"] * 3 + cells[4:])
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(RbhWarning, match="2 lines NaN, infinite or exactly zero dropped"):
        [got] = read_frf_csv(path)
    assert got.f_hz.size == m.f_hz.size - 2
    code, out, err = _cli(["fit", "paper", path, "--params", "k_pu", "--no-modal-check", "--json"], capsys, monkeypatch)
    assert code == 0 and "Traceback" not in err and "dropped" in err
    assert json.loads(out)["params"]["k_pu"]["relative_stderr"] < 1e-6


# ---------------------------------------------------------------------------------------------
# 9. impact tests
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def hammer(paper):
    return simulate_test(
        paper, measured=["y_o"], excitation="impact", fs=2048, duration=24, spacing_s=2.0, noise=0.0, seed=1
    )


def test_impact_force_offset_is_removed(hammer):
    acc = {"a_y_o": hammer.accelerations["y_o"]}
    clean = estimate_frf(hammer.force, acc, hammer.fs, window="impact", df=0.5)
    offset = 0.2 * hammer.force.max()  # ICP hammers: 20 % of the peak is seen
    with pytest.warns(RbhWarning, match="offset"):
        got = estimate_frf(hammer.force + offset, acc, hammer.fs, window="impact", df=0.5)
    assert got.settings["n_averages"] == clean.settings["n_averages"]
    # the 4-sample pulse has no force at 768 Hz (its first spectral zero): compare where it excites
    keep = clean.frfs[0].f_hz < 600
    np.testing.assert_allclose(got.frfs[0].H[keep], clean.frfs[0].H[keep], rtol=1e-9)


def test_impact_refusals_say_what_is_wrong(hammer):
    acc = {"a_y_o": hammer.accelerations["y_o"]}
    f = hammer.force.copy()
    drift = f + np.linspace(0, 0.3 * f.max(), f.size)  # a baseline that wanders off
    with pytest.raises(InputError, match="offset"):
        estimate_frf(drift, acc, hammer.fs, window="impact", df=0.5)
    double = f.copy()
    k = int(np.argmax(f[:4096]))
    double[k + 300 : k + 310] += 0.5 * f.max()
    with pytest.raises(InputError, match="double impact"):
        estimate_frf(double, acc, hammer.fs, window="impact", df=0.5)
    with pytest.raises(InputError, match="too short"):
        estimate_frf(f[:4200], {"a_y_o": acc["a_y_o"][:4200]}, hammer.fs, window="impact", df=0.5)


def test_simulate_test_impact_works_with_its_defaults(tmp_path, capsys, monkeypatch):
    code, out, err = _cli(
        ["simulate-test", "paper", "--excitation", "impact", "--out", tmp_path / "imp", "--duration", "12 s"],
        capsys,
        monkeypatch,
    )
    assert code == 0, err
    truth = json.loads((tmp_path / "imp" / "truth.json").read_text())
    assert truth["test"]["pulse_s"] == pytest.approx(4 / 1024)
    code, out, err = _cli(
        [
            "estimate-frf",
            tmp_path / "imp" / "time.csv",
            "--force-channel",
            "force",
            "--response",
            "a_y_o",
            "--window",
            "impact",
            "--df",
            "0.5",
            "--json",
        ],
        capsys,
        monkeypatch,
    )
    assert code == 0, err
