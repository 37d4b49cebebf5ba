"""UFF dataset 58 (ASCII and binary, lab quirks) and CSV FRF / time-record I/O."""

import numpy as np
import pytest

import rbh
from rbh.errors import InputError
from rbh.identify.measured import MeasuredFRF, apply_mapping, parse_mapping
from rbh.io.frf_csv import frf_unit, read_frf_csv, write_frf_csv
from rbh.io.uff import DEFAULT_NODES, read_uff, write_frf_uff, write_time_uff


def _frf(output="y_o", input="y_i", kind="receptance", n=200, seed=0):
    rng = np.random.default_rng(seed)
    f = np.arange(1, n + 1) * 0.5
    H = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    coh = rng.uniform(0.5, 1.0, n)
    return MeasuredFRF(
        f,
        H * 1e-8,
        kind,
        output,
        input,
        response_label=output,
        reference_label=input,
        coherence=coh,
        n_averages=12345,
        exp_tau_s=0.217147241,
        estimator="H1",
        info={"response_quantity": "acceleration"},
        bin_factor=1 + 2 * (4 / 9 + 1 / 36),
    )


@pytest.mark.parametrize("binary", [False, True])
def test_frf_uff_round_trip(tmp_path, binary):
    frfs = [_frf("y_o", "y_i", "receptance"), _frf("y_i", "y_i", "accelerance", seed=1)]
    path = write_frf_uff(tmp_path / "x.uff", frfs, binary=binary)
    got, chans = read_uff(path)
    assert not chans and len(got) == 2
    for a, b in zip(frfs, got, strict=True):
        b = apply_mapping(b, {}, DEFAULT_NODES)
        assert (b.output, b.input, b.kind) == (a.output, a.input, a.kind)
        assert (b.response_node, b.response_dir) == (2 if a.output == "y_o" else 1, 2)
        np.testing.assert_allclose(b.f_hz, a.f_hz, rtol=1e-5)  # the abscissa increment is E13.5
        np.testing.assert_allclose(b.H, a.H, rtol=1e-10 if binary else 1e-10)
        np.testing.assert_allclose(b.coherence, a.coherence, rtol=1e-10)
        assert b.n_averages == 12345 and b.exp_tau_s == 0.217147241 and b.estimator == "H1"
        assert b.bin_factor == pytest.approx(1 + 2 * (4 / 9 + 1 / 36), rel=1e-8)  # 9 digits in the note
        assert b.info["response_quantity"] == "acceleration"
    if binary:
        # the byte count in each 58b header is the true payload (pyuff writes half of it for complex data)
        raw = path.read_bytes()
        heads = [ln for ln in raw.split(b"\n") if ln.startswith(b"    58b")]
        assert len(heads) == 4
        assert int(heads[0].split()[4]) == 200 * 2 * 8  # complex double, even spacing
        assert int(heads[1].split()[4]) == 200 * 8  # coherence: real double


def test_binary_uff_write_and_read_close_every_file(tmp_path):
    """pyuff's binary 58 writer leaves a handle open per dataset; rbh closes it (no ResourceWarning,
    with CPython's refcounting or without) and the datasets still follow one another intact."""
    import gc
    import warnings

    from pyuff import pyuff as core
    from pyuff.datasets import dataset_58

    frfs = [_frf("y_o", "y_i"), _frf("y_i", "y_i", seed=1), _frf("x_o", "y_i", seed=2)]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ResourceWarning)
        path = write_frf_uff(tmp_path / "x.uff", frfs, binary=True)
        got, _ = read_uff(path)
        gc.collect()
    leaks = [str(w.message) for w in caught if issubclass(w.category, ResourceWarning)]
    assert not leaks, leaks
    assert [(g.response_node, g.response_dir) for g in got] == [(2, 2), (1, 2), (2, 1)]
    for a, b in zip(frfs, got, strict=True):
        np.testing.assert_array_equal(b.H, a.H)  # doubles written and read back bit for bit
    # pyuff is left as it was found
    assert core._write58 is dataset_58._write58 and "open" not in vars(dataset_58)


