"""Co-simulation speed and physical limits: the paper mission's speed and memory on both engines,
sweep throughput, and per seed the limits each run kept (re-derived from the recorded poses and
velocities).

    python bench/sim.py [--duration 120] [--repeat 3] [--profile] [--seeds 5] [--no-speed]
                        [--sweep-runs 12] [--engines python,fast]

Prints a table, one row per engine and configuration (dt, trace sample rate): simulated span, CPU
and wall time (best of --repeat), × real time on CPU time (the machine may be shared) and on wall
time, µs per step, peak traced memory of a 30 s run, and trace bytes per simulated second. The row
"1.0 ms, 1 Hz" shows the cost of the loop alone, without writing samples. The fast engine's
first run loads numba's cache (not counted: best of --repeat). Then the sweep table: `ltlcraft
sweep`'s own task runner (simulate, verify, measure) on --sweep-runs paper runs per engine and
worker count: wall seconds, runs per minute and simulated seconds per wall second.

The second table runs the mission's own cycles (two for the paper) once per seed and prints max
|φ_l| and |φ_f| (the leader's and the follower's joint, degrees), the largest lateral force, the
largest |r| in each mode, the largest |du/dt| and |dr/dt| of the actual velocities, the closest
approach of a footprint to a wall, the mission time and the simulated seconds per CPU second,
then the limits they are held to. Reference (this machine kind, shared, issue 12): paper seeds
0-4 all within the limits, mission time 214 s, ~60-90x real time. Never asserted by tests.

Speed reference (this machine kind, 2 cores shared at load average ~7, so CPU time swings by
±20 %; best of two bench runs each): before the plant clock (wheels, poses and contact state
in generator locals) 15.3 µs a step at 1 ms / 100 Hz (65x), 12.2 µs at 1 Hz, 18.9 µs at 2 ms;
after it 12.9 µs (78x), 11.1 µs and 16.6 µs. Deterministic (callgrind, instructions a step, the
first 10 s of the paper mission with its fixed costs): 91.3k before, 86.8k after.
Controllers' hot path (`Controller.act` called directly, observations unpacked once, plain
tuples from the plant's clock and the mode handlers, the claim detector written out), main vs
this, run alternately, best of two bench runs each at load ~6.5, CPU time: 12.87 -> 10.80 µs a
step at 1 ms / 100 Hz (77.7x -> 92.6x), 9.63 -> 8.10 µs at 1 Hz, 16.38 -> 14.92 µs at 2 ms
(122x -> 134x); callgrind between 10 s and 40 s of the paper mission, seed 0: 76.3k -> 65.4k
instructions a step (-14 %). The 2.7 µs a step between the 100 Hz and the 1 Hz rows is writing
the samples, mostly `SampleEncoder` (ltlcraft.trace.write).
Samples finished a batch at a time on their bytes (NumPy: zeros stripped, small numbers in
repr's form, bad numbers found) and kept as blocks, main vs this, two bench runs each (best of
3), alternately, at load ~5-6, CPU time: 10.14, 9.71 -> 10.19, 9.81 µs a step at 1 ms / 100 Hz
(the ~0.3 µs saved is inside the noise), 13.98, 13.87 -> 12.82, 12.50 µs at 2 ms; callgrind
between 10 s and 40 s of the paper mission, seed 0, 1 ms / 100 Hz: 65.2k -> 61.9k instructions
a step (-5 %: 33k instructions less a recorded sample). The encoder alone on the 21,410 samples
of paper seed 0 (CPU, best of 3): 15.0 -> 8.3 µs a sample (.jsonl), 18.7 -> 11.1 (.jsonl kept
in memory, as sweeps do), 3.5 -> 2.6 (.npz), 31.3 -> 23-24 (.jsonl.gz: now mostly gzip). Peak
traced memory +1.4 MiB: the batch of 500 samples (bounded, whatever the run's length).
The script measures the checkout it sits in (a worktree's code, not the installed ltlcraft).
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # measure this checkout, not whichever ltlcraft is installed

from ltlcraft.mission.product import synthesize  # noqa: E402
from ltlcraft.mission.spec import load_mission  # noqa: E402
from ltlcraft.sim.backend import RunOptions, run  # noqa: E402
from ltlcraft.sim.envelope import trace_envelope  # noqa: E402
from ltlcraft.sim.fast.jit import AVAILABLE  # noqa: E402
from ltlcraft.sweep.engine import Task, run_task, run_tasks  # noqa: E402
from ltlcraft.sweep.params import run_seed  # noqa: E402
from ltlcraft.trace import MODES, read_trace  # noqa: E402


def _once(mission, plans, out: Path, duration: float, engine: str) -> tuple[float, float, float]:
    """(CPU seconds, wall seconds, simulated seconds) of one run."""
    c0, t0 = time.process_time(), time.perf_counter()
    res = run(mission, plans, RunOptions(out, duration=duration, cycles=10**6, engine=engine))
    return time.process_time() - c0, time.perf_counter() - t0, res.t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "specs" / "paper.yaml"))
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="print the top functions of one run")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 of the limits table (0: none)")
    ap.add_argument("--no-speed", action="store_true", help="only the limits table")
    ap.add_argument("--sweep-runs", type=int, default=12, help="runs per engine and worker count (0: no sweep table)")
    ap.add_argument("--engines", default="python,fast", help="engines to measure (comma-separated)")
    args = ap.parse_args(argv)
    args.engines = [e for e in args.engines.split(",") if e != "fast" or AVAILABLE]
    base = load_mission(args.spec)
    plans = synthesize(base)
    if not args.no_speed:
        _speed(base, plans, args)
        if args.sweep_runs:
            _sweeps(base, args)
    if args.seeds:
        _limits(base, plans, args.seeds)
    return 0


def _limits(mission, plans, seeds: int) -> None:
    """One full run per seed; the physical envelope of each, then the limits."""
    head = (f"{'seed':>4} {'phi_l':>6} {'phi_f':>6} {'lat N':>6} "
            + " ".join(f"{'r ' + m:>9}" for m in MODES)
            + f" {'du/dt':>6} {'dr/dt':>6} {'wall m':>7} {'time s':>7} {'x real':>7} {'end':>12}")
    print(head)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "trace.jsonl"
        for seed in range(seeds):
            c0 = time.process_time()
            res = run(mission, plans, RunOptions(out, seed=seed))
            cpu = time.process_time() - c0
            trace = read_trace(out)
            env = trace_envelope(mission, trace.columns)
            cols = [trace.columns.agents.index(a) for a in env.agents]
            lead = trace.columns.leader
            is_leader = np.stack([lead == c for c in cols], axis=1)
            modes = trace.columns.mode[:, cols]
            joint = np.degrees(np.abs(env.joint))
            r_by_mode = [np.abs(env.r[modes == k]).max(initial=0.0) for k in range(len(MODES))]
            print(f"{seed:4d} {joint[is_leader].max():6.1f} {joint[~is_leader].max():6.1f} "
                  f"{np.abs(env.lateral).max():6.2f} " + " ".join(f"{v:9.2f}" for v in r_by_mode)
                  + f" {np.abs(env.du).max():6.2f} {np.abs(env.dr).max():6.2f} {env.wall.min():7.3f} "
                  f"{res.t:7.1f} {res.t / cpu:7.1f} {res.reason:>12}")
    lim = mission.agents[0].robot
    print(f"limits: joint {np.degrees(lim.joint_limit):.0f} deg, lateral {env.lateral_bound(mission):.2f} N, "
          f"r {lim.max_turn_rate:g} rad/s, du/dt {lim.max_accel:g} m/s², dr/dt {lim.max_turn_accel:g} rad/s², "
          f"wall >= 0 m, mission time <= 300 s")


def _speed(base, plans, args) -> None:
    """The speed table: one row per engine and (dt, sample rate)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "trace.jsonl"
        for engine in args.engines:
            for dt, rate in ((0.001, 100.0), (0.001, 1.0), (0.002, 100.0)):
                sim = dataclasses.replace(base.simulation, dt=dt, sample_rate=rate)
                mission = dataclasses.replace(base, simulation=sim)
                runs = [_once(mission, plans, out, args.duration, engine) for _ in range(args.repeat)]
                cpu, wall, span = min(r[0] for r in runs), min(r[1] for r in runs), runs[0][2]
                size = out.stat().st_size
                tracemalloc.start()
                _once(mission, plans, out, min(args.duration, 30.0), engine)
                peak = tracemalloc.get_traced_memory()[1]
                tracemalloc.stop()
                rows.append((engine, dt, rate, span, cpu, wall, 1e6 * cpu / (span / dt), peak / 2**20,
                             size / span / 1024))
            if args.profile:
                prof = cProfile.Profile()
                prof.runcall(_once, base, plans, out, 30.0, engine)
                pstats.Stats(prof, stream=sys.stdout).sort_stats("tottime").print_stats(15)
    print(f"{'engine':>7} {'dt (ms)':>8} {'samples (Hz)':>12} {'simulated (s)':>14} {'CPU (s)':>8} {'wall (s)':>9} "
          f"{'x real (CPU)':>13} {'x real (wall)':>14} {'us/step':>8} {'peak MiB':>9} {'trace KiB/s':>12}")
    for engine, dt, rate, span, cpu, wall, us, mib, kib in rows:
        print(f"{engine:>7} {dt * 1e3:8.1f} {rate:12g} {span:14.1f} {cpu:8.2f} {wall:9.2f} {span / cpu:13.1f} "
              f"{span / wall:14.1f} {us:8.2f} {mib:9.2f} {kib:12.1f}")


def _sweeps(base, args) -> None:
    """The sweep table: the sweep's task runner per engine and worker count (wall clock)."""
    print(f"{'engine':>7} {'workers':>7} {'runs':>5} {'wall (s)':>9} {'runs/min':>9} {'sim s / wall s':>15} "
          f"{'all certified':>14}")
    for engine in args.engines:
        for workers in (1, 2):
            tasks = [Task(base, i, run_seed(base.simulation.seed, i), engine=engine) for i in range(args.sweep_runs)]
            if engine == "fast":
                run_task(tasks[0])                  # load numba's cache in this process first
            t0 = time.perf_counter()
            records = list(run_tasks(tasks, workers=workers))
            wall = time.perf_counter() - t0
            simulated = sum(r.mission_time for r in records)
            ok = sum(r.success for r in records)
            print(f"{engine:>7} {workers:7d} {len(records):5d} {wall:9.1f} {60 * len(records) / wall:9.1f} "
                  f"{simulated / wall:15.0f} {ok:>8d}/{len(records)}")


if __name__ == "__main__":
    raise SystemExit(main())
