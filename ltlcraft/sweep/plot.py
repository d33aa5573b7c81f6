"""`success.png`: the success rate of a sweep against each varied parameter, binned, with 95 %
Clopper–Pearson intervals (`ltlcraft.sweep.stats`, the one interval the table and summary.json
use too) and the number of runs in each bin; with nothing varied, the overall rate."""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ltlcraft.fsutil import write_atomic
from ltlcraft.report.draw import new_figure
from ltlcraft.report.style import MIN_FONT, FigureStyle, ImageFormat, PaperSize, figure_bytes, paper_style
from ltlcraft.sweep.params import Range
from ltlcraft.sweep.stats import clopper_pearson
from ltlcraft.sweep.summary import RunRecord


def binned_rate(values: Sequence[float], success: Sequence[bool], lo: float, hi: float,
                bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(bin centres, successes per bin, runs per bin, success rate per bin; NaN when empty)."""
    edges = np.linspace(lo, hi, bins + 1)
    which = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, bins - 1)
    counts = np.bincount(which, minlength=bins)
    wins = np.bincount(which, weights=np.asarray(success, dtype=float), minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(counts > 0, wins / np.maximum(counts, 1), np.nan)
    return (edges[:-1] + edges[1:]) / 2, wins, counts, rate


def plot_success(records: Sequence[RunRecord], ranges: Sequence[Range], path: Path) -> Path:
    """Write one panel per varied parameter, or one bar for all runs when nothing was varied (the
    file always exists after a sweep); atomic like the JSON."""
    varied = [r for r in ranges if r.high > r.low]
    bins = max(2, min(10, int(math.sqrt(max(1, len(records))))))
    success = [r.success for r in records]
    style = FigureStyle(size=PaperSize.COLUMN if len(varied) <= 1 else PaperSize.PAGE)
    cols = style.columns(max(1, len(varied)), 3)
    rows = math.ceil(max(1, len(varied)) / cols)
    with paper_style():
        fig = new_figure(style.width, 2.3 * rows + 0.3)
        axes = fig.subplots(rows, cols, squeeze=False).flat
        if not varied:
            _overall(next(axes), success)
        for ax, rng in zip(axes, varied, strict=False):
            values = [r.overrides[rng.key] for r in records]
            centres, wins, counts, rate = binned_rate(values, success, rng.low, rng.high, bins)
            low, high = clopper_pearson(wins, counts)
            width = (rng.high - rng.low) / bins
            ax.bar(centres, np.nan_to_num(rate), width=0.9 * width, color="#a1d99b", edgecolor="0.2", lw=0.6)
            ok = counts > 0
            spread = np.maximum(0.0, [rate[ok] - low[ok], high[ok] - rate[ok]])
            ax.errorbar(centres[ok], rate[ok], yerr=spread, fmt="none", ecolor="k", elinewidth=0.8, capsize=2.0)
            for c, k in zip(centres, counts, strict=True):
                ax.annotate(f"{k}", (c, 1.0), xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                            fontsize=MIN_FONT)
            ax.set_xlabel(rng.key)
            ax.set_ylim(0, 1.16)
            ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
            ax.set_ylabel("success rate")
        for ax in list(axes):
            ax.set_axis_off()
        fig.suptitle(f"{len(records)} runs. Bars: success rate; whiskers: its 95 % Clopper–Pearson interval"
                     + ("; number over a bar: the runs in its bin" if varied else ""), wrap=True)
        data = figure_bytes(fig, ImageFormat.PNG, style.dpi)
    write_atomic(path, data)
    return path


def _overall(ax, success: Sequence[bool]) -> None:
    """One bar: the share of successful runs with its interval (nothing was varied)."""
    n, wins = len(success), sum(success)
    low, high = clopper_pearson(wins, n)
    rate = wins / n if n else 0.0
    ax.bar([0.0], [rate], width=0.5, color="#a1d99b", edgecolor="0.2", lw=0.6)
    if n:
        ax.errorbar([0.0], [rate], yerr=[[rate - float(low)], [float(high) - rate]], fmt="none", ecolor="k",
                    elinewidth=0.8, capsize=2.0)
    ax.set_xticks([0.0], [f"all runs ({wins}/{n})"])
    ax.set_xlim(-1.0, 1.0)
    ax.set_ylim(0, 1.16)
    ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
    ax.set_ylabel("success rate")
