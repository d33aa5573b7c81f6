"""Shared drawing: agent and mode colours, the workspace with its regions, robot glyphs, paths.

Figures are plain `matplotlib.figure.Figure` objects on their own Agg canvas: no pyplot, no display,
no global figure registry to leak between reports, and no `matplotlib.use`, so importing the report
never changes a library user's backend.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from matplotlib.patheffects import withStroke
from matplotlib.ticker import MaxNLocator

from ltlcraft.report.data import NO_LEADER, RunData, decimate
from ltlcraft.report.labels import LabelPlacer, around_disc
from ltlcraft.report.style import MIN_FONT, FigureStyle
from ltlcraft.vocab import Mode

# The paper's colours (green for Agent-A, blue for Agent-G); a mission has exactly two agents.
AGENT_COLORS = ("#2ca02c", "#1f77b4")
AGENT_STYLES = ("-", "--")
# Mode colours stay clear of the agents' green and blue (a test keeps them apart), so a mode bar
# never reads as "this agent leads": warm hues, a grey and a brown.
MODE_COLORS = {Mode.LEAD: "#d62728", Mode.ALIGN: "#ff9f1c", Mode.SPIN: "#c51b8a", Mode.WAIT: "#bdbdbd",
               Mode.FOLLOW: "#8c6d31"}
PATH_POINTS = 1500
HALO = [withStroke(linewidth=2.0, foreground="white")]  # keeps a label readable over a path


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


def draw_workspace(ax: Axes, run: RunData, placer: LabelPlacer, *, goal: str | None = None,
                   goal_color: str = "k", services: bool = True,
                   keep_clear: np.ndarray | None = None) -> dict[str, Circle]:
    """Arena box, obstacles and regions to scale, each region labelled with its name (and services) by `placer`,
    clear of the other labels and of the points `keep_clear`; `goal` filled. Returns the region
    discs by name (the animation recolours them)."""
    (x0, y0), (x1, y1) = run.bounds
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.0, ec="0.3"))
    pad = 0.04 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 5, 10]))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    draw_obstacles(ax, run)
    discs = {}
    for r in run.regions:
        is_goal = r.name == goal
        disc = discs[r.name] = Circle(r.center, r.radius, fc=goal_color if is_goal else "0.85",
                                      alpha=0.6 if is_goal else 1.0, ec=goal_color if is_goal else "0.4",
                                      lw=1.6 if is_goal else 0.6, zorder=1)
        ax.add_patch(disc)
        label = r.name
        if services and r.services:
            label += " " + "; ".join(",".join(ss) for _, ss in r.services)
        placer.add(ax, label, around_disc(r.center, r.radius), keep_clear=keep_clear, zorder=5,
                   fontweight="bold" if is_goal else "normal", path_effects=HALO)
    return discs


def draw_obstacles(ax: Axes, run: RunData) -> None:
    """The mission's obstacles to scale, filled dark grey under everything else."""
    for o in run.mission.obstacles:
        shape = (Circle(o.vertices[0], o.radius) if o.is_circle else Polygon(np.asarray(o.vertices), closed=True))
        shape.set(fc="0.45", ec="0.2", lw=0.6, zorder=0.5)
        ax.add_patch(shape)


def pair_points(run: RunData, i: int, n: int = 12) -> np.ndarray:
    """Points along the object at sample `i` (between the two robots): what region labels avoid."""
    a, b = run.agents[0], run.agents[-1]
    k = np.linspace(0.0, 1.0, n)[:, None]
    p, q = np.array([run.x[a][i], run.y[a][i]]), np.array([run.x[b][i], run.y[b][i]])
    return p + k * (q - p)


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
    """Both robots at sample `i` to scale — the footprint disc (`robot.radius`) with a triangle
    along the heading inside it — and the object as a bar between them."""
    xs = [float(run.x[a][i]) for a in run.agents]
    ys = [float(run.y[a][i]) for a in run.agents]
    ax.plot(xs, ys, color="0.15", lw=3.0, solid_capstyle="round", zorder=6)
    mission = run.header.mission
    for a in run.agents:
        x, y, radius = float(run.x[a][i]), float(run.y[a][i]), mission.agent(a).robot.radius
        color = agent_color(run, a)
        ax.add_patch(Circle((x, y), radius, fc=color, alpha=0.25, ec=color, lw=0.8, zorder=5))
        size = 0.9 * radius if radius > 0 else glyph_size(run)   # a point robot keeps a readable glyph
        ax.add_patch(Polygon(robot_outline(x, y, float(run.theta[a][i]), size), closed=True, fc=color, ec="k",
                             lw=2.0 if a == leader else 0.8, zorder=7))


def legend_columns(handles: Sequence[Artist], style: FigureStyle, most: int = 4) -> int:
    """How many legend columns fit across the figure: entries are about 0.55 em per character
    plus the handle and the gaps (~30 pt), at the legend's 8 pt."""
    longest = max((len(str(h.get_label())) for h in handles), default=1)
    return max(1, min(most, len(handles), int(style.width * 72 / (0.55 * MIN_FONT * longest + 30))))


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


LEADER_SHADE = 0.09  # opacity of the background that shows who leads


def shade_leaders(ax: Axes, run: RunData) -> None:
    """Shade the time axis by who led (the agents' colours, faint; `leader_handles` is its legend)."""
    for start, stop, code in spans(run.t, run.leader):
        if code != NO_LEADER:
            ax.axvspan(start, stop, color=leader_color(code), alpha=LEADER_SHADE, lw=0)


def legend_below(fig: Figure, axes: list[Axes], extra: list[Artist], style: FigureStyle) -> None:
    """One legend under the figure for the labelled lines of `axes` and `extra` entries."""
    handles: list[Artist] = []
    seen: set[str] = set()
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in seen:
                seen.add(label)
                handles.append(h)
    handles += extra
    fig.legend(handles=handles, loc="outside lower center", ncols=legend_columns(handles, style))


def leader_handles(run: RunData) -> list[Artist]:
    """Legend entries for `shade_leaders`."""
    return [Patch(color=agent_color(run, a), alpha=2 * LEADER_SHADE, label=f"background: {a} leads")
            for a in run.agents]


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
