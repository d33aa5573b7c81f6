"""A one-line progress bar on stderr, drawn only when stderr is a terminal."""
from __future__ import annotations

import sys
import time
from typing import TextIO

from ltlcraft.sweep.summary import RunRecord

WIDTH = 28


class SweepProgress:
    """Counts finished runs and redraws `[####....] k/n  ok s  r runs/min  ETA m:ss` in place."""

    def __init__(self, total: int, stream: TextIO | None = None, *, enabled: bool | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total = total
        self.done = 0
        self.ok = 0
        self.start = time.monotonic()

    def __call__(self, record: RunRecord) -> None:
        """Count one finished run and redraw the line."""
        self.done += 1
        self.ok += record.success
        if self.enabled:
            self.stream.write("\r" + self.line())
            self.stream.flush()

    def line(self) -> str:
        """The progress line for the runs counted so far."""
        elapsed = max(time.monotonic() - self.start, 1e-9)
        rate = self.done / elapsed * 60
        left = (self.total - self.done) / (self.done / elapsed) if self.done else 0.0
        fill = round(WIDTH * self.done / self.total) if self.total else WIDTH
        return (f"[{'#' * fill}{'.' * (WIDTH - fill)}] {self.done}/{self.total}  ok {self.ok}  "
                f"{rate:.1f} runs/min  ETA {int(left) // 60}:{int(left) % 60:02d}")

    def close(self) -> None:
        """End the progress line, if one was drawn."""
        if self.enabled and self.done:
            self.stream.write("\n")
            self.stream.flush()
