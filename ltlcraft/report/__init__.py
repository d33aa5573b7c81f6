"""Figures (matplotlib, Agg) and the self-contained HTML run report: `build_report(trace, out_dir)`."""
from __future__ import annotations

from ltlcraft.report.build import build_report

__all__ = ["build_report"]
