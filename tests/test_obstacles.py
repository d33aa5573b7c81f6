"""Obstacles and transitions in mission files: the geometry tests, the loader's forms, and one
located error (exit 2, file:line:col) per kind of bad obstacle input."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from worlds import WALL

from ltlcraft.cli import main
from ltlcraft.geometry import Shapes, point_segment_distance, polygon_area, segment_distance, self_intersection
from ltlcraft.mission.codec import mission_from_json, mission_to_json, mission_to_spec
from ltlcraft.mission.spec import load_mission


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def with_(old: str, new: str) -> str:
    assert old in WALL, old
    return WALL.replace(old, new, 1)


# -- geometry ------------------------------------------------------------------------------------

def test_point_and_segment_distances_match_closed_forms() -> None:
    d = point_segment_distance(np.array([0.0, 2.0, -1.0]), np.array([1.0, 0.0, 0.0]), 0.0, 0.0, 1.0, 0.0)
    assert np.allclose(d, [1.0, 1.0, 1.0])
    p, q = np.array([[0.0, 1.0], [0.5, -1.0]]), np.array([[1.0, 1.0], [0.5, 1.0]])
    a, b = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    assert np.allclose(segment_distance(p, q, a, b), [1.0, 0.0])


def test_self_intersection_finds_crossing_folding_and_repeated_vertices() -> None:
    assert self_intersection([(0, 0), (1, 0), (1, 1), (0, 1)]) is None
    assert self_intersection([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]) is None   # an L: not convex, simple
    assert self_intersection([(0, 0), (1, 1), (1, 0), (0, 1)]) == (0, 2)                # a bow tie
    assert self_intersection([(0, 0), (2, 0), (1, 0), (1, 1)]) is not None              # folds back on itself
    assert self_intersection([(0, 0), (0, 0), (1, 0), (1, 1)]) == (0, 0)
    assert polygon_area([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]) == pytest.approx(3.0)


def test_clearance_of_points_and_segments_against_a_non_convex_polygon_and_a_disc() -> None:
    shapes = Shapes.of([[(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]], [(5.0, 5.0, 1.0)])
    gaps = shapes.clearance(np.array([0.5, 1.5, 3.0, 5.0, 1.5]), np.array([0.5, 1.5, 0.0, 5.0, 3.0]))
    assert gaps[0] <= 0 and gaps[3] < 0                      # inside the L, inside the disc
    assert gaps[1] == pytest.approx(0.5) and gaps[2] == pytest.approx(1.0)   # in the L's notch; beside it
    assert gaps[4] == pytest.approx(math.hypot(0.5, 1.0))
    seg = shapes.segment_clearance(np.array([[3, 0], [-1, 1.5], [0.2, 0.2], [3, 5]]),
                                   np.array([[3, 3], [3, 1.5], [0.3, 0.3], [7, 5]]))
    assert seg[0] == pytest.approx(1.0) and seg[1] <= 0 and seg[2] <= 0 and seg[3] < 0


# -- the mission file ----------------------------------------------------------------------------

def test_the_three_shapes_load_and_round_trip_through_json_and_the_spec_form(tmp_path: Path) -> None:
    m = load_mission(write(tmp_path, WALL))
    wall, table, pillar = m.obstacles
    assert wall.vertices == ((2.9, 0.0), (3.1, 0.0), (3.1, 2.2), (2.9, 2.2)) and not wall.is_circle
    assert pillar.is_circle and pillar.vertices == ((5.3, 2.0),) and pillar.radius == 0.2
    assert polygon_area(table.vertices) == pytest.approx(0.8 * 0.6)
    c, s = math.cos(0.3), math.sin(0.3)
    assert table.vertices[0] == pytest.approx((1.0 - 0.4 * c + 0.3 * s, 3.0 - 0.4 * s - 0.3 * c))
    assert mission_from_json(mission_to_json(m)) == m
    import yaml

    again = write(tmp_path, yaml.safe_dump(mission_to_spec(m), sort_keys=False))
    assert load_mission(again).obstacles == m.obstacles


def test_a_mission_without_obstacles_writes_the_json_it_wrote_before() -> None:
    m = load_mission(Path(__file__).parents[1] / "specs" / "paper.yaml")
    assert "obstacles" not in mission_to_json(m) and "transitions" not in mission_to_json(m)


def test_transitions_load_with_and_without_cost(tmp_path: Path) -> None:
    m = load_mission(write(tmp_path, with_("agents:", "transitions: [[P1, P2], [P2, P3, 4.5]]\nagents:")))
    assert [(t.a, t.b, t.cost) for t in m.transitions] == [("P1", "P2", None), ("P2", "P3", 4.5)]


BAD = [
    # (what is changed, replacement, line:col, words in the message)
    ("[3.1, 0.0], [3.1, 2.2]", "[3.1, 2.2], [3.1, 0.0]", "9:21",
     "obstacles.wall.polygon: the polygon intersects itself"),
    ("center: [1.5, 1.0]", "center: [3.0, 1.0]", "5:16", "regions.P1.center: region P1's centre (3, 1) is inside"),
    ("[2.9, 2.2]]}", "[2.9, 2.2]]}\n  wall2: {polygon: [[2.9, 2.2], [3.1, 2.2], [3.1, 4.0], [2.9, 4.0]]}", "6:16",
     "regions.P2.center: no collision-free path for the pair reaches region P2"),
    ("radius: 0.2}}", "radius: -1}}", "11:49", "obstacles.pillar.circle.radius: expected a number > 0"),
    ("size: [0.8, 0.6]", "size: [0.8, 0]", "10:44", "obstacles.table.box.size: expected a width and height > 0"),
    ("{circle: {center", "{polygon: [[1, 1], [2, 2]], circle: {center", "11:11",
     "obstacles.pillar: expected exactly one of polygon, box, circle"),
    ("{polygon: [[2.9, 0.0], [3.1, 0.0], [3.1, 2.2], [2.9, 2.2]]}", "{polygon: [[2.9, 0.0], [3.1, 0.0]]}", "9:21",
     "obstacles.wall.polygon: expected a list of at least 3 vertices"),
    ("{polygon: [[2.9, 0.0], [3.1, 0.0], [3.1, 2.2], [2.9, 2.2]]}", "{polygon: [[2.9, 0.0], [3.0, 1.0], [3.1, 2.0]]}",
     "9:21", "obstacles.wall.polygon: the polygon has no area: its vertices lie on one line"),
    ("agents:", "transitions: [[P1, P2], [P2, P9]]\nagents:", "12:25", "unknown region 'P9'"),
    ("agents:", "transitions: [[P1, P2, -3]]\nagents:", "12:24", "transitions[0].cost: expected a cost >= 0"),
    ("agents:", "transitions: []\nagents:", "12:14", "transitions: expected at least one [region, region] edge"),
    ("start: [1.6, 1.8, 0.0]", "start: [3.47, 1.0, 0.0]", "19:12",
     "agents.G.start: the object between the two start poses crosses an obstacle"),
]


@pytest.mark.parametrize(("old", "new", "where", "words"), BAD, ids=[b[3].split(":")[0] for b in BAD])
def test_bad_obstacle_input_exits_2_naming_file_line_col(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                          old: str, new: str, where: str, words: str) -> None:
    text = with_(old, new)
    if "3.47, 1.0" in new:   # both starts moved, clear of the wall, the object across it
        text = text.replace("start: [0.63, 1.8, 0.0]", "start: [2.53, 1.0, 0.0]")
    path = write(tmp_path, text)
    assert main(["compile", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:{where}: " in err and words in err, err
    assert "Traceback" not in err


def test_a_start_footprint_touching_an_obstacle_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = with_("start: [1.6, 1.8, 0.0]", "start: [2.75, 1.0, 0.0]").replace("start: [0.63, 1.8, 0.0]",
                                                                               "start: [1.8, 1.0, 0.0]")
    path = write(tmp_path, text)
    assert main(["compile", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:14:12: agents.A.start: robot A's footprint (radius 0.2 m) at (2.75, 1) touches an obstacle (wall)" \
        in err, err
