"""ltlcraft: LTL missions for two robots that carry one object without exchanging messages.

The public API, loaded lazily so that `import ltlcraft` stays cheap:
`parse`, `translate`, `load_mission`, `synthesize`, `execute`, `verify_trace`.
"""
from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_API = {
    "parse": "ltlcraft.logic.parse",
    "translate": "ltlcraft.logic.translate",
    "load_mission": "ltlcraft.mission.spec",
    "synthesize": "ltlcraft.mission.product",
    "execute": "ltlcraft.sim.backend",
    "verify_trace": "ltlcraft.verify",
}
__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    """Import the public API lazily (PEP 562), so `import ltlcraft` stays cheap for the CLI."""
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    msg = f"module 'ltlcraft' has no attribute {name!r}"
    raise AttributeError(msg)
