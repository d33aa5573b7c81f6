"""The co-simulation loop (`ltlcraft.sim.world.simulate`) compiled: each tick the plant's true contact
state → each robot's noisy reading → both agents' steps → the world's bookkeeping of their events
→ a sample every `every` ticks → one step of the plant, as the reference does it.

`run_chunk` runs ticks until the noise block in hand is used up, an event or sample buffer fills,
or the run ends; the caller (`ltlcraft.sim.fast.run`) refills, writes what was recorded and calls
again. The world's own state is a small vector (`W_*`). Samples are rows of the trace's field
table (`SAMPLE_FLOATS` floats, then the leader, both modes and the violation count); events are
rows of `ltlcraft.sim.fast.agent` (step, agent, kind, payload).
"""
from __future__ import annotations

import math

import numpy as np

from ltlcraft.sim.fast import agent as fa
from ltlcraft.sim.fast import faults, follower, plant
from ltlcraft.sim.fast.jit import njit

# the world's vector: variables, then constants
W_K, W_LEADER, W_SPIN_END, W_LEGS, W_NOISE_AT, W_LOST = range(6)
W_DT, W_EVERY, W_N_STEPS, W_CYCLES, W_FAULTY = range(6, 11)
W_SIZE = 11
#: `run_chunk`'s results: go on (the noise block is used up, or a buffer is full), or how the run ended.
MORE, CYCLES_DONE, DURATION, LOST = range(4)
#: Floats in a sample row before its codes (the trace's field table, `SampleEncoder.sample`).
SAMPLE_FLOATS = 29
#: ... and the tick it was taken at.
SAMPLE_STEP = SAMPLE_FLOATS + 4
SAMPLE_ROW = SAMPLE_STEP + 1
#: Event rows the buffer keeps free for one tick (both agents' events, the world's own).
EVENT_SLACK = 16
_PI = math.pi
_TWO_PI = 2.0 * math.pi


@njit
def _sample(row: np.ndarray, k: int, t: float, p: np.ndarray, o0: tuple[float, float, float],
            o1: tuple[float, float, float], c0: tuple[float, float], c1: tuple[float, float], ag0, ag1,
            leader: int) -> None:
    """`ltlcraft.sim.world._sample`: one trace sample into `row`."""
    b0, b1 = 0, plant.BODY
    a0, a1 = ag0[0], ag1[0]
    fag = ag1 if leader == 0 else ag0
    ppc = fag[1]
    if leader != 0:
        tq_f, psi_f, psi_l = p[plant.TQ0], p[plant.PSI0], p[plant.PSI1]
    else:
        tq_f, psi_f, psi_l = p[plant.TQ1], p[plant.PSI1], p[plant.PSI0]
    row[0] = t
    row[1], row[2], row[3] = p[b0 + plant.X], p[b0 + plant.Y], (p[b0 + plant.TH] + _PI) % _TWO_PI - _PI
    row[4], row[5], row[6], row[7] = p[b0 + plant.U], p[b0 + plant.R], c0[0], c0[1]
    row[8], row[9], row[10] = o0[0], o0[1], o0[2]
    row[11], row[12], row[13] = p[b1 + plant.X], p[b1 + plant.Y], (p[b1 + plant.TH] + _PI) % _TWO_PI - _PI
    row[14], row[15], row[16], row[17] = p[b1 + plant.U], p[b1 + plant.R], c1[0], c1[1]
    row[18], row[19], row[20] = o1[0], o1[1], o1[2]
    row[21], row[22], row[23], row[24], row[25] = p[plant.LENGTH], p[plant.FORCE], tq_f, psi_f, -psi_l
    row[26], row[27] = ppc[follower.RHO_F], ppc[follower.RHO_TAU]
    row[28] = fa.tone_c(fag) if fag[0][fa.MODE] == fa.FOLLOW else 0.0
    row[29], row[30], row[31] = leader, a0[fa.MODE], a1[fa.MODE]
    row[32] = ag0[1][follower.VIOLATIONS] + ag1[1][follower.VIOLATIONS]
    row[SAMPLE_STEP] = k


