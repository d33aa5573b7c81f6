"""The leader's manoeuvre planner, reference `plan_leg` against the compiled `plan_leg_fast`
(`ltlcraft.sim.fast.manoeuvre`), on random legs in arenas without obstacles.

    python bench/fast_manoeuvre.py [--legs 2000] [--seed 0] [--narrow 0.5]

Draws seeded random legs: an open arena (1.2 to 8 m a side) or, a share --narrow of them, a
corridor (1 to 2.2 m across, where the via grid plans), anywhere in the plane; a start anywhere
in the workspace or up to 0.5 m beyond it, a centre in it, rod and turning radius 0.2 to 1.5 m,
a reach among 0.1, 0.2, 0.25, 0.5 m and inf. Plans each leg with both, compares the results bit
for bit (every start, piece, length and cusp count by float.hex, and each path's samples,
Path.sample against sample, byte for byte), and prints per outcome (no plan, one path, two
through the via grid) the legs, the differing ones and the CPU per plan of each side
(time.process_time; the compiled code loaded before timing).

Reference (this machine kind, 2 cores shared, load ~3.5; --legs 5000 --seed 1): 0 differing
legs of 5,000 (no plan 2,300, one path 2,639, via grid 61); CPU per plan, reference / compiled:
no plan 5.73 / 0.104 ms, one path 8.44 / 0.352 ms, via grid 73.3 / 1.19 ms.
"""
from __future__ import annotations

import argparse
import math
import random
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path as FilePath
from typing import Any

ROOT = FilePath(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # measure this checkout, not whichever ltlcraft is installed

from ltlcraft.sim.fast.manoeuvre import plan_leg_fast, sample  # noqa: E402
from ltlcraft.sim.leader import SAMPLE_STEP  # noqa: E402
from ltlcraft.sim.manoeuvre import Arena, Path, PathSamples, plan_leg  # noqa: E402

REACHES = (0.1, 0.2, 0.25, 0.5, math.inf)


def _bytes(s: PathSamples) -> tuple[bytes, ...]:
    return tuple(getattr(s, f).tobytes() for f in ("x", "y", "theta", "curvature", "direction", "left"))


def bits(paths: tuple[Path, ...] | None, samples: Callable[[Path], PathSamples]) -> object:
    """A plan's every value, floats by their bits, and its paths' `samples` as bytes."""
    if paths is None:
        return None
    return [(tuple(float(v).hex() for v in p.start), tuple((k.hex(), ln.hex()) for k, ln in p.pieces),
             float(p.length).hex(), type(p.length), p.cusps, _bytes(samples(p)))
            for p in paths]


def leg(rng: random.Random, narrow: float) -> tuple[Any, ...]:
    """One random leg: (start, centre, rod, radius, arena, reach)."""
    if rng.random() < narrow:
        short, long = rng.uniform(1.0, 2.2), rng.uniform(1.5, 7.0)
        w, h = (short, long) if rng.random() < 0.5 else (long, short)
    else:
        w, h = rng.uniform(1.2, 8.0), rng.uniform(1.2, 8.0)
    x0, y0 = rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0)
    arena = Arena.of(((x0, y0), (x0 + w, y0 + h)), rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.4),
                     rng.uniform(0.0, 0.2))
    start = (rng.uniform(x0 - 0.5, x0 + w + 0.5), rng.uniform(y0 - 0.5, y0 + h + 0.5), rng.uniform(-7.0, 7.0))
    center = (rng.uniform(x0, x0 + w), rng.uniform(y0, y0 + h))
    return start, center, rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5), arena, rng.choice(REACHES)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--narrow", type=float, default=0.5, help="share of corridor arenas")
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    plan_leg_fast(*leg(random.Random(-1), 0.0))       # load (or compile) the kernels
    count: Counter[int] = Counter()
    differ: Counter[int] = Counter()
    cpu: dict[str, dict[int, float]] = {"reference": {0: 0.0, 1: 0.0, 2: 0.0}, "compiled": {0: 0.0, 1: 0.0, 2: 0.0}}
    for _ in range(args.legs):
        a = leg(rng, args.narrow)
        c0 = time.process_time()
        ref = plan_leg(*a)
        c1 = time.process_time()
        got = plan_leg_fast(*a)
        c2 = time.process_time()
        kind = 0 if ref is None else len(ref)
        count[kind] += 1
        cpu["reference"][kind] += c1 - c0
        cpu["compiled"][kind] += c2 - c1
        if bits(ref, lambda p: p.sample(SAMPLE_STEP)) != bits(got, lambda p: sample(p, SAMPLE_STEP)):
            differ[kind] += 1
            print("differs:", a)
    print(f"{args.legs} legs, seed {args.seed}: {sum(differ.values())} differ")
    print(f"{'outcome':<10} {'legs':>7} {'differ':>7} {'reference ms':>13} {'compiled ms':>12} {'ratio':>6}")
    for kind, name in ((0, "no plan"), (1, "one path"), (2, "via grid")):
        n = count[kind]
        if n:
            r, c = cpu["reference"][kind] / n * 1e3, cpu["compiled"][kind] / n * 1e3
            print(f"{name:<10} {n:>7} {differ[kind]:>7} {r:>13.2f} {c:>12.3f} {r / c if c else math.inf:>6.1f}")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
