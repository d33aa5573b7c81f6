"""Shared drawing: agent colours, the workspace with its regions, robot glyphs, paths, PNG output.

Figures are plain `matplotlib.figure.Figure` objects on their own Agg canvas: no pyplot, no display,
no global figure registry to leak between reports, and no `matplotlib.use`, so importing the report
never changes a library user's backend.
"""
from __future__ import annotations

import io
import math
from collections.abc import Iterable

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle
from matplotlib.ticker import MaxNLocator

from ltlcraft.report.data import NO_LEADER, RunData, decimate
from ltlcraft.vocab import Mode

# The paper's colours first (green for Agent-A, blue for Agent-G), then matplotlib's cycle.
AGENT_COLORS = ("#2ca02c", "#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2")
AGENT_STYLES = ("-", "--", ":", "-.")
MODE_COLORS = {Mode.LEAD: "#d62728", Mode.ALIGN: "#ff7f0e", Mode.SPIN: "#9467bd", Mode.WAIT: "#bcbd22",
               Mode.FOLLOW: "#17becf"}
PATH_POINTS = 1500


def agent_color(run: RunData, agent: str) -> str:
    """The agent's colour, fixed by its position in the mission so every figure agrees."""
    return AGENT_COLORS[run.agents.index(agent) % len(AGENT_COLORS)]


def mode_color(mode: Mode) -> str:
    """The colour of an agent mode."""
    return MODE_COLORS[mode]


