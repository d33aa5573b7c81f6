"""Workspace figures: the paper's Fig. 1 (one panel per leadership leg) and the whole trajectory."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from ltlcraft.report.data import Leg, RunData, goal_of
from ltlcraft.report.draw import (
    agent_color,
    draw_pair,
    draw_paths,
    draw_workspace,
    glyph_size,
    new_figure,
    pair_legend_handles,
    pair_segment,
    robot_outline,
)

PANEL_INCHES = 3.4


@dataclass(frozen=True, slots=True)
class _Panel:
    """One snapshot: the pair at `sample`, paths before `fade_before` faint, `leg`'s goal filled."""

    sample: int
    fade_before: int
    leg: Leg
    title: str


def _panels(run: RunData) -> list[_Panel]:
    """The start (the paper's Fig. 1(a)), then each leg at its end."""
    first = run.legs[0]
    panels = [_Panel(0, 0, first, f"start: {first.leader} leads to {goal_of(run, first) or '?'}\nt = {run.t[0]:.1f} s")]
    for leg in run.legs:
        service = f", {leg.service}" if leg.service else ""
        status = f"arrived t = {leg.arrival:.1f} s" if leg.arrival is not None else f"no arrival (t = {leg.end:.1f} s)"
        panels.append(_Panel(leg.end_sample, int(run.t.searchsorted(leg.start)), leg,
                             f"leg {leg.index}: {leg.leader} leads to {goal_of(run, leg) or '?'}{service}\n{status}"))
    return panels


def snapshots_figure(run: RunData) -> Figure:
    """The start and one panel per leg at the leg's end: paths so far coloured by leader, robots,
    object, the leader's goal highlighted."""
    panels = _panels(run)
    n = len(panels)
    cols = min(n, 3 if n <= 9 else 4)
    rows = math.ceil(n / cols)
    fig = new_figure(PANEL_INCHES * cols, PANEL_INCHES * rows + 0.5)
    axes = fig.subplots(rows, cols, squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_axis_off()
            continue
        p = panels[k]
        color = agent_color(run, p.leg.leader)
        draw_workspace(ax, run, goal=goal_of(run, p.leg), goal_color=color, fontsize=6.5,
                       avoid=pair_segment(run, p.sample))
        if p.sample > 0:
            draw_paths(ax, run, p.sample, fade_before=p.fade_before)
        draw_pair(ax, run, p.sample, leader=p.leg.leader)
        letter = chr(ord("a") + k) if k < 26 else str(k + 1)
        ax.set_title(f"({letter}) {p.title}", fontsize=8.5, color=color)
        inner_x, inner_y = k + cols < n, k % cols > 0  # another panel below / to the left
        ax.tick_params(labelsize=7, labelbottom=not inner_x, labelleft=not inner_y)
        if inner_x:
            ax.set_xlabel("")
        if inner_y:
            ax.set_ylabel("")
    fig.suptitle(f"{run.name}: the run leg by leg (faint: earlier legs; bold outline: leader)", fontsize=10)
    fig.legend(handles=pair_legend_handles(run), loc="outside lower center", ncols=2 * len(run.agents),
               fontsize=8)
    return fig


def _fit_paths(ax: Axes, run: RunData) -> None:
    """Widen the view beyond the arena where a path leaves it: the whole arena and every path show."""
    (x0, y0), (x1, y1) = run.bounds
    xs = np.concatenate([run.x[a] for a in run.agents])
    ys = np.concatenate([run.y[a] for a in run.agents])
    xs, ys = xs[np.isfinite(xs)], ys[np.isfinite(ys)]
    if len(xs):
        pad = 0.04 * max(x1 - x0, y1 - y0)
        lo_x, hi_x = ax.get_xlim()
        lo_y, hi_y = ax.get_ylim()
        ax.set_xlim(min(lo_x, float(xs.min()) - pad), max(hi_x, float(xs.max()) + pad))
        ax.set_ylim(min(lo_y, float(ys.min()) - pad), max(hi_y, float(ys.max()) + pad))


def trajectory_figure(run: RunData) -> Figure:
    """The whole run on one workspace plot: paths by leader, start and end poses, arrivals."""
    fig = new_figure(7.5, 7.0)
    ax = fig.subplots()
    last = len(run.t) - 1
    draw_workspace(ax, run, services=True, avoid=pair_segment(run, last))
    draw_paths(ax, run, last)
    _fit_paths(ax, run)
    size = glyph_size(run)
    for a in run.agents:
        ax.add_patch(Polygon(robot_outline(float(run.x[a][0]), float(run.y[a][0]), float(run.theta[a][0]), size),
                             closed=True, fill=False, ec=agent_color(run, a), lw=1.5, zorder=7))
    draw_pair(ax, run, last, leader=run.agents[int(run.leader[last])] if run.leader[last] >= 0 else None)
    for leg in run.legs:
        if leg.arrival is not None:
            ax.plot(run.x[leg.leader][leg.end_sample], run.y[leg.leader][leg.end_sample], "X", ms=7,
                    color=agent_color(run, leg.leader), mec="k", mew=0.6, zorder=8)
    handles = pair_legend_handles(run) + [
        Line2D([], [], marker="^", ls="", mfc="none", mec="0.3", label="start pose"),
        Line2D([], [], marker="^", ls="", color="0.3", label="end pose"),
        Line2D([], [], marker="X", ls="", color="0.3", mec="k", label="leader's arrival"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_title(f"{run.name}: whole run, {run.t[-1] - run.t[0]:.1f} s, {len(run.legs)} legs")
    return fig
