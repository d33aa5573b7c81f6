"""The roadmap: shortest collision-free paths between points of a workspace with obstacles.

Why a visibility graph (and not a PRM): the planner needs exact, deterministic costs between
every pair of regions; among polygonal obstacles the shortest paths bend only at obstacle
vertices, so a visibility graph gives them exactly, with no sampling and no seed.

The obstacles are first grown by the `clearance` the pair needs (`pair_clearance`): every point
of the leader's route keeps that far from every obstacle. The grown obstacle is a union of
convex polygons that contain the exact Minkowski sum with the disc of that radius
(`grown_pieces`): the clearance circle round each polygon vertex is replaced by its circumscribed
`VERTEX_SIDES`-gon (vertices at clearance / cos(π/8) = 1.082 × clearance; its edges are tangent to
the circle, so a path round a corner is at most that much longer than round the exact disc), a
disc obstacle by the circumscribed `CIRCLE_SIDES`-gon of radius r + clearance.
The roadmap is the visibility graph of the pieces' vertices that lie outside every other piece
(and inside the workspace), reduced to the edges tangent at both ends (a shortest path only
bends round the piece a vertex belongs to, so the others never lie on one). A segment is
visible when it crosses the interior of no piece; a segment ending at a point inside a piece (a
start or region centre nearer an obstacle than the clearance) ignores the pieces that point is
in (but may not touch an obstacle), so the pair may leave or enter such a place straight.
Distances between the points asked for are exact shortest-path lengths in that graph (a metric:
the points may be passed through).

The graph is a networkx `Graph` (nodes: corner indices with their `xy`); its all-pairs
distances come from SciPy's compiled Dijkstra over the same graph (`to_scipy_sparse_array`):
networkx's own Dijkstra in Python would take minutes at a thousand regions.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import networkx as nx
import numpy as np

from ltlcraft.geometry import Point, Shapes, _orient, point_segment_distance, polygon_area
from ltlcraft.mission.model import Mission, Obstacle

VERTEX_SIDES = 8       # sides of the polygon circumscribing the clearance circle at a vertex (45° steps)
CIRCLE_SIDES = 16      # sides of the circumscribed polygon of a grown disc
_DEPTH = 1e-9          # m: a segment must go this deep into a piece to cross it (grazing is allowed)
_BLOCK = 4096          # segments tested per batch (bounds the candidate arrays' memory)
ANGLE_BINS = 720       # directions of the angular broad phase (0.5° each)


def pair_clearance(mission: Mission) -> float:
    """How far the leader's route keeps from every obstacle (m): the larger footprint radius, plus
    the rod's off-tracking at the steering the leader plans with, plus the leader's tracking margin.

    The leader drives the pair like a car whose front wheel it is and whose rear axle the follower
    is (`ltlcraft.sim.manoeuvre`): turning at steering (joint) angle φ, the front point runs on a
    circle of radius L/sin φ and the rear on one of L/tan φ about the same centre, so the rear
    cuts the corner by L/sin φ − L/tan φ = L·tan(φ/2) (the off-tracking; L the rod length at the
    follower's force set-point). The leader plans with φ ≤ joint_limit − PLAN_MARGIN, so a route
    that keeps this clearance leaves room for the follower's footprint inside the turn too."""
    from ltlcraft.sim.leader import PLAN_MARGIN, TRACK_MARGIN

    obj = mission.object
    rod = obj.length - mission.controllers.f_d / obj.stiffness
    steer = max(0.0, max(a.robot.joint_limit for a in mission.agents) - PLAN_MARGIN)
    radius = max(a.robot.radius for a in mission.agents)
    return radius + rod * math.tan(steer / 2.0) + TRACK_MARGIN


def _ring(center: np.ndarray, r: float, sides: int) -> np.ndarray:
    """The regular `sides`-gon circumscribing the circle of radius r round `center` (counter-clockwise,
    one fixed orientation for all, so neighbouring rings share their directions)."""
    far = r / math.cos(math.pi / sides)
    ang = 2.0 * math.pi * (np.arange(sides) + 0.5) / sides
    return center + far * np.column_stack([np.cos(ang), np.sin(ang)])


def _hull(pts: np.ndarray) -> np.ndarray:
    """The convex hull, counter-clockwise (Andrew's monotone chain), collinear points dropped."""
    pts = np.unique(pts, axis=0)
    if len(pts) < 3:
        return pts

    def half(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1]) - (
                    out[-1][1] - out[-2][1]) * (p[0] - out[-2][0]) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _convex(v: np.ndarray) -> bool:
    turns = _orient(np.roll(v[:, 0], 1), np.roll(v[:, 1], 1), v[:, 0], v[:, 1], np.roll(v[:, 0], -1),
                    np.roll(v[:, 1], -1))
    return bool((turns >= 0).all() or (turns <= 0).all())


