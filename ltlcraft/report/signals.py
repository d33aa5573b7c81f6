"""Time-series figures: forces and funnels, the synchronisation detector, and the mode timeline."""
from __future__ import annotations

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ltlcraft.report.data import NO_LEADER, RunData, decimate
from ltlcraft.report.draw import (
    AGENT_STYLES,
    agent_color,
    has_data,
    mode_color,
    new_figure,
    no_data,
    shade_leaders,
    spans,
    stride,
)
from ltlcraft.trace import Provide
from ltlcraft.vocab import EventKind

MAX_MARKERS = 400


def funnel_violations(run: RunData) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices where the true F leaves (F_d, F_d + ρ_f) and where |T_f| reaches ρ_τ."""
    with np.errstate(invalid="ignore"):
        f_bad = (run.F <= run.F_d) | (run.F >= run.F_d + run.rho_f)
        t_bad = np.abs(run.T_f) >= run.rho_tau
    f_ok = np.isfinite(run.F) & np.isfinite(run.F_d) & np.isfinite(run.rho_f)
    t_ok = np.isfinite(run.T_f) & np.isfinite(run.rho_tau)
    return np.flatnonzero(f_bad & f_ok), np.flatnonzero(t_bad & t_ok)


def _mark(ax, t: np.ndarray, v: np.ndarray, bad: np.ndarray, label: str) -> None:
    if len(bad):
        keep = bad[decimate(len(bad), MAX_MARKERS)]
        ax.plot(t[keep], v[keep], "x", color="#d62728", ms=5, label=f"{label} ({len(bad)} samples)", zorder=5)


def forces_figure(run: RunData) -> Figure:
    """F inside its funnel [F_d, F_d + ρ_f], T_f inside ±ρ_τ, and each robot's lateral force."""
    fig = new_figure(10.0, 8.0)
    ax_f, ax_t, ax_n = fig.subplots(3, 1, sharex=True)
    idx = stride(run)
    t = run.t[idx]
    f_bad, t_bad = funnel_violations(run)
    for ax in (ax_f, ax_t, ax_n):
        shade_leaders(ax, run)
    if has_data(run.F):
        ax_f.fill_between(t, run.F_d[idx], run.F_d[idx] + run.rho_f[idx], color="0.6", alpha=0.3, lw=0,
                          label="funnel F_d … F_d + ρ_f(t)")
        ax_f.plot(t, run.F_d[idx], color="0.3", lw=1.0, ls="--", label="F_d")
        ax_f.plot(t, run.F_d[idx] + run.rho_f[idx], color="0.3", lw=1.0, ls=":", label="F_d + ρ_f(t)")
        ax_f.plot(t, run.F[idx], color="k", lw=0.9, label="F (true axial force)")
        _mark(ax_f, run.t, run.F, f_bad, "funnel violated")
        ax_f.legend(loc="upper right", fontsize=8, ncols=3)
    else:
        no_data(ax_f, "axial force F")
    ax_f.set_ylabel("axial force (N)")
    if has_data(run.T_f):
        ax_t.fill_between(t, -run.rho_tau[idx], run.rho_tau[idx], color="0.6", alpha=0.3, lw=0,
                          label="funnel ±ρ_τ(t)")
        ax_t.plot(t, run.T_f[idx], color="k", lw=0.9, label="T_f (true follower joint torque)")
        _mark(ax_t, run.t, run.T_f, t_bad, "funnel violated")
        ax_t.legend(loc="upper right", fontsize=8, ncols=3)
    else:
        no_data(ax_t, "follower torque T_f")
    ax_t.set_ylabel("torque (N·m)")
    if any(has_data(v) for v in run.lateral.values()):
        for k, a in enumerate(run.agents):
            ax_n.plot(t, run.lateral[a][idx], color=agent_color(run, a), lw=0.8, ls=AGENT_STYLES[k % len(AGENT_STYLES)],
                      label=f"lateral force at {a} (sensed)")
        ax_n.legend(loc="upper right", fontsize=8, ncols=len(run.agents))
    else:
        no_data(ax_n, "lateral force")
    ax_n.set_ylabel("lateral force (N)")
    ax_n.set_xlabel("time (s)")
    for e in run.events_of(EventKind.CONTACT_LOST):
        for ax in (ax_f, ax_t, ax_n):
            ax.axvline(e.t, color="#d62728", lw=1.5)
        ax_n.annotate(f"contact lost ({getattr(e, 'reason', '') or '?'})", (e.t, 0.0),
                      xycoords=("data", "axes fraction"),
                      xytext=(-4, 4), textcoords="offset points", ha="right", va="bottom", color="#d62728",
                      fontsize=8)
    ax_f.set_title("Contact forces and the follower's prescribed-performance funnels (background: who leads)")
    return fig


