"""``rbh estimate-frf DATA --force-channel COL --response COL``: FRFs (H1/H2/Hv) and coherence from time records.

DATA is a CSV (a header row; columns named by the user; the sampling rate
from ``--fs`` or a time column) or a UFF file of dataset-58 time records
(channels named by their ID line 1 or node/direction, e.g. ``2+Y``).
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path


from ..errors import MISSING, DataWarning, InputError, user_stacklevel
from ..identify.estimate import ESTIMATORS, WINDOWS, estimate_frf, signal_unit
from ..identify.measured import MEASURABLE_KINDS
from ..units import parse_quantity
from .common import add_deprecated_option, check_output_path, emit

_DOF = re.compile(r"^[avxd]_([xy]_\w+)$")
_PREFIX_QUANTITY = {"a": "acceleration", "v": "velocity", "x": "displacement", "d": "displacement"}


def _mapping(items) -> dict[str, str]:
    """``--map COL=DOF`` items; one without ``=`` is a typo, not something to skip."""
    for item in items:
        if "=" not in item or not item.split("=", 1)[0].strip() or not item.split("=", 1)[1].strip():
            raise InputError("--map", item, "COL=DOF, e.g. a_y_o=y_o")
    return dict(item.split("=", 1) for item in items)


def add_parser(sub):
    p = sub.add_parser(
        "estimate-frf",
        help="FRFs (H1/H2/Hv) and coherence from force/response time records",
        description="Estimate FRFs from time records (CSV or UFF 58) with averaging, windows, "
        "unit handling and checks of the records (clipping, NaN, lengths, double hits).",
    )
    p.add_argument("data", metavar="DATA", help="time records: CSV with a header row, or UFF (.uff/.unv)")
    # --force, in rbh paper and rbh example, replaces an existing output; here it was the force channel
    add_deprecated_option(p, "--force", "--force-channel", dest="force_channel")
    p.add_argument(
        "--force-channel", metavar="COL", help="force column (CSV) or channel (UFF; default: the force channel)"
    )
    p.add_argument("--response", help="comma-separated response columns/channels (UFF default: all others)")
    p.add_argument("--fs", help="sampling rate, Hz (CSV: default from the time column)")
    p.add_argument(
        "--time-column",
        default="t",
        help="time column of a CSV, seconds (default t; used if present; 'none': take --fs)",
    )
    p.add_argument("--estimator", choices=ESTIMATORS, default="H1", help="default H1")
    p.add_argument(
        "--window",
        choices=WINDOWS,
        default="hann",
        help="hann (random/sweep), rect (periodic excitation) or impact (force + exponential window)",
    )
    p.add_argument("--df", default=None, help="frequency resolution, Hz (default 1 Hz; or --nperseg)")
    p.add_argument("--nperseg", type=int, help="segment (impact: record) length in samples")
    p.add_argument("--overlap", type=float, help="segment overlap fraction (default 0.5 for hann, 0 for rect)")
    p.add_argument(
        "--exp-end",
        type=float,
        metavar="FRACTION",
        help="impact: exponential window falling to FRACTION at the end of the record (e.g. 0.01)",
    )
    p.add_argument("--kind", choices=MEASURABLE_KINDS, default="receptance", help="FRF kind (default receptance)")
    p.add_argument("--force-unit", help="unit of the force samples (default N, or the header's [unit])")
    p.add_argument(
        "--response-unit",
        help="unit of the response samples, e.g. m/s^2, g, mm/s, um (default: "
        "the header's [unit]; a_/v_/x_ names are taken as m/s^2, m/s, m)",
    )
    p.add_argument("--input-dof", help="model DOF of the force, e.g. y_i (labels the FRFs for rbh fit)")
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="COL=DOF",
        help="model DOF of a response column (default: a_<dof> names give the DOF)",
    )
    p.add_argument("--fmin", help="lowest frequency kept, Hz")
    p.add_argument("--fmax", help="highest frequency kept, Hz (default Nyquist)")
    p.add_argument(
        "--clip-run",
        type=int,
        default=3,
        help="samples held at the extreme that count as clipping (default 3; 0 disables)",
    )
    # --out is every command's output path (a file here, as in equations, example, explore and sweep; a directory
    # where a command writes several files); --save is the same option, both stay
    p.add_argument(
        "--save",
        "--out",
        dest="out",
        metavar="FILE",
        help="write the FRFs to FILE: .uff/.unv (dataset 58) or .csv (--out and --save are the same)",
    )
    p.add_argument("--binary", action="store_true", help="write the UFF as binary 58b")
    p.add_argument("--plot", metavar="FILE.png", help="plot magnitude, phase and coherence")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=run)


def _channels_csv(path: Path, args):
    from ..io.frf_csv import read_time_csv

    cols = read_time_csv(path)
    if not args.force_channel or not args.response:
        raise InputError(
            "--force-channel/--response",
            MISSING,
            f"the force and response columns of {path.name} (columns: {', '.join(cols)})",
        )
    names = [args.force_channel] + [r.strip() for r in args.response.split(",")]
    for n in names:
        if n not in cols:
            field = "--force-channel" if n == args.force_channel else "--response"
            raise InputError(field, n, f"a column of {path.name} ({', '.join(cols)})")
    n_samples = len(cols[names[0]][0])
    fs_given = parse_quantity(args.fs, "--fs", "frequency", positive=True) if args.fs else None
    fs = fs_given
    how = {"fs_from": "--fs"} if fs_given is not None else {}
    use_time = args.time_column.lower() != "none"
    if use_time and args.time_column in cols and args.time_column not in names:
        from ..io.frf_csv import printed_resolution, sampling_rate

        t, unit = cols[args.time_column]
        factor = parse_quantity(f"1 {unit}", args.time_column, "time") if unit else 1.0
        resolution = printed_resolution(cols.text[args.time_column]) * factor
        try:
            fs_t, how = sampling_rate(t * factor, resolution, f"{path.name}: time column {args.time_column!r}")
        except InputError as exc:  # the way out is the command's: a rate given instead of the column
            raise InputError(
                exc.field, exc.value, f"{exc.expected} (or give --fs RATE with --time-column none)"
            ) from None
        how["fs_from"] = f"time column {args.time_column!r}"
        if fs_given is not None and abs(fs_given - fs_t) > 1e-6 * fs_t:
            raise InputError(
                "--fs",
                args.fs,
                f"the sampling rate of the time column ({fs_t:.9g} Hz), or --time-column none to use --fs alone",
            )
        fs = fs_t
    if fs is None:
        raise InputError("--fs", MISSING, f"a sampling rate (no time column {args.time_column!r} in {path.name})")
    force, funit = cols[args.force_channel]
    _overrides("--force-unit", args.force_unit, funit, args.force_channel)
    funit = args.force_unit or funit or "N"
    _, ffac = signal_unit(funit, "--force-unit", ("force",))
    responses, quantities, outputs = {}, {}, {}
    mapping = _mapping(args.map)
    for name in names[1:]:
        data, unit = cols[name]
        m = _DOF.match(name)
        _overrides("--response-unit", args.response_unit, unit, name)
        unit = args.response_unit or unit
        if unit is None and m:
            unit = {"a": "m/s^2", "v": "m/s", "x": "m", "d": "m"}[name[0]]
        if unit is None:
            raise InputError("--response-unit", MISSING, f"the unit of column {name!r} (e.g. m/s^2, g, mm/s)")
        q, fac = signal_unit(unit, "--response-unit")
        dof, sign = mapping.get(name, (m.group(1) if m else None, 1))
        responses[name] = data * (sign * fac)
        quantities[name] = q
        outputs[name] = dof
    return force * ffac, responses, quantities, outputs, fs, n_samples, how


def _mapping(items) -> dict:
    """``--map COL=DOF`` items -> {COL: (DOF, sign)}; ``COL=-DOF`` reverses a sensor mounted the other way round."""
    out = {}
    for item in items:
        if "=" not in item:
            raise InputError("--map", item, "COL=DOF, e.g. a_y_o=y_o (or a_y_o=-y_o for a reversed sensor)")
        col, dof = (s.strip() for s in item.split("=", 1))
        sign = -1 if dof.startswith("-") else 1
        dof = dof.lstrip("-").strip()
        direction, _, node = dof.partition("_")
        if direction not in ("x", "y") or not node:
            raise InputError("--map", item, "COL=DOF with a model DOF name such as y_o (or -y_o)")
        out[col] = (dof, sign)
    return out


def _overrides(option: str, given: str | None, file_unit: str | None, channel: str) -> None:
    """Say that a unit option replaces the unit the file gives a channel (it is applied once, not on top)."""
    if given and file_unit and given.strip() != file_unit.strip():
        warnings.warn(
            f"{option} {given} overrides the unit the file gives {channel} ({file_unit}): its samples "
            f"are read as {given}",
            DataWarning,
            stacklevel=user_stacklevel(),
        )


def _channels_uff(path: Path, args):
    from ..io.uff import DEFAULT_NODES, read_uff

    _, chans = read_uff(path)
    if not chans:
        raise InputError("data", str(path), "a UFF file with time records (dataset 58, function type 1)")

    def find(key, option):
        hits = [c for c in chans if c.label == key or c.code == key]
        if not hits:
            raise InputError(
                option,
                key,
                "a channel of the file ("
                + ", ".join(f"{c.label} [{c.code}]" if c.code else c.label for c in chans)
                + ")",
            )
        return hits[0]

    if args.force_channel:
        fch = find(args.force_channel, "--force-channel")
    else:
        forces = [c for c in chans if c.quantity == "force"]
        if len(forces) != 1:
            raise InputError(
                "--force-channel", MISSING, f"the force channel (the file has {len(forces)} force channels)"
            )
        fch = forces[0]
    rch = (
        [find(r.strip(), "--response") for r in args.response.split(",")]
        if args.response
        else [c for c in chans if c is not fch]
    )
    if not rch:
        raise InputError("--response", MISSING, "at least one response channel")
    for c in [fch] + rch:
        if abs(c.dt - fch.dt) > 1e-9 * fch.dt:
            raise InputError(
                c.label,
                f"sampling interval {c.dt:.9g} s",
                f"the force's ({fch.dt:.9g} s): one sampling rate for all channels",
            )
        if c.data.size != fch.data.size:
            raise InputError(c.label, f"{c.data.size} samples", f"as many samples as the force ({fch.data.size})")
    fs = 1.0 / fch.dt
    if args.fs:
        fs_given = parse_quantity(args.fs, "--fs", "frequency", positive=True)
        if abs(fs_given - fs) > 1e-6 * fs:
            raise InputError("--fs", args.fs, f"the sampling rate of the file ({fs:.9g} Hz)")
    mapping = _mapping(args.map)
    inv = {v: k for k, v in DEFAULT_NODES.items()}
    responses, quantities, outputs = {}, {}, {}
    for c in rch:
        q = c.quantity
        data = c.data
        if args.response_unit:
            # the option replaces the file's unit (never applied on top of it): re-read the file's numbers
            _overrides("--response-unit", args.response_unit, c.unit_label or None, c.label)
            q, fac = signal_unit(args.response_unit, "--response-unit")
            data = data / c.factor * (fac * (-1 if c.factor < 0 else 1))
        if q not in ("acceleration", "velocity", "displacement"):
            raise InputError(
                c.label, q, "a response channel of acceleration, velocity or displacement (or give --response-unit)"
            )
        dof, sign = mapping.get(c.label) or mapping.get(c.code) or (None, 1)
        if dof is None and c.node in inv and abs(c.direction) in (1, 2):
            dof = f"{'x' if abs(c.direction) == 1 else 'y'}_{inv[c.node]}"
        responses[c.label] = data * sign
        quantities[c.label] = q
        outputs[c.label] = dof
    input_dof = None
    if fch.node in inv and abs(fch.direction) in (1, 2):
        input_dof = f"{'x' if abs(fch.direction) == 1 else 'y'}_{inv[fch.node]}"
    force = fch.data
    if args.force_unit:
        _overrides("--force-unit", args.force_unit, fch.unit_label or None, fch.label)
        force = (
            force
            / fch.factor
            * (signal_unit(args.force_unit, "--force-unit", ("force",))[1] * (-1 if fch.factor < 0 else 1))
        )
    return force, responses, quantities, outputs, fs, fch.data.size, input_dof


def run(args) -> int:
    out_path = check_output_path(args.out, "--save", (".uff", ".unv", ".csv"))
    plot_path = check_output_path(args.plot, "--plot", (".png",))
    path = Path(args.data)
    if not path.is_file():
        raise InputError("DATA", args.data, "an existing CSV or UFF file")
    uff_input = None
    if path.suffix.lower() in (".uff", ".unv", ".uf"):
        force, responses, quantities, outputs, fs, n, uff_input = _channels_uff(path, args)
        how = {"fs_from": "the UFF records' sampling interval"}
    else:
        force, responses, quantities, outputs, fs, n, how = _channels_csv(path, args)
    force_map = _mapping(args.map).get(args.force_channel) if args.force_channel else None
    if force_map is not None:  # --map force=-y_i: a hammer/load cell mounted the other way round
        uff_input = uff_input or force_map[0]
        force = force * force_map[1]
    df = None
    if args.nperseg is None:
        df = parse_quantity(args.df or "1 Hz", "--df", "frequency", positive=True)
    elif args.df:
        raise InputError("--df", args.df, "either --df or --nperseg, not both")
    nperseg = args.nperseg if args.nperseg is not None else int(round(fs / df))
    exp_tau = None
    if args.exp_end is not None:
        if args.window != "impact":
            raise InputError("--exp-end", args.exp_end, "an exponential window only with --window impact")
        if not (0 < args.exp_end < 1):
            raise InputError("--exp-end", args.exp_end, "a fraction in (0, 1)")
        exp_tau = (nperseg / fs) / -math.log(args.exp_end)
    fmin = parse_quantity(args.fmin, "--fmin", "frequency", nonnegative=True) if args.fmin else 0.0
    fmax = parse_quantity(args.fmax, "--fmax", "frequency", positive=True) if args.fmax else None
    input_dof = args.input_dof or uff_input
    if input_dof is not None:
        direction, _, node = input_dof.partition("_")
        if direction not in ("x", "y") or not node:
            raise InputError("--input-dof", input_dof, "a DOF name such as y_i")
    result = estimate_frf(
        force,
        responses,
        fs,
        estimator=args.estimator,
        window=args.window,
        nperseg=nperseg,
        overlap=args.overlap,
        response_quantity=quantities,
        kind=args.kind,
        outputs=outputs,
        input_dof=input_dof,
        exp_tau=exp_tau,
        fmin=fmin,
        fmax=fmax,
        clip_run=args.clip_run,
    )
    for m in result.frfs:
        object.__setattr__(m, "source", str(path))
    result.settings.update(how)
    if out_path is not None:
        if out_path.suffix.lower() == ".csv":
            from ..io.frf_csv import write_frf_csv

            write_frf_csv(out_path, result.frfs)
        else:
            from ..io.uff import write_frf_uff

            unmapped = [m.response_label for m in result.frfs if m.output is None] + (
                ["force (--input-dof)"] if input_dof is None else []
            )
            if unmapped:
                raise InputError(
                    "--save",
                    str(out_path),
                    "model DOFs for every channel to write UFF nodes "
                    f"(missing for {', '.join(unmapped)}: use --map / "
                    "--input-dof, or write .csv)",
                )
            write_frf_uff(out_path, result.frfs, binary=args.binary)
    if plot_path is not None:
        result.plot(plot_path)
    emit(result.to_json() if args.json else result.summary())
    return 0
