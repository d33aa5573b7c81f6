"""Throughput of `ltlcraft verify`: a 1-hour trace at 100 Hz (360,000 samples, a real run tiled in
time), the whole `ltlcraft verify` process for each format, and its phases in process; printed
beside the peers' figures (bench/data/verify_peers.csv). Printed only, never asserted.

The processes run as an installed ltlcraft would: with compiled bytecode (a throw-away
PYTHONPYCACHEPREFIX, warmed by one run first; PYTHONDONTWRITEBYTECODE would recompile every
module on every start, ~0.3 s). Each row gives the best wall time and the best CPU time (user +
system) of the child: on a shared machine the CPU time is the steadier figure.

Run from the repository root: PYTHONPATH=. python bench/verify.py [SAMPLES]   (default 360000)
"""
from __future__ import annotations

import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import RunOptions, execute
from ltlcraft.trace import read_trace
from ltlcraft.trace.convert import convert
from ltlcraft.trace.read import read_exact
from ltlcraft.verify import verify_trace

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "paper.yaml"
PEERS = ROOT / "bench" / "data" / "verify_peers.csv"


def tile(src: Path, dst: Path, n_samples: int) -> None:
    """Repeat the body of `src`, shifted in time by its span plus one sample period (so the time
    stays on the sample grid), until `dst` holds at least `n_samples` samples."""
    lines = src.read_text().splitlines()
    header, body = json.loads(lines[0]), [json.loads(line) for line in lines[1:-1]]
    period = 1.0 / header["sample_rate"]
    samples = [r for r in body if "agents" in r]
    span = samples[-1]["t"] - samples[0]["t"] + period
    copies = -(-n_samples // len(samples))
    n_events = 0
    with dst.open("w") as fh:
        fh.write(lines[0] + "\n")
        for k in range(copies):
            for r in body:
                fh.write(json.dumps({**r, "t": round(r["t"] + k * span, 6)}, separators=(",", ":")) + "\n")
                n_events += "event" in r
        fh.write(json.dumps({"end": True, "reason": "duration", "samples": copies * len(samples),
                             "events": n_events}) + "\n")


def best(fn: Callable[[], object], repeat: int = 3) -> float:
    """Best wall time of `repeat` calls."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def process(env: dict[str, str], repeat: int, *args: str) -> tuple[float, float]:
    """Best wall and best CPU time (user + system) of `repeat` runs of `python ARGS`."""
    walls, cpus = [], []
    for _ in range(repeat):
        cpu, t = _children_cpu(), time.perf_counter()
        subprocess.run([sys.executable, *args], cwd=ROOT, env=env, check=False, capture_output=True)
        walls.append(time.perf_counter() - t)
        cpus.append(_children_cpu() - cpu)
    return min(walls), min(cpus)


def peers() -> list[tuple[str, str, str]]:
    with PEERS.open() as fh:
        return [(r["tool"], r["samples_per_second"], r["source"]) for r in csv.DictReader(fh)]


def main(n: int = 360_000) -> None:
    mission = load_mission(SPEC)
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        run = execute(mission, synthesize(mission), RunOptions(out=Path(tmp) / "run.jsonl", cycles=1))
        jsonl, npz = Path(tmp) / "long.jsonl", Path(tmp) / "long.npz"
        tile(run.trace, jsonl, n)
        convert(jsonl, npz)
        samples = len(read_trace(npz).columns)
        verify = ("-m", "ltlcraft", "verify", "--min-cycles", "1")
        process(env, 1, *verify, str(run.trace))   # compiles the bytecode once
        start = process(env, 3, "-c", "pass")
        rows = []
        for name, path in (("columnar .npz", npz), ("JSON Lines", jsonl)):
            wall, cpu = process(env, 3 if path is npz else 2, *verify, str(path))
            rows.append((f"ltlcraft verify process, {name} ({path.stat().st_size / 1e6:.0f} MB)", wall, cpu))
        in_memory = read_trace(npz)
        phases = [
            ("  in process: read .npz", best(lambda: read_trace(npz))),
            ("  in process: read JSON Lines, fast reader", best(lambda: read_trace(jsonl), 2)),
            ("  in process: read JSON Lines, exact json path", best(lambda: read_exact(jsonl), 1)),
            ("  in process: verify_trace of the trace in memory",
             best(lambda: verify_trace(in_memory, min_cycles=1), 3)),
        ]
    rtamt = next(float(rate) for tool, rate, _ in peers() if tool.startswith("rtamt"))
    print(f"trace: {samples:,} samples (paper mission, one run tiled; 100 Hz); interpreter start {start[0]:.3f} s "
          f"wall, {start[1]:.3f} s CPU; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'what':<58} {'wall s':>7} {'CPU s':>6} {'CPU beyond start':>16} {'samples/s (CPU)':>15} {'x rtamt':>7}")
    for what, wall, cpu in rows:
        print(f"{what:<58} {wall:>7.3f} {cpu:>6.3f} {cpu - start[1]:>16.3f} {samples / cpu:>15,.0f} "
              f"{samples / cpu / rtamt:>7.1f}")
    for what, wall in phases:
        print(f"{what:<58} {wall:>7.3f} {'':>6} {'':>16} {samples / wall:>15,.0f}")
    print("peers and earlier figures (bench/data/verify_peers.csv):")
    for tool, rate, source in peers():
        print(f"  {tool:<56} {'':>7} {'':>6} {'':>16} {rate:>15}  ({source})")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
