"""The compiled engine against the reference loop, seed by seed: the same trace, byte for byte,
and the same outcome (end reason, time, legs, violations, samples, events), plus the verdicts of
`verify` on both traces.

    python bench/engines.py [--spec specs/paper.yaml] [--seeds 200] [--first 0] [--duration T]
                            [--fault KIND[:P=V,...] ...]

Prints one line per seed that differs (and the first differing line of the traces), then a
summary: seeds compared, identical traces, identical outcomes and verdicts, and the CPU seconds
of each engine (`time.process_time`; the first fast run includes loading numba's cache).
Reference (this machine kind, 2 cores shared with other work, paper mission): see README,
"Simulation throughput".
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # measure this checkout, not whichever ltlcraft is installed

from ltlcraft.mission.product import synthesize  # noqa: E402
from ltlcraft.mission.spec import load_mission  # noqa: E402
from ltlcraft.sim.backend import RunOptions, run  # noqa: E402
from ltlcraft.sim.faults import parse_fault, resolve  # noqa: E402
from ltlcraft.verify import verify_trace  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "specs" / "paper.yaml"))
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--fault", action="append", default=[], help="as `ltlcraft sweep --fault`, drawn per seed")
    args = ap.parse_args(argv)
    mission = load_mission(args.spec)
    plans = synthesize(mission)
    requested = [parse_fault(f) for f in args.fault]
    g, names = mission.controllers, [a.name for a in mission.agents]
    cpu = {"python": 0.0, "fast": 0.0}
    same_trace = same_outcome = same_verdict = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.first, args.first + args.seeds):
            outs, results, verdicts = {}, {}, {}
            faults = resolve(requested, names, seed, u_limit=g.uf_max, r_limit=g.rf_max)
            for engine in ("python", "fast"):
                out = Path(tmp) / f"{engine}.jsonl"
                c0 = time.process_time()
                results[engine] = run(mission, plans, RunOptions(out, seed=seed, duration=args.duration, engine=engine,
                                                                 faults=faults))
                cpu[engine] += time.process_time() - c0
                outs[engine] = out.read_bytes()
                v = verify_trace(out, mission, min_cycles=mission.simulation.cycles)
                verdicts[engine] = ([a.verdict for a in v.agents], [(c.name, c.ok, c.count) for c in v.checks])
            same_trace += outs["python"] == outs["fast"]
            same_outcome += results["python"] == results["fast"]
            same_verdict += verdicts["python"] == verdicts["fast"]
            if outs["python"] != outs["fast"] or results["python"] != results["fast"]:
                a, b = outs["python"].splitlines(), outs["fast"].splitlines()
                first = next((i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b)))
                print(f"seed {seed}: DIFFERS at line {first}: {results['python']} vs {results['fast']}")
                print(f"  python: {a[first][:300]!r}" if first < len(a) else "  python: (ends)")
                print(f"  fast:   {b[first][:300]!r}" if first < len(b) else "  fast:   (ends)")
            sys.stdout.flush()
    n = args.seeds
    print(f"{n} seeds: identical traces {same_trace}/{n}, identical outcomes {same_outcome}/{n}, "
          f"identical verdicts and checks {same_verdict}/{n}")
    print(f"CPU: python {cpu['python']:.1f} s, fast {cpu['fast']:.1f} s ({cpu['python'] / cpu['fast']:.1f}x)")
    return 0 if same_trace == same_outcome == same_verdict == n else 1


if __name__ == "__main__":
    raise SystemExit(main())