@njit
def run_chunk(w: np.ndarray, p: np.ndarray, noise: np.ndarray, ag0, ag1, i0: np.ndarray, i1: np.ndarray,
              ev: np.ndarray, n_ev: np.ndarray, samples: np.ndarray, n_samples: np.ndarray) -> int:
    """Run ticks from w[W_K] on; MORE when the noise block, a buffer or an injector's burst noise
    (`faults.needs_block`) is used up (w[W_K] is the next tick), else how the run ended
    (CYCLES_DONE at tick w[W_K], DURATION, or LOST with the `contact_lost` event recorded).
    `i0`, `i1`: each robot's fault injector (`ltlcraft.sim.fast.faults`), used when w[W_FAULTY]."""
    dt, every, n_steps, cycles = w[W_DT], int(w[W_EVERY]), int(w[W_N_STEPS]), int(w[W_CYCLES])
    faulty = w[W_FAULTY] != 0.0
    b0, b1 = 0, plant.BODY
    k = int(w[W_K])
    j = int(w[W_NOISE_AT])
    leader = int(w[W_LEADER])
    spin_end, legs = w[W_SPIN_END], int(w[W_LEGS])
    result = MORE
    while k <= n_steps:
        if j >= noise.shape[1] or n_ev[0] + EVENT_SLACK > ev.shape[0] or n_samples[0] >= samples.shape[0]:
            break
        t = k * dt
        force, fn = p[plant.FORCE], p[plant.LATERAL]
        x0, y0, th0 = p[b0 + plant.X], p[b0 + plant.Y], p[b0 + plant.TH]
        x1, y1, th1 = p[b1 + plant.X], p[b1 + plant.Y], p[b1 + plant.TH]
        o0 = (force + noise[0, j], p[plant.TQ0] + noise[1, j], fn + noise[2, j])
        o1 = (force + noise[3, j], p[plant.TQ1] + noise[4, j], fn + noise[5, j])
        stamp0 = stamp1 = t
        if faulty:
            spinning = ag0[0][fa.MODE] == fa.SPIN or ag1[0][fa.MODE] == fa.SPIN
            if faults.needs_block(i0, spinning) or faults.needs_block(i1, spinning):
                break
            f, tq, lat, stamp0 = faults.inject_sense(i0, t, o0[0], o0[1], o0[2], spinning)
            o0 = (f, tq, lat)
            f, tq, lat, stamp1 = faults.inject_sense(i1, t, o1[0], o1[1], o1[2], spinning)
            o1 = (f, tq, lat)
        j += 1
        first = mid = n_ev[0]
        c0 = c1 = (0.0, 0.0)
        for i in range(2):      # one call site: `act` is inlined once, for both robots
            if i == 0:
                ag, x, y, th, o, stamp = ag0, x0, y0, th0, o0, stamp0
            else:
                ag, x, y, th, o, stamp = ag1, x1, y1, th1, o1, stamp1
            c = fa.act(ag, ev, n_ev, t, x, y, th, o[0], o[1], o[2], stamp)
            if i == 0:
                c0, mid = c, n_ev[0]
            else:
                c1 = c
        last = n_ev[0]
        if last > first:
            for e in range(first, last):
                row = ev[e]
                i = 0 if e < mid else 1
                row[0], row[1] = k, i
                kind = int(row[2])
                if kind == fa.EV_SPIN_END:
                    spin_end = t
                elif kind == fa.EV_SYNC:
                    row[2 + fa.EVENT_DATA] = spin_end
                elif kind == fa.EV_CLAIM:
                    leader = i
                elif kind == fa.EV_YIELD and row[3] == fa.RIVAL and (ag1 if i == 0 else ag0)[0][fa.MODE] == fa.LEAD:
                    leader = 1 - i
                elif kind == fa.EV_ARRIVE:
                    legs += 1
            if min(fa.cycles_done(ag0[0]), fa.cycles_done(ag1[0])) >= cycles:
                _sample(samples[n_samples[0]], k, t, p, o0, o1, c0, c1, ag0, ag1, leader)
                n_samples[0] += 1
                result = CYCLES_DONE
                break
        if k % every == 0:
            _sample(samples[n_samples[0]], k, t, p, o0, o1, c0, c1, ag0, ag1, leader)
            n_samples[0] += 1
        u0, r0, u1, r1 = c0[0], c0[1], c1[0], c1[1]
        if faulty:
            u0, r0 = faults.inject_act(i0, u0, r0)
            u1, r1 = faults.inject_act(i1, u1, r1)
        code = plant.plant_step(p, u0, r0, u1, r1)
        if code != plant.HELD:
            if k == n_steps:
                k += 1
                break
            row = ev[n_ev[0]]
            row[0], row[1], row[2] = k + 1, leader, fa.EV_LOST
            row[3], row[4], row[5] = code, p[plant.LENGTH], p[plant.FORCE]
            n_ev[0] += 1
            w[W_LOST] = code
            k += 1
            result = LOST
            break
        k += 1
    if result == MORE and k > n_steps:
        result = DURATION
    w[W_K], w[W_NOISE_AT], w[W_LEADER], w[W_SPIN_END], w[W_LEGS] = k, j, leader, spin_end, legs
    return result
