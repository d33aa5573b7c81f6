"""ltlcraft: LTL missions for two robots that carry one object without exchanging messages."""
from __future__ import annotations

__version__ = "0.1.0"
