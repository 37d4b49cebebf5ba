"""How a design's values and metrics are printed (units in every label)."""

from __future__ import annotations

from .batch import METRICS


def _metric_unit(m: str) -> str:
    """The unit of a metric as :meth:`rbh.design.study.DesignResult._metric_out` gives it."""
    return "degC" if m == "temperature" else ("- (fraction)" if METRICS[m][0] == "-" else METRICS[m][0])


def _fmt(key, v):
    if isinstance(v, float):
        if key.endswith(("thickness", "length", "width", "inner_radius")):
            return f"{v * 1e3:.5g} mm"
        return f"{v:.5g}"
    return str(v)


def _fmt_metric(key, v):
    if v is None:
        return "-"
    if key.endswith("_m"):
        return f"{v * 1e6:.4g} um" if v < 1e-3 else f"{v * 1e3:.4g} mm"
    if key.endswith("_n"):
        return f"{v:.4g} N"
    if key.endswith("_c"):
        return f"{v:.4g} degC"
    return f"{v:.4g}"