def sync_figure(run: RunData) -> Figure:
    """The detector statistic C_ML with its threshold, the true spin ends and the detections."""
    fig = new_figure(10.0, 6.0)
    ax, ax_e = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    shade_leaders(ax, run)
    idx = stride(run, 6000)
    c = np.where(run.c_ml[idx] > 0, run.c_ml[idx], np.nan)  # 0: the detector is not running
    if has_data(c):
        ax.semilogy(run.t[idx], c, color="k", lw=0.8, label="C_ML (follower's detector; gaps: not running)")
    else:
        no_data(ax, "detector statistic c_ml")
    ax.axhline(run.threshold, color="#d62728", ls="--", lw=1.0, label=f"threshold N a_min²/8 = {run.threshold:.2f} N²")
    for e in run.events_of(EventKind.SPIN_START):
        ends = [s for s in run.events_of(EventKind.SPIN_END) if s.agent == e.agent and s.t >= e.t]
        ax.axvspan(e.t, ends[0].t if ends else run.t[-1], color=agent_color(run, e.agent), alpha=0.15, lw=0)
    for leg in run.legs:
        if leg.spin_end is not None:
            ax.axvline(leg.spin_end, color=agent_color(run, leg.leader), lw=1.2)
        if leg.detected is not None:
            ax.axvline(leg.detected, color="k", lw=1.0, ls=":")
    errs = [(leg.detected, 1000.0 * leg.sync_error, leg.leader) for leg in run.legs if leg.sync_error is not None]
    for td, err, leader in errs:
        ax_e.plot([td, td], [0, err], color=agent_color(run, leader), lw=1.2)
        ax_e.plot(td, err, "o", color=agent_color(run, leader), ms=5)
    ax_e.axhline(0, color="0.5", lw=0.8)
    if not errs:
        no_data(ax_e, "sync detection")
    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(color="0.5", alpha=0.3, label="leader spins (colour: spinner)"),
                Line2D([], [], color="0.3", lw=1.2, label="true spin end"),
                Line2D([], [], color="k", lw=1.0, ls=":", label="detected spin end t̂_sync")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    ax.set_ylabel("C_ML (N²)")
    ax.set_title("Implicit synchronisation: the follower detects the leader's spin in its lateral force")
    ax_e.set_ylabel("t̂ − t (ms)")
    ax_e.set_xlabel("time (s)")
    return fig


def timeline_figure(run: RunData) -> Figure:
    """Gantt bars of leadership and of each agent's mode, services marked, and C_i at each election."""
    fig = new_figure(10.0, 6.5)
    ax, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1.3))
    rows = ["leader", *run.agents]
    for start, stop, code in spans(run.t, run.leader):
        if code != NO_LEADER:
            ax.broken_barh([(start, stop - start)], (len(rows) - 1 - 0.35, 0.7),
                           color=agent_color(run, run.agents[code]))
    for k, a in enumerate(run.agents):
        y = len(rows) - 2 - k
        for start, stop, code in spans(run.t, run.mode[a]):
            if code != NO_LEADER:  # a sample without a mode
                ax.broken_barh([(start, stop - start)], (y - 0.35, 0.7), color=mode_color(run.modes[code]))
        provides = [e for e in run.events if isinstance(e, Provide) and e.agent == a]
        for j, e in enumerate(provides):
            ax.plot(e.t, y + 0.42, "v", color="k", ms=6, zorder=4)
            ax.annotate(e.service, (e.t, y + 0.42), xytext=(2, 4 + 8 * (j % 2)),
                        textcoords="offset points", fontsize=7, rotation=20)
    ax.set_yticks(range(len(rows)), rows[::-1])
    ax.set_ylim(-0.6, len(rows) - 0.4)
    used = sorted({run.modes[c] for a in run.agents for c in np.unique(run.mode[a]) if c != NO_LEADER},
                  key=run.modes.index)
    handles: list[Artist] = [Patch(color=mode_color(m), label=m) for m in used]
    handles += [Patch(color=agent_color(run, a), label=f"{a} leads") for a in run.agents]
    handles.append(Line2D([], [], marker="v", ls="", color="k", label="service provided"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    ax.set_title("Leadership and modes per agent")
    _criteria(ax_c, run)
    ax_c.set_xlabel("time (s)")
    ax_c.set_xlim(run.t[0], run.t[-1] + 0.03 * (run.t[-1] - run.t[0]))  # room for the last label
    return fig


def _criteria(ax, run: RunData) -> None:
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
                ax.plot(x, c.value, "*", color="k", ms=9)
            drawn = True
    if drawn:
        handles: list[Artist] = [Patch(color=agent_color(run, a), label=f"C of {a}") for a in run.agents]
        handles.append(Line2D([], [], marker="*", ls="", color="k", label="won the election"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    else:
        no_data(ax, "racing criterion")
    ax.set_ylabel("C_i (s)")
    ax.set_title("Racing criterion C_i = W1·distance + W2·N_i at each election", fontsize=10)
