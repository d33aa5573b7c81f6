"""Mission files: defaults, partial sections, and one located SpecError per kind of bad input."""
from __future__ import annotations

from pathlib import Path

import pytest

from ltlcraft.errors import SpecError
from ltlcraft.mission.model import Gains, ProtocolParams, SimSettings
from ltlcraft.mission.spec import load_mission, load_spec

BASE = """\
version: 1
regions:
  P1: {center: [1.30, 3.47], radius: 0.15}
  P2: {center: [3.48, 1.78], radius: 0.15}
  P4: {center: [2.32, 2.53], radius: 0.15}
agents:
  A:
    start: [1.53, 3.63, 0.50]
    leader: true
    services: {P1: [pA1], P4: [pA4]}
    goal: "GF pA1 & GF pA4"
  G:
    start: [0.678745, 3.164957, 0.50]
    services: {P2: [pG2]}
    goal: GF pG2
"""


def write(tmp_path: Path, text: str, name: str = "m.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error(tmp_path: Path, text: str) -> str:
    path = write(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_mission(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    return message[len(str(path)):]


def test_minimal_file_gets_model_defaults_and_file_stem_name(tmp_path: Path) -> None:
    m = load_mission(write(tmp_path, BASE, "arena-3.yaml"))
    assert m.name == "arena-3"
    assert m.protocol == ProtocolParams() and m.simulation == SimSettings() and m.controllers == Gains()
    assert [a.name for a in m.agents] == ["A", "G"]
    assert m.agent("A").labelling == {"P1": ("pA1",), "P4": ("pA4",)}
    assert m.agent("G").leader is False and m.agent("A").leader is True
    assert m.region("P2").center == (3.48, 1.78)


def test_partial_sections_override_single_fields(tmp_path: Path) -> None:
    text = BASE + "simulation: {seed: 3, dt: 2e-3, noise: {force: 0.5}}\ncontrollers: {steer_gain: 4}\nplanner: {suffix_weight: 2}\n"
    m = load_mission(write(tmp_path, text))
    assert m.simulation.seed == 3 and m.simulation.noise.force == 0.5 and m.simulation.dt == 0.002
    assert m.simulation.duration == SimSettings().duration and m.simulation.noise.torque == SimSettings().noise.torque
    assert m.controllers.steer_gain == 4.0 and m.controllers.track_lateral == Gains().track_lateral
    assert m.planner.suffix_weight == 2.0


def test_paper_spec_loads_the_sim_notes_layout() -> None:
    m = load_mission(Path(__file__).parents[1] / "specs" / "paper.yaml")
    assert m.name == "paper-experiment"
    assert [(r.name, r.center) for r in m.regions] == [
        ("P1", (1.30, 3.47)), ("P2", (3.48, 1.78)), ("P3", (2.91, 0.52)), ("P4", (2.32, 2.53)), ("P5", (1.06, 0.62))]
    assert m.agent("G").start == (0.678745, 3.164957, 0.50)


CASES = [
    # (replace this, with that, expected message fragment)
    ("regions:\n", "regions: [\n", ":4:3: YAML syntax error: expected ',' or ']'"),
    ("radius: 0.15}\n  P2", "radious: 0.15}\n  P2", ":3:30: regions.P1.radious: unknown key 'radious'; did you mean 'radius'?"),
    ("    leader: true\n", "    leader: true\n    goals: GF pA1\n", "agents.A.goals: unknown key 'goals'; did you mean 'goal'?"),
    ("start: [1.53, 3.63, 0.50]", "start: [1.53, 3.63]", ":8:12: agents.A.start: expected a list of 3 numbers [x, y, theta]"),
    ("start: [1.53, 3.63, 0.50]", "start: [1.53, '3.63', 0.50]", ":8:19: agents.A.start[1]: expected a number"),
    ("radius: 0.15}\n  P2", "radius: true}\n  P2", "regions.P1.radius: expected a number, got a boolean (true)"),
    ("radius: 0.15}\n  P2", "radius: 0}\n  P2", "regions.P1.radius: expected a number > 0"),
    ("radius: 0.15}\n  P2", "radius: -1}\n  P2", "regions.P1.radius: expected a number > 0"),
    ("[3.48, 1.78]", "[4.48, 1.78]", ":4:16: regions.P2.center: region (4.48, 1.78) radius 0.15 is not inside the workspace"),
    ("{P2: [pG2]}", "{P9: [pG2]}", "agents.G.services.P9: unknown region 'P9'"),
    ("{P2: [pG2]}", "{P2: [pA1]}", "agents.G.services.P2[0]: service 'pA1' is already offered by agent A"),
    ('goal: "GF pA1 & GF pA4"', 'goal: "GF pA1 & GF (pA4"', ":11:24: agents.A.goal: missing closing parenthesis"),
    ("goal: GF pG2", "goal: GF pG2 &", ":15:18: agents.G.goal: missing right operand for \"&\""),
    ("goal: GF pG2", "goal: |\n      GF pG2 U", ":16:14: agents.G.goal: missing right operand for \"U\""),
    ('goal: "GF pA1 & GF pA4"', 'goal: "GF pA1 & GF pA7"', "agents.A.goal: the goal names service 'pA7', which A offers at no region"),
    ('goal: "GF pA1 & GF pA4"', 'goal: "GF pA1 & GF pG2"', "it is a service of agent G"),
    ("    leader: true\n", "", "agents: exactly one agent must start as leader ('leader: true'), got none"),
    ("    services: {P2: [pG2]}", "    leader: true\n    services: {P2: [pG2]}", "got A and G"),
    ("    leader: true\n", "    leader: yes please\n", "agents.A.leader: expected true or false"),
    ("start: [0.678745, 3.164957, 0.50]", "start: [0.2, 3.164957, 0.50]",
     "agents.G.start: the start poses do not hold the object: A and G start 1.409 m apart, need L0 - F̄/k_s < d < L0, i.e. 0.880 < d < 1.000"),
    ("start: [0.678745, 3.164957, 0.50]", "start: [1.53, 3.0, 0.50]", "0.630 m apart"),
    ("version: 1\n", "version: 2\n", ":1:10: version: unsupported format version 2"),
    ("  G:\n", "  H:\n    start: [1, 1, 0]\n    services: {P2: [h]}\n    goal: GF h\n  G:\n",
     "agents: expected exactly 2 agents (the method is for two robots"),
    ("version: 1\n", "version: 1\nsimulation: {seed: -1}\n", "simulation.seed: expected an integer >= 0"),
    ("version: 1\n", "version: 1\nprotocol: {t_syn: 2.5}\n", ":2:19: protocol.t_syn: t_syn * f_syn must be a whole number "
     "of spin cycles (>= 2), got 2.5 * 1 = 2.5"),
    ("version: 1\n", "version: 1\nsimulation: {dt: '1e-3'}\n", ":2:18: simulation.dt: expected a number > 0, got the string '1e-3'"),
    ("version: 1\n", "version: 1\nsimulation: {cycles: 1.5}\n", "simulation.cycles: expected an integer >= 1"),
    ("version: 1\n", "version: 1\ncontrollers: {steer_gian: 1}\n",
     "controllers.steer_gian: unknown key 'steer_gian'; did you mean 'steer_gain'?"),
    ("version: 1\n", "version: 1\nplanner: {suffix_weight: 0}\n", "planner.suffix_weight: expected a number > 0"),
    ("version: 1\n", "version: 1\nworkspace: {bounds: [[0, 0], [0, 4]]}\n", "workspace.bounds: expected xmin < xmax"),
    ("agents:\n", "agents:\n  A: 3\n  B: 4\nzz:\n", "unknown key 'zz'"),
]


@pytest.mark.parametrize(("old", "new", "fragment"), CASES)
def test_bad_input_is_located(tmp_path: Path, old: str, new: str, fragment: str) -> None:
    assert old in BASE
    assert fragment in error(tmp_path, BASE.replace(old, new, 1))


def test_goal_syntax_error_shows_the_yaml_line_with_a_caret(tmp_path: Path) -> None:
    message = error(tmp_path, BASE.replace("goal: GF pG2", "goal: GF pG2 &"))
    lines = message.splitlines()
    assert lines[1] == ">>>     goal: GF pG2 &"
    assert lines[2].index("^") == lines[1].index("&")


def test_missing_empty_and_non_mapping_files(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="no such file"):
        load_mission(tmp_path / "absent.yaml")
    assert "empty file" in error(tmp_path, "")
    assert "empty file" in error(tmp_path, "# only a comment\n")
    assert ":1:1: expected a mission" in error(tmp_path, "- 1\n- 2\n")
    assert "missing required key 'agents'" in error(tmp_path, "regions: {P1: {center: [1, 1], radius: 0.1}}\n")


def test_overlapping_regions_warn_but_load(tmp_path: Path) -> None:
    loaded = load_spec(write(tmp_path, BASE.replace("[3.48, 1.78]", "[2.40, 2.60]")))
    assert len(loaded.warnings) == 1
    assert "regions P2 and P4 overlap" in loaded.warnings[0] or "regions P4 and P2 overlap" in loaded.warnings[0]
    assert loaded.mission.region("P2").center == (2.40, 2.60)
    assert load_spec(write(tmp_path, BASE)).warnings == ()


def test_a_service_may_be_written_as_one_string(tmp_path: Path) -> None:
    m = load_mission(write(tmp_path, BASE.replace("{P2: [pG2]}", "{P2: pG2}")))
    assert m.agent("G").labelling == {"P2": ("pG2",)}
