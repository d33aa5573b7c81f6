"""The follower's tone detector (`ltlcraft.sim.sync.ToneDetector`) compiled: `push`, `_update`,
`_estimate`, `_refresh` and `reset`, the same operations in the same order as the reference (so
the same bits: its estimates, C, share, noise and every sum).

State: one float64 vector, the variables then the constants (built by `tone_state`). Z, the
phase e^{−iωk}, e^{−iω} and e^{+iωN} are complex128 inside the kernels, stored as (real, imag)
pairs. Two arrays go alongside: `win`, the window's N block values as a ring buffer (oldest at
`WHEAD`, `WLEN` of them), and `hist`, the (t, C) rows of the last N full windows as a ring buffer
(`HHEAD`, `HLEN`). `tone_push` and `tone_update` return the spin-end estimate, NaN for the
reference's None. The reference needs N ≥ 2 (its noise estimate divides by N − 1); so do these.
"""
from __future__ import annotations

import math

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import pmax, pmin, square
from ltlcraft.sim.sync import REFRESH_WINDOWS, ToneDetector

# variables
ACC, M, K, WLEN, WHEAD, Z_RE, Z_IM, S1, S2, SC, D2, PHASE_RE, PHASE_IM = range(13)
CAND_C, CAND_T, ARMED, HLEN, HHEAD, C, SHARE, NOISE = range(13, 21)
# constants
BLOCK, N, ROT_RE, ROT_IM, BACK_RE, BACK_IM, DT, C_MIN, RATIO, CONFIRM, DROP, CYCLE, CFAR, DIP = range(21, 35)
SIZE = 35


def tone_state(det: ToneDetector) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(state, win, hist) equal to a reference `ToneDetector`'s current state, rings from slot 0."""
    s = np.zeros(SIZE)
    win = np.zeros(det.n)
    hist = np.zeros((det.n, 2))
    w = list(det._win)
    h = list(det._hist)
    win[:len(w)] = w
    if h:
        hist[:len(h)] = h
    s[ACC], s[M], s[K], s[WLEN], s[WHEAD] = det._acc, det._m, det._k, len(w), 0.0
    s[Z_RE], s[Z_IM], s[PHASE_RE], s[PHASE_IM] = det._z.real, det._z.imag, det._phase.real, det._phase.imag
    s[S1], s[S2], s[SC], s[D2] = det._s1, det._s2, det._sc, det._d2
    s[CAND_C], s[CAND_T], s[ARMED], s[HLEN], s[HHEAD] = det._cand_c, det._cand_t, det._armed, len(h), 0.0
    s[C], s[SHARE], s[NOISE] = det.c, det.share, det.noise
    s[BLOCK], s[N], s[DT], s[CYCLE] = det.block, det.n, det._dt, det._cycle
    s[ROT_RE], s[ROT_IM], s[BACK_RE], s[BACK_IM] = det._rot.real, det._rot.imag, det._back.real, det._back.imag
    s[C_MIN], s[RATIO], s[CONFIRM], s[DROP], s[CFAR], s[DIP] = (
        det._c_min, det._ratio, det._confirm, det._drop, det._cfar, det._dip)
    return s, win, hist


@njit
def tone_reset(s: np.ndarray) -> None:
    """`ToneDetector.reset`: forget everything (the rings' contents count only up to their lengths)."""
    s[ACC] = s[M] = s[K] = 0.0
    s[WLEN] = s[WHEAD] = 0.0
    s[Z_RE] = s[Z_IM] = 0.0
    s[S1] = s[S2] = s[SC] = s[D2] = 0.0
    s[PHASE_RE], s[PHASE_IM] = 1.0, 0.0
    s[CAND_C] = s[CAND_T] = 0.0
    s[HLEN] = s[HHEAD] = 0.0
    s[ARMED] = 1.0
    s[C] = s[SHARE] = s[NOISE] = 0.0


@njit
def tone_push(s: np.ndarray, win: np.ndarray, hist: np.ndarray, t: float, value: float, fresh: bool) -> float:
    """`ToneDetector.push`: one raw sample at time t (a stale one enters as the last tone
    period's mean); the spin-end estimate when a peak is confirmed, else NaN."""
    if not fresh:
        m = pmin(s[WLEN], s[CYCLE])
        value = s[SC] / m if m else 0.0
    s[ACC] += value
    m = s[M] = s[M] + 1.0
    if m < s[BLOCK]:
        return math.nan
    f = s[ACC] / s[BLOCK]
    s[ACC] = 0.0
    s[M] = 0.0
    return tone_update(s, win, hist, t + s[DT], f)


