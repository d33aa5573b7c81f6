"""Benchmark the LTL → Büchi translator on the shared formula sets against reference tools.

Prints, per set, state counts of our BA and TGBA, paired size ratios against LTL2BA, LTL3BA,
Spot (BA) and Spot (TGBA) from `reference_sizes.csv`, and translation times; writes one row per
formula to `reports/bench/translate.csv`. Usage: `python bench/translate.py [--quick]
[--limit-seconds S] [--sets dac,eh,...]`. Times are wall-clock, cold caches, the best of three
runs for formulas that take under 0.1 s (other load on the machine inflates single runs).
"""
from __future__ import annotations

import argparse
import csv
import signal
import statistics
import time
from pathlib import Path

from ltlcraft.logic.parse import parse
from ltlcraft.logic.translate import clear_caches, translate

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(__file__).resolve().parent / "data"
REFS = ("ltl2ba", "ltl3ba", "spot", "spot-tgba")
REPEAT_BELOW = 0.1  # seconds: faster formulas are timed three times, keeping the best


class _Timeout(Exception):
    pass


def _expire(signum: int, frame: object) -> None:
    raise _Timeout


def _load(quick: bool, sets: set[str] | None) -> list[dict[str, str]]:
    rows = list(csv.DictReader((SHARED / "reference_sizes.csv").open()))
    if sets:
        rows = [r for r in rows if r["set"] in sets]
    return [r for i, r in enumerate(rows) if not quick or i % 8 == 0]


def _run(text: str, limit: float) -> tuple[int | None, int | None, float | None]:
    """(BA states, TGBA states, seconds for both) or Nones on timeout."""
    # Spot's strong next `X[!]` equals `X` on infinite words; our grammar has only `X`.
    f = parse(text.replace("X[!]", "X"))
    best = None
    for _ in range(3):
        clear_caches()
        signal.setitimer(signal.ITIMER_REAL, limit)
        try:
            start = time.perf_counter()
            tgba = translate(f, form="tgba")
            ba = translate(f, form="ba")
            took = time.perf_counter() - start
        except _Timeout:
            return None, None, None
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        best = took if best is None else min(best, took)
        if took > REPEAT_BELOW:
            break
    return ba.n_states, tgba.n_states, best


def _ref(row: dict[str, str], tool: str) -> int | None:
    cell = row[f"{tool}_states"]
    return int(cell) if cell.strip().isdigit() else None


def _ratio(ours: list[int | None], theirs: list[int | None]) -> str:
    pairs = [(a, b) for a, b in zip(ours, theirs) if a is not None and b is not None]
    if not pairs:
        return "-"
    return f"{sum(a for a, _ in pairs) / max(1, sum(b for _, b in pairs)):.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every 8th formula only")
    ap.add_argument("--limit-seconds", type=float, default=10.0)
    ap.add_argument("--sets", default="", help="comma-separated set names (default: all)")
    args = ap.parse_args()
    signal.signal(signal.SIGALRM, _expire)
    rows = _load(args.quick, set(filter(None, args.sets.split(","))))
    results = []
    for row in rows:
        ba, tgba, took = _run(row["formula"], args.limit_seconds)
        results.append((row, ba, tgba, took))
    out = ROOT / "reports" / "bench" / "translate.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["set", "idx", "formula", "ba_states", "tgba_states", "seconds",
                    *(f"{t}_states" for t in REFS)])
        for row, ba, tgba, took in results:
            w.writerow([row["set"], row["idx"], row["formula"], ba, tgba,
                        "" if took is None else f"{took:.5f}", *(_ref(row, t) for t in REFS)])
    head = (f"{'set':<11}{'n':>4}{'t/o':>4}{'BA med':>7}{'BA tot':>7}{'TG med':>7}{'TG tot':>7}"
            f"{'/l2ba':>7}{'/l3ba':>7}{'/spotB':>7}{'/spotT':>7}{'<=l2ba':>8}{'<=spotB':>8}"
            f"{'ms med':>8}{'ms p99':>8}{'ms max':>8}")
    print(head)
    groups: dict[str, list] = {}
    for res in results:
        groups.setdefault(res[0]["set"], []).append(res)
    groups["ALL"] = results
    for name, res in groups.items():
        ba = [r[1] for r in res]
        tg = [r[2] for r in res]
        times = sorted(r[3] * 1000 for r in res if r[3] is not None)
        done_ba = [b for b in ba if b is not None]
        done_tg = [t for t in tg if t is not None]
        ref = {t: [_ref(r[0], t) for r in res] for t in REFS}
        le_l2 = [b <= l for b, l in zip(ba, ref["ltl2ba"]) if b is not None and l is not None]
        le_sp = [b <= s for b, s in zip(ba, ref["spot"]) if b is not None and s is not None]
        p99 = times[min(len(times) - 1, int(0.99 * len(times)))] if times else 0.0
        print(f"{name:<11}{len(res):>4}{len(res) - len(done_ba):>4}"
              f"{statistics.median(done_ba) if done_ba else 0:>7g}{sum(done_ba):>7}"
              f"{statistics.median(done_tg) if done_tg else 0:>7g}{sum(done_tg):>7}"
              f"{_ratio(ba, ref['ltl2ba']):>7}{_ratio(ba, ref['ltl3ba']):>7}"
              f"{_ratio(ba, ref['spot']):>7}{_ratio(tg, ref['spot-tgba']):>7}"
              f"{f'{sum(le_l2)}/{len(le_l2)}':>8}{f'{sum(le_sp)}/{len(le_sp)}':>8}"
              f"{statistics.median(times) if times else 0:>8.2f}{p99:>8.1f}"
              f"{times[-1] if times else 0:>8.1f}")
    print(f"times: wall ms per formula (TGBA + BA); limit {args.limit_seconds:g} s; "
          f"rows written to {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
