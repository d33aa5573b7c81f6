"""Benchmark the LTL → Büchi translator on the shared formula sets against reference tools.

Prints, per set, state counts of our BA and TGBA, paired size ratios against LTL2BA, LTL3BA,
Spot (BA) and Spot (TGBA) from `reference_sizes.csv`, and translation times; writes one row per
formula to `reports/bench/translate.csv`. Usage: `python bench/translate.py [--quick]
[--limit-seconds S] [--repeat N] [--sets dac,eh,...] [--random N [--seed S]] [--slowest K]`.
A formula's time is the CPU time of this process (`time.process_time`) for both forms (TGBA,
then BA) with cold caches, the best of `--repeat` runs (3): the targets are about the
translator, and on a shared machine a single run also counts other processes' cache and
frequency effects, by as much as the margins. Each run starts after a garbage collection, so
that no formula pays for collecting its predecessors' garbage, and the objects alive then (the
imports, the formulas read, what earlier formulas left interned) are frozen out of the collector
(`gc.freeze`): the run's collections see what the translation makes, as in a process that
translates one formula. Without the freeze each collection sweeps the whole, growing process
and leaves the CPU caches cold for the run after it: a sixth to a quarter of a median formula's
measured time, an effect of the benchmark, not of the translator. The wall time of the best run
is in the CSV too; `--slowest K` lists the K slowest formulas. The time limit is wall time
(an armed CPU-time interval timer makes this kernel count process CPU time in 4 ms ticks).

`--random N` checks N fresh formulas shaped like Spot's `randltl` (4 atoms, tree sizes 5-30,
`ltlcraft.logic.randltl`) instead: no tool's reference sizes exist for them, so the baseline is
our own unreduced tableau (the LTL2BA-style automaton `expand` builds before any reduction,
degeneralised for the BA column), plus any formula that happens to be in `bench/data/`.
"""
from __future__ import annotations

import argparse
import csv
import gc
import signal
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # measure this checkout, not whichever ltlcraft is installed

from ltlcraft.logic.degen import degeneralize  # noqa: E402
from ltlcraft.logic.expand import Alphabet, expand  # noqa: E402
from ltlcraft.logic.parse import parse  # noqa: E402
from ltlcraft.logic.randltl import random_formulas  # noqa: E402
from ltlcraft.logic.rewrite import simplify  # noqa: E402
from ltlcraft.logic.translate import clear_caches, translate  # noqa: E402

SHARED = Path(__file__).resolve().parent / "data"
REFS = ("ltl2ba", "ltl3ba", "spot", "spot-tgba")
TABLEAU = ("tableau", "tableau-tgba")  # our unreduced tableau (BA, TGBA): the --random baseline


class _Timeout(Exception):
    pass


def _expire(signum: int, frame: object) -> None:
    raise _Timeout


def _load(quick: bool, sets: set[str] | None) -> list[dict[str, str]]:
    rows = list(csv.DictReader((SHARED / "reference_sizes.csv").open()))
    if sets:
        rows = [r for r in rows if r["set"] in sets]
    return [r for i, r in enumerate(rows) if not quick or i % 8 == 0]


def _load_random(count: int, seed: int) -> list[dict[str, str]]:
    """Random rows; reference sizes copied from `reference_sizes.csv` for formulas found there."""
    refs = csv.DictReader((SHARED / "reference_sizes.csv").open())
    known = {parse(r["formula"].replace("X[!]", "X")): r for r in refs}
    rows = []
    for i, f in enumerate(random_formulas(count, seed), start=1):
        ref = known.get(f, {})
        rows.append({"set": "random", "idx": str(i), "formula": str(f),
                     **{f"{t}_states": ref.get(f"{t}_states", "") for t in REFS}})
    return rows


def _tableau(text: str, limit: float) -> tuple[int | None, int | None]:
    """(BA, TGBA) states of the unreduced tableau of the simplified formula, None on timeout."""
    f = simplify(parse(text))
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        tgba = expand(f, Alphabet(tuple(sorted(f.atoms())), exclusive=False))
        return degeneralize(tgba).n_states, tgba.n_states
    except _Timeout:
        return None, None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def _run(text: str, limit: float, repeat: int,
         ) -> tuple[int | None, int | None, float | None, float | None]:
    """(BA states, TGBA states, wall seconds, CPU seconds) of the run with the least CPU time
    among `repeat`, or Nones on timeout."""
    # Spot's strong next `X[!]` equals `X` on infinite words; our grammar has only `X`.
    f = parse(text.replace("X[!]", "X"))
    wall = cpu = None
    for _ in range(repeat):
        clear_caches()
        gc.collect()
        gc.freeze()
        signal.setitimer(signal.ITIMER_REAL, limit)
        try:
            start, start_cpu = time.perf_counter(), time.process_time()
            tgba = translate(f, form="tgba")
            ba = translate(f, form="ba")
            took, took_cpu = time.perf_counter() - start, time.process_time() - start_cpu
        except _Timeout:
            return None, None, None, None
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        if cpu is None or took_cpu < cpu:
            wall, cpu = took, took_cpu
    return ba.n_states, tgba.n_states, wall, cpu


def _ref(row: dict[str, str], tool: str) -> int | None:
    cell = row.get(f"{tool}_states", "")
    return int(cell) if cell.strip().isdigit() else None


def _ratio(ours: list[int | None], theirs: list[int | None]) -> str:
    pairs = [(a, b) for a, b in zip(ours, theirs, strict=True) if a is not None and b is not None]
    if not pairs:
        return "-"
    return f"{sum(a for a, _ in pairs) / max(1, sum(b for _, b in pairs)):.2f}"


