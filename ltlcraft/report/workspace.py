"""Workspace figures: the paper's Fig. 1 (one panel per leadership leg) and the whole trajectory."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from ltlcraft.report.data import Leg, RunData, goal_of
from ltlcraft.report.draw import (
    agent_color,
    draw_pair,
    draw_paths,
    draw_workspace,
    glyph_size,
    legend_columns,
    new_figure,
    pair_legend_handles,
    pair_points,
    robot_outline,
)
from ltlcraft.report.labels import LabelPlacer
from ltlcraft.report.style import FigureStyle, panel_label


@dataclass(frozen=True, slots=True)
class _Panel:
    """One snapshot: the pair at `sample`, paths before `fade_before` faint, `leg`'s goal filled."""

    sample: int
    fade_before: int
    leg: Leg
    title: str


def _panels(run: RunData, style: FigureStyle) -> list[_Panel]:
    """The start (the paper's Fig. 1(a)) unless legs were chosen, then each chosen leg at its end."""
    first = run.legs[0]
    panels = []
    if style.legs is None:
        title = f"start: {first.leader} → {goal_of(run, first) or '?'}\nt = {run.t[0]:.1f} s"
        panels.append(_Panel(0, 0, first, title))
    for leg in run.legs:
        if not style.shows(leg.index):
            continue
        service = f" ({leg.service})" if leg.service else ""
        status = f"arrived t = {leg.arrival:.1f} s" if leg.arrival is not None else f"no arrival (t = {leg.end:.1f} s)"
        panels.append(_Panel(leg.end_sample, int(run.t.searchsorted(leg.start)), leg,
                             f"leg {leg.index}: {leg.leader} → {goal_of(run, leg) or '?'}{service}\n{status}"))
    return panels


def region_legend_handles(run: RunData) -> list[Artist]:
    """Legend entries for the discs: a region, and the leader's goal filled in the leader's colour."""
    handles: list[Artist] = [Patch(fc="0.85", ec="0.4", lw=0.6, label="region")]
    handles += [Patch(fc=agent_color(run, a), alpha=0.6, ec=agent_color(run, a), label=f"goal of {a}")
                for a in run.agents]
    return handles


def snapshots_figure(run: RunData, style: FigureStyle) -> Figure:
    """The start and one panel per chosen leg at the leg's end: paths so far coloured by leader,
    robots, object, the leader's goal filled; panels lettered (a), (b), … (z), (aa), …"""
    panels = _panels(run, style)
    if not panels:
        msg = f"none of the chosen legs is in this run (it has legs 1-{len(run.legs)})"
        raise ValueError(msg)
    n = len(panels)
    cols = style.columns(n, 3)
    rows = math.ceil(n / cols)
    side = style.width / cols
    fig = new_figure(style.width, side * 1.1 * rows + 0.45)
    axes = fig.subplots(rows, cols, squeeze=False)
    placer = LabelPlacer()
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_axis_off()
            continue
        p = panels[k]
        color = agent_color(run, p.leg.leader)
        draw_workspace(ax, run, placer, goal=goal_of(run, p.leg), goal_color=color, services=False,
                       keep_clear=pair_points(run, p.sample))
        if p.sample > 0:
            draw_paths(ax, run, p.sample, fade_before=p.fade_before)
        draw_pair(ax, run, p.sample, leader=p.leg.leader)
        ax.set_title(f"({panel_label(k)}) {p.title}", color=color, fontsize=8, loc="left")
        inner_x, inner_y = k + cols < n, k % cols > 0  # another panel below / to the left
        ax.tick_params(labelbottom=not inner_x, labelleft=not inner_y)
        if inner_x:
            ax.set_xlabel("")
        if inner_y:
            ax.set_ylabel("")
    handles = pair_legend_handles(run) + region_legend_handles(run)
    fig.legend(handles=handles, loc="outside lower center", ncols=legend_columns(handles, style))
    placer.settle(fig)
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


def trajectory_figure(run: RunData, style: FigureStyle) -> Figure:
    """The whole run on one workspace plot: paths by leader, start and end poses, arrivals."""
    fig = new_figure(style.width, 0.8 * style.width)
    ax = fig.subplots()
    last = len(run.t) - 1
    placer = LabelPlacer()
    draw_workspace(ax, run, placer, services=True, keep_clear=pair_points(run, last))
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
    fig.legend(handles=handles, loc="outside lower center", ncols=legend_columns(handles, style))
    ax.set_title(f"{run.name}: whole run, {run.t[-1] - run.t[0]:.1f} s, {len(run.legs)} legs")
    placer.settle(fig)
    return fig