def grown_pieces(obstacles: Sequence[Obstacle], clearance: float) -> list[np.ndarray]:
    """Convex pieces (counter-clockwise vertex arrays) whose union contains every obstacle grown by
    `clearance`: a disc's circumscribed `CIRCLE_SIDES`-gon; a convex polygon's one piece, the hull of
    the `VERTEX_SIDES`-gons circumscribing the clearance circle at each vertex; a non-convex
    polygon's such ring per vertex and, per edge, the rectangle the edge sweeps (which with the rings
    covers the grown boundary; the inside needs no piece: a segment from outside must cross it)."""
    pieces = []
    for o in obstacles:
        v = np.asarray(o.vertices, dtype=float)
        if o.is_circle:
            pieces.append(_ring(v[0], o.radius + clearance, CIRCLE_SIDES))
            continue
        if clearance <= 0:
            pieces.append(v if polygon_area(o.vertices) > 0 else v[::-1])
            continue
        rings = [_ring(p, clearance, VERTEX_SIDES) for p in v]
        if _convex(v):
            pieces.append(_hull(np.vstack(rings)))
            continue
        pieces += rings
        for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
            d = b - a
            n = clearance * np.array([-d[1], d[0]]) / math.hypot(d[0], d[1])
            pieces.append(np.array([a - n, b - n, b + n, a + n]))
    return pieces


