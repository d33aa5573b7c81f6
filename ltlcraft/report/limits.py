"""The physical-limits figure: joints, lateral force, commanded and actual velocities, walls.

Every curve comes from `ltlcraft.sim.envelope` (re-derived from the recorded poses and actual
velocities), each against the limit the mission's robots declare.
"""
from __future__ import annotations

import math
import textwrap

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ltlcraft.report.data import RunData
from ltlcraft.report.draw import (
    AGENT_STYLES,
    agent_color,
    leader_handles,
    legend_below,
    new_figure,
    shade_leaders,
    stride,
)
from ltlcraft.report.style import MIN_FONT, FigureStyle
from ltlcraft.sim.envelope import Envelope, trace_envelope


def _bound(ax: Axes, value: float, label: str, symmetric: bool = True) -> None:
    ax.axhline(value, color="#d62728", lw=0.9, ls="--", label=label)
    if symmetric:
        ax.axhline(-value, color="#d62728", lw=0.9, ls="--")


def _per_agent(ax: Axes, run: RunData, env: Envelope, idx: np.ndarray, values: np.ndarray, what: str,
               scale: float = 1.0, t: np.ndarray | None = None) -> None:
    t = env.t[idx] if t is None else t
    for k, a in enumerate(env.agents):
        ax.plot(t, scale * values[idx, k], color=agent_color(run, a), lw=0.8,
                ls=AGENT_STYLES[k % len(AGENT_STYLES)], label=f"{what} {a}")


def limits_figure(run: RunData, style: FigureStyle) -> Figure:
    """Five panels over time: both joint deflections with ±joint limit, the lateral force with
    its bound 2T(limit)/L_min, u and r (actual solid, commanded faint) with ±limits, and each
    footprint's clearance to the nearest wall."""
    mission = run.header.mission
    env = trace_envelope(mission, run.trace.columns)
    fig = new_figure(style.width, 1.25 * style.width if style.width > 5 else 2.2 * style.width)
    axes = fig.subplots(5, 1, sharex=True)
    idx = stride(run)
    for ax in axes:
        shade_leaders(ax, run)
    ax_j, ax_n, ax_u, ax_r, ax_w = axes
    joint = min(lim.joint_limit for lim in env.limits)
    _per_agent(ax_j, run, env, idx, env.joint, "joint ψ of", math.degrees(1.0))
    _bound(ax_j, math.degrees(joint), f"±joint limit {math.degrees(joint):.0f}°")
    ax_j.set_ylabel("joint angle (°)")
    ax_n.plot(env.t[idx], env.lateral[idx], color="k", lw=0.8, label="lateral force (from the joints)")
    _bound(ax_n, env.lateral_bound(mission), f"±(T(φ̄_0) + T(φ̄_1))/L_min = {env.lateral_bound(mission):.2f} N")
    ax_n.set_ylabel("lateral force (N)")
    for ax, actual, command, limit, unit, name in (
            (ax_u, env.u, env.u_cmd, min(lim.max_speed for lim in env.limits), "m/s", "u"),
            (ax_r, env.r, env.r_cmd, min(lim.max_turn_rate for lim in env.limits), "rad/s", "r")):
        for k, a in enumerate(env.agents):
            ax.plot(env.t[idx], command[idx, k], color=agent_color(run, a), lw=0.6, alpha=0.35,
                    label=f"{name} commanded {a}")
        _per_agent(ax, run, env, idx, actual, f"{name} actual")
        _bound(ax, limit, f"±limit {limit:g} {unit}")
        ax.set_ylabel(f"{name} ({unit})")
    _per_agent(ax_w, run, env, idx, env.wall, "wall clearance of")
    _bound(ax_w, 0.0, "footprint touches a wall", symmetric=False)
    ax_w.set_ylabel("clearance (m)")
    ax_w.set_xlabel("time (s)")
    legend_below(fig, list(axes), leader_handles(run), style)
    worst = ", ".join(f"{a}: |ψ| ≤ {math.degrees(float(np.abs(env.joint[:, k]).max())):.0f}°, "
                      f"wall ≥ {float(env.wall[:, k].min()):.2f} m" for k, a in enumerate(env.agents))
    chars = int(style.width * 72 / (0.56 * MIN_FONT))  # a character is about 0.5 em wide
    fig.suptitle(textwrap.fill(f"{run.name}: physical limits ({worst})", chars), fontsize=MIN_FONT)
    return fig