def _lab_58b(
    path, H, f0, df, *, crlf=True, big_endian=True, declared=None, extra_newline=True, num_label="m/s2", den_label="N"
):
    """A binary FRF as some lab systems write it: CR/LF, single precision, a line break before -1."""
    nl = "\r\n" if crlf else "\n"
    n = H.size
    vals = np.empty(2 * n, dtype=np.float32)
    vals[0::2], vals[1::2] = H.real, H.imag
    payload = vals.astype(">f4" if big_endian else "<f4").tobytes()
    declared = len(payload) if declared is None else declared
    head = [
        "    -1",
        "    58b%6i%6i%12i%12i%6i%6i%12i%12i" % (2 if big_endian else 1, 2, 11, declared, 0, 0, 0, 0),
        "Point2/Point1 FRF",
        "LAB SYSTEM",
        "01-Jan-26 12:00:00",
        "NONE",
        "NONE",
        "%5i%10i%5i%10i %10s%10i%4i %10s%10i%4i" % (4, 1, 1, 0, "NONE", 2, 2, "NONE", 1, 2),
        "%10i%10i%10i%13.5e%13.5e%13.5e" % (5, n, 1, f0, df, 0.0),
        "%10i%5i%5i%5i %-20s %-20s" % (18, 0, 0, 0, "Frequency", "Hz"),
        "%10i%5i%5i%5i %-20s %-20s" % (12, 0, 0, 0, "Acceleration", num_label),
        "%10i%5i%5i%5i %-20s %-20s" % (13, 0, 0, 0, "Force", den_label),
        "%10i%5i%5i%5i %-20s %-20s" % (0, 0, 0, 0, "NONE", "NONE"),
    ]
    data = (
        (nl.join(head) + nl).encode() + payload + ((nl.encode()) if extra_newline else b"") + ("    -1" + nl).encode()
    )
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    "crlf,big_endian,wrong_count", [(True, True, True), (False, False, False), (True, False, False)]
)
def test_lab_binary_58b_variants(tmp_path, crlf, big_endian, wrong_count):
    rng = np.random.default_rng(4)
    H = (rng.standard_normal(300) + 1j * rng.standard_normal(300)).astype(np.complex64)
    path = _lab_58b(
        tmp_path / "lab.unv",
        H,
        0.5,
        0.25,
        crlf=crlf,
        big_endian=big_endian,
        declared=H.size * 4 if wrong_count else None,
    )
    if wrong_count:
        with pytest.warns(rbh.errors.RbhWarning, match="declares"):
            got, _ = read_uff(path)
    else:
        got, _ = read_uff(path)
    assert len(got) == 1
    m = apply_mapping(got[0], {}, DEFAULT_NODES)
    assert (m.output, m.input, m.kind) == ("y_o", "y_i", "accelerance")
    np.testing.assert_allclose(m.H, H.astype(complex), rtol=1e-6)
    np.testing.assert_allclose(m.f_hz, 0.5 + 0.25 * np.arange(300))


def test_a_58b_byte_count_warning_points_at_the_call_of_read_uff(tmp_path):
    """The warning about a lab file's byte count names the user's line that read the file, not rbh's code."""
    H = np.ones(8, dtype=np.complex64)
    path = _lab_58b(tmp_path / "lab.unv", H, 0.5, 0.25, declared=H.size * 4)
    with pytest.warns(rbh.errors.DataWarning, match="declares") as caught:
        read_uff(path)
    assert [w.filename for w in caught if "declares" in str(w.message)] == [__file__]


def test_uff_unit_labels_and_sign_mapping(tmp_path):
    H = np.linspace(1, 2, 50) + 0.5j
    got, _ = read_uff(_lab_58b(tmp_path / "g.unv", H, 1.0, 1.0, num_label="g", den_label="kN"))
    np.testing.assert_allclose(got[0].H, H * 9.80665 / 1000.0, rtol=1e-6)
    # an explicit mapping with a negative direction flips the sign
    m = apply_mapping(got[0], parse_mapping(["2-Y=y_o", "1+Y=y_i"]))
    assert (m.output, m.input) == ("y_o", "y_i")
    np.testing.assert_allclose(m.H, -got[0].H)
    with pytest.raises(InputError, match="FROM=DOF"):
        parse_mapping(["2+Y"])
    with pytest.raises(InputError):
        read_uff(_lab_58b(tmp_path / "bad.unv", H, 1.0, 1.0, num_label="kg"))


