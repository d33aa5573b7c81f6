"""Confidence intervals for the rates a sweep reports: one method, Clopper–Pearson, everywhere.

The exact (Clopper–Pearson) 95 % interval of a binomial rate k/n inverts two one-sided binomial
tests through the beta distribution: low = Beta⁻¹(α/2; k, n − k + 1), high = Beta⁻¹(1 − α/2;
k + 1, n − k), with low = 0 at k = 0 and high = 1 at k = n. Its coverage is at least 95 % for
every n and rate, which matters here: the claims are about rates near 0 or 1 (0 drops in 200
runs gives [0, 1.8 %]; 1,000 successes in 1,000 runs a lower bound of 99.63 %). The summary
table, `summary.json` and `success.png` all take their intervals from `clopper_pearson`.
"""
from __future__ import annotations

import numpy as np
from scipy.stats import beta

CONFIDENCE = 0.95


def clopper_pearson(successes: int | np.ndarray, runs: int | np.ndarray,
                    confidence: float = CONFIDENCE) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the exact binomial interval of successes/runs (element-wise); NaN where
    runs = 0."""
    k = np.asarray(successes, dtype=float)
    n = np.asarray(runs, dtype=float)
    a = 1.0 - confidence
    with np.errstate(invalid="ignore", divide="ignore"):
        low = np.where(k > 0, beta.ppf(a / 2, k, n - k + 1), 0.0)
        high = np.where(k < n, beta.ppf(1 - a / 2, k + 1, n - k), 1.0)
    empty = n <= 0
    return np.where(empty, np.nan, low), np.where(empty, np.nan, high)


def rate(successes: int, runs: int) -> dict[str, float | int | list[float]]:
    """A JSON-ready rate: count, runs, share, and its 95 % Clopper–Pearson interval."""
    low, high = clopper_pearson(successes, runs)
    share = successes / runs if runs else float("nan")
    out: dict[str, float | int | list[float]] = {"count": successes, "runs": runs}
    if runs:
        out |= {"rate": round(share, 6), "ci95": [round(float(low), 6), round(float(high), 6)]}
    return out
