"""The public API: every export is visible to `dir()`, formulas are accepted as text or parsed,
and `import ltlcraft` itself loads nothing heavy."""
from __future__ import annotations

import subprocess
import sys

import ltlcraft
from ltlcraft import LassoWord, holds, parse, translate


def test_exports_are_listed_and_importable() -> None:
    assert set(ltlcraft.__all__) <= set(dir(ltlcraft))
    for name in ltlcraft.__all__:
        assert getattr(ltlcraft, name) is not None


def test_formulas_as_text_or_parsed_give_the_same_result() -> None:
    f = parse("GF a & G !b")
    assert translate("GF a & G !b", form="ba") == translate(f, form="ba")
    a, none = frozenset({"a"}), frozenset()
    assert holds("GF a & G !b", LassoWord((), (a, none))) and holds(f, LassoWord((), (a, none)))
    assert not holds("GF a", LassoWord((a,), (none,)))


def test_import_ltlcraft_is_cheap() -> None:
    code = "import sys, ltlcraft; sys.exit(any(m in sys.modules for m in ('numpy', 'lark', 'matplotlib')))"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
