"""The run report: figures and the self-contained HTML page, from synthetic and real traces."""
from __future__ import annotations

import base64
import dataclasses
import gzip
import json
import math
import shutil
import subprocess
from dataclasses import dataclass
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest

from ltlcraft.cli import build_parser, main
from ltlcraft.errors import TraceError
from ltlcraft.mission.codec import mission_to_json
from ltlcraft.mission.model import Agent, Mission, ObjectParams, Region, Workspace
from ltlcraft.report import build_report
from ltlcraft.report.data import funnel_violations, load_run
from ltlcraft.report.figures import FIGURES
from ltlcraft.trace import TraceWriter
from ltlcraft.verify import AgentVerdict, Check, VerifyResult
from ltlcraft.vocab import CheckName, Verdict

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SPEED, ROD, SPIN_AMPLITUDE = 0.3, 0.97, 0.25
SYNC_ERROR = 0.005


# --- a synthetic trace in the simulator's format ---------------------------------------------------

def synthetic_mission(name: str = "synthetic") -> Mission:
    return Mission(
        name=name, workspace=Workspace(((0.0, 0.0), (4.0, 4.0))),
        regions=(Region("P1", (1.3, 3.47), 0.15), Region("P2", (3.48, 1.78), 0.15), Region("P3", (2.91, 0.52), 0.15)),
        object=ObjectParams(),
        agents=(Agent("A", (1.53, 3.63, 0.5), True, (("P1", ("pA1",)), ("P3", ("pA3",))), "GF pA1 & GF pA3"),
                Agent("G", (0.59, 3.37, 0.5), False, (("P2", ("pG2",)),), "GF pG2")))


# (leader, goal) per leg; A leads twice in a row, as after the paper's first election.
SCRIPT = (("A", "P1"), ("A", "P3"), ("G", "P2"))


class _ContactLost(Exception):
    pass


@dataclass
class _Sim:
    """A kinematic stand-in for the co-simulation: the leader drives straight to its goal and drags
    the follower on a rigid rod; modes, forces and events follow the protocol's shape."""

    writer: TraceWriter
    mission: Mission
    h: float
    violate: tuple[float, float] | None
    lose_contact_at: float = math.inf
    t: float = 0.0
    leg_t0: float = 0.0

    def __post_init__(self) -> None:
        self.pos = {a.name: np.array(a.start[:2]) for a in self.mission.agents}
        self.th = {a.name: a.start[2] for a in self.mission.agents}
        self.leader = next(a.name for a in self.mission.agents if a.leader)

    def event(self, kind: str, agent: str, **data: Any) -> None:
        self.writer.event(round(self.t, 6), kind, agent, **data)

    def sample(self, modes: dict[str, str], spin: float = 0.0) -> None:
        if self.t >= self.lose_contact_at:
            self.event("contact_lost", self.leader, reason="slack", L=1.01, F=0.0)
            raise _ContactLost
        tau = self.t - self.leg_t0
        rho_f, rho_tau = 9.0 * math.exp(-0.5 * tau) + 3.0, 1.3 * math.exp(-0.5 * tau) + 0.2
        force = 5.0 + 0.4 * rho_f + 0.3 * math.sin(self.t)
        if self.violate and self.violate[0] <= self.t <= self.violate[1]:
            force = 4.0
        lateral = 0.05 * math.sin(3 * self.t) + 0.5 * spin
        agents = {a: {"x": round(float(p[0]), 6), "y": round(float(p[1]), 6), "theta": round(self.th[a], 6),
                      "u": 0.0, "r": 0.0, "u_cmd": 0.0, "r_cmd": 0.0, "mode": modes[a], "F": force, "T": 0.0, "lateral": lateral,
                      "extra_field": 1} for a, p in self.pos.items()}
        self.writer.sample({"t": round(self.t, 6), "agents": agents, "leader": self.leader, "L": ROD,
                            "F": force, "T_f": 0.1 * math.sin(0.7 * self.t), "phi_f": 0.0, "phi_l": 0.0,
                            "F_d": 5.0, "rho_f": rho_f, "rho_tau": rho_tau,
                            "c_ml": 40.0 * abs(spin) if modes[self.follower] == "follow" else 0.0})
        self.t += self.h

    @property
    def follower(self) -> str:
        return next(a for a in self.pos if a != self.leader)

    def drive(self, goal: tuple[float, float]) -> None:
        lead, fol = self.leader, self.follower
        while (gap := np.asarray(goal) - self.pos[lead]) @ gap > 0.08 ** 2:
            self.sample({lead: "lead", fol: "follow"})
            step = gap / np.linalg.norm(gap) * min(SPEED * self.h, float(np.linalg.norm(gap)))
            self.pos[lead] = self.pos[lead] + step
            self.th[lead] = math.atan2(step[1], step[0])
            rod = self.pos[lead] - self.pos[fol]
            self.pos[fol] = self.pos[lead] - ROD * rod / np.linalg.norm(rod)
            self.th[fol] = math.atan2(rod[1], rod[0])

    def hold(self, seconds: float, modes: dict[str, str], spinning: bool = False) -> None:
        t0, th0 = self.t, self.th[self.leader]
        while self.t < t0 + seconds - 1e-9:
            tone = math.sin(2 * math.pi * (self.t - t0)) if spinning else 0.0
            self.th[self.leader] = th0 + SPIN_AMPLITUDE * tone
            self.sample(modes, tone)
        self.th[self.leader] = th0


