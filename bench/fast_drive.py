"""The leader's driving, reference Driver vs the compiled kernels (`ltlcraft.sim.fast.drive`), on
the calls one co-simulation makes.

    python bench/fast_drive.py [--spec specs/paper.yaml] [--duration 100] [--repeat 3]

Runs the spec's co-simulation once, recording every `Driver.begin` and `Driver.command` call of
both agents (the inputs only), then replays them (best of --repeat, CPU time): into fresh
reference Drivers, and through the kernels, `drive_command` called inside one compiled loop that
stops only where a step asks for a plan (`drive_plan` in Python, then `drive_resume`). Prints
the time a `command` call takes without its plans (plan time measured and taken off on both
sides), the plans' own time, and checks that both replays gave the same commands.

Reference (this machine kind, 2 cores shared with the fault campaign, CPU time, best of 3,
seed 0; a call is one 1 ms step, a control tick every 10th): paper 100 s (47,695 calls, 5 legs)
1336 ns a call for the reference, 64.5 ns for the kernels; office 120 s (84,873 calls, via-point
plans) 2162 vs 66.2 ns. The same commands on both paths. Never asserted by tests.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ltlcraft.mission.product import synthesize  # noqa: E402
from ltlcraft.mission.spec import load_mission  # noqa: E402
from ltlcraft.sim import agent as agent_module  # noqa: E402
from ltlcraft.sim.fast import drive as k  # noqa: E402
from ltlcraft.sim.fast.jit import njit  # noqa: E402
from ltlcraft.sim.leader import Driver  # noqa: E402
from ltlcraft.sim.world import simulate  # noqa: E402
from ltlcraft.trace.write import TraceWriter  # noqa: E402


class Recorder(Driver):
    """A reference Driver that keeps its constructor arguments and every call's inputs."""

    __slots__ = ("args", "calls")

    def __init__(self, *args: object) -> None:
        super().__init__(*args)  # type: ignore[arg-type]
        self.args = args
        self.calls: list[tuple] = []
        made.append(self)

    def begin(self, *args: object) -> None:  # type: ignore[override]
        self.calls.append(("begin", args))
        super().begin(*args)  # type: ignore[arg-type]

    def command(self, *args: object) -> tuple[float, float] | None:  # type: ignore[override]
        self.calls.append(("command", args))
        return super().command(*args)  # type: ignore[arg-type]


made: list[Recorder] = []


def segments(rec: Recorder) -> list[tuple[tuple, np.ndarray]]:
    """The calls as (begin's arguments, the commands' inputs as one (n, 7) array) per leg."""
    out: list[tuple[tuple, list]] = []
    for kind, args in rec.calls:
        if kind == "begin":
            out.append((args, []))
        elif out:
            t, x, y, theta, force, torque, *stale = args
            out[-1][1].append((t, x, y, theta, force, torque, float(bool(stale and stale[0]))))
    return [(b, np.array(rows, dtype=float).reshape(-1, 7)) for b, rows in out]


@njit
def run_kernel(s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, rows: np.ndarray,
               start: int, out: np.ndarray) -> int:
    """drive_command over rows[start:], the results into out; the row that asks for a plan, or -1."""
    for j in range(start, rows.shape[0]):
        status, u, r = k.drive_command(s, paths, offsets, route, rows[j, 0], rows[j, 1], rows[j, 2], rows[j, 3],
                                       rows[j, 4], rows[j, 5], rows[j, 6] != 0.0)
        if status == k.PLAN:
            return j
        out[j, 0], out[j, 1], out[j, 2] = status, u, r
    return -1


class Timed(Driver):
    """A reference Driver that adds up the CPU time of its plans."""

    __slots__ = ("plan_time",)

    def __init__(self, *args: object) -> None:
        super().__init__(*args)  # type: ignore[arg-type]
        self.plan_time = 0.0

    def _plan(self, *args: object) -> None:  # type: ignore[override]
        t0 = time.process_time()
        super()._plan(*args)  # type: ignore[arg-type]
        self.plan_time += time.process_time() - t0


def replay_reference(rec: Recorder, legs: list) -> tuple[float, float, int, list]:
    """CPU time of the replay, of its plans, the command calls, the results."""
    d = Timed(*rec.args)
    results = []
    n = 0
    t0 = time.process_time()
    for args, rows in legs:
        d.begin(*args)
        for t, x, y, theta, force, torque, stale in rows.tolist():
            results.append(d.command(t, x, y, theta, force, torque, stale != 0.0))
        n += len(rows)
    return time.process_time() - t0, d.plan_time, n, results


def replay_kernel(rec: Recorder, legs: list) -> tuple[float, float, int, list]:
    """As `replay_reference`, through the kernels (plan time: drive_begin, drive_plan and the resumes)."""
    template = Driver(*rec.args)  # type: ignore[arg-type]
    st, planning = k.drive_state(template), k.drive_planning(template)
    outs: list[np.ndarray] = []
    plan_time = 0.0
    n = 0
    t0 = time.process_time()
    for args, rows in legs:
        p0 = time.process_time()
        st = k.drive_begin(st, planning, *args)
        plan_time += time.process_time() - p0
        out = np.empty((len(rows), 3))
        j = 0
        while True:
            j = run_kernel(st.s, st.paths, st.offsets, st.route, rows, j, out)
            if j < 0:
                break
            p0 = time.process_time()
            t, x, y, theta = rows[j, :4]
            status = k.PLAN
            while status == k.PLAN:
                st = k.drive_plan(st, planning, float(t))
                status, u, r = k.drive_resume(st.s, st.paths, st.offsets, st.route, t, x, y, theta)
            out[j] = status, u, r
            plan_time += time.process_time() - p0
            j += 1
        outs.append(out)
        n += len(rows)
    spent = time.process_time() - t0
    results = [None if status == k.ARRIVED else (u, r) for out in outs for status, u, r in out.tolist()]
    return spent, plan_time, n, results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "specs" / "paper.yaml"))
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    mission = load_mission(a.spec)
    agent_module.Driver = Recorder  # type: ignore[misc]
    with TraceWriter(Path("/dev/null"), {}) as writer:
        outcome = simulate(mission, synthesize(mission), writer, seed=0, cycles=1, duration=a.duration)
        writer.close(outcome.reason)
    agent_module.Driver = Driver  # type: ignore[misc]
    work = [(rec, segments(rec)) for rec in made if rec.calls]
    replay_kernel(*work[0])                                     # compile (or load the cache) first
    print(f"{Path(a.spec).name}, {outcome.t:.1f} s simulated, {outcome.legs} legs; CPU time, best of {a.repeat}")
    print(f"{'path':<10} {'calls':>8} {'plans s':>8} {'ns/call':>9}  (without plans)")
    same = True
    for name, replay in (("reference", replay_reference), ("kernels", replay_kernel)):
        best = math.inf
        plans = 0.0
        calls = 0
        for _ in range(a.repeat):
            runs = [replay(rec, legs) for rec, legs in work]
            total = sum(r[0] - r[1] for r in runs)
            if total < best:
                best, plans, calls = total, sum(r[1] for r in runs), sum(r[2] for r in runs)
            if name == "reference":
                ref = [r[3] for r in runs]
            else:
                same = same and [r[3] for r in runs] == ref
        print(f"{name:<10} {calls:>8} {plans:>8.3f} {1e9 * best / calls:>9.1f}")
    print("same commands:", same)


if __name__ == "__main__":
    main()
