"""Progress of a long run on stderr: a one-line bar on a terminal, a line every few percent in a log.

A bar redrawn with carriage returns is unreadable in a log file or a CI transcript, so when the
stream is not a terminal each report is its own line, printed when at least ``log_every`` of the
work (or the last item) has been done since the previous line.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _fmt_seconds(s: float) -> str:
    s = int(round(s))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{s % 3600 // 60:02d}m"


class Progress:
    """done/total, current item, errors so far, ETA."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30,
                 log_every: float = 0.05, tty: bool | None = None):
        self.total, self.width, self.log_every = total, width, log_every
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty()) if tty is None else tty
        self.done = 0
        self.errors = 0
        self.t0 = time.perf_counter()
        self._last_logged = -1.0  # fraction at the last line printed (not a terminal)

    def _eta(self) -> str:
        if not self.done:
            return "?"
        el = time.perf_counter() - self.t0
        return _fmt_seconds(el / self.done * (self.total - self.done))

    def _text(self, label: str) -> str:
        err = f" errors {self.errors}" if self.errors else ""
        return f"{self.done}/{self.total} {label}{err} ETA {self._eta()}"

    def show(self, label: str) -> None:
        """The item now under way (redrawn on a terminal; nothing in a log)."""
        if self.tty:
            frac = self.done / self.total if self.total else 1.0
            bar = "#" * int(round(frac * self.width))
            err = f" errors {self.errors}" if self.errors else ""
            self.stream.write(f"\r[{bar:<{self.width}}] {self.done}/{self.total} {label:<24}{err} "
                              f"ETA {self._eta()}  ")
            self.stream.flush()

    def step(self, label: str, error: int = 0, n: int = 1) -> None:
        """``n`` more items done, ``error`` of them with an error."""
        self.done += n
        self.errors += int(error)
        if self.tty:
            self.show(label)
            return
        frac = self.done / self.total if self.total else 1.0
        if frac - self._last_logged >= self.log_every or self.done >= self.total:
            self._last_logged = frac
            self.stream.write(f"{100 * frac:5.1f}% {self._text(label)}\n")
            self.stream.flush()

    def finish(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