def _criterion(sim: _Sim, agent: str, goal: str, n: int) -> dict[str, Any]:
    d = float(np.linalg.norm(np.asarray(sim.mission.region(goal).center) - sim.pos[agent]))
    return {"criterion": round(2.0 * d + 2.4 * n, 6), "n_led": n, "distance": round(d, 6)}


def _legs(sim: _Sim, script: tuple[tuple[str, str], ...], services: dict[str, dict[str, tuple[str, ...]]],
          goals: dict[str, list[str]], led: dict[str, int], initial_lead_event: bool) -> None:
    mission = sim.mission
    for k, (leader, goal) in enumerate(script):
        if k > 0 or initial_lead_event:
            sim.event("lead", leader, region=goal)
        fol = sim.follower
        sim.drive(mission.region(goal).center)
        sim.event("arrive", leader, region=goal)
        sim.event("provide", leader, region=goal, service=services[leader][goal][0])
        sim.hold(1.0, {leader: "align", fol: "follow"})
        sim.event("spin_start", leader)
        sim.hold(3.0, {leader: "spin", fol: "follow"}, spinning=True)
        spin_end = round(sim.t, 6)
        nxt = {a: next((g for who, g in script[k + 1:] if who == a), gs[0]) for a, gs in goals.items()}
        sim.event("spin_end", leader, **_criterion(sim, leader, nxt[leader], led[leader]))
        sim.hold(0.2, {leader: "wait", fol: "follow"})
        sim.event("sync_detected", fol, estimate=spin_end + SYNC_ERROR, true_end=spin_end,
                  **_criterion(sim, fol, nxt[fol], led[fol]))
        sim.hold(1.5, {leader: "wait", fol: "wait"})
        if k + 1 == len(script):
            break
        winner = script[k + 1][0]
        loser = next(a for a in led if a != winner)
        sim.event("claim", winner, **_criterion(sim, winner, nxt[winner], led[winner]))
        led[winner], led[loser] = led[winner] + 1, 0
        sim.leader = winner
        sim.leg_t0 = sim.t
        sim.hold(sim.h, {winner: "lead", loser: "wait"})
        sim.event("yield", loser)