def new_figure(width: float, height: float) -> Figure:
    """A figure on an Agg canvas, without pyplot, so drawing needs no display and keeps no global state."""
    fig = Figure(figsize=(width, height), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig: Figure) -> bytes:
    """The figure as PNG (no timestamp metadata, so the same run gives the same bytes)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    k = 0.0 if not ab.any() else float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + k * ab)))


def _label_place(center: tuple[float, float], radius: float, bounds: tuple[tuple[float, float], tuple[float, float]],
                 avoid: tuple[tuple[float, float], tuple[float, float]] | None) -> tuple[float, float, str, str]:
    """Where a region's label goes: above, else below, left or right of its disc; the first side
    that stays in the arena and clear of the `avoid` segment (the object), else the clearest one."""
    (x0, y0), (x1, y1) = bounds
    scale = max(x1 - x0, y1 - y0) / 4.0
    cx, cy = center
    gap = 1.3 * radius
    sides = [  # anchor x, y, ha, va, label centre
        (cx, cy + gap, "center", "bottom", (cx, cy + gap + 0.12 * scale)),
        (cx, cy - gap, "center", "top", (cx, cy - gap - 0.12 * scale)),
        (cx - gap, cy, "right", "center", (cx - gap - 0.2 * scale, cy)),
        (cx + gap, cy, "left", "center", (cx + gap + 0.2 * scale, cy)),
    ]
    inside = [s for s in sides if x0 + 0.2 * scale <= s[4][0] <= x1 - 0.2 * scale
              and y0 + 0.12 * scale <= s[4][1] <= y1 - 0.12 * scale] or sides
    if avoid is None:
        return inside[0][:4]
    a, b = np.asarray(avoid[0], float), np.asarray(avoid[1], float)
    clear = [_segment_distance(np.asarray(s[4]), a, b) for s in inside]
    good = [s for s, c in zip(inside, clear, strict=True) if c > 0.3 * scale]
    return (good[0] if good else inside[int(np.argmax(clear))])[:4]


def draw_workspace(ax: Axes, run: RunData, *, goal: str | None = None, goal_color: str = "k",
                   services: bool = True, fontsize: float = 8.0,
                   avoid: tuple[tuple[float, float], tuple[float, float]] | None = None) -> dict[str, Circle]:
    """Arena box and regions to scale, each labelled with its name (and services) clear of the
    `avoid` segment; `goal` filled. Returns the region discs by name (the animation recolours them)."""
    (x0, y0), (x1, y1) = run.bounds
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.2, ec="0.3"))
    pad = 0.04 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 5, 10]))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    discs = {}
    for r in run.regions:
        is_goal = r.name == goal
        disc = discs[r.name] = Circle(r.center, r.radius, fc=goal_color if is_goal else "0.85",
                                      alpha=0.6 if is_goal else 1.0, ec=goal_color if is_goal else "0.4",
                                      lw=2.0 if is_goal else 0.8, zorder=1)
        ax.add_patch(disc)
        label = r.name
        if services and r.services:
            label += "\n" + "; ".join(",".join(ss) for _, ss in r.services)
        x, y, ha, va = _label_place(r.center, r.radius, run.bounds, avoid)
        ax.text(x, y, label, ha=ha, va=va, fontsize=fontsize, zorder=5, linespacing=1.0,
                multialignment="center", fontweight="bold" if is_goal else "normal")
    return discs


def pair_segment(run: RunData, i: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """The object at sample `i`: the segment between the first two robots."""
    a, b = run.agents[0], run.agents[-1]
    return (float(run.x[a][i]), float(run.y[a][i])), (float(run.x[b][i]), float(run.y[b][i]))


def robot_outline(x: float, y: float, theta: float, size: float) -> np.ndarray:
    """An isosceles triangle pointing along `theta`, centred on the mid-axle point."""
    body = np.array([[size, 0.0], [-0.6 * size, 0.55 * size], [-0.6 * size, -0.55 * size]])
    c, s = math.cos(theta), math.sin(theta)
    return body @ np.array([[c, s], [-s, c]]) + (x, y)


def glyph_size(run: RunData) -> float:
    """Robot glyph size in metres: a fixed fraction of the workspace, so it reads at any scale."""
    (x0, y0), (x1, y1) = run.bounds
    return 0.035 * max(x1 - x0, y1 - y0)


def draw_pair(ax: Axes, run: RunData, i: int, *, leader: str | None = None) -> None:
    """Both robots at sample `i` as oriented triangles and the object as a bar between them."""
    xs = [float(run.x[a][i]) for a in run.agents]
    ys = [float(run.y[a][i]) for a in run.agents]
    ax.plot(xs, ys, color="0.15", lw=3.0, solid_capstyle="round", zorder=6)
    size = glyph_size(run)
    for a in run.agents:
        ax.add_patch(Polygon(robot_outline(float(run.x[a][i]), float(run.y[a][i]), float(run.theta[a][i]), size),
                             closed=True, fc=agent_color(run, a), ec="k", lw=2.0 if a == leader else 0.8,
                             zorder=7))


def leader_color(code: int) -> str:
    """The colour of the agent with this leader code (grey for no leader)."""
    return AGENT_COLORS[code % len(AGENT_COLORS)] if code != NO_LEADER else "#7f7f7f"


def path_pieces(run: RunData, idx: np.ndarray, cut: int | None = None) -> list[tuple[int, int, int]]:
    """The decimated path `idx` split where the leader changes (and at sample `cut`), as
    (first, last, leader code) positions in `idx`; a piece ends where the next one starts."""
    codes = run.leader[idx]
    starts = {0, *(np.flatnonzero(np.diff(codes)) + 1).tolist()}
    if cut is not None and 0 < (k := int(np.searchsorted(idx, cut))) < len(idx):
        starts.add(k)
    ordered = sorted(starts)
    pieces = [(a, b, int(codes[a])) for a, b in zip(ordered, [*ordered[1:], len(idx) - 1], strict=True) if b > a]
    return pieces or [(0, 0, int(codes[0]))]


def path_lines(ax: Axes, run: RunData, idx: np.ndarray, pieces: list[tuple[int, int, int]]) -> list[
        tuple[Line2D, str, int, int]]:
    """One line per agent and piece, coloured by who led, agents told apart by line style."""
    lines = []
    for k, a in enumerate(run.agents):
        for first, last, code in pieces:
            (line,) = ax.plot(run.x[a][idx[first:last + 1]], run.y[a][idx[first:last + 1]], lw=1.4,
                              color=leader_color(code), ls=AGENT_STYLES[k % len(AGENT_STYLES)], zorder=3)
            lines.append((line, a, first, last))
    return lines


def draw_paths(ax: Axes, run: RunData, upto: int, *, fade_before: int = 0) -> None:
    """Each robot's path over samples [0, upto], coloured by who led; the part before sample
    `fade_before` is drawn faint."""
    idx = decimate(upto + 1, PATH_POINTS)
    for line, _, first, _ in path_lines(ax, run, idx, path_pieces(run, idx, fade_before)):
        if idx[first] < fade_before:
            line.set_alpha(0.35)


def pair_legend_handles(run: RunData) -> list[Line2D]:
    """Legend entries: who led (path colour) and which robot a path belongs to (line style)."""
    handles = [Line2D([], [], color=agent_color(run, a), lw=2, label=f"{a} leads") for a in run.agents]
    handles += [Line2D([], [], color="0.3", lw=1.4, ls=AGENT_STYLES[k % len(AGENT_STYLES)],
                       label=f"path of {a}") for k, a in enumerate(run.agents)]
    return handles


def shade_leaders(ax: Axes, run: RunData) -> None:
    """Shade the time axis by who led (the agents' colours, faint)."""
    for start, stop, code in spans(run.t, run.leader):
        if code != NO_LEADER:
            ax.axvspan(start, stop, color=AGENT_COLORS[code % len(AGENT_COLORS)], alpha=0.08, lw=0)


def spans(t: np.ndarray, codes: np.ndarray) -> Iterable[tuple[float, float, int]]:
    """Maximal runs of equal `codes` as (start time, end time, code)."""
    if len(codes) == 0:
        return []
    cut = np.flatnonzero(np.diff(codes)) + 1
    starts = np.concatenate([[0], cut])
    stops = np.concatenate([cut, [len(codes) - 1]])
    return [(float(t[a]), float(t[b]), int(codes[a])) for a, b in zip(starts, stops, strict=True)]


def no_data(ax: Axes, what: str) -> None:
    """Mark an empty panel, so a missing trace field shows as such rather than as a blank plot."""
    ax.text(0.5, 0.5, f"no {what} in this trace", transform=ax.transAxes, ha="center", va="center",
            color="0.4")


def has_data(values: np.ndarray) -> bool:
    """Whether any value is finite (missing trace fields are read as NaN)."""
    return bool(np.isfinite(values).any())


def stride(run: RunData, limit: int = 4000) -> np.ndarray:
    """Sample indices for time-series plots of long runs."""
    return decimate(len(run.t), limit)
