"""Co-simulation speed: simulated seconds per wall second for the paper mission, and peak memory.

    python bench/sim.py [--duration 120] [--repeat 3] [--profile]

Prints a table (one row per configuration): dt, simulated span, wall time (best of --repeat),
× real time, µs per step, and peak traced memory of one run. Never asserted by tests.
"""
from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import RunOptions, run

ROOT = Path(__file__).resolve().parents[1]


def _once(mission, plans, out: Path, duration: float) -> tuple[float, float]:
    t0 = time.perf_counter()
    res = run(mission, plans, RunOptions(out, duration=duration, cycles=10**6))
    return time.perf_counter() - t0, res.t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "specs" / "paper.yaml"))
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="print the top functions of one run")
    args = ap.parse_args(argv)
    base = load_mission(args.spec)
    plans = synthesize(base)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "trace.jsonl"
        for dt in (0.001, 0.002):
            mission = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, dt=dt))
            best, span = min(_once(mission, plans, out, args.duration) for _ in range(args.repeat))
            tracemalloc.start()
            _once(mission, plans, out, min(args.duration, 30.0))
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            size = out.stat().st_size
            rows.append((dt, span, best, span / best, 1e6 * best / (span / dt), peak / 2**20, size / span / 1024))
        if args.profile:
            prof = cProfile.Profile()
            prof.runcall(_once, base, plans, out, 30.0)
            pstats.Stats(prof, stream=sys.stdout).sort_stats("tottime").print_stats(15)
    print(f"{'dt (ms)':>8} {'simulated (s)':>14} {'wall (s)':>9} {'x real time':>12} {'us/step':>8} "
          f"{'peak MiB (30 s)':>16} {'trace KiB/s':>12}")
    for dt, span, wall, speed, us, mib, kib in rows:
        print(f"{dt * 1e3:8.1f} {span:14.1f} {wall:9.2f} {speed:12.1f} {us:8.2f} {mib:16.2f} {kib:12.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
