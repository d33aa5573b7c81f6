"""How every figure is sized, lettered and written: the paper presets, fonts, panel labels, formats.

A figure is drawn at the width it is printed at (a single column of 3.5 in, or a double column
of 7 in), so a font size in points here is the size on paper; nothing is drawn below `MIN_FONT`
points. Figures are written as PNG (at `FigureStyle.dpi`), PDF or SVG, each with fixed metadata,
so the same trace gives the same bytes.
"""
from __future__ import annotations

import io
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, cast

import matplotlib
from matplotlib.figure import Figure

MIN_FONT = 8.0  # pt at printed size: the smallest text on any figure


class ImageFormat(StrEnum):
    """The file formats figures are written in: a raster one and two vector ones."""

    PNG = "png"
    PDF = "pdf"
    SVG = "svg"


class PaperSize(StrEnum):
    """Printed widths: one column of a two-column paper, or the whole page width."""

    COLUMN = "column"
    PAGE = "page"

    @property
    def inches(self) -> float:
        """The printed width in inches."""
        return 3.5 if self is PaperSize.COLUMN else 7.0


# Sizes in points at the printed width; the PDF embeds TrueType (Type 42) fonts, as journals ask;
# the SVG's ids come from a fixed salt so that they are the same on every run.
RC: dict[str, Any] = {
    "font.size": 8.0, "axes.titlesize": 9.0, "axes.labelsize": 8.0, "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0, "legend.fontsize": 8.0, "legend.title_fontsize": 8.0, "figure.titlesize": 9.0,
    "axes.linewidth": 0.6, "lines.linewidth": 1.0, "xtick.major.width": 0.6, "ytick.major.width": 0.6,
    "xtick.major.size": 2.5, "ytick.major.size": 2.5, "legend.handlelength": 1.6, "legend.borderaxespad": 0.3,
    "pdf.fonttype": 42, "svg.fonttype": "path", "svg.hashsalt": "ltlcraft", "axes.titlepad": 3.0,
}
METADATA = {ImageFormat.PNG: {"Software": None}, ImageFormat.PDF: {"Creator": None, "Producer": None,
                                                                   "CreationDate": None},
            ImageFormat.SVG: {"Creator": None, "Date": None}}


@dataclass(frozen=True, slots=True)
class FigureStyle:
    """What the caller chose: the printed width, the raster resolution, and which legs the
    per-leg figures (snapshots, synchronisation zooms) show (None: all of them)."""

    size: PaperSize = PaperSize.PAGE
    dpi: int = 200
    legs: frozenset[int] | None = None

    @property
    def width(self) -> float:
        """The figure's width in inches."""
        return self.size.inches

    def columns(self, n: int, page: int = 3) -> int:
        """How many panels go side by side: `page` across a page, two across a column, at most `n`."""
        return max(1, min(n, page if self.size is PaperSize.PAGE else 2))

    def shows(self, leg: int) -> bool:
        """Whether leg number `leg` (1-based) is among the chosen ones."""
        return self.legs is None or leg in self.legs


@contextmanager
def paper_style() -> Iterator[None]:
    """Draw and save inside this, so every text and line takes the paper sizes of `RC`."""
    with matplotlib.rc_context(cast("Any", RC)):  # matplotlib types its keys as one Literal
        yield


def panel_label(k: int) -> str:
    """The letter of panel k (0-based): a … z, then aa, ab, … az, ba, … as spreadsheet columns."""
    out = ""
    k += 1
    while k:
        k, r = divmod(k - 1, 26)
        out = chr(ord("a") + r) + out
    return out


def figure_bytes(fig: Figure, fmt: ImageFormat, dpi: int) -> bytes:
    """The figure in `fmt` (PNG at `dpi`), with no timestamps or version strings inside."""
    buf = io.BytesIO()
    with paper_style():
        fig.savefig(buf, format=fmt.value, dpi=dpi, metadata=METADATA[fmt])
    return buf.getvalue()


_LEGS = re.compile(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?")


def parse_legs(text: str) -> frozenset[int]:
    """`1-5,8` as {1, 2, 3, 4, 5, 8}: leg numbers (from 1) and inclusive ranges, comma-separated;
    ValueError with the offending part otherwise."""
    legs: set[int] = set()
    for part in text.split(","):
        m = _LEGS.fullmatch(part)
        if m is None:
            msg = f"expected leg numbers and ranges such as 1-5,8, got {part.strip()!r} in {text!r}"
            raise ValueError(msg)
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) else lo
        if lo < 1 or hi < lo:
            msg = f"expected legs from 1 and ranges low-high with low <= high, got {part.strip()!r}"
            raise ValueError(msg)
        legs.update(range(lo, hi + 1))
    return frozenset(legs)
