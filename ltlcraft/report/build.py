"""`build_report`: a trace in, its figures (PNG, PDF or SVG) and a self-contained `report.html` out."""
from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from ltlcraft.errors import LtlcraftError
from ltlcraft.fsutil import write_atomic
from ltlcraft.report.animate import write_gif
from ltlcraft.report.data import RunData, load_run
from ltlcraft.report.figures import FIGURES, render_figure
from ltlcraft.report.html import Verification, render_html, status_of
from ltlcraft.report.style import FigureStyle, ImageFormat
from ltlcraft.verify import VerifyResult

PAGE = "report.html"
GIF = "animation.gif"


def verification_of(run: RunData, result: VerifyResult | None) -> Verification:
    """`result` if given, else `verify_trace` of the run's trace (the same `Trace` the report
    draws); 'not verified' (with the reason) when the verifier refuses the trace."""
    if result is None:
        try:
            from ltlcraft.verify import verify_trace
        except ImportError:
            return Verification(None, "not verified: the verifier (ltlcraft.verify) is not available")
        try:
            result = verify_trace(run.trace)
        except LtlcraftError as err:
            return Verification(None, f"not verified: {err}")
    return Verification(result, status_of(result))


def build_report(trace_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                 verify_result: VerifyResult | None = None, gif: bool = False, run: RunData | None = None,
                 style: FigureStyle | None = None, fmt: ImageFormat = ImageFormat.PNG,
                 progress: Callable[[str, int, int], None] | None = None) -> Path:
    """Draw the figures of the trace at `trace_path` in format `fmt` at the sizes of `style`, and
    write them and `report.html` (written last) into `out_dir`; `verify_result` is shown instead
    of verifying here, `run` is the trace's data if the caller has already loaded it, and
    `progress(file, done, total)` hears of each figure before it is drawn. Returns the page's path."""
    run = load_run(trace_path) if run is None else run
    style = FigureStyle() if style is None else style
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    for k, spec in enumerate(FIGURES):
        if progress is not None:
            progress(spec.file(fmt), k, len(FIGURES))
        figures.append(render_figure(spec, run, style, fmt))
    verification = verification_of(run, verify_result)
    for fig in figures:
        write_atomic(out / fig.file, fig.data)
    if gif:
        write_gif(run, out / GIF)
    page = out / PAGE
    write_atomic(page, render_html(run, figures, verification, gif=GIF if gif else None).encode("utf-8"))
    return page
