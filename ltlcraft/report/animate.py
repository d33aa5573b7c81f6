"""An animated GIF of the run, at most 200 frames, written with Pillow (matplotlib's own dependency;
no ffmpeg). The static workspace is drawn once and each frame only blits the moving artists, which
is ~50x faster than redrawing the figure per frame as FuncAnimation.save does."""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon
from matplotlib.text import Text
from PIL import Image

from ltlcraft.fsutil import write_atomic
from ltlcraft.report.data import RunData, decimate, goal_of, leg_at
from ltlcraft.report.draw import (
    PATH_POINTS,
    agent_color,
    draw_workspace,
    glyph_size,
    new_figure,
    pair_legend_handles,
    path_lines,
    path_pieces,
    robot_outline,
)
from ltlcraft.report.labels import LabelPlacer

MAX_FRAMES = 200
FPS = 10


def write_gif(run: RunData, path: Path, *, max_frames: int = MAX_FRAMES, fps: int = FPS) -> Path:
    """Animate the robots, the object, the paths so far and the current goal; write `path` atomically."""
    frames = decimate(len(run.t), max_frames)
    idx = np.union1d(decimate(len(run.t), PATH_POINTS), frames)
    fig = new_figure(6.4, 6.0)
    fig.set_dpi(80)
    ax = fig.subplots()
    placer = LabelPlacer()
    discs = draw_workspace(ax, run, placer, services=True)
    trails = path_lines(ax, run, idx, path_pieces(run, idx))
    (rod,) = ax.plot([], [], color="0.15", lw=3.0, solid_capstyle="round", zorder=6)
    robots = {a: Polygon(np.zeros((3, 2)), closed=True, fc=agent_color(run, a), ec="k", zorder=7) for a in run.agents}
    for robot in robots.values():
        ax.add_patch(robot)
    ax.legend(handles=pair_legend_handles(run), loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False)
    title = ax.set_title("")

    moving = sorted([line for line, *_ in trails] + [rod, *robots.values(), *discs.values(), title],
                    key=lambda artist: artist.get_zorder())
    for artist in moving:
        artist.set_animated(True)
    _pose_frame(run, int(frames[0]), 0, idx, trails, rod, robots, discs, title)  # lay out a full title
    placer.settle(fig)
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # `new_figure` draws on Agg
    canvas.draw()
    fig.set_layout_engine("none")  # keep the layout of the first draw for every frame
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for i in frames:
        _pose_frame(run, int(i), int(np.searchsorted(idx, i)), idx, trails, rod, robots, discs, title)
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        rgb = np.asarray(canvas.buffer_rgba())[:, :, :3]
        images.append(Image.fromarray(rgb).quantize(colors=128, method=Image.Quantize.FASTOCTREE,
                                                      dither=Image.Dither.NONE))
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    return write_atomic(path, buf.getvalue())


def _pose_frame(run: RunData, i: int, m: int, idx: np.ndarray, trails: list[tuple[Line2D, str, int, int]],
                rod: Line2D, robots: dict[str, Polygon], discs: dict[str, Circle], title: Text) -> None:
    """Move the artists to sample `i` (`m`: its position in the path samples `idx`)."""
    leg = leg_at(run, float(run.t[i]))
    goal = goal_of(run, leg)
    for line, a, first, last in trails:
        shown = idx[first:min(last, m) + 1] if first <= m else idx[:0]
        line.set_data(run.x[a][shown], run.y[a][shown])
    size = glyph_size(run)
    for a in run.agents:
        robots[a].set_xy(robot_outline(float(run.x[a][i]), float(run.y[a][i]), float(run.theta[a][i]), size))
        robots[a].set_linewidth(2.0 if a == leg.leader else 0.8)
    rod.set_data([run.x[a][i] for a in run.agents], [run.y[a][i] for a in run.agents])
    for name, disc in discs.items():
        disc.set_facecolor(agent_color(run, leg.leader) if name == goal else "0.85")
        disc.set_alpha(0.6 if name == goal else 1.0)
    title.set_text(f"{run.name}  t = {run.t[i]:6.1f} s  leg {leg.index}: {leg.leader} leads to {goal or '?'}")