def write_trace(path: Path, *, script: tuple[tuple[str, str], ...] = SCRIPT, rate: float = 20.0,
                initial_lead_event: bool = True, violate: tuple[float, float] | None = None,
                lose_contact_at: float = math.inf, mission: Mission | None = None) -> Path:
    """A trace of `script` in the exact trace format, each leg: lead, arrive + provide, align,
    spin, sync detection, election (claim by the next leader, yield by the other); the run stops
    with `contact_lost` at time `lose_contact_at`."""
    mission = mission or synthetic_mission()
    mission = dataclasses.replace(mission, simulation=dataclasses.replace(mission.simulation, sample_rate=rate))
    services = {a.name: a.labelling for a in mission.agents}
    goals = {a.name: [g for who, g in script if who == a.name] or [a.services[0][0]] for a in mission.agents}
    plans = {a: {"agent": a, "prefix": [], "suffix": [{"region": g, "service": services[a][g][0]} for g in gs],
                 "cost": {"prefix": 0.0, "suffix": 1.0, "total": 10.0}, "certified": True}
             for a, gs in goals.items()}
    header = {"mission": mission_to_json(mission), "plans": plans, "seed": 0, "dt": 0.001,
              "sample_rate": rate, "backend": "synthetic"}
    led = {a.name: int(a.leader) for a in mission.agents}
    with TraceWriter(path, header) as writer:
        sim = _Sim(writer, mission, 1.0 / rate, violate, lose_contact_at)
        try:
            _legs(sim, script, services, goals, led, initial_lead_event)
        except _ContactLost:
            writer.close("contact_lost")
        else:
            writer.close("cycles_done")
    return path


# --- helpers ------------------------------------------------------------------------------------------