def test_uff_truncated_binary_is_refused(tmp_path):
    H = np.ones(100) + 0j
    path = _lab_58b(tmp_path / "t.unv", H, 1.0, 1.0)
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) - 300])
    with pytest.raises(InputError, match="58b"):
        read_uff(path)


@pytest.mark.parametrize("binary", [False, True])
def test_time_uff_round_trip(tmp_path, binary):
    fs = 1024.0
    rng = np.random.default_rng(2)
    chans = {"force": rng.standard_normal(5000), "a_y_o": rng.standard_normal(5000)}
    path = write_time_uff(
        tmp_path / "t.uff",
        chans,
        fs,
        {"force": "force", "a_y_o": "acceleration"},
        {"force": "y_i", "a_y_o": "y_o"},
        binary=binary,
    )
    _, got = read_uff(path)
    by = {c.label: c for c in got}
    assert by["force"].quantity == "force" and by["a_y_o"].quantity == "acceleration"
    assert by["a_y_o"].fs == fs  # exact, although record 7 stores 9.76563e-04 s
    assert (by["a_y_o"].node, by["a_y_o"].direction) == (2, 2)
    for k in chans:
        np.testing.assert_allclose(by[k].data, chans[k], rtol=1e-10, atol=1e-12)


def test_frf_csv_round_trip_and_rbh_frf_output(tmp_path, cli):
    frfs = [_frf("y_o", "y_i"), _frf("y_i", "y_i", seed=3)]
    got = read_frf_csv(write_frf_csv(tmp_path / "m.csv", frfs))
    for a, b in zip(frfs, got, strict=True):
        assert (b.output, b.input, b.kind, b.n_averages, b.exp_tau_s) == (a.output, a.input, a.kind, 12345, 0.217147241)
        np.testing.assert_allclose(b.H, a.H, rtol=1e-14)
        np.testing.assert_allclose(b.coherence, a.coherence, rtol=1e-14)
        assert b.bin_factor == pytest.approx(a.bin_factor, rel=1e-8)
    # the CSV of `rbh frf` reads back as the model's FRF
    r = cli("frf", "paper", "--kind", "accelerance", "--fmin", "1", "--fmax", "200", "--df", "1", "--csv", "a.csv")
    assert r.returncode == 0, r.stderr
    [m] = read_frf_csv(tmp_path / "a.csv")
    assert (m.output, m.input, m.kind) == ("y_o", "y_i", "accelerance")
    machine = rbh.load_machine("paper")
    ref = rbh.frf(machine.system(), "y_i", "y_o", m.f_hz, "accelerance")["y_o", "y_i"]
    np.testing.assert_allclose(m.H, ref, rtol=1e-12)


def test_generic_csv_magnitude_phase(tmp_path):
    f = np.arange(1, 11.0)
    H = (1 + 1j * f) * 1e-3
    text = "frequency [Hz],mag [g/N],phase [deg]\n" + "".join(
        f"{a},{abs(h)},{np.degrees(np.angle(h))}\n" for a, h in zip(f, H, strict=True)
    )
    (tmp_path / "g.csv").write_text(text)
    [m] = read_frf_csv(tmp_path / "g.csv", output="y_o", input="y_i")
    assert m.kind == "accelerance" and (m.output, m.input) == ("y_o", "y_i")
    np.testing.assert_allclose(m.H, H * 9.80665, rtol=1e-12)
    (tmp_path / "n.csv").write_text("f_hz,re,im\n1,1,0\n2,1,0\n")
    with pytest.raises(InputError, match="`kind`"):  # the parameter (the CLI prints --kind)
        read_frf_csv(tmp_path / "n.csv")
    assert read_frf_csv(tmp_path / "n.csv", kind="mobility")[0].kind == "mobility"
    assert frf_unit("mm/(s N)", "u") == ("mobility", pytest.approx(1e-3))
    (tmp_path / "bad.csv").write_text("f_hz,re,im\n1,1,0\n2,x,0\n")
    with pytest.raises(InputError, match="line 3"):
        read_frf_csv(tmp_path / "bad.csv", kind="receptance")
