"""Input messages a newcomer met: typos of required keys, bare numbers in options, derived values, CSV FRFs.

Each case drives the CLI as a user types it (in this process, rbh.cli.main) and checks the one line
it prints on stderr and its exit code.
"""

from __future__ import annotations

import tomllib
from importlib import resources

import pytest

import rbh
from conftest import EXAMPLES
from rbh.errors import MISSING, InputError

BEARING = EXAMPLES / "bearing_6312.toml"


def _error(r) -> str:
    """The one error line of a refused run (exit 2, nothing after it, no traceback)."""
    lines = r.stderr.strip().splitlines()
    errors = [ln for ln in lines if ln.startswith("rbh: error:")]
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(errors) == 1 and lines[-1] == errors[0], r.stderr[-2000:]
    assert "Traceback" not in r.stderr and "got None" not in r.stderr
    assert len(errors[0]) < 600, "an error is one readable line"
    return errors[0]


def _fan(tmp_path, edit=lambda text: text, name="fan.toml"):
    """A copy of examples/bearing_6312.toml, edited."""
    path = tmp_path / name
    path.write_text(edit(BEARING.read_text(encoding="utf-8")), encoding="utf-8")
    return path


# ----- 1. a typo in a required key is reported as the typo -----------------------------------------------
def test_a_misspelt_required_key_is_named_with_the_closest_accepted_one(cli, tmp_path):
    path = _fan(tmp_path, lambda t: t.replace("\nthickness =", "\nthicknes ="), "typo.toml")
    err = _error(cli("modal", path))
    assert err.startswith("rbh: error: support.thicknes: "), err
    assert "unknown key" in err and "did you mean 'thickness'?" in err and "support.thickness is required" in err


def test_a_misspelt_section_is_named_before_the_absence_it_causes(cli, tmp_path):
    path = _fan(tmp_path, lambda t: t.replace("[support]", "[suport]"), "typo.toml")
    err = _error(cli("modal", path))
    assert err.startswith("rbh: error: suport: got a table of 8 keys, "), err
    assert "did you mean 'support'?" in err


def test_an_unknown_key_that_is_no_near_miss_is_still_reported_first(cli, tmp_path):
    path = _fan(tmp_path, lambda t: t.replace("\nthickness =", "\nt ="), "typo.toml")
    err = _error(cli("modal", path))
    assert err.startswith("rbh: error: support.t: ") and "support.thickness is required and missing" in err, err


def test_a_missing_required_key_says_missing(cli, tmp_path):
    path = _fan(tmp_path, lambda t: t.replace('\nthickness = "2 mm"', "\n"), "gap.toml")
    err = _error(cli("modal", path))
    assert err == 'rbh: error: support.thickness: missing, expected a length such as "2 mm" (the field is required)'
    path = _fan(tmp_path, lambda t: t.replace('m_o = "115 kg"', ""), "gap.toml")
    assert _error(cli("modal", path)).startswith("rbh: error: masses.m_o: missing, expected a mass such as ")


def test_an_empty_configuration_names_the_sections_it_needs(cli, tmp_path):
    (tmp_path / "empty.toml").write_text("", encoding="utf-8")
    err = _error(cli("modal", tmp_path / "empty.toml"))
    assert err.startswith("rbh: error: config: got '") and "[masses], [bearing] and [support]" in err, err
    with pytest.raises(InputError) as exc:
        rbh.machine_from_dict({})
    assert exc.value.field == "config" and exc.value.value is MISSING


def test_an_optional_misspelling_gets_the_closest_name(cli):
    err = _error(cli("modal", "paper", "--set", "support.temprature=20 degC"))
    assert "support.temprature" in err and "did you mean 'temperature'?" in err and "accepted keys:" in err


def test_missing_required_sections_say_missing():
    paper = tomllib.loads(resources.files("rbh.data").joinpath("examples", "paper.toml").read_text("utf-8"))
    with pytest.raises(InputError) as exc:
        rbh.machine_from_dict({k: v for k, v in paper.items() if k != "support"})
    assert str(exc.value) == "support: missing, expected a table [support] (the section is required)"


