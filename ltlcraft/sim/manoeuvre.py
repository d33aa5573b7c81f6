"""Curvature-bounded manoeuvres of the carrying pair: Reeds–Shepp paths inside the arena.

A leader that pulls (or pushes) the object, with the follower holding the rod length and facing
the leader's joint, moves the pair like a kinematic car (bicycle) whose rear axle is the
follower, whose front wheel is the leader and whose steering angle is the leader's joint angle
φ_l: with rod angle θ (follower → leader) and leader speed ue along its effective heading,
ṗ_f = ue cos φ_l (cos θ, sin θ) and θ̇ = ue sin φ_l / L. So |φ_l| ≤ φ_max bounds the follower's
path curvature by tan φ_max / L, forward is pulling, reverse is pushing, and the shortest paths
of such a car between two poses are the Reeds–Shepp words (Reeds & Shepp 1990; formulas 8.1–8.11,
as corrected in LaValle, Planning Algorithms §15.3.2): arcs of the minimum radius and straight
segments, with cusps where the driving direction changes.

`plan_leg` picks, for a leg to a region, the cheapest word over a set of final rod headings (the
leader may arrive with any heading: only its position counts) whose samples keep both robots'
positions inside the arena shrunk by their footprints and a tracking margin; or, if no single
word fits, a word to one of a grid of intermediate poses followed by a word to the goal.
Everything here is geometry of the pair's own configuration: the leader evaluates it on its own
estimate of where the follower is (its pose, its joint angle and the rod length).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from ltlcraft.geometry import Shapes

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
_EPS = 1e-9
#: How far a word's computed end may miss the goal (unit radius) before it is discarded.
END_TOL = 1e-6

Pose = tuple[float, float, float]
Box = tuple[float, float, float, float]          # xmin, ymin, xmax, ymax
#: A word: (steer, signed length) pieces at unit radius; steer +1 left, −1 right, 0 straight;
#: a negative length drives in reverse.
Word = tuple[tuple[int, float], ...]


def _mod2pi(a: float) -> float:
    """a wrapped to (−π, π]."""
    a = math.fmod(a, TWO_PI)
    if a <= -math.pi:
        return a + TWO_PI
    if a > math.pi:
        return a - TWO_PI
    return a


def _polar(x: float, y: float) -> tuple[float, float]:
    return math.hypot(x, y), math.atan2(y, x)


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _mod2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _mod2pi(t1 + math.pi) if t2 < 0 else _mod2pi(t1)
    return tau, _mod2pi(tau - u + v - phi)


# -- the base formulas (unit radius, start at the origin facing +x, goal (x, y, phi)) ------------
# Each returns the pieces of one word or None; the transforms in `_words` give the other 40.

def _lsl(x: float, y: float, phi: float) -> Word | None:          # 8.1  L+ S+ L+
    u, t = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    v = _mod2pi(phi - t)
    return ((1, t), (0, u), (1, v)) if t >= -_EPS and v >= -_EPS else None


def _lsr(x: float, y: float, phi: float) -> Word | None:          # 8.2  L+ S+ R+
    u1, t1 = _polar(x + math.sin(phi), y - 1.0 - math.cos(phi))
    if u1 * u1 < 4.0:
        return None
    u = math.sqrt(u1 * u1 - 4.0)
    t = _mod2pi(t1 + math.atan2(2.0, u))
    v = _mod2pi(t - phi)
    return ((1, t), (0, u), (-1, v)) if t >= -_EPS and v >= -_EPS else None


def _lrl(x: float, y: float, phi: float) -> Word | None:          # 8.3  L+ R- L
    u1, theta = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    if u1 > 4.0:
        return None
    u = -2.0 * math.asin(0.25 * u1)
    t = _mod2pi(theta + 0.5 * u + math.pi)
    v = _mod2pi(phi - t + u)
    return ((1, t), (-1, u), (1, v)) if t >= -_EPS and u <= _EPS else None


def _lrlr_a(x: float, y: float, phi: float) -> Word | None:       # 8.7  L+ R+ L- R-
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = 0.25 * (2.0 + math.hypot(xi, eta))
    if rho > 1.0:
        return None
    u = math.acos(rho)
    t, v = _tau_omega(u, -u, xi, eta, phi)
    return ((1, t), (-1, u), (1, -u), (-1, v)) if t >= -_EPS and v <= _EPS else None


def _lrlr_b(x: float, y: float, phi: float) -> Word | None:       # 8.8  L+ R- L- R+
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if not 0.0 <= rho <= 1.0:
        return None
    u = -math.acos(rho)
    if u < -HALF_PI:
        return None
    t, v = _tau_omega(u, u, xi, eta, phi)
    return ((1, t), (-1, u), (1, u), (-1, v)) if t >= -_EPS and v >= -_EPS else None


def _lrsl(x: float, y: float, phi: float) -> Word | None:         # 8.9  L+ R-(π/2) S- L-
    rho, theta = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    if rho < 2.0:
        return None
    r = math.sqrt(rho * rho - 4.0)
    u = 2.0 - r
    t = _mod2pi(theta + math.atan2(r, -2.0))
    v = _mod2pi(phi - HALF_PI - t)
    return ((1, t), (-1, -HALF_PI), (0, u), (1, v)) if t >= -_EPS and u <= _EPS and v <= _EPS else None


def _lrsr(x: float, y: float, phi: float) -> Word | None:         # 8.10 L+ R-(π/2) S- R-
    rho, theta = _polar(-(y - 1.0 - math.cos(phi)), x + math.sin(phi))
    if rho < 2.0:
        return None
    t, u = theta, 2.0 - rho
    v = _mod2pi(t + HALF_PI - phi)
    return ((1, t), (-1, -HALF_PI), (0, u), (-1, v)) if t >= -_EPS and u <= _EPS and v <= _EPS else None


def _lrslr(x: float, y: float, phi: float) -> Word | None:        # 8.11 L+ R-(π/2) S- L-(π/2) R+
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho, _ = _polar(xi, eta)
    if rho < 2.0:
        return None
    u = 4.0 - math.sqrt(rho * rho - 4.0)
    if u > _EPS:
        return None
    t = _mod2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _mod2pi(t - phi)
    return ((1, t), (-1, -HALF_PI), (0, u), (1, -HALF_PI), (-1, v)) if t >= -_EPS and v >= -_EPS else None


#: (formula, whether its time-reversed "backwards" form is a word too).
_FORMULAS: tuple[tuple[Callable[[float, float, float], Word | None], bool], ...] = (
    (_lsl, False), (_lsr, False), (_lrl, True), (_lrlr_a, False), (_lrlr_b, False), (_lrsl, True),
    (_lrsr, True), (_lrslr, False))


def _words(x: float, y: float, phi: float) -> Iterator[Word]:
    """Every Reeds–Shepp candidate word from the origin to (x, y, phi), unit radius: each base
    formula under time-flip (reverse every piece), reflection (swap left and right) and both,
    and for the CCC and CCSC families also read backwards."""
    xb, yb = x * math.cos(phi) + y * math.sin(phi), x * math.sin(phi) - y * math.cos(phi)
    for f, backwards in _FORMULAS:
        for flip in (1, -1):
            for refl in (1, -1):
                w = f(flip * x, refl * y, flip * refl * phi)
                if w is not None:
                    yield tuple((refl * s, flip * ln) for s, ln in w)
                if backwards:
                    w = f(flip * xb, refl * yb, flip * refl * phi)
                    if w is not None:
                        yield tuple((refl * s, flip * ln) for s, ln in reversed(w))


def _advance(pose: Pose, steer: int, length: float) -> Pose:
    """Drive one piece (unit radius) from pose."""
    x, y, th = pose
    if steer == 0:
        return x + length * math.cos(th), y + length * math.sin(th), th
    th2 = th + steer * length
    return x + (math.sin(th2) - math.sin(th)) / steer, y - (math.cos(th2) - math.cos(th)) / steer, th2


@dataclass(frozen=True, slots=True)
class Path:
    """A manoeuvre of the follower's (rear) point: pieces (curvature, signed length in metres)
    from `start`; `length` the distance driven, `cusps` the changes of driving direction."""

    start: Pose
    pieces: tuple[tuple[float, float], ...]
    length: float
    cusps: int

    def end(self) -> Pose:
        """The pose the path ends at."""
        pose = self.start
        for k, ln in self.pieces:
            pose = drive(pose, k, ln)
        return pose

    def sample(self, ds: float) -> PathSamples:
        """Poses every ≤ ds metres along the path, with curvature, direction and the distance left
        to the end of the current direction (a cusp or the goal)."""
        xs, ys, ths, ks, dirs, dist = [self.start[0]], [self.start[1]], [self.start[2]], [], [], [0.0]
        pose = self.start
        for k, ln in self.pieces:
            n = max(1, math.ceil(abs(ln) / ds))
            step = ln / n
            for _ in range(n):
                pose = drive(pose, k, step)
                xs.append(pose[0])
                ys.append(pose[1])
                ths.append(pose[2])
                ks.append(k)
                dirs.append(1.0 if ln > 0 else -1.0)
                dist.append(dist[-1] + abs(step))
        if dirs:
            ks.insert(0, ks[0])
            dirs.insert(0, dirs[0])
        else:                                   # no pieces (already at the goal): the start alone
            ks, dirs = [0.0], [1.0]
        d, s_cum = np.array(dirs), np.array(dist)
        left = np.empty(len(d))
        end = len(d) - 1
        for i in range(len(d) - 1, -1, -1):     # a cusp sample ends its run: the next one turns back
            if i < len(d) - 1 and d[i + 1] != d[i]:
                end = i
            left[i] = s_cum[end] - s_cum[i]
        return PathSamples(np.array(xs), np.array(ys), np.array(ths), np.array(ks), d, left)


@dataclass(frozen=True, slots=True)
class PathSamples:
    """A path sampled densely: rear-point poses, curvature, driving direction (+1 pull, −1 push)
    and the distance left to the next cusp or the end."""

    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    curvature: np.ndarray
    direction: np.ndarray
    left: np.ndarray


def drive(pose: Pose, curvature: float, length: float) -> Pose:
    """The rear-point pose after driving `length` (signed) at constant `curvature` from `pose`."""
    x, y, th = pose
    if abs(curvature) < 1e-12:
        return x + length * math.cos(th), y + length * math.sin(th), th
    th2 = th + curvature * length
    return (x + (math.sin(th2) - math.sin(th)) / curvature, y - (math.cos(th2) - math.cos(th)) / curvature, th2)


def reeds_shepp(start: Pose, goal: Pose, radius: float) -> list[Path]:
    """All Reeds–Shepp candidate paths from `start` to `goal` at minimum turning `radius`, each
    checked to end at the goal, shortest first."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    c, s = math.cos(start[2]), math.sin(start[2])
    x, y, phi = (c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, _mod2pi(goal[2] - start[2])
    out = []
    seen = set()
    for w in _words(x, y, phi):
        pieces = tuple((st, ln) for st, ln in w if abs(ln) > 1e-10)
        key = tuple((st, round(ln, 9)) for st, ln in pieces)
        if key in seen:
            continue
        seen.add(key)
        end = (0.0, 0.0, 0.0)
        for st, ln in pieces:
            end = _advance(end, st, ln)
        if math.hypot(end[0] - x, end[1] - y) > END_TOL or abs(_mod2pi(end[2] - phi)) > END_TOL:
            continue
        metric = tuple((st / radius, ln * radius) for st, ln in pieces)
        cusps = sum(1 for (_, a), (_, b) in pairwise(pieces) if a * b < 0)
        out.append(Path(start, metric, sum(abs(ln) for _, ln in metric), cusps))
    out.sort(key=lambda p: p.length)
    return out


@dataclass(frozen=True, slots=True)
class Arena:
    """Where the pair's two points may go: the follower's (rear) and the leader's (front)
    positions each inside the workspace shrunk by that robot's footprint and a margin, and with
    `obstacles`, each footprint that margin off every obstacle and the rod between them off
    every obstacle too."""

    rear: Box
    front: Box
    obstacles: Shapes | None = None
    radii: tuple[float, float, float] = (0.0, 0.0, 0.0)    # rear and front footprint radius + margin, margin

    @classmethod
    def of(cls, bounds: tuple[tuple[float, float], tuple[float, float]], rear_radius: float,
           front_radius: float, margin: float, obstacles: Shapes | None = None) -> Arena:
        """The arena for workspace `bounds`, footprint radii, a tracking margin (metres) and obstacles."""
        (x0, y0), (x1, y1) = bounds

        def shrink(r: float) -> Box:
            m = r + margin
            return x0 + m, y0 + m, x1 - m, y1 - m

        shapes = obstacles if obstacles is not None and not obstacles.empty else None
        return cls(shrink(rear_radius), shrink(front_radius), shapes,
                   (rear_radius + margin, front_radius + margin, margin))

    def clearance(self, x: np.ndarray, y: np.ndarray, theta: np.ndarray, rod: float) -> float:
        """The smallest signed distance of the two points to their boxes' edges over the samples
        (negative: outside), and with obstacles, of each footprint (with the margin) and of the rod
        (the margin only) to the nearest obstacle."""
        fx, fy = x + rod * np.cos(theta), y + rod * np.sin(theta)
        worst = math.inf
        for (bx0, by0, bx1, by1), px, py in ((self.rear, x, y), (self.front, fx, fy)):
            inside = np.minimum(np.minimum(px - bx0, bx1 - px), np.minimum(py - by0, by1 - py))
            worst = min(worst, float(np.min(inside)))
        if self.obstacles is not None:
            rear, front, margin = self.radii
            worst = min(worst, float(np.min(self.obstacles.clearance(x, y))) - rear,
                        float(np.min(self.obstacles.clearance(fx, fy))) - front,
                        float(np.min(self.obstacles.segment_clearance(np.column_stack([x, y]),
                                                                      np.column_stack([fx, fy])))) - margin)
        return worst


#: Cost of a cusp and of a reversal of the steering direction, in metres of path (a cusp stops
#: the pair; flipping the steering turns the leader in place under the rod).
CUSP_COST = 0.6
STEER_FLIP_COST = 0.3
#: Final rod headings tried for a goal, and the sampling step of the containment check (m).
GOAL_HEADINGS = 36
CHECK_STEP = 0.04
#: Intermediate poses tried when no single word fits: a grid of positions × headings.
VIA_GRID = 6
VIA_HEADINGS = 8
VIA_TRIES = 80


def path_cost(path: Path) -> float:
    """Length plus the cusp and steering-flip penalties."""
    flips = sum(1 for (a, _), (b, _) in pairwise(path.pieces) if a * b < 0)
    return path.length + CUSP_COST * path.cusps + STEER_FLIP_COST * flips


def _poses(path: Path, ds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rear-point poses every ≤ ds metres along the path, piece by piece in closed form."""
    xs, ys, ths = [np.array([path.start[0]])], [np.array([path.start[1]])], [np.array([path.start[2]])]
    x, y, th = path.start
    for k, ln in path.pieces:
        s = ln * np.arange(1, max(1, math.ceil(abs(ln) / ds)) + 1) / max(1, math.ceil(abs(ln) / ds))
        if abs(k) < 1e-12:
            px, py, pth = x + s * math.cos(th), y + s * math.sin(th), np.full(len(s), th)
        else:
            pth = th + k * s
            px, py = x + (np.sin(pth) - math.sin(th)) / k, y - (np.cos(pth) - math.cos(th)) / k
        xs.append(px)
        ys.append(py)
        ths.append(pth)
        x, y, th = drive((x, y, th), k, ln)
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ths)


def fits(path: Path, arena: Arena, rod: float, slack: float = 0.0) -> bool:
    """Whether both points stay inside the arena along the path (within `slack` metres)."""
    return arena.clearance(*_poses(path, CHECK_STEP), rod) >= -slack


def goal_poses(center: tuple[float, float], rod: float, arena: Arena, extra: tuple[float, ...] = (),
               n: int = GOAL_HEADINGS) -> list[Pose]:
    """Rear poses that put the front point on `center` with both points inside the arena: n rod
    headings around the circle and the `extra` ones."""
    out = []
    for th in (*extra, *(-math.pi + TWO_PI * k / n for k in range(n))):
        pose = (center[0] - rod * math.cos(th), center[1] - rod * math.sin(th), th)
        if arena.clearance(np.array([pose[0]]), np.array([pose[1]]), np.array([th]), rod) >= 0.0:
            out.append(pose)
    return out


def truncate(path: Path, center: tuple[float, float], rod: float, reach: float) -> Path:
    """The path up to where the front point first comes within `reach` of `center` (the leader
    arrives by position: what lies beyond is never driven)."""
    pose, done = path.start, 0.0
    pieces: list[tuple[float, float]] = []
    for k, ln in path.pieces:
        n = max(1, math.ceil(abs(ln) / CHECK_STEP))
        for i in range(1, n + 1):
            q = drive(pose, k, ln * i / n)
            if math.hypot(q[0] + rod * math.cos(q[2]) - center[0], q[1] + rod * math.sin(q[2]) - center[1]) <= reach:
                part = (*pieces, (k, ln * i / n))
                return Path(path.start, part, done + abs(ln) * i / n,
                            sum(1 for (_, a), (_, b) in pairwise(part) if a * b < 0))
        pieces.append((k, ln))
        done += abs(ln)
        pose = drive(pose, k, ln)
    return path


#: Candidates (cheapest first before truncation) whose truncated cost is compared.
SHORTLIST = 40


def _best(start: Pose, goals: list[Pose], radius: float, arena: Arena, rod: float, slack: float,
          target: tuple[tuple[float, float], float] | None = None) -> Path | None:
    """The cheapest word from start to any of the goals that fits the arena; with `target`
    (centre, reach) each is cut where the front point reaches the target and compared so."""
    cands = [p for g in goals for p in reeds_shepp(start, g, radius)]
    cands.sort(key=path_cost)
    if target is None:
        return next((p for p in cands if fits(p, arena, rod, slack)), None)
    best: Path | None = None
    for p in cands[:SHORTLIST]:
        q = truncate(p, target[0], rod, target[1])
        if (best is None or path_cost(q) < path_cost(best)) and fits(q, arena, rod, slack):
            best = q
    if best is None:
        return next((truncate(p, target[0], rod, target[1]) for p in cands[SHORTLIST:] if fits(p, arena, rod, slack)),
                    None)
    return best


def plan_leg(start: Pose, center: tuple[float, float], rod: float, radius: float, arena: Arena,
             reach: float) -> tuple[Path, ...] | None:
    """Paths (one, or two through an intermediate pose) taking the rear point from `start` to a
    pose with the front point on `center`, both points inside the arena all the way; None when
    neither a single word nor one through the via grid fits. Each path ends where the front
    point comes within `reach` of the centre. A start already closer to a wall than the margin
    is given that much slack."""
    # also the start's rod heading and the bearing to the centre: straight pulls and pushes
    goals = goal_poses(center, rod, arena, (start[2], math.atan2(center[1] - start[1], center[0] - start[0])))
    if not goals:
        return None
    here = arena.clearance(np.array([start[0]]), np.array([start[1]]), np.array([start[2]]), rod)
    slack = max(0.0, -here) + 1e-6
    direct = _best(start, goals, radius, arena, rod, slack, (center, reach))
    if direct is not None:
        return (direct,)
    (x0, y0, x1, y1) = arena.rear
    vias = [(x0 + (x1 - x0) * (i + 0.5) / VIA_GRID, y0 + (y1 - y0) * (j + 0.5) / VIA_GRID,
             -math.pi + TWO_PI * k / VIA_HEADINGS)
            for i in range(VIA_GRID) for j in range(VIA_GRID) for k in range(VIA_HEADINGS)]
    vias = [v for v in vias if arena.clearance(np.array([v[0]]), np.array([v[1]]), np.array([v[2]]), rod) >= 0.0]
    vias.sort(key=lambda v: math.dist(start[:2], v[:2]) + math.dist(v[:2], center))
    for via in vias[:VIA_TRIES]:
        first = _best(start, [via], radius, arena, rod, slack)
        if first is None:
            continue
        second = _best(via, goals, radius, arena, rod, 1e-6, (center, reach))
        if second is not None:
            return first, second
    return None


def reachable(start: Pose, center: tuple[float, float], rod: float, radius: float, arena: Arena) -> bool:
    """Whether `plan_leg` finds a manoeuvre (any, not the cheapest: the first word that fits,
    trying goal headings one at a time, before the via grid)."""
    goals = goal_poses(center, rod, arena, (start[2],))
    here = arena.clearance(np.array([start[0]]), np.array([start[1]]), np.array([start[2]]), rod)
    slack = max(0.0, -here) + 1e-6
    for g in goals:
        if any(fits(p, arena, rod, slack) for p in reeds_shepp(start, g, radius)[:4]):
            return True
    return bool(goals) and plan_leg(start, center, rod, radius, arena, math.inf) is not None
