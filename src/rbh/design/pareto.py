"""The Pareto front of designs: the rows no other row dominates."""

from __future__ import annotations

import numpy as np


def _pareto(F: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of F (minimise every column)."""
    order = np.lexsort(F.T[::-1])
    keep = []
    for i in order:
        if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in keep):
            keep.append(i)
    return np.array(sorted(keep, key=lambda i: tuple(F[i])), dtype=int)
