"""The compiled PPC (`ltlcraft.sim.fast.follower`) against the reference `PPC`: the same commands,
funnels, violation counts and coasts, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from ltlcraft.mission.model import Gains, ObjectParams
from ltlcraft.sim.follower import PPC, STALE_HOLD, CoastBudget, stale_scale

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast import follower as ff  # noqa: E402


def _same(ppc: PPC, s: np.ndarray) -> None:
    assert (ppc.f, ppc.tq, ppc.rho_f, ppc.rho_tau, ppc.violations, ppc.xi_max, *ppc._fresh) == (
        s[ff.F], s[ff.TQ], s[ff.RHO_F], s[ff.RHO_TAU], s[ff.VIOLATIONS], s[ff.XI_MAX], s[ff.FRESH_U], s[ff.FRESH_R])
    assert (ppc._rho_f_span, ppc._rho_tau_span) == (s[ff.SPAN_F], s[ff.SPAN_TAU])


@pytest.mark.parametrize(("seed", "budget"), [(0, True), (1, True), (2, False), (3, True)])
def test_ppc_matches_reference(seed: int, budget: bool) -> None:
    rng = np.random.default_rng(seed)
    g = Gains()
    obj = ObjectParams()
    cap = CoastBudget(obj, 0.05, 1.0, g.f_d, g.f_d + g.rho_f_inf) if budget else None
    ppc = PPC(g, 0.001, cap)
    ppc.start(g.f_d + 1.0, 0.1, g.rho_f0, g.rho_tau0)
    s = ff.ppc_state(ppc)
    _same(ppc, s)
    force, torque, age = g.f_d + 1.0, 0.0, 0.0
    outside = 0
    for _ in range(20000):
        event = rng.random()
        if event < 0.001:
            f0, t0 = float(rng.normal(g.f_d, 3.0)), float(rng.normal(0.0, 0.5))
            ppc.warm_start(f0, t0)
            ff.ppc_warm_start(s, f0, t0)
        elif event < 0.002:
            ppc.start(force, torque, g.rho_f0, g.rho_tau0)
            ff.ppc_start(s, force, torque, g.rho_f0, g.rho_tau0)
        if age > 0.0 or rng.random() < 0.002:          # a stale window of up to 0.4 s
            age = age + 0.001 if age < rng.uniform(0.0, 0.4) else 0.0
        if age > 0.0:
            assert ppc.coast(age) == ff.ppc_coast(s, age)
        else:
            force = force + float(rng.normal(0.0, 0.4)) + 0.02 * (g.f_d + 1.5 - force)
            torque = 0.98 * torque + float(rng.normal(0.0, 0.05))
            got = ff.ppc_command(s, force, torque)
            assert ppc.command(force, torque) == got
            outside += abs(got[0]) >= g.uf_max
        _same(ppc, s)
    assert ppc.violations > 0 and outside > 0             # funnels left, commands saturated


def test_stale_scale() -> None:
    for age in np.linspace(0.0, 0.5, 501).tolist():
        for hold in (0.0, STALE_HOLD):
            assert ff.stale_scale(age, hold) == stale_scale(age, hold)
