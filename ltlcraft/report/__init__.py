"""Figures (matplotlib, Agg) and the self-contained HTML run report."""
