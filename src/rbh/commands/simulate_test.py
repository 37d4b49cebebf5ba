"""``rbh synth-test CONFIG --out DIR``: a synthetic shaker (or hammer) test through the model.

``rbh simulate-test`` is the former name (an alias).

Writes ``DIR/time.csv`` (``t`` [s], ``force`` [N], ``a_<dof>`` [m/s^2]),
``DIR/time.uff`` (the same records as UFF datasets 58), ``DIR/exact_frf.csv``
(the model's exact receptance at the measured DOFs, for comparison) and
``DIR/truth.json`` (the simulated parameter values, modes and test settings).
``--set`` overrides make the simulated ("true") machine differ from CONFIG.
"""

from __future__ import annotations

import json

import numpy as np

from ..analysis.frf import frf
from ..analysis.modal import modal
from ..errors import InputError
from ..identify.parameters import Parameterisation
from ..results import atomic_write, jsonable, units_map
from ..testrig import EXCITATIONS, simulate_test
from ..units import parse_quantity
from .common import add_config_arguments, check_output_path, emit, machine_from_args, output_dir

FILES = ("time.csv", "time.uff", "exact_frf.csv", "truth.json")


def add_parser(sub):
    p = sub.add_parser(
        "synth-test",
        aliases=["simulate-test"],
        help="synthetic shaker/hammer test through the model (CSV + UFF)",
        description="Simulate a vibration test on the model: force and accelerations with sensor "
        "noise, written as time.csv, time.uff, exact_frf.csv and truth.json in DIR.",
    )
    add_config_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    p.add_argument(
        "--excitation",
        choices=EXCITATIONS,
        default="random",
        help="random (band-limited Gaussian), sweep (linear sine sweep) or impact (default random)",
    )
    p.add_argument("--input", help="DOF of the force (default: [frf] input)")
    p.add_argument("--measure", help="comma-separated DOFs with accelerometers (default: [frf] output)")
    p.add_argument("--fs", default="1024 Hz", help="sampling rate (default 1024 Hz)")
    p.add_argument("--duration", default="300 s", help="record length (default 300 s)")
    p.add_argument("--band", help="excitation band FMIN:FMAX in Hz (default 1 Hz to 0.4 fs)")
    p.add_argument("--force-rms", default="100 N", help="RMS force for random/sweep (default 100 N)")
    p.add_argument("--force-peak", default="1000 N", help="peak force of an impact (default 1000 N)")
    p.add_argument("--spacing", default="2 s", help="time between impacts (default 2 s)")
    p.add_argument(
        "--pulse",
        default=None,
        help="impact pulse width (default 4 samples: 3.9 ms at 1024 Hz, exciting up to ~0.375 fs)",
    )
    p.add_argument(
        "--noise", type=float, default=0.01, help="sensor noise, fraction of each channel's RMS (default 0.01 = 1 %%)"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--binary", action="store_true", help="write time.uff as binary 58b")
    p.set_defaults(func=run)


def parse_band(text: str, option: str) -> tuple[float, float]:
    """``"5:200"`` (Hz, or with units) -> (5.0, 200.0)."""
    if text.count(":") != 1:
        raise InputError(option, text, "FMIN:FMAX, e.g. 5:200 (Hz)")
    lo, hi = (parse_quantity(v.strip(), option, "frequency", nonnegative=True) for v in text.split(":"))
    if not hi > lo:
        raise InputError(option, text, "FMIN:FMAX with FMAX > FMIN")
    return lo, hi


def run(args) -> int:
    out = check_output_path(args.out, "--out", kind="dir")
    machine = machine_from_args(args)
    fs = parse_quantity(args.fs, "--fs", "frequency", positive=True)
    duration = parse_quantity(args.duration, "--duration", "time", positive=True)
    band = parse_band(args.band, "--band") if args.band else None
    measured = [d.strip() for d in args.measure.split(",")] if args.measure else None
    test = simulate_test(
        machine,
        input_dof=args.input,
        measured=measured,
        excitation=args.excitation,
        fs=fs,
        duration=duration,
        band=band,
        force_rms=parse_quantity(args.force_rms, "--force-rms", "force", positive=True),
        noise=args.noise,
        seed=args.seed,
        pulse_s=parse_quantity(args.pulse, "--pulse", "time", positive=True) if args.pulse else None,
        spacing_s=parse_quantity(args.spacing, "--spacing", "time", positive=True),
        force_peak=parse_quantity(args.force_peak, "--force-peak", "force", positive=True),
    )
    system = machine.system()
    modes = modal(system)
    cols = test.columns()
    f_hz = np.arange(1, int(fs / 2)) * 1.0
    exact = frf(system, test.input_dof, list(test.accelerations), f_hz, "receptance")
    truth = {
        "config": str(args.config),
        "overrides": list(args.overrides),
        "model": machine.name,
        "parameters": Parameterisation(machine, []).all_values(),
        "modes": [
            {"f_n_hz": m.f_n_hz, "zeta": m.zeta, "shape_abs": {d: abs(v) for d, v in m.shape.items()}}
            for m in modes.modes
        ],
        "test": test.settings,
        "files": {
            "time.csv": "t [s], force [N], a_<dof> [m/s^2]",
            "time.uff": "the same, UFF 58",
            "exact_frf.csv": "model receptance [m/N] at the measured DOFs (no noise)",
        },
    }
    truth["units"] = units_map(
        truth,
        {
            "shape_abs": "- (normalised mode shape)",
            "noise": "- (fraction of RMS)",
            "noise_fraction_of_rms": "-",
            "force_noise_fraction_of_rms": "-",
            "seed": "-",
        },
    )
    # everything is computed before anything is written; the files appear together at the end (rbh.outputs)
    text_truth = json.dumps(jsonable(truth), indent=2) + "\n"
    from ..io.uff import write_time_uff
    from ..results import write_csv_columns

    output_dir(out, "--out")  # locked: a second run into the same directory is refused, not mixed with this one
    write_csv_columns(out / "time.csv", list(cols), list(cols.values()))  # streamed: no text copy in memory
    quantities = {"force": "force", **{f"a_{d}": "acceleration" for d in test.accelerations}}
    dofs = {"force": test.input_dof, **{f"a_{d}": d for d in test.accelerations}}
    write_time_uff(
        out / "time.uff", {k: v for k, v in cols.items() if k != "t"}, test.fs, quantities, dofs, binary=args.binary
    )
    exact.to_csv(out / "exact_frf.csv")
    atomic_write(out / "truth.json", text_truth)
    s = test.settings
    lines = [
        f"simulated {s['excitation']} test: {s['n_samples']} samples at {s['fs_hz']:g} Hz ({s['duration_s']:g} s), "
        f"force at {s['input_dof']}, accelerometers at {', '.join(s['measured_dofs'])}, "
        f"noise {100 * s['noise_fraction_of_rms']:g} % RMS, seed {s['seed']}",
        "true modes: " + ", ".join(f"{m.f_n_hz:.3f} Hz (zeta {m.zeta:.4f})" for m in modes.modes),
        f"wrote {', '.join(str(out / f) for f in FILES)}",
        f"next: rbh estimate-frf {out / 'time.csv'} --force-channel force --response "
        + ",".join(f"a_{d}" for d in test.accelerations)
        + f" --input-dof {s['input_dof']} --save frf.uff",
    ]
    emit("\n".join(lines))
    return 0
