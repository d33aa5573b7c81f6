"""Executors of plans: `execute(mission, plans, options)` writes a trace with the chosen backend.

The built-in backend is the co-simulation ("cosim"); another executor (e.g. a ROS 2 bridge) plugs
in by adding an object with the `Backend` protocol to `BACKENDS`. Every backend writes the same
trace format (`ltlcraft.trace`).
"""
from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from ltlcraft.errors import SpecError
from ltlcraft.mission import validate
from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan
from ltlcraft.sim.faults import Fault, describe
from ltlcraft.sim.outcome import Outcome
from ltlcraft.sim.world import simulate
from ltlcraft.trace import TraceWriter
from ltlcraft.trace.model import SIMULATED, Event, TraceHeader
from ltlcraft.vocab import EndReason

if TYPE_CHECKING:
    from ltlcraft.verify import VerifyResult


@dataclass(frozen=True, slots=True)
class RunOptions:
    """Where and how long to run: trace path, seed, suffix cycles and horizon (None: the mission's
    `simulation` values), an optional progress callback `(simulated seconds, legs done)` and one
    that hears each event as it happens (a backend may call it or not; the trace has them all), the
    backend's name, resolved faults to inject (`ltlcraft.sim.faults.resolve`), and whether to
    keep the trace in memory as it is written (`Outcome.trace`: no reading it back), and the
    co-simulation's engine (`ENGINES`). The trace's format follows `out`'s name (`.jsonl`,
    `.jsonl.gz`, `.npz`); with no `out` it is only kept in memory (`keep` is then required)."""

    out: Path | None
    seed: int | None = None
    cycles: int | None = None
    duration: float | None = None
    progress: Callable[[float, int], None] | None = None
    on_event: Callable[[Event], None] | None = None
    backend: str = SIMULATED
    faults: tuple[Fault, ...] = ()
    keep: bool = False
    engine: str = "auto"

    def __post_init__(self) -> None:
        if self.out is None and not self.keep:
            msg = "RunOptions: a run with no trace file (out=None) must keep its trace (keep=True)"
            raise ValueError(msg)


#: The co-simulation's engines: the reference loop ("python", `ltlcraft.sim.world`), its compiled
#: twin ("fast", `ltlcraft.sim.fast`: needs numba, the `fast` extra; the same trace) and "auto",
#: the compiled one where numba is installed and its kernels are compiled, else the reference.
ENGINES = ("auto", "python", "fast")


class Backend(Protocol):
    """An executor of two agents' plans that records a trace at `options.out`."""

    def __call__(self, mission: Mission, plans: Mapping[str, Plan], options: RunOptions) -> Outcome: ...


def check_mission(mission: Mission, plans: Mapping[str, Plan]) -> None:
    """What any backend needs: a mission that holds to every rule (`ltlcraft.mission.validate`,
    the same rules `compile` applies to a file) and a plan for each agent."""
    validate.check(mission)
    for a in mission.agents:
        if a.name not in plans:
            msg = f"no plan for agent {a.name}"
            raise SpecError(msg)


def header(mission: Mission, plans: Mapping[str, Plan], seed: int, backend: str,
           faults: Sequence[Fault] = ()) -> TraceHeader:
    """The trace header of a run: the mission and plans, seed, step, sample rate, backend, faults."""
    return TraceHeader(mission, dict(plans), seed, mission.simulation.dt, mission.simulation.sample_rate,
                       backend, tuple(describe(f) for f in faults))


def cosim(mission: Mission, plans: Mapping[str, Plan], options: RunOptions) -> Outcome:
    """The built-in backend: the two-unicycle co-simulation of `ltlcraft.sim.world`."""
    check_mission(mission, plans)
    sim = mission.simulation
    seed = sim.seed if options.seed is None else options.seed
    cycles = sim.cycles if options.cycles is None else options.cycles
    duration = sim.duration if options.duration is None else options.duration
    if not math.isfinite(duration) or duration <= 0:
        msg = f"duration must be a positive number of seconds, got {duration}"
        raise SpecError(msg)
    fast = compiled(options.engine)
    with TraceWriter(options.out, header(mission, plans, seed, SIMULATED, options.faults), keep=options.keep) as writer:
        if fast:
            from ltlcraft.sim.fast.run import simulate as compiled_simulate

            outcome = compiled_simulate(mission, plans, writer, seed=seed, cycles=cycles, duration=duration,
                                        progress=options.progress, faults=options.faults, on_event=options.on_event)
        else:
            outcome = simulate(mission, plans, writer, seed=seed, cycles=cycles, duration=duration,
                               progress=options.progress, faults=options.faults, on_event=options.on_event)
        writer.close(outcome.reason)
    return dataclasses.replace(outcome, samples=writer.n_samples, events=writer.n_events,
                               trace=writer.trace() if options.keep else None)


