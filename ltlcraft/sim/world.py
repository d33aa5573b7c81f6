"""The co-simulation loop: owns every physical state, feeds each agent its own Observation, records.

Each tick (dt): the plant's true contact state → each robot's noisy sensor → `Agent.step` → events
and samples to the trace → one exact unicycle step under the held commands. The world never passes
anything of one agent to the other; it only reads the agents' declared events and telemetry
(mode, funnel widths, detector index) to record them.

Trace records written here (floats rounded to 6 decimals):
- samples at `simulation.sample_rate`: `{"t", "agents": {ID: {"x","y","theta","u","r","mode","F","T",
  "lateral"}}, "leader", "L", "F", "T_f", "phi_f", "phi_l", "F_d", "rho_f", "rho_tau", "c_ml",
  "violations"}` — per-agent values as sensed, run-level values true (follower = the agent that is
  not `leader`, `phi_l`/`phi_f` unwrapped), `violations` the PPC steps so far at which either
  agent's PPC had |ξ| ≥ 1;
- events declared by the agents: `lead` (region), `arrive` (region), `provide` (region, service),
  `spin_start`, `spin_end` (criterion, n_led, distance, claim_at), `sync_detected` (estimate,
  true_end, criterion, n_led, distance, claim_at), `claim` (criterion, n_led, distance, claim_at),
  `yield`; and `contact_lost` (reason: contact_lost | crushed, L, F) from the world.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ltlcraft.mission.model import Mission, Noise
from ltlcraft.mission.plan import Plan
from ltlcraft.sim.agent import FOLLOW, SPIN, Agent, Command, Observation
from ltlcraft.sim.faults import Fault, Injector
from ltlcraft.sim.physics import ContactLost, NoiseSource, Plant, State, wrap
from ltlcraft.trace import TraceWriter

Progress = Callable[[float, int], None]
Observer = Callable[[str, Observation, Command], None]


def _round(v: float) -> float:
    return round(v, 6)


def _rounded(data: Mapping[str, Any]) -> dict[str, Any]:
    return {k: round(v, 6) if isinstance(v, float) else v for k, v in data.items()}


@dataclass(frozen=True, slots=True)
class Outcome:
    """How a run ended: reason (cycles_done | duration | contact_lost | crushed), end time, legs
    arrived, and PPC steps with |ξ| ≥ 1 (funnel violations: the guarantee was lost there)."""

    reason: str
    t: float
    legs: int
    violations: int


def build_agents(mission: Mission, plans: Mapping[str, Plan], betas: tuple[float, float]) -> tuple[Agent, Agent]:
    """One `Agent` per robot, each given only its own plan, mount angle and the shared constants."""
    centers = {r.name: r.center for r in mission.regions}
    a, b = (Agent(ag.name, plans[ag.name], centers, beta, ag.leader, mission.protocol, mission.controllers,
                  mission.simulation.dt) for ag, beta in zip(mission.agents, betas, strict=True))
    return a, b


def simulate(mission: Mission, plans: Mapping[str, Plan], writer: TraceWriter, *, seed: int, cycles: int,
             duration: float, progress: Progress | None = None, observer: Observer | None = None,
             faults: Sequence[Fault] = ()) -> Outcome:
    """Run the co-simulation until both agents completed `cycles` suffix cycles, `duration` passed
    or the contact failed; samples and events go to `writer` (the caller closes it). `faults`
    (`ltlcraft.sim.faults`) corrupt a robot's readings before its agent sees them and its
    commands before its wheels execute them; the trace records what the agents saw and asked."""
    sim = mission.simulation
    dt = sim.dt
    plant = Plant(mission.object, (mission.agents[0].start, mission.agents[1].start), dt)
    agents = build_agents(mission, plans, plant.betas)
    names = (agents[0].name, agents[1].name)
    noise = NoiseSource([np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(2)],
                        sim.noise)
    leader = 0 if mission.agents[0].leader else 1
    every = max(1, round(1.0 / (sim.sample_rate * dt)))
    per_second = max(1, round(1.0 / dt))
    n_steps = math.floor(duration / dt + 1e-9)
    f_d = mission.controllers.f_d
    step0, step1 = agents[0].step, agents[1].step
    inj = _injectors(faults, names, dt, duration, sim.noise, seed)
    spin_end = math.nan
    legs = 0
    for k in range(n_steps + 1):
        t = k * dt
        try:
            st = plant.read()
        except ContactLost as err:
            writer.event(_round(t), "contact_lost", names[leader],
                         **_rounded({"reason": err.reason, "L": err.length, "F": err.force}))
            return Outcome(err.reason, t, legs, _violations(agents))
        n0f, n0t, n0l, n1f, n1t, n1l = noise.draw()
        force, fn = st.force, st.lateral
        s0 = (force + n0f, st.tq0 + n0t, fn + n0l)
        s1 = (force + n1f, st.tq1 + n1t, fn + n1l)
        if inj is not None:
            spinning = agents[0].mode == SPIN or agents[1].mode == SPIN
            s0, s1 = inj[0].sense(t, s0, spinning), inj[1].sense(t, s1, spinning)
        o0 = _obs(Observation, (t, st.x0, st.y0, st.th0, *s0))
        o1 = _obs(Observation, (t, st.x1, st.y1, st.th1, *s1))
        c0, c1 = step0(o0), step1(o1)
        if observer is not None:
            observer(names[0], o0, c0)
            observer(names[1], o1, c1)
        if c0.events or c1.events:
            for i, c in ((0, c0), (1, c1)):
                for kind, data in c.events:
                    if kind == "spin_end":
                        spin_end = t
                    elif kind == "sync_detected":
                        data = {**data, "true_end": spin_end}
                    elif kind == "claim":
                        leader = i
                    elif kind == "arrive":
                        legs += 1
                    writer.event(_round(t), kind, names[i], **_rounded(data))
            if min(agents[0].cycles_done(), agents[1].cycles_done()) >= cycles:
                writer.sample(_sample(t, names, agents, (o0, o1), (c0, c1), st, leader, f_d))
                return Outcome("cycles_done", t, legs, _violations(agents))
        if k % every == 0:
            writer.sample(_sample(t, names, agents, (o0, o1), (c0, c1), st, leader, f_d))
            if progress is not None and k % per_second == 0:
                progress(t, legs)
        if inj is None:
            plant.advance(c0.u, c0.r, c1.u, c1.r)
        else:
            plant.advance(*inj[0].act((c0.u, c0.r)), *inj[1].act((c1.u, c1.r)))
    return Outcome("duration", n_steps * dt, legs, _violations(agents))


def _injectors(faults: Sequence[Fault], names: tuple[str, str], dt: float, duration: float, noise: Noise,
               seed: int) -> tuple[Injector, Injector] | None:
    """One fault injector per robot, or None when no fault touches either (the nominal fast path)."""
    if not faults:
        return None
    sigma = (noise.force, noise.torque, noise.lateral)
    a, b = (Injector(faults, name, dt=dt, duration=duration, noise=sigma, seed=seed, index=i)
            for i, name in enumerate(names))
    return (a, b) if a.active or b.active else None


def _violations(agents: tuple[Agent, Agent]) -> int:
    return agents[0].ppc.violations + agents[1].ppc.violations


_obs = tuple.__new__


def _sample(t: float, names: tuple[str, str], agents: tuple[Agent, Agent], obs: tuple[Observation, Observation],
            cmds: tuple[Command, Command], st: State, leader: int, f_d: float) -> dict[str, Any]:
    """One trace sample: sensed per-agent values, true run-level values of the current pair."""
    fol = 1 - leader
    per = {}
    for i in (0, 1):
        _, x, y, th, force, torque, lateral = obs[i]
        u, r, _ = cmds[i]
        per[names[i]] = {"x": round(x, 6), "y": round(y, 6), "theta": round(wrap(th), 6),
                         "u": round(u, 6), "r": round(r, 6), "mode": agents[i].mode,
                         "F": round(force, 6), "T": round(torque, 6), "lateral": round(lateral, 6)}
    fa = agents[fol]
    psi_f, psi_l = (st.psi1, st.psi0) if fol else (st.psi0, st.psi1)
    return {"t": round(t, 6), "agents": per, "leader": names[leader], "L": round(st.length, 6),
            "F": round(st.force, 6), "T_f": round(st.tq1 if fol else st.tq0, 6), "phi_f": round(psi_f, 6),
            "phi_l": round(-psi_l, 6), "F_d": f_d, "rho_f": round(fa.ppc.rho_f, 6),
            "rho_tau": round(fa.ppc.rho_tau, 6), "c_ml": round(fa.tone.c, 6) if fa.mode == FOLLOW else 0.0,
            "violations": _violations(agents)}
