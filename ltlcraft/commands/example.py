"""`ltlcraft example [NAME] [--out DIR]`: list the packaged example missions, or copy one (or all)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ltlcraft.errors import SpecError
from ltlcraft.fsutil import check_folder, write_atomic
from ltlcraft.mission.examples import DEFAULT_SPEC, example, examples, summary

OUT = Path(DEFAULT_SPEC).parent


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `example` subcommand."""
    p = sub.add_parser(
        "example", help="list the example missions shipped with ltlcraft, or copy one",
        description="Without NAME, list the example missions that ship inside the package. With NAME (or "
        "`all`), copy it to DIR, by default specs/, where `ltlcraft run`, `compile` and `sweep` look for "
        "specs/paper.yaml when no SPEC is given. An existing file is never overwritten.",
        epilog="Exit codes: 0 listed or copied, 2 unknown name, DIR not a folder, or the file exists and differs.")
    p.add_argument("name", nargs="?", metavar="NAME", help="the example to copy, or `all`")
    p.add_argument("-o", "--out", type=Path, default=OUT, metavar="DIR", help=f"where to copy it (default: {OUT}/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """List, or copy without overwriting anything that differs."""
    if args.name is None:
        found = examples()
        width = max(map(len, found))
        for name, path in found.items():
            print(f"{name:<{width}}  {summary(path)}")
        print(f"\ncopy one with `ltlcraft example NAME` (to {OUT}/), then `ltlcraft run {OUT}/NAME.yaml`")
        return 0
    chosen = list(examples().values()) if args.name == "all" else [example(args.name)]
    out = check_folder(args.out)
    for src in chosen:
        dst = out / src.name
        data = src.read_bytes()
        if dst.exists():
            if dst.is_file() and dst.read_bytes() == data:
                print(f"{dst}: already there")
                continue
            raise SpecError(f"{dst}: exists and differs from the example; remove it or pass --out DIR")
        write_atomic(dst, data)
        print(f"wrote {dst}")
    return 0
