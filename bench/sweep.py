"""Sweep throughput: runs per minute of the same small sweep on each engine (printed only).

Each engine runs the same tasks (and must return the same records: checked, not timed).

    python bench/sweep.py [--spec specs/paper.yaml] [--runs 8] [--duration 60] [--workers 1 2]
                          [--dask] [--fault bias ...]
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

from ltlcraft.mission.examples import DEFAULT_SPEC
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.faults import parse_fault
from ltlcraft.sweep.engine import Task, run_tasks
from ltlcraft.sweep.params import parse_vary, run_seed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=DEFAULT_SPEC)
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per run")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--dask", action="store_true", help="also a Dask LocalCluster with 2 worker processes")
    ap.add_argument("--fault", action="append", default=[])
    args = ap.parse_args()
    mission = load_mission(args.spec)
    mission = replace(mission, simulation=replace(mission.simulation, duration=args.duration))
    ranges = (parse_vary("simulation.noise.scale=1:3"),)
    faults = tuple(parse_fault(f) for f in args.fault)
    tasks = [Task(mission, i, run_seed(0, i), ranges, faults) for i in range(args.runs)]

    engines: list[tuple[str, dict]] = [(f"local, {w} worker{'s' * (w > 1)}", {"workers": w}) for w in args.workers]
    cluster = None
    if args.dask:
        from dask.distributed import LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None)
        engines.append(("dask LocalCluster, 2 processes", {"scheduler": cluster.scheduler_address}))
    rows = []
    reference = None
    try:
        for name, kw in engines:
            t = time.perf_counter()
            records = run_tasks(tasks, **kw)
            dt = time.perf_counter() - t
            reference = reference or records
            rows.append((name, dt, 60 * len(tasks) / dt, args.runs * args.duration / dt, records == reference))
    finally:
        if cluster is not None:
            cluster.close()
    print(f"{args.runs} runs of {args.duration:g} simulated s, {args.spec}, noise 1x-3x"
          + (f", faults {', '.join(args.fault)}" if args.fault else ""))
    print(f"{'engine':<34} {'wall s':>8} {'runs/min':>9} {'x real time':>12} {'same records':>13}")
    for name, dt, rpm, speed, same in rows:
        print(f"{name:<34} {dt:>8.1f} {rpm:>9.1f} {speed:>12.1f} {same!s:>13}")


if __name__ == "__main__":
    main()
