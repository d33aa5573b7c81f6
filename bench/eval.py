"""Throughput of the lasso oracle and the parser: evaluations and parses per second (printed only).

Run: python bench/eval.py [N]
"""
from __future__ import annotations

import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from strategies import random_formula  # noqa: E402

from ltlcraft.logic.lasso import holds  # noqa: E402
from ltlcraft.logic.parse import parse  # noqa: E402
from ltlcraft.logic.rewrite import simplify  # noqa: E402

ATOMS = ("a", "b", "c", "d")


def _word(rng: random.Random, length: int) -> tuple[tuple[frozenset[str], ...], tuple[frozenset[str], ...]]:
    letters = [frozenset(a for a in ATOMS if rng.random() < 0.5) for _ in range(length)]
    cut = rng.randint(0, length - 1)
    return tuple(letters[:cut]), tuple(letters[cut:])


def main(n: int = 2000) -> None:
    rng = random.Random(0)
    fs = [random_formula(rng, ATOMS, 20) for _ in range(n)]
    words = [_word(rng, 10) for _ in range(n)]
    texts = list(dict.fromkeys(str(f) for f in fs))  # distinct, so parse()'s cache never hits
    rows = []

    t = time.perf_counter()
    for f, w in zip(fs, words):
        holds(f, *w)
    dt = time.perf_counter() - t
    rows.append(("holds, size-20 formula, |u|+|v| = 10", n / dt, dt / n))

    t = time.perf_counter()
    for text in texts:
        parse(text)
    dt = time.perf_counter() - t
    mean_len = sum(map(len, texts)) / len(texts)
    rows.append((f"parse (first time), {mean_len:.0f} chars", len(texts) / dt, dt / len(texts)))

    t = time.perf_counter()
    for f in fs:
        simplify(f)
    dt = time.perf_counter() - t
    rows.append(("simplify (first call per formula)", n / dt, dt / n))

    print(f"{'operation':<40} {'per second':>12} {'µs each':>10}")
    for name, rate, each in rows:
        print(f"{name:<40} {rate:>12,.0f} {each * 1e6:>10.1f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
