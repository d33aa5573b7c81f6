"""The self-contained HTML page: summary, verdicts, legs, figures (base64 PNG), plans and the spec.

Every piece of text from the trace goes through `html.escape`; the page loads nothing external.
"""
from __future__ import annotations

import base64
import html
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import yaml

from ltlcraft import __version__
from ltlcraft.mission.codec import mission_to_spec
from ltlcraft.mission.plan import Waypoint
from ltlcraft.report.data import RunData, goal_of, violation_count
from ltlcraft.report.draw import agent_color
from ltlcraft.report.figures import RenderedFigure
from ltlcraft.verify import Check, VerifyResult
from ltlcraft.vocab import Verdict

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:1.5em auto;max-width:1100px;
padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0;font-size:.92em}
th,td{border:1px solid #ccc;padding:.25em .55em;text-align:left;vertical-align:top}
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444}pre{background:#f7f7f7;padding:.7em;overflow-x:auto;font-size:.85em}
.verdict{font-weight:bold;padding:.05em .45em;border-radius:.3em}
.ok{background:#d9f2d9}.bad{background:#f8d7d7}.meh{background:#fff3cd}
.swatch{display:inline-block;width:.8em;height:.8em;border-radius:.2em;margin-right:.3em;vertical-align:-.05em}
code{font-size:.92em}nav ol{columns:2;margin:.3em 0}
"""
# How a verdict word or a check's result is coloured.
GOOD = frozenset({Verdict.CERTIFIED, "ok"})
BAD = frozenset({Verdict.VIOLATED, "failed"})
SECTIONS = (("summary", "Summary"), ("verification", "Verification"), ("legs", "Leadership legs"),
            ("figures", "Figures"), ("sources", "Data sources"), ("plans", "Plans"), ("mission", "Mission"))


@dataclass(frozen=True, slots=True)
class Verification:
    """What the verifier said (None when the trace was not verified) and a one-line status."""

    result: VerifyResult | None
    status: str


def esc(value: object) -> str:
    """`value` as HTML text, quotes escaped, so it is safe in element bodies and attributes."""
    return html.escape(str(value), quote=True)


def _num(value: float | None, fmt: str = ".2f", unit: str = "") -> str:
    return "–" if value is None else f"{value:{fmt}}{unit}"


def _table(head: Sequence[str] | None, rows: Iterable[Sequence[str]], numeric: frozenset[int] = frozenset()) -> str:
    """A table from already-escaped cells (no header row when `head` is None)."""
    out = ["<table>"]
    if head is not None:
        out += ["<thead><tr>", *(f"<th>{h}</th>" for h in head), "</tr></thead>"]
    out.append("<tbody>")
    for row in rows:
        cells = (f'<td class="num">{c}</td>' if i in numeric else f"<td>{c}</td>" for i, c in enumerate(row))
        out += ["<tr>", *cells, "</tr>"]
    out.append("</tbody></table>")
    return "".join(out)


def badge(value: object) -> str:
    """A verdict word, coloured: green for certified/ok, red for violated/failed, amber otherwise."""
    word = str(value)
    cls = "ok" if word in GOOD else "bad" if word in BAD else "meh"
    return f'<span class="verdict {cls}">{esc(value)}</span>'


def _word(services: Sequence[str], shown: int = 12) -> str:
    """A provided word: its length and its first services."""
    if not services:
        return "(nothing provided)"
    more = f" … ({len(services)} in all)" if len(services) > shown else ""
    return " ".join(services[:shown]) + more


def _swatch(color: str) -> str:
    return f'<span class="swatch" style="background:{esc(color)}"></span>'


def _summary(run: RunData, verification: Verification) -> str:
    h = run.header
    leads = {a: sum(1 for leg in run.legs if leg.leader == a) for a in run.agents}
    rows = [
        ("mission", esc(run.name)), ("spec file", esc(run.mission.source or "–")),
        ("trace", esc(run.source)), ("backend", esc(h.backend or "–")), ("seed", esc(h.seed)),
        ("step dt / sample rate", esc(f"{h.dt} s / {h.sample_rate} Hz")),
        ("simulated time", esc(f"{run.t[-1] - run.t[0]:.2f} s")),
        ("samples / events", esc(f"{len(run.t)} / {len(run.events)}")),
        ("end of run", esc(run.end.reason)),
        ("funnel violations", esc(f"{violation_count(run)} samples (where an agent follows)")),
        ("legs led", esc(", ".join(f"{a}: {n}" for a, n in leads.items()))),
        ("verification", esc(verification.status)),
    ]
    return _table(None, rows)


def _legs(run: RunData) -> str:
    head = ["leg", "leader", "start (s)", "waypoint", "service", "arrival (s)", "sync error (ms)",
            *(f"C<sub>{esc(a)}</sub> (s) [N, d]" for a in run.agents), "next leader"]
    rows = []
    for leg in run.legs:
        crit = []
        for a in run.agents:
            c = leg.criteria.get(a)
            extra = "" if c is None else f" [{c.n if c.n is not None else '–'}, {_num(c.distance, unit=' m')}]"
            crit.append("–" if c is None else esc(f"{c.value:.2f}{extra}"))
        err = None if leg.sync_error is None else 1000.0 * leg.sync_error
        rows.append([str(leg.index), esc(leg.leader), _num(leg.start), esc(goal_of(run, leg) or "–"),
                     esc(leg.service or "–"), _num(leg.arrival), _num(err, "+.1f"), *crit, esc(leg.winner or "–")])
    return _table(head, rows, numeric=frozenset({0, 2, 5, 6, *range(7, 7 + len(run.agents))}))


def _waypoints(steps: Iterable[Waypoint]) -> str:
    return esc(" → ".join(f"{w.region}/{w.service or '–'}" for w in steps)) or "–"


def _plans(run: RunData) -> str:
    if not run.plans:
        return "<p>The trace header holds no plans.</p>"
    rows = []
    for agent, plan in run.plans.items():
        c = plan.cost
        rows.append([esc(agent), _waypoints(plan.prefix), _waypoints(plan.suffix),
                     esc(f"prefix {c.prefix:.3g}, suffix {c.suffix:.3g}, total {c.total:.3g}"),
                     "yes" if plan.certified else "no"])
    return _table(("agent", "prefix", "suffix (repeated)", "cost (m)", "certified"), rows)


def _pose(start: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in start) + ")"


def spec_text(run: RunData) -> str:
    """The mission of the trace header as a mission file `ltlcraft compile` reads back (a test
    holds it to that)."""
    head = f"# The mission recorded in {run.source.name}, written out in full (every default made explicit).\n"
    return head + yaml.safe_dump(mission_to_spec(run.mission), sort_keys=False, default_flow_style=None,
                                 allow_unicode=True, width=100)


def _spec(run: RunData, colors: Mapping[str, str]) -> str:
    regions = _table(("region", "centre (m)", "radius (m)", "services"), (
        [esc(r.name), esc(_pose(r.center)), esc(f"{r.radius:g}"),
         "; ".join(f"{_swatch(colors[a])}{esc(a)}: {esc(', '.join(ss))}" for a, ss in r.services) or "–"]
        for r in run.regions))
    agents = _table(("agent", "start (x, y, θ)", "leads first", "goal (LTL)"), (
        [_swatch(colors[a.name]) + esc(a.name), esc(_pose(a.start)), "yes" if a.leader else "no",
         f"<code>{esc(a.goal_text)}</code>"] for a in run.mission.agents))
    return (f"<h3>Regions</h3>{regions}<h3>Agents</h3>{agents}"
            "<h3>Mission file</h3><p>Save this as <code>mission.yaml</code> and <code>ltlcraft compile "
            "mission.yaml</code> plans it again; <code>ltlcraft run mission.yaml</code> repeats the run.</p>"
            f'<pre id="mission-file">{esc(spec_text(run))}</pre>')


def _figure(fig: RenderedFigure) -> str:
    data = base64.b64encode(fig.embed).decode("ascii")
    s = fig.spec
    return (f'<figure id="{esc(fig.file)}"><img src="data:{fig.mime};base64,{data}" alt="{esc(s.title)}">'
            f"<figcaption><b>{esc(s.title)}</b> ({esc(fig.file)}). {esc(s.caption)}</figcaption></figure>")


def _when(check: Check) -> str:
    if check.first is None:
        return "–"
    if check.last is None or check.last == check.first:
        return f"{check.first:.3f}"
    return f"{check.first:.3f} – {check.last:.3f}"


def _verification(verification: Verification) -> str:
    result = verification.result
    if result is None:
        return f"<p>{badge('not verified')} {esc(verification.status)}</p>"
    verdicts = _table(("agent", "goal (LTL)", "verdict", "why", "services provided", "judged on the lasso"), (
        [esc(a.agent), f"<code>{esc(a.goal)}</code>", badge(a.verdict), esc(a.reason), esc(_word(a.word)),
         esc("–" if a.lasso is None else f"{' '.join(a.lasso.prefix) or 'ε'} · ({' '.join(a.lasso.loop)})^ω"
             + (f", {a.cycles} loop copies seen" if a.cycles else ""))]
        for a in result.agents))
    checks = _table(("check", "agent", "result", "worst value", "limit (+ tolerance)", "samples or events failing",
                     "first – last failure (s)", "first failure"), (
        [f"<code>{esc(c.name)}</code>", esc(c.agent or "whole run"), badge(_outcome(c)), esc(_amount(c.worst, c)),
         esc(_amount(c.limit, c) + (f" (+ {c.tolerance:.3g})" if c.tolerance else "")),
         str(c.count), esc(_when(c)), esc(c.detail or "–")]
        for c in result.checks), numeric=frozenset({3, 4, 5}))
    span = f"{result.span[0]:.2f} – {result.span[1]:.2f} s"
    return (f"<p>{esc(verification.status)}. Checked {result.samples} samples and {result.events} events "
            f"({esc(span)}); certified needs {result.min_cycles} loop copies"
            f"{' (lasso inferred from the word)' if result.infer else ''}.</p>"
            f"<h3>LTL verdict per agent</h3>{verdicts}<h3>Checks</h3>{checks}")


def _outcome(check: Check) -> str:
    """ok, failed, or not checked (the trace does not record what the check needs)."""
    return "not checked" if check.ok is None else "ok" if check.ok else "failed"


def _amount(value: float | None, check: Check) -> str:
    """A check's number with its unit, or a dash where the check has none."""
    return "–" if value is None else f"{value:.4g} {check.unit}".rstrip()


def status_of(result: VerifyResult) -> str:
    """`violated: A certified, G inconclusive; failed checks: contact.force` in one line."""
    overall = (Verdict.CERTIFIED if result.certified else Verdict.VIOLATED if result.violated
               else Verdict.INCONCLUSIVE)
    agents = ", ".join(f"{a.agent} {a.verdict}" for a in result.agents)
    failed = [c.name for c in result.checks if c.ok is False]   # not checked (None) is no failure
    return f"{overall}: {agents}" + (f"; failed checks: {', '.join(failed)}" if failed else "")


def _contents() -> str:
    items = "".join(f'<li><a href="#{k}">{esc(v)}</a></li>' for k, v in SECTIONS)
    return f"<nav><b>Contents</b><ol>{items}</ol></nav>"


def _section(key: str) -> str:
    return f'<h2 id="{key}">{esc(dict(SECTIONS)[key])}</h2>'


def render_html(run: RunData, figures: Sequence[RenderedFigure], verification: Verification, *,
                gif: str | None = None) -> str:
    """The whole page as one string (`gif`: the animation's file name beside it, if any)."""
    colors = {a: agent_color(run, a) for a in run.agents}
    sources = _table(("figure", "trace fields plotted"), (
        [esc(f.file), "<br>".join(f"<code>{esc(s)}</code>" for s in f.spec.sources)] for f in figures))
    legend = " ".join(f"{_swatch(colors[a])}{esc(a)}" for a in run.agents)
    animation = (f'<p>An animation of the run is beside this page: <a href="{esc(gif)}">{esc(gif)}</a>.</p>'
                 if gif else "")
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>ltlcraft run report: {esc(run.name)}</title>", f"<style>{CSS}</style></head><body>",
        f"<h1>Run report: {esc(run.name)}</h1>",
        f"<p>Agents: {legend}. Generated by ltlcraft {esc(__version__)} from <code>{esc(run.source.name)}</code>.</p>",
        _contents(),
        _section("summary"), _summary(run, verification),
        _section("verification"), _verification(verification),
        _section("legs"),
        "<p>Each leg runs from a claim of leadership to the leader's arrival at its waypoint; the sync "
        "error is the follower's detected spin end minus the true one; C is each agent's racing criterion "
        "at the election that follows (N consecutive leads, d distance to its next waypoint).</p>",
        _legs(run),
        _section("figures"), *(_figure(f) for f in figures), animation,
        _section("sources"), sources,
        _section("plans"), _plans(run),
        _section("mission"), _spec(run, colors),
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"