def test_a_key_read_only_when_present_is_not_called_unknown():
    """``inner_diameter`` of a bushing is read only when it is there (``if "inner_diameter" in fields``), after
    the material: with the material missing it is still unread, and must not be mistaken for a typo."""
    raw = tomllib.loads((EXAMPLES / "bushing.toml").read_text(encoding="utf-8"))
    support = {k: v for k, v in raw["support"].items() if k not in ("inner_radius", "material")}
    support["inner_diameter"] = "140 mm"
    with pytest.raises(InputError) as exc:
        rbh.machine_from_dict({**raw, "support": support})
    assert exc.value.field == "support.material" and exc.value.value is MISSING, str(exc.value)


def _examples():
    from rbh.config import BUILTIN_EXAMPLES

    folder = resources.files("rbh.data").joinpath("examples")
    return {n: tomllib.loads(folder.joinpath(f).read_text("utf-8")) for n, f in sorted(BUILTIN_EXAMPLES.items())}


def test_removing_any_required_key_never_makes_a_valid_key_look_unknown():
    """The keys left in a table when a required one is absent are judged by the schema of every type and
    model (read off the validating code): in every built-in example, removing each key in turn is reported as
    that key missing (or as what the reader asks instead), never as one of the valid keys being unknown."""
    import warnings

    missing = 0
    for name, raw in _examples().items():
        for section, table in raw.items():
            if not isinstance(table, dict):
                continue
            for key in table:
                if isinstance(table[key], dict):
                    continue
                broken = {**raw, section: {k: v for k, v in table.items() if k != key}}
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        rbh.machine_from_dict(broken)
                except InputError as exc:
                    assert "no such key" not in str(exc), (name, section, key, str(exc))
                    missing += exc.value is MISSING
                except Exception:  # a model that is valid key by key but not as a whole: not this test's subject
                    pass
    assert missing >= 20, missing  # the check above is not vacuous: many removals are reported as missing


# ----- 2. bare numbers in speed options: noted, and implausible speeds warned ----------------------------
def _notes(r) -> list[str]:
    return [ln for ln in r.stderr.splitlines() if ln.startswith("rbh: note:")]


def _warnings(r) -> list[str]:
    return [ln for ln in r.stderr.splitlines() if ln.startswith("rbh: warning:")]


def _pitch_diameter_mm(designation: str) -> float:
    """The 6312's pitch diameter, read from the shipped bearing table itself (not from rbh's bearing model)."""
    text = resources.files("rbh.data").joinpath("bearings.csv").read_text("utf-8")
    rows = [ln.split(",") for ln in text.splitlines() if ln and not ln.startswith("#")]
    header = [h.strip() for h in rows[0]]
    row = next(r for r in rows[1:] if r[0].strip() == designation)
    return float(row[header.index("pitch_diameter_mm")])


def test_a_bare_running_speed_is_noted_as_rev_per_s_and_an_absurd_one_warned(cli, tmp_path):
    fan = _fan(tmp_path)
    r = cli("speed", fan, "--speed", "3000")
    assert r.returncode == 0, r.stderr
    assert any("--speed 3000 → 3000 rev/s = 3000 Hz (180000 rpm)" in n for n in _notes(r)), r.stderr
    (warning,) = [w for w in _warnings(r) if "--speed" in w]
    # the bound: a speed factor n·d_m of 3e6 rpm·mm on the 6312's pitch diameter (bearings.csv)
    bound_rpm = 3e6 / _pitch_diameter_mm("6312")
    assert f"above {bound_rpm:.0f} rpm" in warning and "180000 rpm" in warning, warning
    # with a unit: no note, and 1500 rpm is no warning
    r = cli("speed", fan, "--speed", "1500 rpm")
    assert r.returncode == 0 and not any("--speed" in n for n in _notes(r)) and not _warnings(r), r.stderr
    # a plausible bare speed is still noted, not warned
    r = cli("speed", fan, "--speed", "25")
    assert any("--speed 25 → 25 rev/s = 25 Hz (1500 rpm)" in n for n in _notes(r)) and not _warnings(r), r.stderr