@dataclass(frozen=True, slots=True, eq=False)
class _Pieces:
    """Convex pieces as half-planes n·x < h (K pieces × M edges, shorter pieces padded with a
    repeat of their last edge) and enclosing discs (the broad phase), for batched segment tests."""

    normal: np.ndarray      # K × M × 2
    offset: np.ndarray      # K × M
    disc: np.ndarray        # K × 3: a disc containing the piece (centre, radius)
    vertex: np.ndarray      # K × M × 2 (shorter pieces padded with their last vertex)

    @classmethod
    def of(cls, pieces: Sequence[np.ndarray]) -> _Pieces:
        m = max((len(p) for p in pieces), default=1)
        normal = np.zeros((len(pieces), m, 2))
        offset = np.zeros((len(pieces), m))
        disc = np.zeros((len(pieces), 3))
        vertex = np.zeros((len(pieces), m, 2))
        for k, p in enumerate(pieces):
            vertex[k, :len(p)], vertex[k, len(p):] = p, p[-1]
            mid = p.mean(axis=0)
            disc[k] = mid[0], mid[1], np.hypot(*(p - mid).T).max()
            e = np.roll(p, -1, axis=0) - p
            n = np.column_stack([e[:, 1], -e[:, 0]])     # outward for a counter-clockwise polygon
            n /= np.maximum(np.hypot(n[:, 0], n[:, 1]), 1e-300)[:, None]
            h = (n * p).sum(axis=1)
            normal[k, :len(p)], offset[k, :len(p)] = n, h
            normal[k, len(p):], offset[k, len(p):] = n[-1], h[-1]
        return cls(normal, offset, disc, vertex)

    def inside(self, pts: np.ndarray) -> np.ndarray:
        """N × K: which points lie strictly inside which pieces."""
        if not len(self.offset):
            return np.zeros((len(pts), 0), dtype=bool)
        depth = np.einsum("kmd,nd->nkm", self.normal, pts) - self.offset[None]
        return np.asarray((depth < -_DEPTH).all(axis=2))

    def blocked(self, p: np.ndarray, q: np.ndarray, skip_p: np.ndarray, skip_q: np.ndarray) -> np.ndarray:
        """Which segments p_s–q_s cross a piece's interior, ignoring the pieces each endpoint is
        inside (`skip_p`, `skip_q`: S × K)."""
        out = np.zeros(len(p), dtype=bool)
        if not len(self.offset) or not len(p):
            return out
        for lo in range(0, len(p), _BLOCK):
            pp, qq = p[lo:lo + _BLOCK], q[lo:lo + _BLOCK]
            c = self.disc
            cand = point_segment_distance(c[None, :, 0], c[None, :, 1], pp[:, 0, None], pp[:, 1, None],
                                          qq[:, 0, None], qq[:, 1, None]) < c[None, :, 2]
            cand &= ~(skip_p[lo:lo + _BLOCK] | skip_q[lo:lo + _BLOCK])
            s, k = np.nonzero(cand)
            if len(s):
                hit = self._clip(pp[s], qq[s], k)
                out[lo:lo + _BLOCK] |= np.bincount(s[hit], minlength=len(pp)) > 0
        return out

    def _clip(self, p: np.ndarray, q: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Whether each segment p_c–q_c goes into the interior of piece k_c (Cyrus–Beck clipping)."""
        nx_, ny_, h = self.normal[k, :, 0], self.normal[k, :, 1], self.offset[k]      # C × M
        d = q - p
        a = nx_ * p[:, 0, None] + ny_ * p[:, 1, None] - h + _DEPTH        # a + t·bb < 0: inside at t
        bb = nx_ * d[:, 0, None] + ny_ * d[:, 1, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -a / bb
        t_lo = np.max(np.where(bb < 0, t, -np.inf), axis=1, initial=0.0)
        t_hi = np.min(np.where(bb > 0, t, np.inf), axis=1, initial=1.0)
        never = ((bb == 0) & (a >= 0)).any(axis=1)
        return np.asarray((t_lo < t_hi) & ~never)

    def hidden_from(self, p: np.ndarray, targets: np.ndarray, skip_p: np.ndarray,
                    skip_t: np.ndarray | None = None) -> np.ndarray:
        """Which segments from the point p to each of `targets` cross a piece's interior, ignoring
        the pieces p is inside (`skip_p`: K) and each target is inside (`skip_t`: T × K).

        The broad phase is angular: seen from p (outside it) a convex piece covers an interval of
        directions, registered in ANGLE_BINS bins; a target is tested (exactly, `_clip`) only
        against the pieces of its direction's bin that come nearer p than the target is."""
        out = np.zeros(len(targets), dtype=bool)
        if not len(self.offset) or not len(targets):
            return out
        d = self.vertex - p
        c = self.disc[:, :2] - p
        base = np.arctan2(c[:, 1], c[:, 0])
        rel = (np.arctan2(d[..., 1], d[..., 0]) - base[:, None] + math.pi) % (2 * math.pi) - math.pi
        real = (d * d).sum(axis=2) > 1e-24                              # p itself may be a vertex
        lo = np.where(real, rel, np.inf).min(axis=1)
        hi = np.where(real, rel, -np.inf).max(axis=1)
        use = ~skip_p & (lo <= hi)
        width = 2 * math.pi / ANGLE_BINS
        b_lo = np.floor((base + lo - 1e-9) / width).astype(np.int64)
        b_hi = np.floor((base + hi + 1e-9) / width).astype(np.int64)
        count = np.where(use, b_hi - b_lo + 1, 0)
        piece = np.repeat(np.arange(len(count)), count)
        first = np.cumsum(count) - count
        bins = (np.repeat(b_lo, count) + np.arange(len(piece)) - np.repeat(first, count)) % ANGLE_BINS
        order = np.argsort(bins, kind="stable")
        piece = piece[order]
        starts = np.searchsorted(bins[order], np.arange(ANGLE_BINS + 1))
        tv = targets - p
        tb = (np.floor(np.arctan2(tv[:, 1], tv[:, 0]) / width).astype(np.int64)) % ANGLE_BINS
        n_t = starts[tb + 1] - starts[tb]
        pair_t = np.repeat(np.arange(len(targets)), n_t)
        if not len(pair_t):
            return out
        pair_k = piece[np.repeat(starts[tb] - (np.cumsum(n_t) - n_t), n_t) + np.arange(len(pair_t))]
        near = np.hypot(c[:, 0], c[:, 1]) - self.disc[:, 2]
        far = np.sqrt(np.where(real, (d * d).sum(axis=2), 0.0).max(axis=1))
        t_dist = np.hypot(tv[:, 0], tv[:, 1])
        keep = t_dist[pair_t] > near[pair_k]
        if skip_t is not None:
            keep &= ~skip_t[pair_t, pair_k]
        pair_t, pair_k = pair_t[keep], pair_k[keep]
        # a target beyond the piece's farthest vertex, strictly inside its interval of directions, is
        # behind it (the piece is convex): hidden without clipping
        rel_t = (np.arctan2(tv[pair_t, 1], tv[pair_t, 0]) - base[pair_k] + math.pi) % (2 * math.pi) - math.pi
        behind = (rel_t > lo[pair_k] + 1e-9) & (rel_t < hi[pair_k] - 1e-9) & (t_dist[pair_t] > far[pair_k] + 1e-9)
        out[pair_t[behind]] = True
        rest = ~out[pair_t]
        pair_t, pair_k = pair_t[rest], pair_k[rest]
        hit = self._clip(np.broadcast_to(p, (len(pair_t), 2)), targets[pair_t], pair_k)
        out[pair_t[hit]] = True
        return out


@dataclass(frozen=True, slots=True, eq=False)
class Costs:
    """Shortest collision-free path lengths between given points (`dist`, P × P, inf: no path)
    and the via-points of each path (`route`); `_mid[i, j]` a point the path passes through
    (−1: none)."""

    points: np.ndarray
    dist: np.ndarray
    _roadmap: Roadmap
    _mid: np.ndarray          # P × P: a point the path passes through (−1: none)

    def route(self, i: int, j: int) -> tuple[Point, ...]:
        """The via-points (corners and passed points) of the shortest path from point i to j."""
        if i == j or not math.isfinite(self.dist[i, j]):
            return ()
        k = int(self._mid[i, j])
        if k >= 0:
            p = self.points[k]
            return (*self.route(i, k), (float(p[0]), float(p[1])), *self.route(k, j))
        return self._roadmap.between(self.points[i], self.points[j])


class Roadmap:
    """The visibility graph of a workspace's grown obstacles (see the module docstring)."""

    def __init__(self, obstacles: Sequence[Obstacle], clearance: float,
                 bounds: tuple[tuple[float, float], tuple[float, float]], inset: float = 0.0) -> None:
        self.clearance = clearance
        self.shapes = Shapes.of_obstacles(obstacles)
        self._obstacles = tuple(obstacles)
        per = [grown_pieces((o,), clearance) for o in obstacles]
        raw = [p for ps in per for p in ps]
        self._source = np.repeat(np.arange(len(per)), [len(ps) for ps in per])   # piece -> its obstacle
        self.pieces = _Pieces.of(raw)
        corners, prev, nxt = [], [], []
        for p in raw:
            corners.append(p)
            prev.append(np.roll(p, 1, axis=0))
            nxt.append(np.roll(p, -1, axis=0))
        xy = np.vstack(corners) if corners else np.zeros((0, 2))
        owner = np.repeat(np.arange(len(raw)), [len(p) for p in raw]).astype(int)
        inside = self.pieces.inside(xy)
        inside[np.arange(len(xy)), owner] = False
        (x0, y0), (x1, y1) = bounds
        keep = ~inside.any(axis=1) & (xy[:, 0] >= x0 + inset) & (xy[:, 0] <= x1 - inset)
        keep &= (xy[:, 1] >= y0 + inset) & (xy[:, 1] <= y1 - inset)
        keep &= _unique(xy)
        self.corners = xy[keep]
        self._prev = (np.vstack(prev) if prev else np.zeros((0, 2)))[keep]
        self._next = (np.vstack(nxt) if nxt else np.zeros((0, 2)))[keep]
        v = len(self.corners)
        i, j = np.triu_indices(v, 1)
        ok = self._tangent(self.corners[i], i) & self._tangent(self.corners[j], j)
        i, j = i[ok], j[ok]
        seen = np.zeros(len(i), dtype=bool)
        free = np.zeros(len(raw), dtype=bool)
        for u, lo, hi in _runs(i):
            seen[lo:hi] = ~self.pieces.hidden_from(self.corners[u], self.corners[j[lo:hi]], free)
        i, j = i[seen], j[seen]
        w = np.hypot(*(self.corners[i] - self.corners[j]).T)
        self.graph = nx.Graph()
        self.graph.add_nodes_from((k, {"xy": (float(p[0]), float(p[1]))}) for k, p in enumerate(self.corners))
        self.graph.add_weighted_edges_from(zip(i.tolist(), j.tolist(), w.tolist(), strict=True))
        if v:
            from scipy.sparse.csgraph import dijkstra

            matrix = nx.to_scipy_sparse_array(self.graph, nodelist=range(v), weight="weight", format="csr")
            self._dist, self._pred = dijkstra(matrix, directed=False, return_predecessors=True)
        else:
            self._dist, self._pred = np.zeros((0, 0)), np.zeros((0, 0), dtype=int)

    def _hidden(self, p: np.ndarray, targets: np.ndarray, skip_p: np.ndarray,
                skip_t: np.ndarray | None = None) -> np.ndarray:
        """`_Pieces.hidden_from`, and a segment that ignored a piece an end lies in must not touch
        an obstacle itself (it may come nearer than the clearance, never into contact)."""
        out = self.pieces.hidden_from(p, targets, skip_p, skip_t)
        relaxed = np.full(len(targets), bool(skip_p.any())) if skip_t is None else skip_t.any(axis=1) | skip_p.any()
        check = np.flatnonzero(relaxed & ~out)
        if len(check):
            skipped = skip_p | (skip_t[check].any(axis=0) if skip_t is not None else False)
            owners = Shapes.of_obstacles([self._obstacles[i] for i in np.unique(self._source[skipped])])
            near = owners.segment_clearance(np.broadcast_to(p, (len(check), 2)), targets[check])
            out[check[~(near > 0.0)]] = True
        return out

    def _tangent(self, p: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Whether the lines from points p to corners k leave both of k's neighbours on one side
        (only such lines can bend round k on a shortest path)."""
        c = self.corners[k]
        a = _orient(p[:, 0], p[:, 1], c[:, 0], c[:, 1], self._prev[k, 0], self._prev[k, 1])
        b = _orient(p[:, 0], p[:, 1], c[:, 0], c[:, 1], self._next[k, 0], self._next[k, 1])
        return np.asarray(a * b >= 0)

    def _attach(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """P × V lengths of the visible tangent segments from the points to the corners (inf where
        none), and P × K: which pieces each point is inside."""
        v = len(self.corners)
        ins = self.pieces.inside(pts)
        out = np.full((len(pts), v), np.inf)
        if not v or not len(pts):
            return out, ins
        i, j = np.divmod(np.arange(len(pts) * v), v)
        ok = self._tangent(pts[i], j)
        i, j = i[ok], j[ok]
        seen = np.zeros(len(i), dtype=bool)
        for a, lo, hi in _runs(i):
            seen[lo:hi] = ~self._hidden(pts[a], self.corners[j[lo:hi]], ins[a])
        i, j = i[seen], j[seen]
        out[i, j] = np.hypot(*(pts[i] - self.corners[j]).T)
        return out, ins

    def costs(self, points: np.ndarray) -> Costs:
        """Shortest collision-free distances between every pair of `points` (P × 2)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        n = len(pts)
        att, ins = self._attach(pts)
        direct = np.full((n, n), np.inf)
        for a in range(n - 1):
            rest = pts[a + 1:]
            seen = np.flatnonzero(~self._hidden(pts[a], rest, ins[a], ins[a + 1:])) + a + 1
            d = np.hypot(pts[seen, 0] - pts[a, 0], pts[seen, 1] - pts[a, 1])
            direct[a, seen] = direct[seen, a] = d
        np.fill_diagonal(direct, 0.0)
        dist = direct
        if len(self.corners) and n:
            # h[a, v]: from point a to corner v through the corners; then on to each point from its corners
            h = np.full((n, len(self.corners)), np.inf)
            for a in range(n):
                us = np.flatnonzero(np.isfinite(att[a]))
                if len(us):
                    h[a] = (att[a, us, None] + self._dist[us]).min(axis=0)
            dist = dist.copy()
            for b in range(n):                          # only pairs the straight segment does not join
                vs = np.flatnonzero(np.isfinite(att[b]))
                rows = np.flatnonzero(~np.isfinite(direct[:, b]))
                if len(vs) and len(rows):
                    dist[rows, b] = (h[rows[:, None], vs[None, :]] + att[b, vs][None, :]).min(axis=1)
        mid = np.full((n, n), -1, dtype=np.int64)
        for k in np.flatnonzero(ins.any(axis=1)):     # points inside a grown piece: close the metric over them
            cand = dist[:, k, None] + dist[None, k, :]
            better = cand < dist * (1 - 1e-12)
            if better.any():
                dist = np.where(better, cand, dist)
                mid = np.where(better, k, mid)
        return Costs(pts, dist, self, mid)

    def sees(self, p: Point, q: Point) -> bool:
        """Whether the straight segment p–q is clear (as the roadmap's edges are: it crosses no grown
        piece but those an end lies in)."""
        pts = np.array([p, q], dtype=float)
        ins = self.pieces.inside(pts)
        return not self._hidden(pts[0], pts[1:], ins[0], ins[1:])[0]

    def between(self, p: np.ndarray | Point, q: np.ndarray | Point) -> tuple[Point, ...]:
        """The corners on the shortest path from p to q (empty: straight, or no path)."""
        pts = np.array([p, q], dtype=float)
        att, ins = self._attach(pts)
        straight = not self.pieces.blocked(pts[:1], pts[1:], ins[:1], ins[1:])[0]
        direct = float(np.hypot(*(pts[1] - pts[0]))) if straight else math.inf
        if not len(self.corners):
            return ()
        tot = att[0][:, None] + self._dist + att[1][None, :]
        u, v = np.unravel_index(int(np.argmin(tot)), tot.shape)
        if not tot[u, v] < direct:
            return ()
        chain = [int(v)]
        while chain[-1] != u:
            chain.append(int(self._pred[u, chain[-1]]))
        return tuple((float(self.corners[k][0]), float(self.corners[k][1])) for k in reversed(chain))


def _runs(keys: np.ndarray) -> list[tuple[int, int, int]]:
    """(key, start, stop) of each run of equal values in the sorted array `keys`."""
    if not len(keys):
        return []
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    stops = np.r_[starts[1:], len(keys)]
    return [(int(keys[a]), int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


def _unique(xy: np.ndarray) -> np.ndarray:
    """Keep the first of corners that coincide (to 1e-12 m)."""
    if not len(xy):
        return np.zeros(0, dtype=bool)
    _, first = np.unique(np.round(xy, 12), axis=0, return_index=True)
    keep = np.zeros(len(xy), dtype=bool)
    keep[first] = True
    return keep


@lru_cache(maxsize=8)
def roadmap(obstacles: tuple[Obstacle, ...], clearance: float,
            bounds: tuple[tuple[float, float], tuple[float, float]], inset: float = 0.0) -> Roadmap:
    """The roadmap of these obstacles (cached: validation, planning and the leaders share it)."""
    return Roadmap(obstacles, clearance, bounds, inset)


def mission_roadmap(mission: Mission) -> Roadmap:
    """The roadmap of a mission's obstacles, grown by the pair's clearance, with its corners where
    the leader's footprint fits inside the workspace (and its tracking margin)."""
    from ltlcraft.sim.leader import TRACK_MARGIN

    inset = max(a.robot.radius for a in mission.agents) + TRACK_MARGIN
    return roadmap(mission.obstacles, pair_clearance(mission), mission.workspace.bounds, inset)
