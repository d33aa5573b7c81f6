"""`build_report`: a trace in, `snapshots.png` … `timeline.png` and a self-contained `report.html` out."""
from __future__ import annotations

import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from ltlcraft.errors import LtlcraftError
from ltlcraft.fsutil import write_atomic
from ltlcraft.report.animate import write_gif
from ltlcraft.report.data import RunData, load_run
from ltlcraft.report.figures import render_figures
from ltlcraft.report.html import Verification, render_html
from ltlcraft.vocab import Verdict

PAGE = "report.html"
GIF = "animation.gif"


def _verdicts(obj: Any, owner: str = "") -> Iterator[tuple[str, str]]:
    """(whose, verdict) for every `verdict` field in the verifier's JSON."""
    if isinstance(obj, Mapping):
        who = str(obj.get("agent", owner))
        for k, v in obj.items():
            if k == "verdict" and not isinstance(v, (Mapping, list)):
                yield who, str(v)
            else:
                yield from _verdicts(v, str(k) if isinstance(v, Mapping) and k != "verdict" else who)
    elif isinstance(obj, list):
        for v in obj:
            yield from _verdicts(v, owner)


def verification_of(run: RunData, result: Any) -> Verification:
    """The verifier's answer as JSON: `result` if given, else `verify_trace` of the run's trace
    (the same `Trace` the report draws); 'not verified' (with the reason) when it fails."""
    if result is None:
        try:
            from ltlcraft.verify import verify_trace
        except ImportError:
            return Verification(None, "not verified: the verifier (ltlcraft.verify) is not available")
        try:
            result = verify_trace(run.trace)
        except LtlcraftError as err:
            return Verification(None, f"not verified: {err}")
    data = result.to_json() if hasattr(result, "to_json") else result
    data = json.loads(data) if isinstance(data, str) else json.loads(json.dumps(data))  # tuples -> lists
    found = ", ".join(f"{who}: {v}" if who else v for who, v in _verdicts(data))
    overall = (Verdict.CERTIFIED if data.get("certified") else Verdict.VIOLATED if data.get("violated")
               else Verdict.INCONCLUSIVE) if isinstance(data, Mapping) and "certified" in data else "verified"
    failed = [c.get("name") for c in data.get("checks", ()) if isinstance(c, Mapping) and c.get("ok") is False
              ] if isinstance(data, Mapping) else []
    status = overall + (f" ({found})" if found else "") + (f"; failed checks: {', '.join(map(str, failed))}"
                                                             if failed else "")
    return Verification(data, status)


def build_report(trace_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                 verify_result: Any = None, gif: bool = False, run: RunData | None = None) -> Path:
    """Draw the figures of the trace at `trace_path` and write them and `report.html` (written last)
    into `out_dir`; `verify_result` is a VerifyResult (or its JSON) to show instead of verifying
    here, `run` the trace's data if the caller has already loaded it. Returns the HTML path."""
    run = load_run(trace_path) if run is None else run
    figures = render_figures(run)
    verification = verification_of(run, verify_result)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for fig in figures:
        write_atomic(out / fig.spec.file, fig.png)
    if gif:
        write_gif(run, out / GIF)
    page = out / PAGE
    write_atomic(page, render_html(run, figures, verification, gif=GIF if gif else None).encode("utf-8"))
    return page