def test_a_bare_speed_range_is_noted_and_its_top_checked(cli, tmp_path):
    fan = _fan(tmp_path)
    base = ["--points", "3", "--set", "unbalance.grade=G6.3", "--set", "unbalance.service_speed=1500 rpm"]
    r = cli("unbalance", fan, "--speed", "0:6000", *base)
    assert r.returncode == 0, r.stderr
    assert any("--speed 0:6000 → 0:6000 rev/s = 0:6000 Hz (0:360000 rpm)" in n for n in _notes(r)), r.stderr
    assert any("--speed reaches 6000 rev/s = 360000 rpm" in w for w in _warnings(r)), r.stderr
    r = cli("unbalance", fan, "--speed", "0:6000 rpm", *base)  # the unit after the last value applies to both
    assert r.returncode == 0 and not _warnings(r) and not any("--speed" in n for n in _notes(r)), r.stderr


def test_without_a_bearing_size_the_speed_bound_is_fixed(cli):
    r = cli("speed", "paper", "--speed", "2000")  # 120 000 rpm on the paper's linear bearing
    assert r.returncode == 0
    assert any("above 100000 rpm" in w for w in _warnings(r)), r.stderr
    r = cli("speed", "paper", "--speed", "1500")  # 90 000 rpm: below the fixed bound
    assert not _warnings(r), r.stderr


def test_speed_limit_is_the_speed_factor_over_the_pitch_diameter():
    from rbh.plausibility import SPEED_FACTOR_LIMIT, SPEED_LIMIT_RPM, check_speed, speed_limit

    machine = rbh.load_machine(BEARING)
    hz, why = speed_limit(machine)
    assert 60 * hz == pytest.approx(SPEED_FACTOR_LIMIT / _pitch_diameter_mm("6312"), rel=1e-9) and "n·d_m" in why
    assert 60 * speed_limit(rbh.load_machine("paper"))[0] == pytest.approx(SPEED_LIMIT_RPM)
    with pytest.warns(rbh.errors.ValidityWarning, match="speed_hz reaches"):
        check_speed("speed_hz", 1.01 * hz, machine)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_speed("speed_hz", 0.99 * hz, machine)


def test_a_config_speed_given_bare_is_noted_too(cli, tmp_path):
    fan = _fan(tmp_path)
    r = cli(
        "unbalance",
        fan,
        "--speed",
        "0:2000 rpm",
        "--points",
        "3",
        "--set",
        "unbalance.grade=G6.3",
        "--set",
        "unbalance.service_speed=1500",
    )
    assert any("unbalance.service_speed = 1500 → 1500 rev/s" in n for n in _notes(r)), r.stderr
    assert any("unbalance.service_speed reaches 1500 rev/s = 90000 rpm" in w for w in _warnings(r)), r.stderr


@pytest.mark.parametrize("value, warned", [("90", True), ("-7", True), ("90 deg", False), ("1.5", False)])
def test_a_bare_angle_beyond_a_turn_warns_that_it_is_radians(cli, value, warned):
    r = cli("static", "paper", "--set", f"load.angle={value}")
    assert r.returncode == 0, r.stderr
    hits = [w for w in _warnings(r) if "load.angle" in w and "radians" in w]
    assert bool(hits) == warned, r.stderr
    if warned:
        assert f"write '{value} deg' for degrees" in hits[0]


