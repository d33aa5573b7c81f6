"""Throughput of the online monitor: `Monitor.step` calls per second after warm-up (printed only).

Goals: the example missions' and random formulas over four services; words are random services.
Reference (issue 15): at least 10⁶ steps per second in-process. Measured on this machine kind (2 cores
shared, load ~4): 2.2-5.0 million steps/s, 200-450 ns a step.

Run: python bench/monitor.py [STEPS]
"""
from __future__ import annotations

import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from strategies import random_formula

from ltlcraft.monitor import Monitor

SERVICES = ("a", "b", "c", "d")
GOALS = ("GF(a & X(b & X c))", "GF a & GF b", "G(a -> F b) & GF c", "(a U b) & G(c -> X !c)")


def _rate(goal: str, word: list[str]) -> tuple[float, int, int]:
    """Steps per second over `word` after one warm-up pass; deterministic states and table entries."""
    m = Monitor(goal, services=SERVICES)
    m.run(word)  # warm-up: every reachable (state, service) pair is now cached
    m = Monitor(goal, services=SERVICES)
    step = m.step
    t = time.perf_counter()
    for s in word:
        step(s)
    dt = time.perf_counter() - t
    return len(word) / dt, len(m.table.keys), sum(map(len, m.table.rows))


def main(steps: int = 1_000_000) -> None:
    rng = random.Random(0)
    word = [rng.choice(SERVICES) for _ in range(steps)]
    goals = [*GOALS, *(str(random_formula(rng, SERVICES, 12)) for _ in range(4))]
    print(f"{steps:,} steps per goal, random services from {', '.join(SERVICES)}; reference: >= 1,000,000 steps/s")
    print(f"{'goal':<44} {'states':>7} {'entries':>8} {'steps/s':>12} {'ns/step':>8}")
    for goal in goals:
        rate, states, entries = _rate(goal, word)
        shown = goal if len(goal) <= 44 else goal[:41] + "..."
        print(f"{shown:<44} {states:>7} {entries:>8} {rate:>12,.0f} {1e9 / rate:>8.0f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)
