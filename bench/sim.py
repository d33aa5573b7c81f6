"""Co-simulation speed: simulated seconds per wall second for the paper mission, and peak memory.

    python bench/sim.py [--duration 120] [--repeat 3] [--profile]

Prints a table, one row per configuration (dt, trace sample rate): simulated span, CPU and wall
time (best of --repeat), × real time on CPU time (the machine may be shared) and on wall time,
µs per step, peak traced memory of a 30 s run, and trace bytes per simulated second. The row
"1.0 ms, 1 Hz" shows the cost of the loop alone, without writing samples. Never asserted by tests.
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


def _once(mission, plans, out: Path, duration: float) -> tuple[float, float, float]:
    """(CPU seconds, wall seconds, simulated seconds) of one run."""
    c0, t0 = time.process_time(), time.perf_counter()
    res = run(mission, plans, RunOptions(out, duration=duration, cycles=10**6))
    return time.process_time() - c0, time.perf_counter() - t0, res.t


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
        for dt, rate in ((0.001, 100.0), (0.001, 1.0), (0.002, 100.0)):
            sim = dataclasses.replace(base.simulation, dt=dt, sample_rate=rate)
            mission = dataclasses.replace(base, simulation=sim)
            runs = [_once(mission, plans, out, args.duration) for _ in range(args.repeat)]
            cpu, wall, span = min(r[0] for r in runs), min(r[1] for r in runs), runs[0][2]
            size = out.stat().st_size
            tracemalloc.start()
            _once(mission, plans, out, min(args.duration, 30.0))
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            rows.append((dt, rate, span, cpu, wall, 1e6 * cpu / (span / dt), peak / 2**20, size / span / 1024))
        if args.profile:
            prof = cProfile.Profile()
            prof.runcall(_once, base, plans, out, 30.0)
            pstats.Stats(prof, stream=sys.stdout).sort_stats("tottime").print_stats(15)
    print(f"{'dt (ms)':>8} {'samples (Hz)':>12} {'simulated (s)':>14} {'CPU (s)':>8} {'wall (s)':>9} "
          f"{'x real (CPU)':>13} {'x real (wall)':>14} {'us/step':>8} {'peak MiB':>9} {'trace KiB/s':>12}")
    for dt, rate, span, cpu, wall, us, mib, kib in rows:
        print(f"{dt * 1e3:8.1f} {rate:12g} {span:14.1f} {cpu:8.2f} {wall:9.2f} {span / cpu:13.1f} "
              f"{span / wall:14.1f} {us:8.2f} {mib:9.2f} {kib:12.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
