"""Atomic file output shared by every command: a file is complete or absent, never partial."""
from __future__ import annotations

import os
from pathlib import Path

from ltlcraft.errors import LtlcraftError


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write `data` (text is UTF-8 encoded) to `path` via a temporary file in the same folder and a
    rename; an OS failure becomes a user error naming the file, and leaves nothing behind."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.partial")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(tmp, target)
    except OSError as err:
        msg = f"{target}: cannot write ({err.strerror or err})"
        raise LtlcraftError(msg) from None
    finally:
        tmp.unlink(missing_ok=True)
    return target