class _Page(HTMLParser):
    """Collects the text, every tag with its attributes, and the cells of each table row."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.text: list[str] = []
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.rows: list[list[str]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None and self.rows:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data: str) -> None:
        self.text.append(data)
        if self._cell is not None:
            self._cell.append(data)


def parse_page(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


def assert_png(data: bytes, tmp_path: Path) -> None:
    assert data[:8] == PNG_MAGIC
    f = tmp_path / "check.png"
    f.write_bytes(data)
    pixels = matplotlib.image.imread(f)
    assert pixels.ndim == 3 and pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert float(pixels[..., :3].std()) > 0.02, "image is uniform"


def leg_rows(page: _Page) -> list[list[str]]:
    """Rows of the legs table (the one whose header starts with 'leg', 'leader')."""
    start = next(i for i, r in enumerate(page.rows) if r[:2] == ["leg", "leader"])
    out = []
    for r in page.rows[start + 1:]:
        if not r or not r[0].isdigit():
            break
        out.append(r)
    return out


def stand_in(verdicts: tuple[tuple[str, Verdict], ...]) -> VerifyResult:
    """A verifier result with chosen verdicts and one failed check, shown instead of verifying."""
    agents = tuple(AgentVerdict(a, "GF p", ("p", "p"), v, f"because of {a}") for a, v in verdicts)
    checks = (Check(CheckName.CONTACT_FORCE, None, False, 3, 1.5, 2.25, "F = 31 N at t = 1.500 s",
                    worst=31.0, limit=30.0, tolerance=0.001, unit="N"),
              Check(CheckName.PROTOCOL_ONE_LEADER, None, True))
    return VerifyResult("run.jsonl", "synthetic", 10, 5, (0.0, 9.0), "cycles_done", 2, False, agents, checks)


STAND_IN = stand_in((("A", Verdict.CERTIFIED), ("G", Verdict.INCONCLUSIVE)))


@pytest.fixture(autouse=True)
def _no_open_figures():
    """Figures are closed after every test; the report itself must not leave pyplot figures open."""
    yield
    leaked = plt.get_fignums()
    plt.close("all")
    assert not leaked, f"pyplot figures left open: {leaked}"


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("synthetic")
    trace = write_trace(d / "run.jsonl", rate=10.0, violate=(2.0, 2.5))
    return trace, build_report(trace, d / "report", verify_result=STAND_IN)


# --- tests ---------------------------------------------------------------------------------------------

def test_legs_are_recovered_from_the_events(tmp_path: Path) -> None:
    for initial_lead_event in (True, False):
        run = load_run(write_trace(tmp_path / f"t{initial_lead_event}.jsonl", initial_lead_event=initial_lead_event))
        assert [(leg.leader, leg.goal) for leg in run.legs] == list(SCRIPT)
        assert [leg.service for leg in run.legs] == ["pA1", "pA3", "pG2"]
        assert all(leg.arrival is not None and leg.start < leg.arrival for leg in run.legs)
        assert all(leg.sync_error == pytest.approx(SYNC_ERROR, abs=1e-9) for leg in run.legs)
        assert [leg.winner for leg in run.legs] == ["A", "G", None]
        assert all(set(leg.criteria) == {"A", "G"} for leg in run.legs)
        first = run.legs[0].criteria["A"]
        assert first.n == 1 and first.value == pytest.approx(2.0 * first.distance + 2.4)
        assert run.threshold == pytest.approx(1.5)  # N a_min²/8 with N = 3 s · 100 Hz, a_min = 0.2 N


def test_an_unfinished_run_still_reports_its_last_leg(tmp_path: Path) -> None:
    trace = write_trace(tmp_path / "cut.jsonl", rate=5.0, lose_contact_at=8.0)
    run = load_run(trace)
    last = run.legs[-1]
    assert [leg.leader for leg in run.legs] == ["A", "A"] and run.end.reason == "contact_lost"
    assert last.goal == "P3" and last.arrival is None and last.service is None and not last.criteria
    rows = leg_rows(parse_page(build_report(trace, tmp_path / "out", verify_result=STAND_IN)))
    assert rows[-1][1:6] == ["A", f"{last.start:.2f}", "P3", "–", "–"]


def test_funnel_violations_are_found_only_where_the_force_leaves_the_funnel(tmp_path: Path) -> None:
    clean = load_run(write_trace(tmp_path / "clean.jsonl"))
    assert all(len(v) == 0 for v in funnel_violations(clean))
    bad = load_run(write_trace(tmp_path / "bad.jsonl", violate=(2.0, 2.5)))
    f_bad, t_bad = funnel_violations(bad)
    assert len(f_bad) > 0 and len(t_bad) == 0
    assert bad.t[f_bad].min() >= 2.0 - 1e-9 and bad.t[f_bad].max() <= 2.5 + 1e-9


def test_every_file_is_written_and_every_figure_is_a_real_png(synthetic: tuple[Path, Path], tmp_path: Path) -> None:
    _, page = synthetic
    out = page.parent
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([*(f.file() for f in FIGURES), "report.html"])  # no temporary left behind
    for f in FIGURES:
        assert_png((out / f.file()).read_bytes(), tmp_path)


def test_the_page_is_self_contained_and_embeds_every_figure(synthetic: tuple[Path, Path], tmp_path: Path) -> None:
    _, page_path = synthetic
    page = parse_page(page_path)
    images = [attrs["src"] or "" for tag, attrs in page.tags if tag == "img"]
    assert len(images) == len(FIGURES)
    for src in images:
        head, _, data = src.partition(",")
        assert head == "data:image/png;base64"
        assert base64.b64decode(data) == (page_path.parent / _figure_file(page, src)).read_bytes()
    for tag, attrs in page.tags:
        assert tag not in ("script", "link", "iframe", "object")
        for key in ("src", "href"):
            value = attrs.get(key) or ""
            assert not value.startswith(("http:", "https:", "//", "file:")), (tag, value)


def _figure_file(page: _Page, src: str) -> str:
    """The figure whose <figure id=...> holds the image with `src`."""
    for i, (tag, attrs) in enumerate(page.tags):
        if tag == "img" and attrs.get("src") == src:
            return str(page.tags[i - 1][1]["id"])
    raise AssertionError(src)


def test_the_page_names_every_agent_verdict_and_leg(synthetic: tuple[Path, Path]) -> None:
    trace, page_path = synthetic
    page = parse_page(page_path)
    text = " ".join(page.text)
    for agent in ("A", "G"):
        assert f"because of {agent}" in text
    assert "certified" in text and "inconclusive" in text and "contact.force" in text
    assert "violated: A certified, G inconclusive; failed checks: contact.force" in text
    checks = {r[0]: r for r in page.rows if r and r[0] in {c.value for c in CheckName}}
    # check, agent, result, worst value, limit (+ tolerance), failing, first – last failure, first failure
    assert checks["contact.force"][1:3] + checks["contact.force"][5:7] == ["whole run", "failed", "3", "1.500 – 2.250"]
    assert checks["contact.force"][3:5] == ["31 N", "30 N (+ 0.001)"]   # worst value, limit and tolerance
    assert checks["protocol.one_leader"][3:5] == ["–", "–"]             # a check without a measure
    assert checks["protocol.one_leader"][2] == "ok"
    rows = leg_rows(page)
    assert [(r[1], r[3], r[4]) for r in rows] == [("A", "P1", "pA1"), ("A", "P3", "pA3"), ("G", "P2", "pG2")]
    run = load_run(trace)
    for row, leg in zip(rows, run.legs):
        assert float(row[5]) == pytest.approx(leg.arrival, abs=0.01)
        assert float(row[6]) == pytest.approx(1000 * SYNC_ERROR, abs=0.1)
        assert row[7].startswith(f"{leg.criteria['A'].value:.2f}") and row[8].startswith(f"{leg.criteria['G'].value:.2f}")
    for f in FIGURES:
        assert f.file() in text and all(s in text for s in f.sources)


def test_the_same_trace_gives_the_same_files(synthetic: tuple[Path, Path], tmp_path: Path) -> None:
    trace, first = synthetic
    again = build_report(trace, tmp_path / "again", verify_result=STAND_IN)
    for f in ["report.html", *(s.file() for s in FIGURES)]:
        assert (first.parent / f).read_bytes() == (again.parent / f).read_bytes(), f


def _rewrite(src: Path, dst: Path, edit) -> Path:
    lines = [json.loads(line) for line in src.read_text().splitlines()]
    edit(lines)
    dst.write_text("".join(json.dumps(r) + "\n" for r in lines))
    return dst


def test_a_missing_field_is_a_clear_trace_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = write_trace(tmp_path / "good.jsonl", script=SCRIPT[:1], rate=5.0)
    samples = lambda lines: [r for r in lines if "agents" in r]  # noqa: E731
    no_x = _rewrite(good, tmp_path / "no_x.jsonl", lambda ls: samples(ls)[2]["agents"]["G"].pop("x"))
    with pytest.raises(TraceError, match=r"sample 3 .*'agents\.G\.x'"):
        load_run(no_x)
    no_leader = _rewrite(good, tmp_path / "no_leader.jsonl", lambda ls: samples(ls)[4].pop("leader"))
    with pytest.raises(TraceError, match=r"sample 5.*'leader'"):
        load_run(no_leader)
    no_regions = _rewrite(good, tmp_path / "no_regions.jsonl", lambda ls: ls[0]["mission"].pop("regions"))
    with pytest.raises(TraceError, match=r"header mission: missing field 'regions'"):
        load_run(no_regions)
    out = tmp_path / "out"
    assert main(["report", str(no_x), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ltlcraft report: ") and "agents.G.x" in err and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())
    truncated = tmp_path / "cut.jsonl"
    truncated.write_text("".join(good.read_text().splitlines(keepends=True)[:-1]))
    assert main(["report", str(truncated), "--out", str(out)]) == 2
    assert "truncated" in capsys.readouterr().err


def test_cli_defaults_escaping_no_verifier_and_a_bounded_gif(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    name = "a/b <script>alert(1)</script>"
    trace = write_trace(tmp_path / "evil.jsonl.gz", script=SCRIPT[:1], rate=5.0, mission=synthetic_mission(name))
    with gzip.open(trace, "rt") as fh:  # the gzip variant of the format is read as well
        n_samples = sum(1 for line in fh if '"agents"' in line)
    build_parser()  # import every command module first: `ltlcraft verify` needs the verifier
    monkeypatch.delattr("ltlcraft.verify.verify_trace")  # importing the verifier now fails
    monkeypatch.chdir(tmp_path)
    assert main(["report", str(trace), "--gif"]) == 0
    out = Path("reports", "a_b_script_alert_1_script")  # the folder `ltlcraft run` uses, made safe
    assert capsys.readouterr().out.strip() == str(out / "report.html")
    raw = (out / "report.html").read_text(encoding="utf-8")
    assert "<script>" not in raw and "&lt;script&gt;alert(1)&lt;/script&gt;" in raw
    assert "not verified" in " ".join(parse_page(out / "report.html").text)
    assert 'href="animation.gif"' in raw
    gif = out / "animation.gif"
    assert gif.read_bytes()[:6] == b"GIF89a"
    with Image.open(gif) as im:
        assert 1 < im.n_frames <= min(200, n_samples)


# --- a real co-simulated run of the paper's mission --------------------------------------------------

PAPER = Path(__file__).resolve().parents[1] / "specs" / "paper.yaml"


@pytest.fixture(scope="module")
def paper_trace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One co-simulated run of the paper's mission (one cycle), shared by every test that needs it."""
    from ltlcraft.mission.product import synthesize
    from ltlcraft.mission.spec import load_mission
    from ltlcraft.sim.backend import RunOptions, execute

    d = tmp_path_factory.mktemp("paper")
    mission = load_mission(PAPER)
    return execute(mission, synthesize(mission), RunOptions(out=d / "paper.jsonl", cycles=1)).trace