def _quantile(sorted_values: list[float], q: float) -> float:
    if not sorted_values:
        return 0.0
    return sorted_values[min(len(sorted_values) - 1, int(q * len(sorted_values)))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every 8th formula only")
    ap.add_argument("--limit-seconds", type=float, default=10.0,
                    help="wall seconds per formula before it counts as a timeout (10)")
    ap.add_argument("--repeat", type=int, default=3, metavar="N",
                    help="runs per formula, the one with the least CPU time kept (3)")
    ap.add_argument("--slowest", type=int, default=0, metavar="K",
                    help="also list the K formulas that took the most CPU time")
    ap.add_argument("--sets", default="", help="comma-separated set names (default: all)")
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="N randltl-shaped random formulas instead of the benchmark sets")
    ap.add_argument("--seed", type=int, default=0, help="seed of --random (0)")
    args = ap.parse_args()
    signal.signal(signal.SIGALRM, _expire)
    if args.random:
        rows = _load_random(args.random, args.seed)
    else:
        rows = _load(args.quick, set(filter(None, args.sets.split(","))))
    results = []
    for row in rows:
        if args.random:
            base_ba, base_tgba = _tableau(row["formula"], args.limit_seconds)
            row = {**row, "tableau_states": str(base_ba or ""), "tableau-tgba_states": str(base_tgba or "")}
        ba, tgba, took, cpu = _run(row["formula"], args.limit_seconds, max(1, args.repeat))
        results.append((row, ba, tgba, took, cpu))
    out = ROOT / "reports" / "bench" / "translate.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["set", "idx", "formula", "ba_states", "tgba_states", "seconds", "cpu_seconds",
                    *(f"{t}_states" for t in (*REFS, *TABLEAU))])
        for row, ba, tgba, took, cpu in results:
            w.writerow([row["set"], row["idx"], row["formula"], ba, tgba,
                        "" if took is None else f"{took:.5f}", "" if cpu is None else f"{cpu:.5f}",
                        *(_ref(row, t) for t in (*REFS, *TABLEAU))])
    head = (f"{'set':<11}{'n':>4}{'t/o':>4}{'BA med':>7}{'BA tot':>7}{'TG med':>7}{'TG tot':>7}"
            f"{'/l2ba':>7}{'/l3ba':>7}{'/spotB':>7}{'/spotT':>7}{'/tabB':>7}{'/tabT':>7}"
            f"{'<=l2ba':>8}{'<=spotB':>8}{'<=spotT':>8}"
            f"{'cpu med':>8}{'cpu p99':>8}{'cpu max':>8}")
    print(f"CPU ms per formula (TGBA + BA, cold caches): the best of {max(1, args.repeat)} runs")
    print(head)
    groups: dict[str, list] = {}
    for res in results:
        groups.setdefault(res[0]["set"], []).append(res)
    groups["ALL"] = results
    for name, res in groups.items():
        ba = [r[1] for r in res]
        tg = [r[2] for r in res]
        cpus = sorted(r[4] * 1000 for r in res if r[4] is not None)
        done_ba = [b for b in ba if b is not None]
        done_tg = [t for t in tg if t is not None]
        ref = {t: [_ref(r[0], t) for r in res] for t in (*REFS, *TABLEAU)}
        le_l2 = [b <= x for b, x in zip(ba, ref["ltl2ba"], strict=True) if b is not None and x is not None]
        le_sp = [b <= s for b, s in zip(ba, ref["spot"], strict=True) if b is not None and s is not None]
        le_st = [t <= s for t, s in zip(tg, ref["spot-tgba"], strict=True) if t is not None and s is not None]
        print(f"{name:<11}{len(res):>4}{len(res) - len(done_ba):>4}"
              f"{statistics.median(done_ba) if done_ba else 0:>7g}{sum(done_ba):>7}"
              f"{statistics.median(done_tg) if done_tg else 0:>7g}{sum(done_tg):>7}"
              f"{_ratio(ba, ref['ltl2ba']):>7}{_ratio(ba, ref['ltl3ba']):>7}"
              f"{_ratio(ba, ref['spot']):>7}{_ratio(tg, ref['spot-tgba']):>7}"
              f"{_ratio(ba, ref['tableau']):>7}{_ratio(tg, ref['tableau-tgba']):>7}"
              f"{f'{sum(le_l2)}/{len(le_l2)}':>8}{f'{sum(le_sp)}/{len(le_sp)}':>8}{f'{sum(le_st)}/{len(le_st)}':>8}"
              f"{statistics.median(cpus) if cpus else 0:>8.2f}{_quantile(cpus, 0.99):>8.1f}"
              f"{cpus[-1] if cpus else 0:>8.1f}")
    if args.slowest:
        print(f"{'set':<11}{'idx':>5}{'cpu ms':>9}{'BA':>6}{'TGBA':>6}  formula")
        timed = sorted((r for r in results if r[4] is not None), key=lambda r: -r[4])
        for row, ba, tgba, _, cpu in timed[:args.slowest]:
            print(f"{row['set']:<11}{row['idx']:>5}{cpu * 1000:>9.1f}{ba:>6}{tgba:>6}  "
                  f"{row['formula'][:90]}")
    print(f"cpu: this process's CPU ms (process_time), the best of {max(1, args.repeat)} runs; "
          f"limit {args.limit_seconds:g} s wall per run; rows written to {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
