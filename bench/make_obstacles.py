"""Make the planner benchmark with obstacles: `bench/data/planner/obstacles/` (instances and the
brute-force optima of the small ones). Deterministic; run once, the files are committed.

    python bench/make_obstacles.py

Each instance `o{N}_k{K}_s{seed}` is like the fully connected ones (`../README.md`: N regions in a
10 × 10 m square, k = N // 10 regions per service a, b, c, d, goal `GF a & GF b & GF c & G !d`,
suffix weight 10) plus K obstacles in the mission-file form (boxes, discs and non-convex L-shaped
polygons, about 12 % of the square) and the clearance 0.1 m the roadmap grows them by. Region
centres and the start lie outside every obstacle and every region is reachable from the start.

The brute-force optimum (N ≤ 50) is independent of ltlcraft's product search and of its roadmap
code but for the grown obstacle pieces (`grown_pieces`, the definition of what a path must
avoid): a visibility graph over all piece vertices outside the other pieces and the points, every
pair tested against every piece by the separating axis theorem (the roadmap clips segments
instead, and prunes to tangent edges; a segment with an end inside a piece ignores that piece but
may not touch an obstacle), networkx Dijkstra for the distances, and for the GF-conjunction goal the optimum
min over entry p, service orders and one region per service of d(start, p) + 10·(cycle p → X1 →
X2 → X3 → p) (with a metric, a straight move to the entry and a cycle through one region per
service is optimal; regions offering d are never entered as waypoints).
"""
from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path

import networkx as nx
import numpy as np

from ltlcraft.geometry import Shapes
from ltlcraft.mission.model import Obstacle
from ltlcraft.mission.roadmap import Roadmap, grown_pieces

OUT = Path(__file__).resolve().parent / "data" / "planner" / "obstacles"
SIZES = [(10, 10, 0), (10, 10, 1), (10, 10, 2), (50, 20, 0), (50, 20, 1), (200, 50, 0), (1000, 100, 0),
         (2000, 200, 0)]
CLEARANCE = 0.1
SIDE = 10.0
BRUTE_MAX = 50


def _obstacles(rng: np.random.Generator, k: int) -> dict[str, dict]:
    scale = math.sqrt(0.12 * SIDE * SIDE / k)
    out: dict[str, dict] = {}
    for i in range(k):
        cx, cy = (float(v) for v in rng.uniform(0.5, SIDE - 0.5, 2))
        kind = rng.choice(["box", "box", "circle", "L"])
        if kind == "box":
            w, h = (float(v) for v in rng.uniform(0.3, 1.0, 2) * scale)
            out[f"O{i}"] = {"box": {"center": [cx, cy], "size": [w, h], "angle": float(rng.uniform(0, math.pi))}}
        elif kind == "circle":
            out[f"O{i}"] = {"circle": {"center": [cx, cy], "radius": float(rng.uniform(0.2, 0.5) * scale)}}
        else:
            a, t = 0.8 * scale, 0.3 * scale
            turn = float(rng.uniform(0, 2 * math.pi))
            c, s = math.cos(turn), math.sin(turn)
            shape = [(0, 0), (a, 0), (a, t), (t, t), (t, a), (0, a)]
            out[f"O{i}"] = {"polygon": [[cx + c * x - s * y, cy + s * x + c * y] for x, y in shape]}
    return out


def to_model(obstacles: dict[str, dict]) -> tuple[Obstacle, ...]:
    """The instance's obstacles as model objects (the loader's conversions)."""
    out = []
    for name, shape in obstacles.items():
        if "polygon" in shape:
            out.append(Obstacle(name, tuple((float(x), float(y)) for x, y in shape["polygon"])))
        elif "circle" in shape:
            out.append(Obstacle(name, (tuple(shape["circle"]["center"]),), float(shape["circle"]["radius"])))
        else:
            (cx, cy), (w, h), t = shape["box"]["center"], shape["box"]["size"], shape["box"].get("angle", 0.0)
            c, s = math.cos(t), math.sin(t)
            corners = ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))
            out.append(Obstacle(name, tuple((cx + c * x - s * y, cy + s * x + c * y) for x, y in corners)))
    return tuple(out)


