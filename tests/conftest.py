"""Hypothesis settings for the whole suite: no per-example deadline (a loaded 2-core CI machine
is not a correctness signal), and in CI (`CI` set) a derandomized, database-free run so a landing
never depends on which examples happened to be drawn; locally examples stay random."""
from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", parent=settings.get_profile("dev"), derandomize=True, database=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")
