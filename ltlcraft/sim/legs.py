"""A leader's leg through via-points: which target each manoeuvre aims at and how near it comes.

One leg is a route of targets, the roadmap's via-points and then the region's centre. From where
the pair stands (the follower's point, the rear axle of `ltlcraft.sim.manoeuvre`, and the rod
length) the leader drops each via-point whose successor it already sees, plans one `plan_leg`
manoeuvre to the first target left (ending within VIA_REACH of a via-point, within half the
arrival radius of the centre) and plans the next where it passes within VIA_RADIUS of the
via-point (the centre is reached within the arrival radius). The running leader
(`ltlcraft.sim.leader.Driver`) and the compiler's drivability check (`ltlcraft.mission.drivable`)
both take these rules from here, so the check drives what the leader drives.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from ltlcraft.geometry import Point
from ltlcraft.sim.manoeuvre import Arena, Path, Pose, plan_leg

if TYPE_CHECKING:
    from ltlcraft.mission.roadmap import Roadmap

#: m: a via-point counts as passed with the leader this close (its manoeuvre aims within VIA_REACH).
VIA_RADIUS = 0.3
VIA_REACH = 0.2


#: `plan_leg`'s signature: (start, centre, rod, radius, arena, reach) -> paths or None.
Planner = Callable[[Pose, Point, float, float, Arena, float], tuple[Path, ...] | None]


def manoeuvre(rear: Pose, route: Sequence[Point], rod: float, radius: float, arena: Arena,
              roadmap: Roadmap | None, arrive: float, plan: Planner = plan_leg) -> tuple[int, tuple[Path, ...] | None]:
    """The leader's next manoeuvre along `route` from the rear pose `rear` with the object `rod`
    long (turning `radius`, inside `arena`; `arrive`: the arrival radius): how many targets at the
    head of the route it drops first (via-points whose successor is in sight from the leader,
    straight through the roadmap's grown obstacles) and the manoeuvre to the next one, None when
    `plan_leg` finds none. `plan` is `plan_leg` or one with its results (the compiled engine's)."""
    front = rear[0] + rod * math.cos(rear[2]), rear[1] + rod * math.sin(rear[2])
    done = 0
    while len(route) - done > 1 and roadmap is not None and roadmap.sees(front, route[done + 1]):
        done += 1
    last = done == len(route) - 1
    return done, plan(rear, route[done], rod, radius, arena, 0.5 * arrive if last else VIA_REACH)


def passing(last: bool, arrive: float) -> float:
    """How near the leader comes to a target before it is done with it (m): the arrival radius
    `arrive` at the leg's last target, VIA_RADIUS at a via-point (where it plans the next manoeuvre)."""
    return arrive if last else VIA_RADIUS
