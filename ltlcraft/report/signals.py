"""Time-series figures: forces and funnels, the synchronisation detector, and the mode timeline."""
from __future__ import annotations

import math
import textwrap

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import LogLocator, MaxNLocator, NullFormatter

from ltlcraft.report.data import NO_LEADER, Leg, RunData, decimate, funnel_violations
from ltlcraft.report.draw import (
    AGENT_STYLES,
    agent_color,
    has_data,
    leader_handles,
    legend_below,
    legend_columns,
    mode_color,
    new_figure,
    no_data,
    shade_leaders,
    spans,
    stride,
)
from ltlcraft.report.labels import LabelPlacer, stacked
from ltlcraft.report.style import MIN_FONT, FigureStyle, panel_label
from ltlcraft.sim.sync import PEAK_DROP
from ltlcraft.trace import Provide
from ltlcraft.vocab import EventKind

MAX_MARKERS = 400
DECADES_BELOW = 1e-3  # the detector plots show C_ML down to this fraction of the threshold


def _mark(ax: Axes, t: np.ndarray, v: np.ndarray, bad: np.ndarray, label: str) -> None:
    if len(bad):
        keep = bad[decimate(len(bad), MAX_MARKERS)]
        ax.plot(t[keep], v[keep], "x", color="#d62728", ms=4, label=f"{label} ({len(bad)} samples)", zorder=5)


def forces_figure(run: RunData, style: FigureStyle) -> Figure:
    """F inside its funnel [F_d, F_d + ρ_f], T_f inside ±ρ_τ, and each robot's lateral force."""
    fig = new_figure(style.width, 5.2 if style.width > 5 else 5.6)
    ax_f, ax_t, ax_n = fig.subplots(3, 1, sharex=True)
    idx = stride(run)
    t = run.t[idx]
    f_bad, t_bad = funnel_violations(run)
    for ax in (ax_f, ax_t, ax_n):
        shade_leaders(ax, run)
    if has_data(run.F):
        ax_f.fill_between(t, run.F_d[idx], run.F_d[idx] + run.rho_f[idx], color="0.6", alpha=0.3, lw=0,
                          label="force funnel F_d … F_d + ρ_f(t)")
        ax_f.plot(t, run.F_d[idx], color="0.3", lw=0.8, ls="--", label="F_d")
        ax_f.plot(t, run.F[idx], color="k", lw=0.7, label="F (true axial force)")
        _mark(ax_f, run.t, run.F, f_bad, "outside the force funnel")
    else:
        no_data(ax_f, "axial force F")
    ax_f.set_ylabel("axial force (N)")
    if has_data(run.T_f):
        ax_t.fill_between(t, -run.rho_tau[idx], run.rho_tau[idx], color="0.75", alpha=0.5, lw=0,
                          label="torque funnel ±ρ_τ(t)", hatch="....", edgecolor="0.55")
        ax_t.plot(t, run.T_f[idx], color="0.2", lw=0.7, label="T_f (true follower joint torque)")
        _mark(ax_t, run.t, run.T_f, t_bad, "outside the torque funnel")
    else:
        no_data(ax_t, "follower torque T_f")
    ax_t.set_ylabel("torque (N·m)")
    if any(has_data(v) for v in run.lateral.values()):
        for k, a in enumerate(run.agents):
            ax_n.plot(t, run.lateral[a][idx], color=agent_color(run, a), lw=0.7, ls=AGENT_STYLES[k % len(AGENT_STYLES)],
                      label=f"lateral force at {a} (sensed)")
    else:
        no_data(ax_n, "lateral force")
    ax_n.set_ylabel("lateral force (N)")
    ax_n.set_xlabel("time (s)")
    for e in run.events_of(EventKind.CONTACT_LOST):
        for ax in (ax_f, ax_t, ax_n):
            ax.axvline(e.t, color="#d62728", lw=1.2)
        ax_n.annotate(f"contact lost ({getattr(e, 'reason', '') or '?'})", (e.t, 0.0),
                      xycoords=("data", "axes fraction"),
                      xytext=(-4, 4), textcoords="offset points", ha="right", va="bottom", color="#d62728")
    for ax in (ax_f, ax_t, ax_n):
        ax.yaxis.set_major_locator(MaxNLocator(nbins=4))
    legend_below(fig, [ax_f, ax_t, ax_n], leader_handles(run), style)
    return fig


def _sync_legs(run: RunData, style: FigureStyle) -> list[Leg]:
    """The chosen legs that ended in a spin (each one synchronisation)."""
    return [leg for leg in run.legs
            if style.shows(leg.index) and (leg.spin_start is not None or leg.spin_end is not None)]


