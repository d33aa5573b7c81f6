"""Throughput of `ltlcraft verify`: samples per second for reading (JSON parsing into columns) and
for the vectorised numeric checks, on a long trace made by tiling a real run (printed only).

Run: python bench/verify.py [SAMPLES_IN_FILE] [SAMPLES_IN_MEMORY]   (defaults 200000, 1000000)
"""
from __future__ import annotations

import dataclasses
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import RunOptions, execute
from ltlcraft.trace import Columns, Provide, read_trace
from ltlcraft.verify import contact_checks, protocol_checks, validity_check, verify_trace

SPEC = Path(__file__).resolve().parents[1] / "specs" / "paper.yaml"


def tile(src: Path, dst: Path, n_samples: int) -> None:
    """Repeat the body of `src`, shifted in time, until `dst` holds at least `n_samples` samples."""
    lines = src.read_text().splitlines()
    header, body = lines[0], [json.loads(line) for line in lines[1:-1]]
    span = body[-1]["t"] + 1.0
    per_copy = sum("agents" in r for r in body)
    copies = -(-n_samples // per_copy)
    n_events = 0
    with dst.open("w") as fh:
        fh.write(header + "\n")
        for k in range(copies):
            for r in body:
                fh.write(json.dumps({**r, "t": round(r["t"] + k * span, 6)}, separators=(",", ":")) + "\n")
                n_events += "event" in r
        fh.write(json.dumps({"end": True, "reason": "duration", "samples": copies * per_copy, "events": n_events}) + "\n")


def best(fn: Callable[[], object], repeat: int = 3) -> float:
    """Best wall time of `repeat` calls."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def numeric(mission, c: Columns, events) -> None:
    """Every check that reads the samples: contact, protocol and each agent's validity."""
    contact_checks(mission, c, events)
    protocol_checks(mission, c, events)
    for agent in mission.agents:
        validity_check(mission, agent, c, [e for e in events if isinstance(e, Provide) and e.agent == agent.name])


def tiled_columns(c: Columns, n: int) -> Columns:
    """`c` repeated in memory to n samples (time shifted so it keeps increasing)."""
    k = -(-n // len(c))
    span = float(c.t[-1] - c.t[0]) + 1.0
    t = (c.t[None, :] + span * np.arange(k)[:, None]).ravel()[:n]
    rep = lambda a: np.concatenate([a] * k)[:n]  # noqa: E731
    return dataclasses.replace(c, t=t, leader=rep(c.leader), mode=rep(c.mode), run=rep(c.run), agent=rep(c.agent))


def main(n_file: int = 200_000, n_memory: int = 1_000_000) -> None:
    mission = load_mission(SPEC)
    with tempfile.TemporaryDirectory() as tmp:
        run = execute(mission, synthesize(mission), RunOptions(out=Path(tmp) / "run.jsonl", cycles=1)).trace
        long = Path(tmp) / "long.jsonl"
        tile(run, long, n_file)
        size = long.stat().st_size
        t_read = best(lambda: read_trace(long), 2)
        trace = read_trace(long)
        m = trace.header.mission
        c, events = trace.columns, trace.events
        t_num = best(lambda: numeric(m, c, events))
        t_all = best(lambda: verify_trace(long, min_cycles=1), 1)
        big = tiled_columns(c, n_memory)
        t_big = best(lambda: numeric(m, big, events))
    n = len(c)
    rows = [
        (f"read + JSON parse into columns ({size / 1e6:.0f} MB)", n, t_read),
        ("numeric checks (contact, protocol, validity)", n, t_num),
        ("numeric checks, columns tiled in memory", len(big), t_big),
        ("whole verify_trace (parse, checks, LTL verdicts)", n, t_all),
    ]
    print(f"trace: {n} samples, {len(events)} events (paper mission, one run tiled)")
    print(f"{'phase':<52} {'samples':>10} {'seconds':>9} {'samples/s':>14}")
    for name, count, dt in rows:
        print(f"{name:<52} {count:>10,} {dt:>9.3f} {count / dt:>14,.0f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
