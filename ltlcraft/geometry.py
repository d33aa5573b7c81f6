"""Planar geometry of a workspace's obstacles, vectorised with NumPy: the one place where points,
segments and discs are tested against them (the loader's rules, the roadmap, the leader's
manoeuvre check and the verifier all call these, so they agree on what touching means).

An obstacle is a simple polygon (convex or not, ≥ 3 vertices) or a disc: `Shapes` packs a
mission's obstacles into arrays once (polygon edges as rows x0, y0, x1, y1; discs as rows
cx, cy, r), and every query broadcasts over many points or segments at a time.
Distances are Euclidean; a point inside an obstacle has clearance ≤ 0 (minus its depth for a
disc, 0 for a polygon: what matters everywhere is "inside or closer than a margin").
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

Point = tuple[float, float]


def point_segment_distance(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray,
                           bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Distance from points p to segments a–b (all arrays broadcast together)."""
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    num = (px - ax) * dx + (py - ay) * dy
    s = np.zeros(np.broadcast(num, den).shape)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        np.divide(num, den, out=s, where=den > 0)     # a point-like segment: its one point
    np.minimum(np.maximum(s, 0.0, out=s), 1.0, out=s)
    return np.hypot(px - (ax + s * dx), py - (ay + s * dy))


def _orient(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray, cx: np.ndarray,
            cy: np.ndarray) -> np.ndarray:
    """Twice the signed area of triangle a b c (> 0: counter-clockwise)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _crossing(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(segments p–q and a–b cross at one interior point of both, some three endpoints are collinear)."""
    o1 = _orient(p[..., 0], p[..., 1], q[..., 0], q[..., 1], a[..., 0], a[..., 1])
    o2 = _orient(p[..., 0], p[..., 1], q[..., 0], q[..., 1], b[..., 0], b[..., 1])
    o3 = _orient(a[..., 0], a[..., 1], b[..., 0], b[..., 1], p[..., 0], p[..., 1])
    o4 = _orient(a[..., 0], a[..., 1], b[..., 0], b[..., 1], q[..., 0], q[..., 1])
    s1, s2, s3, s4 = np.sign(o1), np.sign(o2), np.sign(o3), np.sign(o4)     # exactly −1, 0 or 1
    return (s1 * s2 < 0) & (s3 * s4 < 0), (o1 == 0) | (o2 == 0) | (o3 == 0) | (o4 == 0)


