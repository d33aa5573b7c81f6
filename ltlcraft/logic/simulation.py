"""Direct-simulation reduction (placeholder while the real one is written)."""
from __future__ import annotations

from ltlcraft.logic.buchi import Buchi


def reduce(aut: Buchi) -> Buchi:
    return aut
