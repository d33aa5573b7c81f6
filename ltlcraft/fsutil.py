"""Atomic file output shared by every command: a file is complete or absent, never partial."""
from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable
from pathlib import Path

from ltlcraft.errors import LtlcraftError


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write `data` (text is UTF-8 encoded) to `path` via a temporary file in the same folder (created
    if missing) and a rename; an OS failure becomes a user error naming the file, leaving no file."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.partial")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(tmp, target)
    except OSError as err:
        blocker = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
        why = f"{blocker} is not a directory" if blocker is not None else err.strerror or err
        raise LtlcraftError(f"{target}: cannot write ({why})") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
    return target


def check_output(path: str | os.PathLike[str], inputs: Iterable[str | os.PathLike[str] | None]) -> Path:
    """Refuse an output path that is one of the command's inputs (or an existing directory) before
    any work is done, so a slip like `--out spec.yaml` cannot destroy the input."""
    target = Path(path)
    if target.is_dir():
        raise LtlcraftError(f"{target}: is a directory; give a file name")
    for src in inputs:
        if src is not None and _same_file(target, Path(src)):
            raise LtlcraftError(f"{target}: refusing to overwrite the input file {src}")
    return target


def check_folder(path: str | os.PathLike[str]) -> Path:
    """Refuse an output folder that exists as something else, before any work is done."""
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise LtlcraftError(f"{target}: exists and is not a folder")
    return target


def check_writable(path: str | os.PathLike[str]) -> Path:
    """Make sure files can be written into the folder `path` (created if missing) before long work
    whose results go there: write and remove a probe file; LtlcraftError naming the folder if not."""
    folder = check_folder(path)
    probe = folder / ".ltlcraft-write-check"
    write_atomic(probe, b"")
    probe.unlink()
    return folder


def _same_file(a: Path, b: Path) -> bool:
    """Do `a` and `b` name one file, now or once `a`'s missing folders exist? The same inode, or
    the same normalised absolute path with every existing symlink resolved (`DIR/../input` is
    the input even while DIR is missing: `write_atomic` creates DIR, then writes through it)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return a.samefile(b)
    except OSError:  # one of them does not exist (yet)
        return False