def _detector(ax: Axes, run: RunData, lo: float, hi: float, lw: float) -> None:
    """C_ML (log scale, zero where the detector is off) and its threshold over [lo, hi]."""
    a, b = int(np.searchsorted(run.t, lo)), int(np.searchsorted(run.t, hi, side="right"))
    idx = np.arange(a, b)[decimate(b - a, 6000)] if b > a else np.arange(0)
    floor = DECADES_BELOW * run.threshold  # what lies far below the threshold is "no tone" alike
    c = np.where(run.c_ml[idx] > 0, np.maximum(run.c_ml[idx], floor), np.nan)
    if has_data(c):
        ax.semilogy(run.t[idx], c, color="k", lw=lw, label="C_ML, the follower's detector index")
        ax.set_ylim(bottom=0.5 * floor)
    else:
        no_data(ax, "detector index c_ml")
    ax.axhline(run.threshold, color="#d62728", ls="--", lw=0.9, label="threshold N a_min²/8")
    ax.yaxis.set_major_locator(LogLocator(numticks=4))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlim(lo, hi)


def _spin_span(ax: Axes, run: RunData, leg: Leg) -> None:
    start = leg.spin_start if leg.spin_start is not None else (leg.spin_end or 0.0) - run.mission.protocol.t_syn
    end = leg.spin_end if leg.spin_end is not None else start + run.mission.protocol.t_syn
    ax.axvspan(start, end, color=agent_color(run, leg.leader), alpha=0.18, lw=0)


def decision_rule(run: RunData) -> str:
    """The detector's rule in words, with this mission's numbers (sim-notes §4)."""
    m = run.mission
    return (f"Decision rule: C_ML is the Kenefic–Nuttall tone index at f_syn = {m.protocol.f_syn:g} Hz over the last "
            f"T_syn = {m.protocol.t_syn:g} s of the follower's lateral force. t̂ comes from its peak above "
            f"N a_min²/8 = {run.threshold:.3g} N² (tone > {m.controllers.detect_ratio:.0%} of the energy noise "
            f"leaves), confirmed {m.controllers.detect_confirm:g} s on by a fall of {PEAK_DROP:.0%} and 3σ.")


def sync_figure(run: RunData, style: FigureStyle) -> Figure:
    """A small strip of the detector over the whole run, then one zoom per synchronisation (the
    detector around the spin, its threshold, the true and detected spin ends), and the rule."""
    legs = _sync_legs(run, style)
    cols = style.columns(len(legs), 3)
    rows = max(1, math.ceil(len(legs) / cols))
    fig = new_figure(style.width, 1.2 + 1.55 * rows + (0.9 if style.width > 5 else 1.4))
    grid = fig.add_gridspec(1 + rows, cols, height_ratios=[0.75] + [1.0] * rows)
    strip = fig.add_subplot(grid[0, :])
    _detector(strip, run, float(run.t[0]), float(run.t[-1]), 0.4)
    shade_leaders(strip, run)
    placer = LabelPlacer()
    t_syn = run.mission.protocol.t_syn
    for k, leg in enumerate(legs):
        _spin_span(strip, run, leg)
        mark = leg.spin_end if leg.spin_end is not None else leg.spin_start
        if mark is not None:
            placer.add(strip, f"({panel_label(k)})", stacked((mark, run.threshold), 9.0, 3), fontsize=MIN_FONT)
    strip.set_title("detector over the whole run (letters: the zooms below)", loc="left")
    strip.set_xlabel("time (s)", labelpad=1)
    strip.set_ylabel("C_ML (N²)")
    for k, leg in enumerate(legs):
        ax = fig.add_subplot(grid[1 + k // cols, k % cols])
        start = leg.spin_start if leg.spin_start is not None else (leg.spin_end or 0.0) - t_syn
        ends = [v for v in (leg.spin_end, leg.detected) if v is not None]
        _detector(ax, run, start - 1.0, max(ends, default=start + t_syn) + 1.5, 0.8)
        _spin_span(ax, run, leg)
        if leg.spin_end is not None:
            ax.axvline(leg.spin_end, color=agent_color(run, leg.leader), lw=1.2)
        if leg.detected is not None:
            ax.axvline(leg.detected, color="k", lw=1.0, ls=":")
        err = "not detected" if leg.sync_error is None else f"t̂ − t = {1000 * leg.sync_error:+.0f} ms"
        ax.set_title(f"({panel_label(k)}) leg {leg.index}: {leg.leader} spins; {err}", loc="left", fontsize=MIN_FONT)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=3))
        if k % cols == 0:
            ax.set_ylabel("C_ML (N²)")
        if k + cols >= len(legs):
            ax.set_xlabel("time (s)")
    if not legs:
        no_data(fig.add_subplot(grid[1, :]), "synchronisation among the chosen legs")
    handles: list[Artist] = [*strip.get_legend_handles_labels()[0]]
    handles += [Patch(color=agent_color(run, a), alpha=0.18, label=f"{a} spins") for a in run.agents]
    handles += [Line2D([], [], color="0.3", lw=1.2, label="true spin end (colour: spinner)"),
                Line2D([], [], color="k", lw=1.0, ls=":", label="detected spin end t̂")]
    handles += leader_handles(run)
    fig.legend(handles=handles, loc="outside upper center", ncols=legend_columns(handles, style))
    chars = int(style.width * 72 / (0.56 * MIN_FONT))  # a character is about 0.5 em wide
    fig.supxlabel(textwrap.fill(decision_rule(run), chars), fontsize=MIN_FONT, ha="left", x=0.01,
                  multialignment="left")
    placer.settle(fig)
    return fig