@pytest.fixture(scope="module")
def paper_report(paper_trace: Path) -> Path:
    return build_report(paper_trace, paper_trace.parent / "report")


def test_the_paper_run_reports_the_papers_leadership_order(paper_report: Path, tmp_path: Path) -> None:
    page = parse_page(paper_report)
    rows = leg_rows(page)
    assert [(r[1], r[3]) for r in rows[:5]] == [("A", "P1"), ("A", "P4"), ("G", "P2"), ("G", "P3"), ("A", "P5")]
    text = " ".join(page.text)
    assert "not verified" not in text and "Verification" in text
    for agent_verdict in ("A: ", "G: "):
        assert agent_verdict in text
    assert_png((paper_report.parent / "snapshots.png").read_bytes(), tmp_path)


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is not installed")
def test_chromium_renders_the_page(paper_report: Path, tmp_path: Path) -> None:
    shot = tmp_path / "shot.png"
    cmd = ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}", "--window-size=1200,1600",
           paper_report.resolve().as_uri()]
    subprocess.run(cmd, check=True, capture_output=True, timeout=60)
    pixels = matplotlib.image.imread(shot)[..., :3]
    assert pixels.shape[:2] == (1600, 1200)
    ink = (pixels < 0.9).any(axis=-1).mean()
    assert 0.01 < ink < 0.9, f"screenshot looks blank (ink {ink:.3f})"


