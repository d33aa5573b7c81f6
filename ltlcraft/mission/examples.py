"""The example missions shipped inside the package (`ltlcraft/examples/`, the project's `specs/`
folder: one copy, packaged as package data), and how a command finds its mission file.

A command given no SPEC reads `specs/paper.yaml` in the current folder; `ltlcraft run` and
`ltlcraft sweep` fall back to the packaged paper mission when there is none, and say so.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ltlcraft.errors import SpecError

DEFAULT_SPEC = "specs/paper.yaml"
DEFAULT_EXAMPLE = "paper"
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def examples() -> dict[str, Path]:
    """Every packaged example mission by name (the file name without `.yaml`), sorted."""
    return {p.stem: p for p in sorted(EXAMPLES.glob("*.yaml"))}


def example(name: str) -> Path:
    """The packaged example called `name`; SpecError listing the names otherwise."""
    found = examples()
    if name not in found:
        msg = f"no example mission {name!r}; the examples are {', '.join(found)}"
        raise SpecError(msg)
    return found[name]


def summary(path: Path) -> str:
    """What an example shows: the comment lines it opens with, joined, without the '#'."""
    words = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("# ").strip())
    return " ".join(words)


def mission_file(spec: str | None, command: str, *, fallback: bool) -> Path:
    """The mission file a command reads: `spec`, else `specs/paper.yaml` here, else (`fallback`)
    the packaged paper example, with a note on stderr. A missing file is a SpecError that says
    where it was looked for and how to get an example."""
    hint = f"`ltlcraft example {DEFAULT_EXAMPLE}` copies the packaged one to {DEFAULT_SPEC}"
    if spec is None:
        here = Path(DEFAULT_SPEC)
        if here.exists():
            return here
        if fallback:
            packaged = example(DEFAULT_EXAMPLE)
            print(f"ltlcraft {command}: no {DEFAULT_SPEC} in {Path.cwd()}; using the packaged example "
                  f"mission {DEFAULT_EXAMPLE!r} ({hint})", file=sys.stderr)
            return packaged
        msg = (f"{here}: no such file; the default mission is looked up relative to the current directory "
               f"({Path.cwd()}): run from the project root, pass SPEC, or {hint}")
        raise SpecError(msg)
    path = Path(spec)
    if not path.exists() and not path.is_absolute():
        msg = (f"{path}: no such file (looked up relative to {Path.cwd()}); `ltlcraft example` lists the "
               "packaged example missions")
        raise SpecError(msg)
    return path
