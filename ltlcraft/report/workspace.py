"""Workspace figures: the paper's Fig. 1 (one panel per leadership leg) and the whole trajectory."""
from __future__ import annotations

import math

from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from ltlcraft.report.data import RunData, goal_of
from ltlcraft.report.draw import (
    agent_color,
    draw_pair,
    draw_paths,
    draw_workspace,
    glyph_size,
    new_figure,
    pair_legend_handles,
    robot_outline,
)

PANEL_INCHES = 3.4


def _leg_title(run: RunData, k: int) -> str:
    leg = run.legs[k]
    letter = chr(ord("a") + k) if k < 26 else str(k + 1)
    goal = goal_of(run, leg) or "?"
    service = f", {leg.service}" if leg.service else ""
    status = f"arrived t = {leg.arrival:.1f} s" if leg.arrival is not None else f"no arrival (t = {leg.end:.1f} s)"
    return f"({letter}) leg {leg.index}: {leg.leader} leads to {goal}{service}\n{status}"


def snapshots_figure(run: RunData) -> Figure:
    """One panel per leg at the leg's end: paths so far by leader, robots, object, goal highlighted."""
    n = len(run.legs)
    cols = min(n, 3 if n <= 9 else 4)
    rows = math.ceil(n / cols)
    fig = new_figure(PANEL_INCHES * cols, PANEL_INCHES * rows + 0.5)
    axes = fig.subplots(rows, cols, squeeze=False)
    samples_at = [int(run.t.searchsorted(leg.start)) for leg in run.legs]
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_axis_off()
            continue
        leg = run.legs[k]
        draw_workspace(ax, run, goal=goal_of(run, leg), goal_color=agent_color(run, leg.leader), fontsize=6.5)
        draw_paths(ax, run, leg.end_sample, fade_before=samples_at[k])
        draw_pair(ax, run, leg.end_sample, leader=leg.leader)
        ax.set_title(_leg_title(run, k), fontsize=8.5, color=agent_color(run, leg.leader))
        if k % cols:
            ax.set_ylabel("")
        if k + cols < n:
            ax.set_xlabel("")
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{run.name}: the run leg by leg (faint: earlier legs; bold outline: leader)", fontsize=10)
    fig.legend(handles=pair_legend_handles(run), loc="outside lower center", ncols=2 * len(run.agents),
               fontsize=8)
    return fig


def trajectory_figure(run: RunData) -> Figure:
    """The whole run on one workspace plot: paths by leader, start and end poses, arrivals."""
    fig = new_figure(7.5, 7.0)
    ax = fig.subplots()
    draw_workspace(ax, run, services=True)
    last = len(run.t) - 1
    draw_paths(ax, run, last)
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