# --- paper quality: sizes, fonts, overlaps, formats ------------------------------------------------

def _boxes(fig):
    from ltlcraft.report.labels import visible_texts

    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    return [(t, t.get_window_extent(renderer)) for t in visible_texts(fig)]


def overlapping_texts(fig) -> list[tuple[str, str]]:
    """Pairs of drawn texts whose boxes overlap by more than a pixel each way."""
    boxes = _boxes(fig)
    bad = []
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1:]:
            w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
            h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
            if w > 1.0 and h > 1.0:
                bad.append((a.get_text(), b.get_text()))
    return bad


def check_figure_text(fig, width: float) -> None:
    from ltlcraft.report.style import MIN_FONT

    assert fig.get_figwidth() == pytest.approx(width)
    texts = _boxes(fig)
    assert texts, "a figure with no text"
    small = [(t.get_text(), t.get_fontsize()) for t, _ in texts if t.get_fontsize() < MIN_FONT - 1e-9]
    assert not small, f"text below {MIN_FONT} pt: {small}"
    assert not overlapping_texts(fig)
    outside = [t.get_text() for t, b in texts if b.x0 < -1 or b.x1 > fig.bbox.x1 + 1 or b.y0 < -1
               or b.y1 > fig.bbox.y1 + 1]
    assert not outside, f"text cut off at the figure's edge: {outside}"


def test_the_paper_runs_figures_have_readable_text_that_never_overlaps(paper_trace: Path) -> None:
    from ltlcraft.report.figures import draw_figure
    from ltlcraft.report.style import FigureStyle

    run = load_run(paper_trace)
    style = FigureStyle()
    for spec in FIGURES:
        check_figure_text(draw_figure(spec, run, style), 7.0)


def test_column_width_figures_are_readable_too(synthetic: tuple[Path, Path]) -> None:
    from ltlcraft.report.figures import draw_figure
    from ltlcraft.report.style import FigureStyle, PaperSize

    run = load_run(synthetic[0])
    for spec in FIGURES:
        check_figure_text(draw_figure(spec, run, FigureStyle(PaperSize.COLUMN)), 3.5)


