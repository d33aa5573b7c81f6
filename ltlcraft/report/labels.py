"""Labels that move out of each other's way: each one is offered a few positions around the point
it names, and after the layout is fixed the first position that overlaps no other text (nor the
points it must keep clear, such as the object) is kept.

Placement is measured on the drawn figure (the renderer's own text extents), so it holds at any
printed size and font; the labels are left out of the layout, so moving them changes nothing else.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.text import Annotation, Text
from matplotlib.transforms import Bbox

# A place for a label: the data point it is anchored at, the (dx, dy) offset in points from there,
# and its horizontal and vertical alignment.
HAlign = Literal["left", "center", "right"]
VAlign = Literal["bottom", "center", "top"]
Spot = tuple[tuple[float, float], float, float, HAlign, VAlign]


def around_disc(center: tuple[float, float], radius: float, gap: float = 2.0) -> tuple[Spot, ...]:
    """Places just outside a disc (`gap` points off its rim): above, below, right, left, then the
    four diagonals."""
    cx, cy = center
    d = radius / 2 ** 0.5
    g = gap / 2 ** 0.5
    return (((cx, cy + radius), 0, gap, "center", "bottom"), ((cx, cy - radius), 0, -gap, "center", "top"),
            ((cx + radius, cy), gap, 0, "left", "center"), ((cx - radius, cy), -gap, 0, "right", "center"),
            ((cx + d, cy + d), g, g, "left", "bottom"), ((cx - d, cy + d), -g, g, "right", "bottom"),
            ((cx + d, cy - d), g, -g, "left", "top"), ((cx - d, cy - d), -g, -g, "right", "top"))


def stacked(xy: tuple[float, float], step: float, levels: int) -> tuple[Spot, ...]:
    """Places above a point at 0, 1, … `levels` − 1 steps of `step` points (labels on a time axis),
    each to the right of the point, then to its left."""
    sides: tuple[tuple[float, HAlign], ...] = ((1.0, "left"), (-1.0, "right"))
    return tuple((xy, side * 2.0, 2.0 + step * k, ha, "bottom") for k in range(levels) for side, ha in sides)


@dataclass
class _Movable:
    text: Annotation
    spots: tuple[Spot, ...]
    keep_clear: np.ndarray  # data points (n, 2) the label must not cover


@dataclass
class LabelPlacer:
    """Collects movable labels while a figure is drawn; `settle(fig)` places them once it is done."""

    items: list[_Movable] = field(default_factory=list)

    def add(self, ax: Axes, text: str, spots: Sequence[Spot], *, keep_clear: np.ndarray | None = None,
            **kwargs: object) -> Annotation:
        """A label at the first of `spots` for now (the others are tried by `settle`), keeping
        clear of the data points `keep_clear`; `kwargs` style the text."""
        xy, dx, dy, ha, va = spots[0]
        ann = ax.annotate(text, xy, xytext=(dx, dy), textcoords="offset points", ha=ha, va=va,
                          annotation_clip=False, **kwargs)  # type: ignore[arg-type]
        ann.set_in_layout(False)
        clear = np.empty((0, 2)) if keep_clear is None else np.asarray(keep_clear, dtype=float).reshape(-1, 2)
        self.items.append(_Movable(ann, tuple(spots), clear))
        return ann

    def settle(self, fig: Figure) -> None:
        """Lay the figure out, then move each label to its first position that overlaps no text
        placed so far and stays inside its axes; a label with no such position takes the one with
        the least overlap."""
        if not self.items:
            return
        fig.draw_without_rendering()
        renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
        mine = {id(m.text) for m in self.items}
        taken = [t.get_window_extent(renderer) for t in visible_texts(fig) if id(t) not in mine]
        for m in self.items:
            ax = m.text.axes
            frame = Bbox(ax.get_window_extent(renderer) if ax is not None else fig.bbox)
            clear = (ax.transData.transform(m.keep_clear) if ax is not None and len(m.keep_clear)
                     else np.empty((0, 2)))
            best: tuple[float, Spot] | None = None
            for spot in m.spots:
                _move(m.text, spot)
                box = m.text.get_window_extent(renderer)
                cost = (sum(_overlap(box, other) for other in taken) + _outside(box, frame)
                        + 25.0 * int(_covers(box.expanded(1.1, 1.2), clear)))
                if best is None or cost < best[0]:
                    best = (cost, spot)
                if cost == 0.0:
                    break
            assert best is not None
            _move(m.text, best[1])
            taken.append(m.text.get_window_extent(renderer))


def _move(text: Annotation, spot: Spot) -> None:
    xy, dx, dy, ha, va = spot
    text.xy = xy
    text.xyann = (dx, dy)
    text.set_horizontalalignment(ha)
    text.set_verticalalignment(va)


def _overlap(a: Bbox, b: Bbox) -> float:
    """Area (px²) two boxes share."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def _outside(box: Bbox, frame: Bbox) -> float:
    """Area (px²) of `box` outside `frame`, counted double: a label must stay in its panel."""
    return 2.0 * (box.width * box.height - _overlap(box, frame))


def _covers(box: Bbox, points: np.ndarray) -> bool:
    if not len(points):
        return False
    x, y = points[:, 0], points[:, 1]
    return bool(((x >= box.x0) & (x <= box.x1) & (y >= box.y0) & (y <= box.y1)).any())


def visible_texts(fig: Figure) -> list[Text]:
    """Every text the figure draws: its own texts and legends, and per axes the title, axis
    labels, texts and annotations, legend entries and the tick labels inside the view limits."""
    texts: list[Text] = [*fig.texts]
    legends = [*fig.legends]
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
        legend = ax.get_legend()
        if legend is not None:
            legends.append(legend)
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            eps = 1e-9 * max(1.0, abs(hi - lo))
            for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                if tick.get_visible() and lo - eps <= tick.get_loc() <= hi + eps:
                    texts += [tick.label1, tick.label2]
    for legend in legends:
        if legend.get_visible():
            texts += [*legend.get_texts(), legend.get_title()]
    return [t for t in texts if t.get_visible() and t.get_text().strip()]
