"""The implicit claim detector (`ltlcraft.sim.racing.ClaimDetector`) compiled: `push`, `reset`,
`level` and `building`, the same operations in the same order as the reference (so the same bits).

State: one float64 vector, the variables then the constants (built by `claim_state`). The
reference's fast filter is None until the first block: here `PRIMED` is 0 until then (a flag, not
a NaN filter value, so that NaN readings keep the reference's behaviour); `BUILDING` mirrors the
reference's public `building`, and (`SLOW_F`, `SLOW_T`, `SLOW_L`) its `level`.
"""
from __future__ import annotations

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.racing import ClaimDetector

# variables
ACC_F, ACC_T, ACC_L, M, PRIMED, FAST_F, FAST_T, FAST_L, SLOW_F, SLOW_T, SLOW_L, RUN, ARM_T, BUILDING = range(14)
# constants
BLOCK, AF, AS, THR_F, THR_T, THR_L, NEED = range(14, 21)
SIZE = 21


def claim_state(det: ClaimDetector) -> np.ndarray:
    """The kernel state equal to a reference `ClaimDetector`'s current state."""
    s = np.zeros(SIZE)
    s[ACC_F], s[ACC_T], s[ACC_L] = det._acc
    s[M], s[RUN], s[ARM_T], s[BUILDING] = det._m, det._run, det._arm_t, det.building
    if det._fast is not None:
        s[PRIMED] = 1.0
        s[FAST_F], s[FAST_T], s[FAST_L] = det._fast
    s[SLOW_F], s[SLOW_T], s[SLOW_L] = det._slow
    s[BLOCK], s[AF], s[AS], s[NEED] = det.block, det._af, det._as, det._need
    s[THR_F], s[THR_T], s[THR_L] = det._thr
    return s


@njit
def claim_reset(s: np.ndarray, arm_t: float) -> None:
    """`ClaimDetector.reset`: start afresh; deviations count only from time `arm_t` on."""
    s[ARM_T] = arm_t
    s[ACC_F] = s[ACC_T] = s[ACC_L] = 0.0
    s[M] = 0.0
    s[PRIMED] = s[FAST_F] = s[FAST_T] = s[FAST_L] = 0.0
    s[SLOW_F] = s[SLOW_T] = s[SLOW_L] = 0.0
    s[RUN] = 0.0
    s[BUILDING] = 0.0


@njit
def claim_level(s: np.ndarray) -> tuple[float, float, float]:
    """`ClaimDetector.level`: the slow low-pass of the (F, T, lateral) block averages."""
    return s[SLOW_F], s[SLOW_T], s[SLOW_L]


@njit
def claim_push(s: np.ndarray, t: float, force: float, torque: float, lateral: float) -> bool:
    """`ClaimDetector.push`: one sample; True once the claim is felt."""
    s_f = s[ACC_F] = s[ACC_F] + force
    s_t = s[ACC_T] = s[ACC_T] + torque
    s_l = s[ACC_L] = s[ACC_L] + lateral
    m = s[M] = s[M] + 1.0
    if m < s[BLOCK]:
        return False
    n = s[BLOCK]
    b_f, b_t, b_l = s_f / n, s_t / n, s_l / n
    s[ACC_F] = s[ACC_T] = s[ACC_L] = 0.0
    s[M] = 0.0
    if s[PRIMED] == 0.0:
        s[PRIMED] = 1.0
        s[FAST_F], s[FAST_T], s[FAST_L] = b_f, b_t, b_l
        s[SLOW_F], s[SLOW_T], s[SLOW_L] = b_f, b_t, b_l
        return False
    af, as_ = s[AF], s[AS]
    f_f, f_t, f_l = s[FAST_F], s[FAST_T], s[FAST_L]
    w_f, w_t, w_l = s[SLOW_F], s[SLOW_T], s[SLOW_L]
    f_f += af * (b_f - f_f)
    f_t += af * (b_t - f_t)
    f_l += af * (b_l - f_l)
    w_f += as_ * (b_f - w_f)
    w_t += as_ * (b_t - w_t)
    w_l += as_ * (b_l - w_l)
    s[FAST_F], s[FAST_T], s[FAST_L] = f_f, f_t, f_l
    s[SLOW_F], s[SLOW_T], s[SLOW_L] = w_f, w_t, w_l
    dev = abs(f_f - w_f) > s[THR_F] or abs(f_t - w_t) > s[THR_T] or abs(f_l - w_l) > s[THR_L]
    run = s[RUN] = s[RUN] + 1.0 if dev and t >= s[ARM_T] else 0.0
    s[BUILDING] = 1.0 if run > 0.0 else 0.0
    return run >= s[NEED]