def test_a_label_placed_on_another_is_moved_off_it() -> None:
    from ltlcraft.report.draw import new_figure
    from ltlcraft.report.labels import LabelPlacer, around_disc
    from ltlcraft.report.style import paper_style

    with paper_style():
        fig = new_figure(3.5, 3.5)
        ax = fig.subplots()
        ax.set_xlim(0, 4)
        ax.set_ylim(0, 4)
        placer = LabelPlacer()
        for k in range(4):  # four discs close together: their first choices all collide
            placer.add(ax, f"region {k}", around_disc((2.0 + 0.05 * k, 2.0), 0.1))
        assert overlapping_texts(fig)
        placer.settle(fig)
    assert not overlapping_texts(fig)


def test_panel_labels_continue_past_z() -> None:
    from ltlcraft.report.style import panel_label

    assert [panel_label(k) for k in (0, 1, 25, 26, 27, 51, 52, 701, 702)] == [
        "a", "b", "z", "aa", "ab", "az", "ba", "zz", "aaa"]
    assert len({panel_label(k) for k in range(2000)}) == 2000


def test_legs_lists_are_parsed_and_bad_ones_refused() -> None:
    from ltlcraft.report.style import parse_legs

    assert parse_legs("1-5,8") == {1, 2, 3, 4, 5, 8}
    assert parse_legs(" 3 , 2-2 ") == {2, 3}
    for bad in ("", "0", "5-3", "x", "1,,2", "-2"):
        with pytest.raises(ValueError):
            parse_legs(bad)


def test_chosen_legs_are_the_snapshot_panels_and_the_sync_zooms(synthetic: tuple[Path, Path]) -> None:
    from ltlcraft.report.signals import sync_figure
    from ltlcraft.report.style import FigureStyle
    from ltlcraft.report.workspace import snapshots_figure

    run = load_run(synthetic[0])
    style = FigureStyle(legs=frozenset({2, 3}))
    titles = [ax.get_title(loc="left") for ax in snapshots_figure(run, style).axes if ax.get_title(loc="left")]
    assert [t.split(":")[0] for t in titles] == ["(a) leg 2", "(b) leg 3"]
    zooms = [ax.get_title(loc="left") for ax in sync_figure(run, style).axes[1:]]
    assert [t.split(":")[0] for t in zooms] == ["(a) leg 2", "(b) leg 3"]
    every = [ax.get_title(loc="left") for ax in sync_figure(run, FigureStyle()).axes[1:]]
    assert len(every) == len(run.legs)  # one zoom per synchronisation
    sync = sync_figure(run, FigureStyle())
    rule = sync.get_supxlabel().replace("\n", " ")
    assert "Decision rule" in rule and f"{run.threshold:.3g} N²" in rule


def test_mode_colours_are_far_from_the_agents_colours() -> None:
    from matplotlib.colors import to_rgb

    from ltlcraft.report.draw import AGENT_COLORS, MODE_COLORS

    for mode, mc in MODE_COLORS.items():
        for ac in AGENT_COLORS:
            gap = float(np.linalg.norm(np.subtract(to_rgb(mc), to_rgb(ac))))
            assert gap > 0.35, (mode, mc, ac, gap)


def test_vector_formats_are_valid_files_and_the_page_embeds_what_browsers_show(
        synthetic: tuple[Path, Path], tmp_path: Path) -> None:
    import xml.etree.ElementTree as ET

    trace = synthetic[0]
    assert main(["report", str(trace), "--out", str(tmp_path / "pdf"), "--format", "pdf", "--size", "column",
                 "--legs", "1-2"]) == 0
    for f in FIGURES:
        data = (tmp_path / "pdf" / f.file(_fmt("pdf"))).read_bytes()
        assert data.startswith(b"%PDF-1.") and data.rstrip().endswith(b"%%EOF")
        xref = int(data[data.rindex(b"startxref") + 9:].split()[0])
        assert data[xref:xref + 4] == b"xref"  # the cross-reference table is where the trailer says
        assert b"/FontFile2" in data  # TrueType fonts embedded (Type 42), as journals require
    page = parse_page(tmp_path / "pdf" / "report.html")
    assert all((attrs["src"] or "").startswith("data:image/png;base64,") for tag, attrs in page.tags if tag == "img")
    from ltlcraft.report.figures import render_figure
    from ltlcraft.report.html import _figure
    from ltlcraft.report.style import FigureStyle

    svg = render_figure(next(f for f in FIGURES if f.name == "timeline"), load_run(trace), FigureStyle(), _fmt("svg"))
    assert ET.fromstring(svg.data).tag.endswith("svg") and svg.embed == svg.data and svg.file == "timeline.svg"
    assert 'src="data:image/svg+xml;base64,' in _figure(svg)


