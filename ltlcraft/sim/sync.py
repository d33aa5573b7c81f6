"""Synchronisation by a tone in the lateral force: the leader's spin and the follower's detector.

The leader, after ALIGN, swings its heading θ* + A sin(2π F_syn τ) for τ ∈ [0, T_syn] in place,
by feed-forward of the profile's turn rate (its wheels' lag delays the tone by `spin_delay`).
The follower averages its lateral force over blocks (100 Hz) and evaluates the Kenefic–Nuttall
ML tone index C_ML(ω_syn) on a sliding window of T_syn. With whole cycles a12 = 0 and
a11 = a22 = N/2, so C_ML = (2/N)(I² + Q²) = (2/N)|Z|², Z = Σ f_j e^{−iωj}: an O(1) sliding DFT
bin (sim-notes §4). The peak of C marks the window that covers the spin exactly: its end is the
estimate of the instant the spin ended.

Decision rule (constant false-alarm rate). Under H0 (white noise of block variance σ², no tone)
Re Z and Im Z are independent N(0, Nσ²/2), so C/σ² ~ χ²₂ and P(C > c) = exp(−c/2σ²) per window.
σ² is estimated in the same window from first differences of the block averages,
σ̂² = Σ(f_k − f_{k−1})²/(2(N − 1)): differencing removes the tone (gain 4 sin²(ω/2) = 0.004 at
1 Hz / 100 Hz) and slow drifts, so the estimate holds with the tone present. A candidate needs
- C > −2σ̂² ln P_FA (P_FA = `FALSE_ALARM` per window: the CFAR threshold),
- C > N a_min²/8 (a physical floor: a tone weaker than a_min is not the partner's spin), and
- C > ratio · (E − (N − 3)σ̂²): the tone carries at least `ratio` (0.85) of the window's energy E
  that white noise does not explain. A steering drift has energy but little of it at ω_syn (share
  ≤ 0.1), and a window only partly inside the spin shares it with what came before (a mid-spin
  peak reached 0.48 at 0.1 s lag); the old share C/E also counted the noise against the tone and
  so rejected tones at 7× noise (C/E ≈ 0.7) that this share passes.
The peak is confirmed `confirm` s after it when C has fallen below it by 5 % and by three
standard deviations of what noise alone changes C by over that time: near a tone of index C,
std C ≈ 2σ̂√C, and two windows `m` blocks apart differ by √(2m/N) of that. At 7× noise a
noise dip of 5 % confirmed peaks in the middle of spins; a falling edge past the true end drops
C by (1 − τ/T_syn)², so the extra wait costs at most ~0.3 s of detection delay.
The estimate is halfway between the maximum and the start of its plateau: the earliest time, going
back from the maximum, that C stayed within the noise band's excess over the 5 %
floor (so at nominal noise, where the floor binds, it is the maximum itself). C rises steeply up
to the spin's end and decays slowly after it (the follower's own joint still swings), so under
heavy noise the maximum wanders late along the flat top (0.26–0.43 s at 8× noise: the partner's
claim then came too close to tell apart, two leaders; the midpoint was 15–25 ms off).
"""
from __future__ import annotations

import cmath
import math
from collections import deque

#: Recompute the sliding sum exactly every this many windows (rounding drift stays ~1e-14).
REFRESH_WINDOWS = 8


def spin_heading(theta0: float, amplitude: float, f_syn: float, tau: float) -> float:
    """θ*(τ) = θ0 + A sin(2π F_syn τ): starts and ends at θ0 with zero mean over whole cycles."""
    return theta0 + amplitude * math.sin(2.0 * math.pi * f_syn * tau)


def spin_delay(f_syn: float, lag: float) -> float:
    """How much later than commanded wheels with a first-order `lag` turn a tone of F_syn: the
    lag's phase delay atan(ω lag)/ω (48 ms at 1 Hz and 50 ms). The spinner commands the tone for
    T_syn and declares its end this much later, when the tone the partner feels ends."""
    omega = 2.0 * math.pi * f_syn
    return math.atan(omega * lag) / omega


