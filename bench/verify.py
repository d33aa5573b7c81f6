"""Throughput of `ltlcraft verify`: a 1-hour trace at 100 Hz (360,000 samples, a real run tiled in
time), the whole `ltlcraft verify` process for each format, and its phases in process; printed
beside the peers' figures (bench/data/verify_peers.csv). Printed only, never asserted.

Every figure is CPU time (user + system of the child process; `time.process_time` in process):
on a shared machine it is the steady one. Each process row runs twice over:
- with compiled bytecode, as an installed ltlcraft runs (a throw-away PYTHONPYCACHEPREFIX, warmed
  by one run first): the figure issue 13's targets are about (the work of verifying), compared
  as "samples/s beyond start" (samples over the CPU time beyond the interpreter's own start);
- as this environment runs it, PYTHONDONTWRITEBYTECODE=1 and no cached bytecode of ltlcraft:
  every start also compiles ltlcraft's modules (its "start" row is the plain interpreter's).
The tiled trace is one run repeated, so the robots jump back to the start at each seam and the
kinematics and time.rate checks fail there (the verdict is FAIL): the work is the same.

Run from the repository root: PYTHONPATH=. python bench/verify.py [SAMPLES]   (default 360000)
"""
from __future__ import annotations

import argparse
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
    """Least CPU time (`time.process_time`) of `repeat` calls."""
    times = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return min(times)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def process(env: dict[str, str], repeat: int, *args: str) -> float:
    """Least CPU time (user + system) of `repeat` runs of `python ARGS`."""
    cpus = []
    for _ in range(repeat):
        cpu = _children_cpu()
        subprocess.run([sys.executable, *args], cwd=ROOT, env=env, check=False, capture_output=True)
        cpus.append(_children_cpu() - cpu)
    return min(cpus)


def peers() -> list[tuple[str, str, str]]:
    with PEERS.open() as fh:
        return [(r["tool"], r["samples_per_second"], r["source"]) for r in csv.DictReader(fh)]


def main(n: int = 360_000) -> None:
    mission = load_mission(SPEC)
    with tempfile.TemporaryDirectory() as tmp:
        cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        uncached = {k: v for k, v in os.environ.items() if k != "PYTHONPYCACHEPREFIX"}
        uncached["PYTHONDONTWRITEBYTECODE"] = "1"
        run = execute(mission, synthesize(mission), RunOptions(out=Path(tmp) / "run.jsonl", cycles=1))
        jsonl, npz = Path(tmp) / "long.jsonl", Path(tmp) / "long.npz"
        tile(run.trace, jsonl, n)
        convert(jsonl, npz)
        samples = len(read_trace(npz).columns)
        verify = ("-m", "ltlcraft", "verify", "--min-cycles", "1")
        process(cached, 1, *verify, str(run.trace))   # compiles the bytecode once
        rows = []
        for mode, env in (("bytecode cached", cached), ("PYTHONDONTWRITEBYTECODE=1", uncached)):
            start = process(env, 5, "-c", "pass")
            rows.append((f"interpreter start ({mode})", start, None))
            for name, path in (("columnar .npz", npz), ("JSON Lines", jsonl)):
                cpu = process(env, 5 if path is npz else 2, *verify, str(path))
                rows.append((f"ltlcraft verify, {name} ({path.stat().st_size / 1e6:.0f} MB), {mode}", cpu, start))
        in_memory = read_trace(npz)
        phases = [
            ("  in process: read .npz", best(lambda: read_trace(npz))),
            ("  in process: read JSON Lines, fast reader", best(lambda: read_trace(jsonl), 2)),
            ("  in process: read JSON Lines, exact json path", best(lambda: read_exact(jsonl), 1)),
            ("  in process: verify_trace of the trace in memory",
             best(lambda: verify_trace(in_memory, min_cycles=1), 3)),
        ]
    rtamt = next(float(rate) for tool, rate, _ in peers() if tool.startswith("rtamt"))
    print(f"trace: {samples:,} samples (paper mission, one run tiled; 100 Hz); CPU time (user + system); "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'what':<74} {'CPU s':>6} {'beyond start':>12} {'samples/s beyond start':>22} {'samples/s':>10} "
          f"{'x rtamt':>7}")
    for what, cpu, start in rows:
        if start is None:
            print(f"{what:<74} {cpu:>6.3f}")
            continue
        print(f"{what:<74} {cpu:>6.3f} {cpu - start:>12.3f} {samples / (cpu - start):>22,.0f} {samples / cpu:>10,.0f} "
              f"{samples / cpu / rtamt:>7.1f}")
    for what, cpu in phases:
        print(f"{what:<74} {cpu:>6.3f} {'':>12} {'':>22} {samples / cpu:>10,.0f}")
    print("peers and earlier figures (bench/data/verify_peers.csv; samples/s of the whole process):")
    for tool, rate, source in peers():
        print(f"  {tool:<72} {'':>6} {'':>12} {'':>22} {rate:>10}  ({source})")


if __name__ == "__main__":
    cli = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cli.add_argument("samples", nargs="?", type=int, default=360_000,
                     help="samples of the tiled trace, at least (default 360000)")
    main(cli.parse_args().samples)
