"""The compiled manoeuvre planner (`ltlcraft.sim.fast.manoeuvre`) gives the reference's bits:
`plan_leg_fast` returns what `ltlcraft.sim.manoeuvre.plan_leg` returns (None, or the same paths:
every start, piece, length and cusp count equal, float bits included) and `sample` what
`Path.sample` returns, over thousands of seeded random legs: open and narrow arenas anywhere in
the plane, starts inside, outside the margin and outside the workspace, via-grid plans, no plan,
a pair already at its goal; inputs the kernels leave to Python (obstacles, a radius so small
that a word's pieces are a million radii long) come back from the reference."""
from __future__ import annotations

import math
import random
from collections import Counter
from fractions import Fraction

import numpy as np
import pytest

from ltlcraft.geometry import Shapes
from ltlcraft.sim.leader import SAMPLE_STEP
from ltlcraft.sim.manoeuvre import CHECK_STEP, Arena, Path, Pose, plan_leg

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast import manoeuvre as fm  # noqa: E402  (after the skip: the kernels need numba)

REACHES = (0.1, 0.2, 0.25, 0.5, math.inf)


def path_bits(p: Path) -> tuple[object, ...]:
    """Everything of a path, each float by its bits (float.hex tells -0.0 from 0.0)."""
    return (tuple(float(v).hex() for v in p.start), tuple((k.hex(), ln.hex()) for k, ln in p.pieces),
            float(p.length).hex(), p.cusps, tuple(type(v) for k, ln in p.pieces for v in (k, ln)), type(p.length),
            type(p.cusps))


def check_leg(start: Pose, center: tuple[float, float], rod: float, radius: float, arena: Arena,
              reach: float) -> tuple[Path, ...] | None:
    """plan_leg and plan_leg_fast on one leg: the same result, path by path, bit by bit (and the
    same samples); returns the reference's result."""
    ref = plan_leg(start, center, rod, radius, arena, reach)
    got = fm.plan_leg_fast(start, center, rod, radius, arena, reach)
    leg = (start, center, rod, radius, arena, reach)
    if ref is None:
        assert got is None, leg
        return ref
    assert got is not None and len(got) == len(ref), leg
    for p, q in zip(ref, got, strict=True):
        assert q == p, leg
        assert path_bits(q) == path_bits(p), leg
        check_samples(p, SAMPLE_STEP)
    return ref


def check_samples(p: Path, ds: float) -> None:
    """Path.sample(ds) and the compiled sample: the same arrays, byte for byte."""
    ref, got = p.sample(ds), fm.sample(p, ds)
    for field in ("x", "y", "theta", "curvature", "direction", "left"):
        a, b = getattr(ref, field), getattr(got, field)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), (p, ds, field)


def random_arena(rng: random.Random, width: float, height: float) -> Arena:
    x0, y0 = rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)
    return Arena.of(((x0, y0), (x0 + width, y0 + height)), rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.4),
                    rng.uniform(0.0, 0.2))


def random_leg(rng: random.Random, arena: Arena, spill: float) -> tuple[Pose, tuple[float, float], float, float, float]:
    """A start anywhere in the workspace (`spill` metres beyond it), heading unwrapped, a centre in it."""
    (x0, y0, x1, y1), m = arena.rear, arena.radii[0]
    lo_x, lo_y, hi_x, hi_y = x0 - m, y0 - m, x1 + m, y1 + m         # the workspace
    start = (rng.uniform(lo_x - spill, hi_x + spill), rng.uniform(lo_y - spill, hi_y + spill), rng.uniform(-7.0, 7.0))
    center = (rng.uniform(lo_x, hi_x), rng.uniform(lo_y, hi_y))
    return start, center, rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5), rng.choice(REACHES)


def outcome(ref: tuple[Path, ...] | None) -> int:
    return 0 if ref is None else len(ref)


def margin_state(start: Pose, rod: float, arena: Arena) -> str:
    here = arena.clearance(np.array([start[0]]), np.array([start[1]]), np.array([start[2]]), rod)
    return "inside" if here >= 0.0 else "outside"


def test_open_arenas() -> None:
    """Open arenas (1.2 to 8 m a side) anywhere in the plane, starts in and beyond the workspace."""
    rng = random.Random(19)
    seen: Counter[object] = Counter()
    for _ in range(600):
        arena = random_arena(rng, rng.uniform(1.2, 8.0), rng.uniform(1.2, 8.0))
        start, center, rod, radius, reach = random_leg(rng, arena, 0.5)
        seen[outcome(check_leg(start, center, rod, radius, arena, reach))] += 1
        seen[margin_state(start, rod, arena)] += 1
    assert seen[0] > 100 and seen[1] > 300 and seen["outside"] > 100, seen


def test_narrow_arenas_via_grid() -> None:
    """Corridors (1 to 2.2 m across): many legs only the via grid plans, or none at all."""
    rng = random.Random(7)
    seen: Counter[int] = Counter()
    for _ in range(1000):
        short, long = rng.uniform(1.0, 2.2), rng.uniform(1.5, 7.0)
        arena = random_arena(rng, *((short, long) if rng.random() < 0.5 else (long, short)))
        start, center, rod, radius, _ = random_leg(rng, arena, 0.0)
        seen[outcome(check_leg(start, center, rod, radius, arena, rng.choice(REACHES)))] += 1
    assert seen[2] >= 20 and seen[0] > 200 and seen[1] > 200, seen