def spin_limit(f_syn: float, max_turn_rate: float, max_turn_accel: float) -> float:
    """The largest spin amplitude a robot can command: A ω ≤ r̄ and A ω² ≤ ᾱ (ω = 2π F_syn), so
    the tone passes the saturation and the acceleration limit untouched (only its start and end,
    a step in turn rate, are rounded off by the acceleration limit, which shifts no timing)."""
    omega = 2.0 * math.pi * f_syn
    return min(max_turn_rate / omega, max_turn_accel / (omega * omega))


BLOCK_PERIOD = 0.01  # f_n is averaged over blocks of this length: f_s = 100 Hz (sim-notes §4)
PEAK_DROP = 0.05  # a peak is confirmed once C has fallen this fraction below it (and `confirm` s passed)
#: False-alarm probability per window of the CFAR threshold: C > −2σ̂² ln FALSE_ALARM = 27.6 σ̂².
FALSE_ALARM = 1e-6


def detector_window(t_syn: float, dt: float, block_period: float = BLOCK_PERIOD) -> tuple[int, float, int]:
    """(samples per block, block rate f_s, window length N in blocks) of the tone detector."""
    block = max(1, round(block_period / dt))
    rate = 1.0 / (block * dt)
    return block, rate, round(t_syn * rate)


def detector_threshold(t_syn: float, dt: float, a_min: float, block_period: float = BLOCK_PERIOD) -> float:
    """The peak threshold C > N a_min²/8 on the detector index (sim-notes §4)."""
    return detector_window(t_syn, dt, block_period)[2] * a_min * a_min / 8.0


