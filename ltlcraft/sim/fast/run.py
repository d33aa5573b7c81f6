"""`simulate`: the co-simulation through the compiled loop (`ltlcraft.sim.fast.world.run_chunk`),
the same run as `ltlcraft.sim.world.simulate` records, sample for sample and event for event.

Everything the run starts from is built by the reference code (the plant, both `Controller`s, the
noise source) and read into the kernels' vectors, so the constants are the reference's own. The
compiled loop runs a noise block (`ltlcraft.sim.physics.NOISE_BLOCK` ticks) at a time; between
blocks this module writes the samples and events it recorded, in the reference's order (a tick's
events before its sample), and calls `progress` and `on_event` (so they hear of a block's events
when it ends, not at each tick). Fault injection is compiled too (`ltlcraft.sim.fast.faults`); the
observer hook (tests of the information boundary) is the reference loop's alone.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan
from ltlcraft.sim import world as ref
from ltlcraft.sim.fast import agent as fa
from ltlcraft.sim.fast import faults as fault_kernels
from ltlcraft.sim.fast import follower, plant, world
from ltlcraft.sim.fast.noise import NoiseBlocks
from ltlcraft.sim.faults import Fault, Injector
from ltlcraft.sim.outcome import Outcome
from ltlcraft.sim.physics import Plant
from ltlcraft.trace.model import event_from_json
from ltlcraft.trace.write import SampleEncoder, TraceWriter
from ltlcraft.vocab import EndReason, EventKind

#: Rows of the sample and event buffers between two writes.
SAMPLE_ROWS = 4096
EVENT_ROWS = 256
#: Keys of the agents' planning contexts (`ltlcraft.sim.fast.agent.PLANNING`), unique in the process.
_KEYS = itertools.count()
_REASONS = (EndReason.CONTACT_LOST, EndReason.CONTACT_LOST, EndReason.CRUSHED)   # by plant code


class _Plan:
    """One agent's own plan as arrays: its waypoints' regions and services (indices into its own
    lists) and its regions' centres, and the names to write events with."""

    def __init__(self, plan: Plan, centers: Mapping[str, tuple[float, float]]) -> None:
        words = (*plan.prefix, *plan.suffix)
        self.regions = list(dict.fromkeys(wp.region for wp in words))
        self.services = list(dict.fromkeys(wp.service for wp in words if wp.service is not None))
        self.wp = np.array([self.regions.index(wp.region) for wp in words], dtype=np.float64)
        self.svc = np.array([-1 if wp.service is None else self.services.index(wp.service) for wp in words],
                            dtype=np.float64)
        self.centers = np.array([centers[r] for r in self.regions], dtype=np.float64).reshape(-1, 2)


def simulate(mission: Mission, plans: Mapping[str, Plan], writer: TraceWriter, *, seed: int, cycles: int,
             duration: float, progress: ref.ProgressHook | None = None, faults: Sequence[Fault] = (),
             on_event: ref.EventHook | None = None) -> Outcome:
    """`ltlcraft.sim.world.simulate` (without its observer) through the compiled loop."""
    sim = mission.simulation
    dt = sim.dt
    first, second = mission.agents
    names = (first.name, second.name)
    inj = ref._injectors(faults, names, dt, sim.noise, seed)
    wheels = (ref._wheels(first.robot, inj and inj[0]), ref._wheels(second.robot, inj and inj[1]))
    ref_plant = Plant(mission.object, (first.start, second.start), dt, wheels)
    controllers = ref.build_controllers(mission, plans, ref_plant.betas)
    noise = NoiseBlocks([np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(2)],
                        sim.noise)
    p = plant.plant_state(mission.object, (first.start, second.start), dt, wheels)
    n_steps = math.floor(duration / dt + 1e-9)
    injectors = _Injectors(inj, n_steps * dt)
    out = SampleEncoder(writer, names, mission.controllers.f_d)
    leader = 0 if first.leader else 1
    centers = {r.name: r.center for r in mission.regions}
    own = [_Plan(plans[n], centers) for n in names]
    keys = (next(_KEYS), next(_KEYS))
    ags = tuple(fa.agent_arrays(c, key, o.wp, o.svc, o.centers)
                for c, key, o in zip(controllers, keys, own, strict=True))
    try:
        return _run(mission, out, p, noise, ags, injectors, own, names, leader, cycles, n_steps, progress, on_event)
    finally:
        for key in keys:
            fa.PLANNING.pop(key, None)