# ----- 3. derived values are rbh's numbers: no bare-number note ------------------------------------------
def test_the_trial_temperatures_of_the_thermal_fixed_point_are_not_noted(cli):
    r = cli("thermal", "paper_running", "--speed", "1500 rpm")
    assert r.returncode == 0, r.stderr
    assert "support.temperature" not in r.stderr, r.stderr  # the file says "20 degC"
    # a temperature the user gives as a bare number is still noted, once, with the user's value
    r = cli("thermal", "paper_running", "--speed", "1500 rpm", "--set", "support.temperature=300")
    assert r.returncode == 0, r.stderr
    (note,) = _notes(r)
    assert "support.temperature = 300 → 300 K" in note and note.count("support.temperature") == 1, note


# ----- 4. explore names the material it cannot carry -------------------------------------------------------
def _frequency_dependent_fan(tmp_path):
    """The fan's shear pad on a shipped fractional-Zener material (hysteretic: one loss factor is not enough)."""

    def edit(text):
        for line in ('E = "60 MPa"', "nu = 0.49", "eta = 0.12", 'omega_n = "outer"'):
            text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(line)) + "\n"
        return text.replace('damping = "paper"', 'damping = "hysteretic"\nmaterial = "pu-shore-90a-typical"')

    return _fan(tmp_path, edit, "fan_fd.toml")


def test_explore_names_the_material_not_the_type(cli, tmp_path):
    path = _frequency_dependent_fan(tmp_path)
    err = _error(cli("explore", path, "--out", tmp_path / "x.html"))
    assert err.startswith("rbh: error: support.material: got 'pu-shore-90a-typical', expected a constant material")
    assert "'fractional-zener'" in err and "support.type" not in err, err
    assert not (tmp_path / "x.html").exists()
    # a type the page cannot evaluate is still the type's error
    err = _error(cli("explore", "bushing", "--out", tmp_path / "x.html"))
    assert err.startswith("rbh: error: support.type: got 'bushing'"), err


# ----- 5. a CSV FRF without DOF labels gets CSV advice ------------------------------------------------------
def _unlabelled_csv(cli, tmp_path):
    """The paper's model FRF y_o/y_i as a lab CSV without DOF labels (frequency, real, imaginary)."""
    assert cli("frf", "paper", "--csv", tmp_path / "model.csv").returncode == 0
    import csv

    rows = [r for r in csv.reader(open(tmp_path / "model.csv", encoding="utf-8")) if r and not r[0].startswith("#")]
    assert rows[0][1] == "re(y_o/y_i) [m/N]" and rows[0][2] == "im(y_o/y_i) [m/N]", rows[0]
    path = tmp_path / "lab_frf.csv"
    path.write_text("freq,real [m/N],imag [m/N]\n" + "".join(f"{r[0]},{r[1]},{r[2]}\n" for r in rows[1:]))
    return path


def test_fit_of_an_unlabelled_csv_suggests_output_and_input(cli, tmp_path):
    lab = _unlabelled_csv(cli, tmp_path)
    err = _error(cli("fit", "paper", lab, "--params", "k_pu,eta", "--no-modal-check"))
    assert err.startswith("rbh: error: MEASURED: got 'lab_frf.csv (no DOF labels)'"), err
    assert "--output and --input" in err and "--map" not in err and "?/?" not in err, err
    # the advice works: the FRF of the paper's model gives back its k_pu = G A / t (eq. 6)
    import json

    r = cli(
        "fit", "paper", lab, "--params", "k_pu,eta", "--no-modal-check", "--output", "y_o", "--input", "y_i", "--json"
    )
    assert r.returncode == 0, r.stderr
    k_pu = json.loads(r.stdout)["params"]["k_pu"]["value"]
    assert k_pu == pytest.approx(60e6 / (2 * (1 + 0.49)) * 5.408e-3 / 2e-3, rel=1e-6)


def test_modal_fit_band_outside_an_unlabelled_csv_says_no_dof_labels(cli, tmp_path):
    lab = _unlabelled_csv(cli, tmp_path)
    err = _error(cli("modal-fit", lab, "--band", "400:500"))
    assert "lab_frf.csv (no DOF labels) covers 0-200 Hz" in err and "?/?" not in err, err
