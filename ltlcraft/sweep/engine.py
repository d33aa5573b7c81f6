"""Run a sweep's tasks: in this process, on a local process pool, or on a Dask cluster.

`run_task` is a pure, top-level function of its `Task` (so "spawn" pools and Dask workers can
import it): the same task gives the same `RunRecord` on any engine. Engines differ only in where
the tasks run; `run_tasks` returns the records ordered by run index.
"""
from __future__ import annotations

import functools
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path

from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan
from ltlcraft.sim.faults import Fault, describe, resolve
from ltlcraft.sweep.measure import OUTCOME_OF_REASON, protocol_figures
from ltlcraft.sweep.params import Range, SweepError, apply_overrides, draw
from ltlcraft.sweep.summary import RunRecord
from ltlcraft.vocab import CheckName

OnResult = Callable[[RunRecord], None]


@dataclass(frozen=True, slots=True)
class Task:
    """One run: the base mission (duration and cycles already set), its index and seed, what to
    vary and inject, the deadlock horizon, where to keep the trace (None: a temporary file), and
    whether a failing run raises (a replay under --debug) instead of becoming an "error" record."""

    mission: Mission
    index: int
    seed: int
    ranges: tuple[Range, ...] = ()
    faults: tuple[Fault, ...] = ()
    deadlock_after: float = 60.0
    trace: str | None = None
    raise_errors: bool = False
    engine: str = "auto"


@functools.lru_cache(maxsize=8)
def _synthesize(mission: Mission) -> dict[str, Plan]:
    from ltlcraft.mission.product import synthesize

    return synthesize(mission)


def plans_for(mission: Mission, base: Mission) -> dict[str, Plan]:
    """The run's plans. They depend on the workspace, regions, goals and planner only, so the
    cache key takes the other parts from the sweep's base mission (one synthesis per process)."""
    return _synthesize(replace(mission, object=base.object, protocol=base.protocol,
                               simulation=base.simulation, controllers=base.controllers))


def run_mission(task: Task) -> tuple[dict[str, float | int], Mission, tuple[Fault, ...]]:
    """The run's drawn overrides, its concrete mission (overrides applied, its own seed) and its
    concrete faults: all from the task alone."""
    overrides = draw(task.ranges, task.seed)
    mission = apply_overrides(task.mission, overrides)
    mission = replace(mission, simulation=replace(mission.simulation, seed=task.seed))
    g = mission.controllers
    faults = resolve(task.faults, [a.name for a in mission.agents], task.seed,
                     u_limit=g.uf_max, r_limit=g.rf_max)
    return overrides, mission, faults


def run_task(task: Task) -> RunRecord:
    """Simulate, verify and measure one run. A run that fails (a bad drawn value, a crash inside
    the simulation) becomes an "error" record with the message, so one bad run cannot sink a
    thousand; `ltlcraft sweep --replay i --debug` shows its traceback."""
    from ltlcraft.sim.backend import RunOptions, run
    from ltlcraft.verify import verify_trace

    base: dict = {"index": task.index, "seed": task.seed, "overrides": {}, "faults": []}
    # an unkept run's trace stays in memory (columns, as a .npz holds them): no file nobody reads
    path = Path(task.trace) if task.trace else None
    try:
        base["overrides"], mission, faults = run_mission(task)
        base["faults"] = [describe(f) for f in faults]
        sim = mission.simulation
        result = run(mission, plans_for(mission, task.mission),
                     RunOptions(out=path, seed=task.seed, cycles=sim.cycles, duration=sim.duration,
                                faults=faults, keep=True, engine=task.engine))
        trace = result.trace  # kept as written (what reading the file gives): no second parse
        assert trace is not None
        verdict = verify_trace(trace, mission, min_cycles=sim.cycles)
        events = trace.events
    except Exception as err:
        if task.raise_errors:
            raise
        return RunRecord(**base, outcome="error", mission_time=0.0, error=f"{type(err).__name__}: {err}")
    names = [a.name for a in mission.agents]
    fig = protocol_figures(events, names, result.t)
    outcome = OUTCOME_OF_REASON[result.reason]
    failed = {c.name.value: c.count for c in verdict.checks if not c.ok}
    return RunRecord(
        **base, outcome=outcome, mission_time=round(result.t, 6),
        verdicts={a.agent: a.verdict for a in verdict.agents},
        provides=fig.provides, leads=fig.leads,
        funnel_violations=(failed.get(CheckName.CONTACT_FUNNEL_FORCE, 0)
                           + failed.get(CheckName.CONTACT_FUNNEL_TORQUE, 0)),
        sync_missed=fig.sync_missed, sync_false=fig.sync_false,
        claims_missed=fig.claims_missed, claims_false=fig.claims_false, recoveries=fig.recoveries,
        max_gap=round(fig.max_gap, 6),
        deadlock=outcome in ("completed", "timeout") and fig.max_gap >= task.deadlock_after,
        checks_failed=failed,
    )


def _inline(tasks: Sequence[Task]) -> Iterator[RunRecord]:
    return map(run_task, tasks)


def _pool(tasks: Sequence[Task], workers: int) -> Iterator[RunRecord]:
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(run_task, t) for t in tasks]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()


def _dask(tasks: Sequence[Task], scheduler: str) -> Iterator[RunRecord]:
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise SweepError("--scheduler needs Dask: pip install 'ltlcraft[dask]'") from None
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError) as err:
        raise SweepError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({err})") from None
    with client:
        futures = client.map(run_task, tasks, pure=False)
        try:
            for fut in dask_completed(futures):
                yield fut.result()
        finally:
            client.cancel(futures)


def default_workers() -> int:
    """The number of cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def run_tasks(tasks: Sequence[Task], *, workers: int = 1, scheduler: str | None = None,
              on_result: OnResult | None = None) -> list[RunRecord]:
    """Run every task (Dask when `scheduler` is given, else a pool of `workers` processes, or this
    process for one worker) and return the records by run index; `on_result` sees each as it lands."""
    if scheduler is not None:
        stream = _dask(tasks, scheduler)
    elif workers > 1 and len(tasks) > 1:
        stream = _pool(tasks, min(workers, len(tasks)))
    else:
        stream = _inline(tasks)
    records = []
    for rec in stream:
        records.append(rec)
        if on_result is not None:
            on_result(rec)
    return sorted(records, key=lambda r: r.index)