def _segment_distance_raw(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least of the four endpoint-to-segment distances (the segment distance unless they cross)."""
    px, py, qx, qy = p[..., 0], p[..., 1], q[..., 0], q[..., 1]
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    return np.minimum(np.minimum(point_segment_distance(px, py, ax, ay, bx, by),
                                 point_segment_distance(qx, qy, ax, ay, bx, by)),
                      np.minimum(point_segment_distance(ax, ay, px, py, qx, qy),
                                 point_segment_distance(bx, by, px, py, qx, qy)))


def segments_cross(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether segments p–q and a–b (arrays of shape (..., 2), broadcast) share a point
    (touching and collinear overlap included)."""
    proper, collinear = _crossing(p, q, a, b)
    return proper | (collinear & (_segment_distance_raw(p, q, a, b) == 0.0))


def segment_distance(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance between segments p–q and a–b (0 where they cross), broadcast over leading axes."""
    proper, _ = _crossing(p, q, a, b)
    return np.where(proper, 0.0, _segment_distance_raw(p, q, a, b))


def ray_crossings(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray, wx: np.ndarray,
                  wy: np.ndarray) -> np.ndarray:
    """Whether edge v–w crosses the ray from point (x, y) towards +x (what the even-odd rule counts;
    all arrays broadcast together)."""
    straddle = (vy > y) != (wy > y)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        cross_x = vx + (y - vy) * (wx - vx) / np.where(wy != vy, wy - vy, 1.0)
    return np.asarray(straddle & (x < cross_x))


def polygon_area(vertices: Sequence[Point]) -> float:
    """Signed area (> 0: counter-clockwise)."""
    v = np.asarray(vertices, dtype=float)
    return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def self_intersection(vertices: Sequence[Point]) -> tuple[int, int] | None:
    """The first pair (i, j), i < j, of edges (edge k runs from vertex k to vertex k+1) that meet
    where they should not: non-adjacent edges sharing a point, adjacent ones folding back onto
    each other, or a zero-length edge (i = j); None for a simple polygon."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    n = len(v)
    nxt = np.roll(v, -1, axis=0)
    short = np.flatnonzero(np.all(v == nxt, axis=1))
    if len(short):
        return int(short[0]), int(short[0])
    # adjacent edges k, k+1 share vertex k+1: they overlap iff the turn there is a full reversal
    prev, nxt2 = v, np.roll(v, -2, axis=0)
    mid = nxt
    turn = _orient(prev[:, 0], prev[:, 1], mid[:, 0], mid[:, 1], nxt2[:, 0], nxt2[:, 1])
    back = (turn == 0) & (((prev - mid) * (nxt2 - mid)).sum(axis=1) > 0)
    i, j = np.triu_indices(n, 1)
    apart = ~((j == i + 1) | ((i == 0) & (j == n - 1)))
    i, j = i[apart], j[apart]
    hit = np.flatnonzero(segments_cross(v[i], nxt[i], v[j], nxt[j]))
    found = [(int(i[hit[0]]), int(j[hit[0]]))] if len(hit) else []
    found += [(k, (k + 1) % n) if k + 1 < n else (0, n - 1) for k in np.flatnonzero(back).tolist()]
    return min(found) if found else None


@dataclass(frozen=True, slots=True, eq=False)
class Shapes:
    """A set of obstacles as arrays: polygon edges (E×4, polygon after polygon; `first`: each
    polygon's first row), each polygon's vertices and discs (C×3: cx, cy, r). Every query tests
    all edges at once (one even-odd count per polygon), so a call costs a few array operations
    whatever the number of obstacles: the leader asks for one pose at a time."""

    edges: np.ndarray
    polygons: tuple[np.ndarray, ...]
    circles: np.ndarray
    first: np.ndarray

    @classmethod
    def of(cls, polygons: Sequence[Sequence[Point]], circles: Sequence[tuple[float, float, float]]) -> Shapes:
        """Pack polygons (vertex lists) and discs (cx, cy, r)."""
        polys = tuple(np.asarray(p, dtype=float).reshape(-1, 2) for p in polygons)
        edges = [np.hstack([p, np.roll(p, -1, axis=0)]) for p in polys]
        size = np.array([len(p) for p in polys], dtype=np.int64)
        return cls(np.vstack(edges) if edges else np.zeros((0, 4)), polys,
                   np.asarray(circles, dtype=float).reshape(-1, 3), np.cumsum(size) - size)

    @classmethod
    def of_obstacles(cls, obstacles: Sequence[Any]) -> Shapes:
        """Pack a mission's obstacles (`ltlcraft.mission.model.Obstacle`: vertices, and a radius > 0
        for a disc round its one vertex)."""
        return cls.of([o.vertices for o in obstacles if not o.radius > 0],
                      [(*o.vertices[0], o.radius) for o in obstacles if o.radius > 0])

    @property
    def empty(self) -> bool:
        return not len(self.edges) and not len(self.circles)

    def _inside(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether each point lies inside some polygon by the even-odd rule (the ray crossings of
        all edges at once, their parity per polygon; a boundary point may go either way: callers
        compare clearances against a margin, where the boundary is distance 0)."""
        e = self.edges
        cross = ray_crossings(x[..., None], y[..., None], e[:, 0], e[:, 1], e[:, 2], e[:, 3])
        odd = np.bitwise_xor.reduceat(cross.view(np.uint8), self.first, axis=-1)
        return np.asarray(odd.any(axis=-1))

    def clearance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """For each point, the distance to the nearest obstacle (≤ 0 inside one)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        out = np.full(np.broadcast(x, y).shape, np.inf)
        if len(self.edges):
            x, y = np.broadcast_arrays(x, y)
            e = self.edges
            d = point_segment_distance(x[..., None], y[..., None], e[:, 0], e[:, 1], e[:, 2], e[:, 3])
            out = np.minimum(out, d.min(axis=-1))
            out = np.where(self._inside(x, y), np.minimum(out, 0.0), out)
        if len(self.circles):
            c = self.circles
            d = np.hypot(x[..., None] - c[:, 0], y[..., None] - c[:, 1]) - c[:, 2]
            out = np.minimum(out, d.min(axis=-1))
        return out

    def segment_clearance(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """For each segment p_k–q_k (arrays k×2), its distance to the nearest obstacle (≤ 0 when it
        crosses one or lies inside one)."""
        p, q = np.asarray(p, dtype=float).reshape(-1, 2), np.asarray(q, dtype=float).reshape(-1, 2)
        out = np.full(len(p), np.inf)
        if len(self.edges):
            e = self.edges
            d = segment_distance(p[:, None, :], q[:, None, :], e[None, :, :2], e[None, :, 2:])
            out = np.minimum(out, d.min(axis=1))
            # a segment wholly inside a polygon meets no edge
            out = np.where(self._inside(p[:, 0], p[:, 1]), np.minimum(out, 0.0), out)
        if len(self.circles):
            c = self.circles
            d = point_segment_distance(c[None, :, 0], c[None, :, 1], p[:, None, 0], p[:, None, 1],
                                       q[:, None, 0], q[:, None, 1]) - c[None, :, 2]
            out = np.minimum(out, d.min(axis=1))
        return out