class ToneDetector:
    """Sliding C_ML(ω_syn) over the last N block averages, with the peak rule of sim-notes §4.

    `push(t, value)` takes one raw sample at the robot's sensor rate; every `block` samples it
    updates the index and returns the estimated spin end once a peak is confirmed, else None.
    """

    __slots__ = ("block", "n", "rate", "_rot", "_c_min", "_ratio", "_confirm", "_drop", "_acc", "_m",
                 "_k", "_win", "_z", "_s1", "_s2", "_d2", "_phase", "_back", "_dt", "_cand_c", "_cand_t", "_armed",
                 "_cfar", "_dip", "_hist", "_cycle", "_sc", "c", "share", "noise")

    def __init__(self, f_syn: float, t_syn: float, dt: float, a_min: float, ratio: float, confirm: float,
                 block_period: float = BLOCK_PERIOD, drop: float = PEAK_DROP) -> None:
        self.block, self.rate, self.n = detector_window(t_syn, dt, block_period)
        omega = 2.0 * math.pi * f_syn / self.rate
        self._rot = cmath.exp(-1j * omega)                  # e^{−iω}: one block further
        self._back = self._rot ** (-self.n)                 # e^{+iωN}: from block k back to k − N
        self._dt = dt
        self._c_min = detector_threshold(t_syn, dt, a_min, block_period)
        self._ratio = ratio
        self._confirm = confirm
        self._drop = drop
        self._cycle = min(self.n, max(1, round(self.rate / f_syn)))   # blocks in one tone period
        self._cfar = -2.0 * math.log(FALSE_ALARM)
        self._dip = 6.0 * math.sqrt(2.0 * confirm * self.rate / self.n)   # 3 σ of the change in C: × √(σ̂² C)
        self.reset()

    def reset(self) -> None:
        """Forget everything (on entering FOLLOW)."""
        self._acc = 0.0
        self._m = 0
        self._k = 0
        self._win: deque[float] = deque()
        self._z = 0j                 # Σ f_j e^{−iωj} over the window, j absolute block index
        self._s1 = self._s2 = 0.0
        self._sc = 0.0               # Σ f over the window's last tone period (`_cycle` blocks)
        self._d2 = 0.0               # Σ (f_k − f_{k−1})² over consecutive blocks of the window
        self._phase = 1 + 0j         # e^{−iωk}
        self._cand_c = 0.0
        self._cand_t = 0.0
        self._hist: deque[tuple[float, float]] = deque(maxlen=self.n)   # (t, C) over the last window
        self._armed = True           # False after a detection, until C falls below the threshold
        self.c = 0.0
        self.share = 0.0
        self.noise = 0.0             # σ̂²: the window's white-noise power per block

    def push(self, t: float, value: float, fresh: bool = True) -> float | None:
        """Add one sample taken at time t; return the spin-end estimate when a peak is confirmed.
        A block stands for the interval its samples cover, so it is stamped t + dt. A sample that
        is not `fresh` (a sensor holding an old reading) enters as the mean of the last tone period
        of blocks: the local level with the tone averaged out, so it adds no energy at ω_syn and
        no noise, where a held noisy raw sample would add its noise for the whole hold (at 8×
        noise two 0.1 s holds took the tone's share from 0.95 to 0.72). The whole window's mean,
        used before, is the level of up to T_syn ago: when the leg before the spin left a
        different lateral force, each hold became a pulse of that difference, which shifted the
        peak of C by up to 0.6 s under dropout (two claims too close to tell apart: two leaders)."""
        if not fresh:
            m = min(len(self._win), self._cycle)
            value = self._sc / m if m else 0.0
        self._acc += value
        m = self._m = self._m + 1
        if m < self.block:
            return None
        f = self._acc / self.block
        self._acc = 0.0
        self._m = 0
        return self._update(t + self._dt, f)

    def _update(self, t: float, f: float) -> float | None:
        n, win = self.n, self._win
        if win:
            self._d2 += (f - win[-1]) ** 2
        win.append(f)
        self._sc += f
        if len(win) > self._cycle:
            self._sc -= win[-self._cycle - 1]
        self._z += f * self._phase
        self._s1 += f
        self._s2 += f * f
        if len(win) > n:
            old = win.popleft()
            self._d2 -= (win[0] - old) ** 2
            self._z -= old * self._phase * self._back
            self._s1 -= old
            self._s2 -= old * old
        self._k += 1
        self._phase *= self._rot
        if self._k % (REFRESH_WINDOWS * n) == 0:
            self._refresh()
        if len(win) < n:
            return None
        c = self.c = 2.0 * abs(self._z) ** 2 / n
        self._hist.append((t, c))
        noise = self.noise = max(0.0, self._d2) / (2.0 * (n - 1))
        structured = self._s2 - self._s1 * self._s1 / n - (n - 3) * noise   # energy white noise leaves
        share = self.share = c / structured if structured > c else 1.0
        c_min = max(self._c_min, self._cfar * noise)
        if not self._armed:
            self._armed = c <= c_min
            return None
        if c > c_min and share > self._ratio and c > self._cand_c:
            self._cand_c, self._cand_t = c, t
            return None
        cand = self._cand_c
        if cand <= 0.0:
            return None
        floor = self._drop * cand
        band = max(floor, self._dip * math.sqrt(noise * cand))
        if t - self._cand_t >= self._confirm and c < cand - band:
            found = self._estimate(cand - (band - floor))
            self._cand_c = 0.0
            self._armed = False
            return found
        return None

    def _estimate(self, level: float) -> float:
        """Halfway between the maximum and the start of its plateau: the earliest time, going back
        from the maximum, with C at or above `level` throughout."""
        t_peak = self._cand_t
        start = t_peak
        for t, c in reversed(self._hist):
            if t > t_peak:
                continue
            if c < level:
                break
            start = t
        return 0.5 * (start + t_peak)

    def _refresh(self) -> None:
        """Recompute Z, S1, S2 exactly from the window (phase restarts at the window's start)."""
        self._phase = 1 + 0j
        z = 0j
        for f in self._win:
            z += f * self._phase
            self._phase *= self._rot
        self._z = z
        w = list(self._win)
        self._s1 = sum(w)
        self._s2 = sum(f * f for f in w)
        self._sc = sum(w[-self._cycle:])
        self._d2 = sum((b - a) ** 2 for a, b in zip(w, w[1:], strict=False))