def compiled(engine: str) -> bool:
    """Whether a run with this `RunOptions.engine` goes through the compiled loop: "fast" always
    (SpecError without numba), "auto" where numba is installed and the kernels are compiled
    already (a run never waits a minute for them unasked: a sweep compiles them first, `warm`),
    "python" never; SpecError for an unknown engine."""
    from ltlcraft.sim.fast.jit import AVAILABLE, cold

    if engine not in ENGINES:
        msg = f"unknown engine {engine!r} (known: {', '.join(ENGINES)})"
        raise SpecError(msg)
    if engine == "fast":
        if not AVAILABLE:
            msg = "the fast engine needs numba: pip install 'ltlcraft[fast]' (or use --engine python)"
            raise SpecError(msg)
        return True
    return engine == "auto" and AVAILABLE and not cold()


def compiles(engine: str) -> bool:
    """Whether `warm` would compile the kernels for this engine now (numba installed, the kernels
    not cached for this version, the engine not "python")."""
    from ltlcraft.sim.fast.jit import AVAILABLE, cold

    compiled(engine)                            # an unknown engine, or fast without numba: SpecError
    return engine != "python" and AVAILABLE and cold()


def warm(mission: Mission, plans: Mapping[str, Plan], engine: str) -> bool:
    """Compile the fast engine's kernels now, unless they are cached or the engine is "python"
    (a few simulated steps of `mission`; about a minute of CPU once per version): a sweep, whose
    runs repay it many times, does it before its workers start, so they load the kernels instead
    of each compiling them. Whether it compiled."""
    if not compiles(engine):
        return False
    with tempfile.TemporaryDirectory(prefix="ltlcraft-warm-") as tmp:
        cosim(mission, plans, RunOptions(Path(tmp) / "warm.npz", duration=10 * mission.simulation.dt, engine="fast"))
    return True


#: Registered executors by name; `RunOptions.backend` picks one.
BACKENDS: dict[str, Backend] = {SIMULATED: cosim}


def run(mission: Mission, plans: Mapping[str, Plan], options: RunOptions) -> Outcome:
    """Execute with the backend named in `options` and report how the run ended."""
    try:
        backend = BACKENDS[options.backend]
    except KeyError:
        msg = f"unknown backend {options.backend!r} (known: {', '.join(sorted(BACKENDS))})"
        raise SpecError(msg) from None
    return backend(mission, plans, options)


@dataclass(frozen=True, slots=True)
class Execution:
    """A finished run: its trace file and how it ended; `verify()` and `report(out)` use the trace."""

    trace: Path
    outcome: Outcome

    @property
    def reason(self) -> EndReason:
        """How the run ended."""
        return self.outcome.reason

    @property
    def legs(self) -> int:
        """Legs arrived."""
        return self.outcome.legs

    @property
    def violations(self) -> int:
        """PPC steps with |ξ| ≥ 1."""
        return self.outcome.violations

    @property
    def samples(self) -> int:
        """Samples in the trace."""
        return self.outcome.samples

    @property
    def events(self) -> int:
        """Events in the trace."""
        return self.outcome.events

    def verify(self, mission: Mission | None = None, *, min_cycles: int = 2, infer: bool = False) -> VerifyResult:
        """`ltlcraft.verify.verify_trace` of this run's trace."""
        from ltlcraft.verify import verify_trace

        return verify_trace(self.trace, mission, min_cycles=min_cycles, infer=infer)

    def report(self, out: str | os.PathLike[str], *, gif: bool = False) -> Path:
        """Write the figures and report.html of this run into `out`; the page's path."""
        from ltlcraft.report.build import build_report

        return build_report(self.trace, out, gif=gif)


def execute(mission: Mission, plans: Mapping[str, Plan], options: RunOptions) -> Execution:
    """Execute with the backend named in `options`: the trace written and how the run ended."""
    if options.out is None:
        msg = "execute needs a trace file (RunOptions.out); use run() for a trace kept in memory only"
        raise ValueError(msg)
    return Execution(options.out, run(mission, plans, options))
