"""What one step of a plan costs: travel between a robot's slots and from its start.

The product search (`ltlcraft.mission.product`) asks only for rows and blocks of these costs, so
it runs unchanged on either form:
- `Straight`: Euclidean distances between the slots' centres, computed when asked (an empty
  workspace with every pair of regions joined: no N² matrix is ever built, whatever N);
- `Table`: a metric given as a matrix over regions (the roadmap's shortest collision-free path
  lengths, or the shortest paths over explicit `transitions:`), each slot looking up its region.
Both are metrics (symmetric, triangle inequality), which the search's prunings rely on.
"""
from __future__ import annotations

import numpy as np

#: Up to this many point pairs the nearest-target distances are computed directly (the same
#: sqrt(dx² + dy²) a k-d tree returns), which spares small missions the import of scipy.spatial.
_DIRECT_PAIRS = 1 << 20


class Straight:
    """Straight-line costs between slot centres `xy` (n × 2) and from the start point `p0`."""

    __slots__ = ("p0", "start", "xy")

    def __init__(self, xy: np.ndarray, p0: np.ndarray, start: np.ndarray | None = None) -> None:
        self.xy, self.p0 = xy, p0
        self.start = np.hypot(xy[:, 0] - p0[0], xy[:, 1] - p0[1]) if start is None else start

    def __len__(self) -> int:
        return len(self.xy)

    def sub(self, idx: np.ndarray) -> Straight:
        return Straight(self.xy[idx], self.p0, self.start[idx])

    def row(self, i: int, idx: np.ndarray | None = None) -> np.ndarray:
        """Costs from slot i to the slots `idx` (all when None)."""
        xy = self.xy if idx is None else self.xy[idx]
        return np.hypot(xy[:, 0] - self.xy[i, 0], xy[:, 1] - self.xy[i, 1])

    def block(self, a: np.ndarray | slice, b: np.ndarray) -> np.ndarray:
        """Costs from the slots `a` (rows) to the slots `b` (columns)."""
        xa, xb = self.xy[a], self.xy[b]
        return np.hypot(xa[:, None, 0] - xb[None, :, 0], xa[:, None, 1] - xb[None, :, 1])

    def nearest(self, targets: np.ndarray) -> np.ndarray:
        """For each slot, the cost to its nearest slot among `targets` (a bool mask)."""
        points, t = self.xy, self.xy[targets]
        if len(points) * len(t) <= _DIRECT_PAIRS:
            return np.sqrt(((points[:, None, :] - t[None, :, :]) ** 2).sum(axis=-1)).min(axis=1)
        from scipy.spatial import cKDTree

        near, _ = cKDTree(t).query(points)
        return np.asarray(near)


class Table:
    """Costs looked up in a region metric `dist` (R × R, inf: no path) and the start's row
    `from_start` (R), slot k standing at region `region[k]`."""

    __slots__ = ("dist", "from_start", "region", "start")

    def __init__(self, dist: np.ndarray, from_start: np.ndarray, region: np.ndarray,
                 start: np.ndarray | None = None) -> None:
        self.dist, self.from_start, self.region = dist, from_start, region
        self.start = from_start[region] if start is None else start

    def __len__(self) -> int:
        return len(self.region)

    def sub(self, idx: np.ndarray) -> Table:
        return Table(self.dist, self.from_start, self.region[idx], self.start[idx])

    def row(self, i: int, idx: np.ndarray | None = None) -> np.ndarray:
        """Costs from slot i to the slots `idx` (all when None)."""
        cols = self.region if idx is None else self.region[idx]
        return np.asarray(self.dist[self.region[i], cols])

    def block(self, a: np.ndarray | slice, b: np.ndarray) -> np.ndarray:
        """Costs from the slots `a` (rows) to the slots `b` (columns)."""
        return np.asarray(self.dist[np.ix_(self.region[a], self.region[b])])

    def nearest(self, targets: np.ndarray) -> np.ndarray:
        """For each slot, the cost to its nearest slot among `targets` (a bool mask)."""
        cols = np.unique(self.region[targets])
        if not len(cols):
            return np.full(len(self.region), np.inf)
        return np.asarray(self.dist[:, cols].min(axis=1)[self.region])


Travel = Straight | Table
