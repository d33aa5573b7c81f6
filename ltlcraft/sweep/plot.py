"""`success.png`: the success rate of a sweep against each varied parameter, binned."""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ltlcraft.fsutil import write_atomic
from ltlcraft.report.draw import new_figure, png_bytes
from ltlcraft.sweep.params import Range
from ltlcraft.sweep.summary import RunRecord


def binned_rate(values: Sequence[float], success: Sequence[bool], lo: float, hi: float,
                bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(bin centres, success rate per bin, runs per bin); an empty bin has rate NaN."""
    edges = np.linspace(lo, hi, bins + 1)
    which = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, bins - 1)
    counts = np.bincount(which, minlength=bins)
    wins = np.bincount(which, weights=np.asarray(success, dtype=float), minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(counts > 0, wins / np.maximum(counts, 1), np.nan)
    return (edges[:-1] + edges[1:]) / 2, rate, counts


def plot_success(records: Sequence[RunRecord], ranges: Sequence[Range], path: Path) -> Path | None:
    """Write one panel per varied parameter (None when nothing was varied); atomic like the JSON."""
    varied = [r for r in ranges if r.high > r.low]
    if not varied or not records:
        return None
    bins = max(2, min(10, int(math.sqrt(len(records)))))
    success = [r.success for r in records]
    fig = new_figure(4.2 * len(varied), 3.4)
    for ax, rng in zip(fig.subplots(1, len(varied), squeeze=False)[0], varied, strict=True):
        values = [r.overrides[rng.key] for r in records]
        centres, rate, counts = binned_rate(values, success, rng.low, rng.high, bins)
        width = (rng.high - rng.low) / bins
        ax.bar(centres, np.nan_to_num(rate), width=0.9 * width, color="tab:green", edgecolor="black")
        for c, k in zip(centres, counts, strict=True):
            ax.annotate(str(k), (c, 1.0), ha="center", va="bottom", fontsize=7, color="grey")
        ax.set_xlabel(rng.key)
        ax.set_ylim(0, 1.1)
        ax.set_ylabel("success rate")
    fig.suptitle(f"{len(records)} runs (number above each bar: runs in the bin)", fontsize=9)
    write_atomic(path, png_bytes(fig))
    return path
