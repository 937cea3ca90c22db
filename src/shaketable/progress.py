"""A progress bar for long commands: on a terminal only, silent otherwise or when asked."""

from __future__ import annotations

import sys


class Progress:
    """``step(label)`` advances one of ``total`` steps; draws on stderr when it is a terminal."""

    def __init__(self, total: int, *, quiet: bool = False, stream=None, width: int = 30):
        self.total = max(int(total), 1)
        self.done = 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = not quiet and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.width = width

    def step(self, label: str = "") -> None:
        self.done = min(self.done + 1, self.total)
        if not self.enabled:
            return
        filled = int(self.width * self.done / self.total)
        print(f"\r[{'#' * filled}{' ' * (self.width - filled)}] {self.done}/{self.total} {label:<30}", end="",
              file=self.stream, flush=True)
        if self.done == self.total:
            print(file=self.stream, flush=True)

    def callback(self, done: int, total: int, best: float) -> None:
        """For optimisers that report (done, total, best)."""
        self.total = max(total, 1)
        self.done = done - 1
        self.step(f"best {best:.3g}")