def _run(mission: Mission, out: SampleEncoder, p: np.ndarray, noise: NoiseBlocks, ags: tuple[Any, ...],
         injectors: _Injectors, own: list[_Plan], names: tuple[str, str], leader: int, cycles: int, n_steps: int,
         progress: ref.ProgressHook | None, on_event: ref.EventHook | None) -> Outcome:
    """The run from its built state: the compiled loop a noise block at a time."""
    sim = mission.simulation
    dt = sim.dt
    if plant.plant_contact(p) != plant.HELD:
        return _lost_at_start(out, p, names[leader], ags)
    every = max(1, round(1.0 / (sim.sample_rate * dt)))
    w = np.zeros(world.W_SIZE)
    w[world.W_LEADER], w[world.W_SPIN_END] = leader, math.nan
    w[world.W_DT], w[world.W_EVERY], w[world.W_N_STEPS] = dt, every, n_steps
    w[world.W_CYCLES], w[world.W_FAULTY] = cycles, injectors.faulty
    ev = np.zeros((EVENT_ROWS, fa.EVENT_ROW))
    samples = np.zeros((SAMPLE_ROWS, world.SAMPLE_ROW))
    n_ev, n_samples = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    block = noise.next()
    while True:
        result = world.run_chunk(w, p, block, ags[0], ags[1], *injectors.states, ev, n_ev, samples, n_samples)
        _record(out, names, own, dt, ev[:n_ev[0]], samples[:n_samples[0]], on_event)
        n_ev[0] = n_samples[0] = 0
        if progress is not None:
            progress(w[world.W_K] * dt, int(w[world.W_LEGS]))
        if result != world.MORE:
            break
        if w[world.W_NOISE_AT] >= block.shape[1]:
            block = noise.next()
            w[world.W_NOISE_AT] = 0
        injectors.refill()
    out.flush()
    legs, violations = int(w[world.W_LEGS]), _violations(ags)
    k = int(w[world.W_K])
    if result == world.CYCLES_DONE:
        return Outcome(EndReason.CYCLES_DONE, k * dt, legs, violations)
    if result == world.DURATION:
        return Outcome(EndReason.DURATION, int(w[world.W_N_STEPS]) * dt, legs, violations)
    return Outcome(_REASONS[int(w[world.W_LOST])], k * dt, legs, violations)


class _Injectors:
    """Both robots' fault injectors as the kernels take them (`ltlcraft.sim.fast.faults`), each with
    its own copy of the reference injector's burst-noise generator; placeholders without faults."""

    def __init__(self, inj: tuple[Injector, Injector] | None, horizon: float) -> None:
        self.faulty = inj is not None
        if inj is None:
            self.states = (np.zeros(1), np.zeros(1))
            self._rngs: tuple[np.random.Generator, ...] = ()
        else:
            self.states = (fault_kernels.injector_state(inj[0], horizon), fault_kernels.injector_state(inj[1], horizon))
            self._rngs = (fault_kernels.noise_rng(inj[0]), fault_kernels.noise_rng(inj[1]))

    def refill(self) -> None:
        """Draw the burst noise an injector used up (`faults.refill`; nothing when none did)."""
        for s, rng in zip(self.states, self._rngs, strict=False):
            fault_kernels.refill(s, rng)


def _violations(ags: tuple[Any, ...]) -> int:
    return int(ags[0][1][follower.VIOLATIONS] + ags[1][1][follower.VIOLATIONS])


def _lost_at_start(out: SampleEncoder, p: np.ndarray, leader: str, ags: tuple[Any, ...]) -> Outcome:
    """The starting poses are outside the force model: the run ends at t = 0 (`world._lost`)."""
    code = 1 if p[plant.LENGTH] >= p[plant.L0] else 2
    out.event(0.0, EventKind.CONTACT_LOST, leader, {"reason": str(_REASONS[code]), "L": float(p[plant.LENGTH]),
                                                     "F": float(p[plant.FORCE])})
    return Outcome(_REASONS[code], 0.0, 0, _violations(ags))


def _event_data(kind: EventKind, row: list[float], own: _Plan) -> dict[str, Any]:
    """The reference's payload dict of an event row (same keys, same order, same types)."""
    d = row[3:]
    if kind in (EventKind.LEAD, EventKind.ARRIVE):
        return {"region": own.regions[int(d[0])]}
    if kind is EventKind.PROVIDE:
        return {"region": own.regions[int(d[0])], "service": own.services[int(d[1])]}
    if kind is EventKind.SPIN_START:
        return {}
    race = {"criterion": d[0], "n_led": int(d[1]), "distance": d[2], "claim_at": d[3]}
    if kind in (EventKind.SPIN_END, EventKind.CLAIM):
        return race
    if kind is EventKind.SYNC_DETECTED:
        race = {"criterion": d[1], "n_led": int(d[2]), "distance": d[3], "claim_at": d[4]}
        head: dict[str, Any] = {"estimate": d[0], "fallback": "stalled"} if d[5] else {"estimate": d[0]}
        return {**head, **race, "true_end": d[6] if d[6] == d[6] else None}
    if kind is EventKind.YIELD:
        return {"cause": fa.CAUSES[int(d[0])]}
    return {"reason": str(_REASONS[int(d[0])]), "L": d[1], "F": d[2]}


def _record(out: SampleEncoder, names: tuple[str, str], own: list[_Plan], dt: float, ev: np.ndarray,
            samples: np.ndarray, on_event: ref.EventHook | None) -> None:
    """Write a block's samples and events in the reference's order: a tick's events, then its sample."""
    n = world.SAMPLE_FLOATS
    steps = samples[:, world.SAMPLE_STEP]
    at = 0
    for row in ev.tolist():
        step, agent, kind = int(row[0]), int(row[1]), fa.EVENT_KINDS[int(row[2])]
        upto = int(np.searchsorted(steps, step, side="left"))     # the samples of earlier ticks
        if upto > at:
            out.sample_block(samples[at:upto, :n], samples[at:upto, n:n + 4])
            at = upto
        t = step * dt
        data = _event_data(kind, row, own[agent])
        out.event(t, kind, names[agent], data)
        if on_event is not None:
            on_event(event_from_json({"t": t, "event": kind, "agent": names[agent], **data}))
    if len(samples) > at:
        out.sample_block(samples[at:, :n], samples[at:, n:n + 4])