@njit
def tone_update(s: np.ndarray, win: np.ndarray, hist: np.ndarray, t: float, f: float) -> float:
    """`ToneDetector._update`: one block average f stamped t; the estimate or NaN."""
    n = int(s[N])
    cycle = int(s[CYCLE])
    length = int(s[WLEN])
    head = int(s[WHEAD])
    if length:
        s[D2] += square(f - win[(head + length - 1) % n])
    s[SC] += f
    if length + 1 > cycle:                       # the block a tone period before f leaves Σ f
        s[SC] -= win[(head + length - cycle) % n]
    z = complex(s[Z_RE], s[Z_IM])
    phase = complex(s[PHASE_RE], s[PHASE_IM])
    z += f * phase
    s[S1] += f
    s[S2] += f * f
    if length == n:                              # the oldest block leaves the window
        old = win[head]
        first = win[(head + 1) % n] if n > 1 else f
        s[D2] -= square(first - old)
        z -= old * phase * complex(s[BACK_RE], s[BACK_IM])
        s[S1] -= old
        s[S2] -= old * old
        win[head] = f
        head = (head + 1) % n
        s[WHEAD] = head
    else:
        win[(head + length) % n] = f
        length += 1
        s[WLEN] = length
    k = int(s[K]) + 1
    s[K] = k
    phase *= complex(s[ROT_RE], s[ROT_IM])
    s[Z_RE], s[Z_IM] = z.real, z.imag
    s[PHASE_RE], s[PHASE_IM] = phase.real, phase.imag
    if k % (REFRESH_WINDOWS * n) == 0:
        _refresh(s, win)
    if length < n:
        return math.nan
    c = s[C] = 2.0 * square(abs(complex(s[Z_RE], s[Z_IM]))) / n
    _remember(s, hist, t, c)
    noise = s[NOISE] = pmax(0.0, s[D2]) / (2.0 * (n - 1))
    structured = s[S2] - s[S1] * s[S1] / n - (n - 3) * noise
    share = s[SHARE] = c / structured if structured > c else 1.0
    c_min = pmax(s[C_MIN], s[CFAR] * noise)
    if s[ARMED] == 0.0:
        s[ARMED] = 1.0 if c <= c_min else 0.0
        return math.nan
    if c > c_min and share > s[RATIO] and c > s[CAND_C]:
        s[CAND_C], s[CAND_T] = c, t
        return math.nan
    cand = s[CAND_C]
    if cand <= 0.0:
        return math.nan
    floor = s[DROP] * cand
    band = pmax(floor, s[DIP] * math.sqrt(noise * cand))
    if t - s[CAND_T] >= s[CONFIRM] and c < cand - band:
        found = _estimate(s, hist, cand - (band - floor))
        s[CAND_C] = 0.0
        s[ARMED] = 0.0
        return found
    return math.nan


@njit
def _remember(s: np.ndarray, hist: np.ndarray, t: float, c: float) -> None:
    """Append (t, C) to the history ring, dropping its oldest row when full (deque(maxlen=N))."""
    n = hist.shape[0]
    length = int(s[HLEN])
    head = int(s[HHEAD])
    if length < n:
        j = (head + length) % n
        s[HLEN] = length + 1
    else:
        j = head
        s[HHEAD] = (head + 1) % n
    hist[j, 0] = t
    hist[j, 1] = c


@njit
def _estimate(s: np.ndarray, hist: np.ndarray, level: float) -> float:
    """`ToneDetector._estimate`: halfway between the maximum and the start of its plateau."""
    n = hist.shape[0]
    head = int(s[HHEAD])
    t_peak = s[CAND_T]
    start = t_peak
    for i in range(int(s[HLEN]) - 1, -1, -1):
        j = (head + i) % n
        t = hist[j, 0]
        if t > t_peak:
            continue
        if hist[j, 1] < level:
            break
        start = t
    return 0.5 * (start + t_peak)


@njit
def _refresh(s: np.ndarray, win: np.ndarray) -> None:
    """`ToneDetector._refresh`: Z, S1, S2, the last period's Σ f and Σ(Δf)² summed afresh from the
    window, left to right as Python 3.11's `sum` adds (the phase restarts at the window's start)."""
    n = win.shape[0]
    length = int(s[WLEN])
    head = int(s[WHEAD])
    rot = complex(s[ROT_RE], s[ROT_IM])
    phase = 1 + 0j
    z = 0j
    s1 = s2 = sc = d2 = 0.0
    last = length - int(pmin(length, s[CYCLE]))  # w[-cycle:] starts here
    for i in range(length):
        f = win[(head + i) % n]
        z += f * phase
        phase *= rot
        s1 += f
        s2 += f * f
        if i >= last:
            sc += f
        if i:
            d2 += square(f - win[(head + i - 1) % n])
    s[Z_RE], s[Z_IM] = z.real, z.imag
    s[PHASE_RE], s[PHASE_IM] = phase.real, phase.imag
    s[S1], s[S2], s[SC], s[D2] = s1, s2, sc, d2