def test_at_goal() -> None:
    """The front point on the centre already (and a hair off it): the words to the start's own
    heading are empty or tiny, paths with no pieces included."""
    rng = random.Random(3)
    empty = 0
    for i in range(150):
        arena = random_arena(rng, rng.uniform(2.0, 6.0), rng.uniform(2.0, 6.0))
        (x0, y0, x1, y1) = arena.front
        center = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        rod, th = rng.uniform(0.2, 1.5), rng.uniform(-math.pi, math.pi)
        start = (center[0] - rod * math.cos(th), center[1] - rod * math.sin(th), th)
        if i % 3 == 1:
            center = (math.nextafter(center[0], math.inf), center[1])
        elif i % 3 == 2:
            center = (center[0] + rng.uniform(-1e-3, 1e-3), center[1] + rng.uniform(-1e-3, 1e-3))
        ref = check_leg(start, center, rod, rng.uniform(0.2, 1.5), arena, rng.choice((0.0, 1e-9, 0.1)))
        empty += ref is not None and not ref[0].pieces
    assert empty > 0


def test_samples() -> None:
    """Path.sample at other spacings, of planned paths and of hand-made ones (no pieces, cusps,
    straight and curved pieces, lengths at multiples of the spacing)."""
    rng = random.Random(11)
    paths = []
    while len(paths) < 60:
        arena = random_arena(rng, rng.uniform(2.0, 8.0), rng.uniform(2.0, 8.0))
        found = plan_leg(*random_leg(rng, arena, 0.0)[:4], arena, 0.2)
        paths.extend(found or ())
    start = (0.3, -1.2, 2.0)
    paths += [Path(start, (), 0.0, 0), Path(start, ((0.0, 0.4),), 0.4, 0),
              Path(start, ((1.25, -0.3), (0.0, 0.12), (-1.25, 0.9)), 1.32, 1),
              Path(start, ((1e-13, 1.0), (0.5, -0.04 * 7)), 1.28, 1)]
    for p in paths:
        for ds in (SAMPLE_STEP, CHECK_STEP, rng.uniform(0.005, 0.3)):
            check_samples(p, ds)


def test_decimal_is_round_9() -> None:
    """`_decimal(x)` is the integer CPython's round(x, 9) rounds to (ties to even), and round(x, 9)
    the double nearest that many 1e-9: so the kernels' word keys match the reference's."""
    rng = random.Random(5)
    xs = [rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-10.0, 6.0) for _ in range(20000)]
    # x * 1e9 is a tie (k + 1/2) exactly when x = j / 1024, j odd
    ties = [m / 1024.0 for m in range(-5000, 5000, 3)]
    ties += [(2 * rng.randrange(5 * 10 ** 8) + 1) / 1024.0 for _ in range(500)]
    xs += ties + [math.nextafter(t, math.inf) for t in ties] + [math.nextafter(t, -math.inf) for t in ties]
    xs += [1e-10, 5e-10, 1.5e-9, 999999.9999999995, -999999.9999999995]
    for x in xs:
        if not 0.0 < abs(x) < fm._LONGEST:
            continue
        n = round(Fraction(x) * 10 ** 9)                 # exact, ties to even
        assert fm._decimal(x) == n, x
        assert round(x, 9) == float(Fraction(n, 10 ** 9)), x


def test_left_to_python() -> None:
    """Obstacles, or pieces a million radii long: the kernels do not promise the bits, and the
    reference plans (plan_leg_fast's result is still plan_leg's)."""
    rng = random.Random(2)
    shapes = Shapes.of([[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0)]], [(3.0, 3.0, 0.4)])
    arena = Arena.of(((0.0, 0.0), (5.0, 5.0)), 0.2, 0.2, 0.05, shapes)
    assert arena.obstacles is not None
    for _ in range(5):
        check_leg(*random_leg(rng, arena, 0.0)[:4], arena, 0.2)
    open_arena = Arena.of(((0.0, 0.0), (5.0, 5.0)), 0.2, 0.2, 0.05)
    start, center, rod, radius = (1.0, 1.0, 0.3), (4.0, 3.5), 0.5, 5e-7
    out = np.empty(fm.OUT_SIZE)
    fm.plan_kernel(*start, *center, rod, radius, np.array((*open_arena.rear, *open_arena.front)), 0.2, out,
                   *fm.scratch())
    assert out[0] == fm.DEFER
    assert check_leg(start, center, rod, radius, open_arena, 0.2) is not None


def test_stable_order() -> None:
    """The kernels' merge sort orders as Python's stable sort does: ties in index order."""
    rng = random.Random(13)
    order, spare = np.empty(300, dtype=np.int64), np.empty(300, dtype=np.int64)
    for n in [*range(0, 20), *(rng.randrange(20, 300) for _ in range(200))]:
        keys = np.array([rng.choice((0.5, 1.0, 1.5, -0.0, 0.0, rng.uniform(-2.0, 2.0))) for _ in range(n)])
        fm._stable_order(keys, n, order, spare)
        assert order[:n].tolist() == sorted(range(n), key=lambda i: keys[i])
