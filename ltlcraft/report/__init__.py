"""Figures (matplotlib, Agg) and the self-contained HTML run report: `build_report(trace, out_dir)`.

`build_report` is imported on first use, so that `ltlcraft.report.data` (the legs table of
`ltlcraft run --no-report`) does not pull in matplotlib.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ltlcraft.report.build import build_report

__all__ = ["build_report"]


def __getattr__(name: str) -> Any:
    if name == "build_report":
        return importlib.import_module("ltlcraft.report.build").build_report
    msg = f"module 'ltlcraft.report' has no attribute {name!r}"
    raise AttributeError(msg)


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