def make(n: int, k: int, seed: int) -> dict:
    rng = np.random.default_rng(1000 + seed)
    obstacles = _obstacles(rng, k)
    model = to_model(obstacles)
    shapes = Shapes.of_obstacles(model)
    box = ((0.0, 0.0), (SIDE, SIDE))
    while True:
        start = rng.uniform(0, SIDE, 2)
        if shapes.clearance(start[:1], start[1:])[0] > 0:
            break
    cand = rng.uniform(0, SIDE, (n + n // 5 + 5, 2))
    cand = cand[shapes.clearance(cand[:, 0], cand[:, 1]) > 0]
    reach = Roadmap(model, CLEARANCE, box).costs(np.vstack([start, cand])).dist[0, 1:]
    centres = cand[np.isfinite(reach)][:n]
    assert len(centres) == n, (n, k, seed)
    per = max(1, n // 10)
    idx = rng.choice(n, size=4 * per, replace=False)
    services = {int(i): s for s, part in zip("abcd", np.split(idx, 4), strict=True) for i in part}
    return {"name": f"o{n}_k{k}_s{seed}", "start": [float(v) for v in start],
            "regions": {f"R{i}": {"center": [float(x), float(y)], "services": [services[i]] if i in services else []}
                        for i, (x, y) in enumerate(centres)},
            "goal": "GF a & GF b & GF c & G !d", "suffix_weight": 10, "bounds": [[0, 0], [SIDE, SIDE]],
            "clearance": CLEARANCE, "obstacles": obstacles}


def _separated(piece: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """For segments p_s–q_s (S × 2), whether a separating axis keeps each out of the interior of the
    convex polygon `piece`: one of its edge normals or the segment's own normal (the separating axis
    theorem; touching counts as separated)."""
    a, b = piece, np.roll(piece, -1, axis=0)
    e = b - a
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]   # outward (counter-clockwise)
    top = (n * a).sum(axis=1)                                                         # max of the piece along n
    low = np.minimum(p @ n.T, q @ n.T)                                                # S × edges
    by_edge = (low >= top[None, :] - 1e-9).any(axis=1)
    d = q - p
    m = np.column_stack([-d[:, 1], d[:, 0]]) / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)[:, None]
    proj = m @ piece.T                                                                # S × vertices
    at = (m * p).sum(axis=1)
    by_line = (at <= proj.min(axis=1) + 1e-9) | (at >= proj.max(axis=1) - 1e-9)
    return by_edge | by_line


def _inside(piece: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Which points are strictly inside the convex counter-clockwise polygon."""
    a, b = piece, np.roll(piece, -1, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (pts[:, None, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (pts[:, None, 0] - a[:, 0])
    return (cross > 1e-9 * np.hypot(*(b - a).T)).all(axis=1)


def brute_distances(inst: dict) -> np.ndarray:
    """Shortest paths between the regions and the start (last) by a visibility graph over every pair
    of nodes (no pruning), each tested against each piece by the separating axis theorem."""
    pieces = grown_pieces(to_model(inst["obstacles"]), inst["clearance"])
    (x0, y0), (x1, y1) = inst["bounds"]
    corners = []
    for i, piece in enumerate(pieces):
        inner = np.zeros(len(piece), dtype=bool)
        for j, other in enumerate(pieces):
            if j != i:
                inner |= _inside(other, piece)
        keep = ~inner & (piece[:, 0] >= x0) & (piece[:, 0] <= x1) & (piece[:, 1] >= y0) & (piece[:, 1] <= y1)
        corners.append(piece[keep])
    points = np.array([r["center"] for r in inst["regions"].values()] + [inst["start"]], dtype=float)
    nodes = np.vstack([points, *corners])
    holds = np.column_stack([_inside(piece, nodes) for piece in pieces])              # nodes × pieces
    a, b = np.triu_indices(len(nodes), 1)
    clear = np.ones(len(a), dtype=bool)
    for k, piece in enumerate(pieces):
        test = ~(holds[a, k] | holds[b, k]) & clear
        clear[test] = _separated(piece, nodes[a[test]], nodes[b[test]])
    relaxed = np.flatnonzero((holds[a] | holds[b]).any(axis=1) & clear)   # an end inside a piece: no contact
    shapes = Shapes.of_obstacles(to_model(inst["obstacles"]))
    clear[relaxed] = shapes.segment_clearance(nodes[a[relaxed]], nodes[b[relaxed]]) > 0.0
    graph = nx.Graph()
    graph.add_nodes_from(range(len(nodes)))
    w = np.hypot(*(nodes[a] - nodes[b]).T)
    graph.add_weighted_edges_from(zip(a[clear].tolist(), b[clear].tolist(), w[clear].tolist(), strict=True))
    m = len(points)
    dist = np.full((m, m), np.inf)
    for i in range(m):
        for j, d in nx.single_source_dijkstra_path_length(graph, i).items():
            if j < m:
                dist[i, j] = d
    return dist


def brute_optimum(inst: dict, dist: np.ndarray) -> float:
    """min over entry p, service orders and regions of d(s, p) + β·cycle (see the module docstring)."""
    names = list(inst["regions"])
    offers = [inst["regions"][r]["services"] for r in names]
    allowed = [i for i, s in enumerate(offers) if "d" not in s]
    groups = [[i for i, s in enumerate(offers) if x in s] for x in "abc"]
    beta, start = float(inst["suffix_weight"]), len(names)
    best = math.inf
    for order in itertools.permutations(groups):
        layer = dist[np.ix_(allowed, order[0])]
        for prev, cur in itertools.pairwise(order):
            layer = (layer[:, :, None] + dist[np.ix_(prev, cur)][None]).min(axis=1)
        back = dist[np.ix_(order[-1], allowed)].T
        cycle = (layer + back).min(axis=1)
        best = min(best, float((dist[start, allowed] + beta * cycle).min()))
    return best


def main() -> None:
    (OUT / "instances").mkdir(parents=True, exist_ok=True)
    rows = []
    for n, k, seed in SIZES:
        inst = make(n, k, seed)
        (OUT / "instances" / f"{inst['name']}.json").write_text(json.dumps(inst, separators=(",", ":")) + "\n")
        opt = brute_optimum(inst, brute_distances(inst)) if n <= BRUTE_MAX else None
        rows.append({"instance": inst["name"], "n": n, "obstacles": k,
                     "brute_total": "" if opt is None else f"{opt:.9f}"})
        print(rows[-1], flush=True)
    with (OUT / "results.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
