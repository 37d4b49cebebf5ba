"""A sweep's arrays as an :class:`xarray.Dataset` (named dims, units in attributes), written atomically."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import InputError
from .plan import SweepPlan

__all__ = ["to_dataset", "write_dataset"]


def to_dataset(p: SweepPlan, arrays: Mapping[str, np.ndarray]):
    """Wrap chunk arrays (design axis first) as an :class:`xarray.Dataset` with named dims and units."""
    import xarray as xr

    if p.mode == "grid":
        dims = list(p.keys)
        coords = {k: (k, c, {"units": u}) for k, c, u in zip(p.keys, p.coords, p.units, strict=True)}
    else:
        dims = ["design"]
        coords = {"design": ("design", np.arange(p.size))}
        coords.update({k: ("design", c, {"units": u}) for k, c, u in zip(p.keys, p.coords, p.units, strict=True)})
    shape = p.shape
    pair_names = [f"{o}/{i}" for o, i in p.pairs]
    coords["mode"] = ("mode", np.arange(1, p.n_dofs + 1))
    data = {}

    def put(name, arr, extra_dims, attrs):
        data[name] = (dims + extra_dims, arr.reshape(shape + arr.shape[1:]), attrs)

    if "modes" in p.outputs:
        put(
            "f_n_hz",
            arrays["f_n_hz"],
            ["mode"],
            {
                "units": "Hz",
                "long_name": "undamped natural frequency |lambda|/2pi",
                "note": "NaN: no oscillatory root (overdamped) in this design",
            },
        )
        put("f_d_hz", arrays["f_d_hz"], ["mode"], {"units": "Hz", "long_name": "damped natural frequency"})
        put("zeta", arrays["zeta"], ["mode"], {"units": "1", "long_name": "damping ratio"})
    if "peaks" in p.outputs or "frf" in p.outputs:
        coords["pair"] = ("pair", pair_names, {"long_name": "output/input DOFs of the receptance"})
    if "peaks" in p.outputs:
        coords["peak"] = ("peak", np.arange(1, p.max_peaks + 1))
        put(
            "peak_f_hz",
            arrays["peak_f_hz"],
            ["pair", "peak"],
            {
                "units": "Hz",
                "long_name": "receptance peak frequency, refined below the grid step",
                "note": "NaN: fewer peaks than the peak dimension",
            },
        )
        put(
            "peak_amplitude_m_per_n",
            arrays["peak_amplitude"],
            ["pair", "peak"],
            {"units": "m/N", "long_name": "receptance peak amplitude |H|"},
        )
        put("n_peaks", arrays["n_peaks"], ["pair"], {"units": "1", "long_name": "peaks found on the grid"})
    if "frf" in p.outputs:
        coords["f_hz"] = ("f_hz", p.f_hz, {"units": "Hz"})
        put("receptance_re_m_per_n", arrays["frf"].real, ["pair", "f_hz"], {"units": "m/N"})
        put("receptance_im_m_per_n", arrays["frf"].imag, ["pair", "f_hz"], {"units": "m/N"})
    if "static" in p.outputs:
        coords["dof"] = ("dof", list(p.dofs))
        put(
            "static_displacement_m",
            arrays["static_displacement_m"],
            ["dof"],
            {"units": "m", "long_name": "static displacement under the load"},
        )
        for key, arr in arrays.items():
            if key.startswith("static:"):
                _, link, check = key.split(":", 2)
                put(f"{link}_{check}", arr, [], {"units": _unit_of_check(check), "long_name": f"{link}: {check}"})
    if "unbalance" in p.outputs:
        from .unbalance import add_to_dataset

        add_to_dataset(p, arrays, put, coords)
    attrs = {
        "rbh_analysis": "sweep",
        "source": p.description.source,
        "mode": p.mode,
        "varied": ", ".join(p.keys),
        "outputs": ", ".join(p.outputs),
        "frf_fmin_hz": float(p.f_hz[0]),
        "frf_fmax_hz": float(p.f_hz[-1]),
        "frf_points": int(p.f_hz.size),
    }
    attrs.update(dict(p.unbalance_attrs))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _unit_of_check(name: str) -> str:
    for suffix, unit in (("_pa", "Pa"), ("_m", "m"), ("_n", "N")):
        if name.endswith(suffix):
            return unit
    return "1"


def write_dataset(ds, path) -> Path:
    """Write a dataset to ``.nc`` (netCDF-4 via h5netcdf) or ``.zarr`` atomically (temporary sibling + rename)."""
    import os
    import shutil
    import tempfile

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".nc", ".zarr"):
        raise InputError("out", str(path), "a file name ending in .nc (netCDF) or .zarr (Zarr store)")
    from ..outputs import make_parents, write_error

    make_parents(path)
    try:
        tmpdir = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    except OSError as exc:  # named by the user's option and path, not by the temporary
        raise write_error(path, exc) from None
    tmp = tmpdir / path.name
    try:
        if suffix == ".nc":
            ds.to_netcdf(tmp, engine="h5netcdf")
            os.replace(tmp, path)
        else:
            import inspect

            # zarr_format exists from xarray 2024.10 (zarr 3); older xarray with zarr 2 writes format 2 anyway
            fmt = {"zarr_format": 2} if "zarr_format" in inspect.signature(ds.to_zarr).parameters else {}
            ds.to_zarr(tmp, mode="w", consolidated=True, **fmt)
            if path.exists():
                old = tmpdir / (path.name + ".old")
                os.replace(path, old)
                os.replace(tmp, path)
            else:
                os.replace(tmp, path)
    except OSError as exc:  # a full disk while writing, a rename refused
        raise write_error(path, exc) from None
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
    return path