def timeline_figure(run: RunData, style: FigureStyle) -> Figure:
    """Gantt bars of leadership and of each agent's mode, services marked, and C_i at each election."""
    fig = new_figure(style.width, 4.2 if style.width > 5 else 4.8)
    ax, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1.2))
    rows = ["leader", *run.agents]
    for start, stop, code in spans(run.t, run.leader):
        if code != NO_LEADER:
            ax.broken_barh([(start, stop - start)], (len(rows) - 1 - 0.3, 0.6),
                           color=agent_color(run, run.agents[code]))
    placer = LabelPlacer()
    for k, a in enumerate(run.agents):
        y = len(rows) - 2 - k
        for start, stop, code in spans(run.t, run.mode[a]):
            if code != NO_LEADER:  # a sample without a mode
                ax.broken_barh([(start, stop - start)], (y - 0.3, 0.6), color=mode_color(run.modes[code]))
        for e in (e for e in run.events if isinstance(e, Provide) and e.agent == a):
            ax.plot(e.t, y + 0.3, "v", color="k", ms=4, zorder=4)
            placer.add(ax, e.service, stacked((e.t, y + 0.3), 9.0, 3), fontsize=MIN_FONT, zorder=6)
    ax.set_yticks(range(len(rows)), rows[::-1])
    ax.set_ylim(-0.5, len(rows) - 0.1)
    ax.set_title("who leads, and each agent's mode", loc="left")
    used = sorted({run.modes[c] for a in run.agents for c in np.unique(run.mode[a]) if c != NO_LEADER},
                  key=run.modes.index)
    handles: list[Artist] = [Patch(color=mode_color(m), label=f"mode {m}") for m in used]
    handles += [Patch(color=agent_color(run, a), label=f"{a} leads") for a in run.agents]
    handles.append(Line2D([], [], marker="v", ls="", color="k", ms=4, label="service provided"))
    _criteria(ax_c, run)
    handles += [Patch(color=agent_color(run, a), alpha=0.8, label=f"C of {a}") for a in run.agents]
    handles.append(Line2D([], [], marker="*", ls="", color="k", label="won the election"))
    fig.legend(handles=handles, loc="outside lower center", ncols=legend_columns(handles, style))
    ax_c.set_xlabel("time (s)")
    ax_c.set_xlim(run.t[0], run.t[-1] + 0.04 * (run.t[-1] - run.t[0]))  # room for the last label
    placer.settle(fig)
    return fig


def _criteria(ax: Axes, run: RunData) -> None:
    """The racing criterion C_i of each agent at each election; the winner's marker is a star."""
    width = max(0.01 * float(run.t[-1] - run.t[0]), 1e-3)
    n = len(run.agents)
    drawn = False
    for leg in run.legs:
        if not leg.criteria:
            continue
        at = leg.detected if leg.detected is not None else leg.end
        for k, a in enumerate(run.agents):
            c = leg.criteria.get(a)
            if c is None:
                continue
            x = at + (k - (n - 1) / 2) * width
            ax.bar(x, c.value, width=width, color=agent_color(run, a), alpha=0.8)
            if a == leg.winner:
                ax.plot(x, c.value, "*", color="k", ms=6)
            drawn = True
    if not drawn:
        no_data(ax, "racing criterion")
    ax.set_ylabel("C_i (s)")
    ax.set_title("racing criterion C_i at each election", loc="left")
    ax.yaxis.set_major_locator(MaxNLocator(nbins=4))