def _fmt(name: str):
    from ltlcraft.report.style import ImageFormat

    return ImageFormat(name)


def test_report_options_are_validated(synthetic: tuple[Path, Path], tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    trace = str(synthetic[0])
    for bad in (["--legs", "3-1"], ["--dpi", "0"], ["--format", "jpg"], ["--size", "a4"]):
        with pytest.raises(SystemExit) as exc:
            main(["report", trace, "--out", str(tmp_path), *bad])
        assert exc.value.code == 2
    capsys.readouterr()
    assert main(["report", trace, "--out", str(tmp_path / "x"), "--legs", "9"]) == 2
    assert "none of the chosen legs" in capsys.readouterr().err and not (tmp_path / "x").exists()


def _mission_file(page_path: Path) -> str:
    raw = page_path.read_text(encoding="utf-8")
    start = raw.index('<pre id="mission-file">') + len('<pre id="mission-file">')
    import html as _html

    return _html.unescape(raw[start:raw.index("</pre>", start)])


def test_the_page_shows_the_mission_as_a_spec_file_compile_accepts(paper_report: Path, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from ltlcraft.mission.spec import load_mission

    spec = tmp_path / "mission.yaml"
    spec.write_text(_mission_file(paper_report), encoding="utf-8")
    assert main(["compile", str(spec)]) == 0
    assert capsys.readouterr().out.startswith("A  prefix")
    recorded = load_run(paper_report.parent.parent / "paper.jsonl").mission
    assert dataclasses.replace(load_mission(spec), source="") == dataclasses.replace(recorded, source="")


def test_the_page_has_contents_tables_and_no_json_or_python_reprs(paper_report: Path) -> None:
    import re

    page = parse_page(paper_report)
    ids = {attrs.get("id") for _, attrs in page.tags}
    links = [attrs["href"] for tag, attrs in page.tags if tag == "a" and (attrs.get("href") or "").startswith("#")]
    assert len(links) >= 6 and all(href[1:] in ids for href in links)
    raw = paper_report.read_text(encoding="utf-8")
    body = re.sub(r'<pre id="mission-file">.*?</pre>', "", raw, flags=re.S)  # the YAML file is meant as text
    body = re.sub(r"<style>.*?</style>", "", body, flags=re.S)
    text = " ".join(_Page_text(body))
    for repr_mark in ("{'", '{"', "['", '["', "True", "False", "None", "Verdict.", "CheckName.", "Mode.",
                      "(1.53, 3.63, 0.5)" if False else "((", "Mission(", "Agent("):
        assert repr_mark not in text, repr_mark
    heads = [r for r in page.rows if r[:3] == ["check", "agent", "result"]]
    assert heads, "no table of checks"
    assert any(r[:1] == ["agent"] and "verdict" in r for r in page.rows)


def _Page_text(raw: str) -> list[str]:
    page = _Page()
    page.feed(raw)
    return page.text


def test_the_report_and_the_verifier_count_the_same_funnel_violations(tmp_path: Path) -> None:
    from ltlcraft.report.data import violation_count
    from ltlcraft.verify import verify_trace

    run = load_run(write_trace(tmp_path / "bad.jsonl", violate=(2.0, 2.5)))
    checks = {c.name: c.count for c in verify_trace(run.trace, min_cycles=1).checks}
    counted = checks[CheckName.CONTACT_FUNNEL_FORCE] + checks[CheckName.CONTACT_FUNNEL_TORQUE]
    assert counted > 0 and violation_count(run) == counted
