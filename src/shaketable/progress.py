"""A progress bar for long commands: on a terminal only, silent otherwise or when asked."""

from __future__ import annotations

import sys
from typing import TextIO


class Progress:
    """``step(label)`` advances one of ``total`` steps; draws on stderr when it is a terminal.

    Parameters
    ----------
    total : int
        Steps in all (at least 1 is counted).
    quiet : bool, optional
        Draw nothing.
    stream : file, optional
        Where to draw (default: stderr); only a terminal is drawn on.
    width : int, optional
        Characters of the bar.
    """

    def __init__(self, total: int, *, quiet: bool = False, stream: TextIO | None = None, width: int = 30) -> None:
        self.total = max(int(total), 1)
        self.done = 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = not quiet and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.width = width

    def step(self, label: str = "") -> None:
        """Advance one step and redraw.

        Parameters
        ----------
        label : str, optional
            What the step was.
        """
        self.done = min(self.done + 1, self.total)
        if not self.enabled:
            return
        filled = int(self.width * self.done / self.total)
        print(f"\r[{'#' * filled}{' ' * (self.width - filled)}] {self.done}/{self.total} {label:<30}", end="",
              file=self.stream, flush=True)
        if self.done == self.total:
            print(file=self.stream, flush=True)

    def callback(self, done: int, total: int, best: float) -> None:
        """For optimisers that report (done, total, best).

        Parameters
        ----------
        done : int
            Steps done, this one included.
        total : int
            Steps in all.
        best : float
            The best value so far, shown as the step's label.
        """
        self.total = max(total, 1)
        self.done = done - 1
        self.step(f"best {best:.3g}")


class JobProgress:
    """Counts, rate and time left for a batch: ``start(total, already)``, then ``advance(n)``.

    Draws on ``stream`` (default stderr) when it is a terminal, at most ten times a second;
    ``force=True`` draws on any stream (tests, logs).

    Parameters
    ----------
    unit : str, optional
        What is counted, as the line names it.
    quiet : bool, optional
        Draw nothing.
    stream : file, optional
        Where to draw (default: stderr).
    force : bool, optional
        Draw on ``stream`` even when it is not a terminal.
    width : int, optional
        Characters of the bar.
    """

    def __init__(self, *, unit: str = "jobs", quiet: bool = False, stream: TextIO | None = None, force: bool = False,
                 width: int = 30) -> None:
        import time

        self._clock = time.monotonic
        self.stream = sys.stderr if stream is None else stream
        tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.enabled = not quiet and (force or tty)
        self.unit, self.width = unit, width
        self.total = self.done = self.already = 0
        self._t0 = self._drawn = 0.0

    def start(self, total: int, already: int = 0) -> None:
        """Start counting ``total`` jobs, ``already`` of them done before.

        Parameters
        ----------
        total : int
            Jobs in all.
        already : int, optional
            Jobs done before (a resumed batch).
        """
        self.total, self.already, self.done = int(total), int(already), int(already)
        self._t0 = self._clock()
        self._draw(final=self.done >= self.total)

    def advance(self, n: int = 1) -> None:
        """Count ``n`` more jobs done and redraw (at most ten times a second).

        Parameters
        ----------
        n : int, optional
            Jobs done.
        """
        self.done = min(self.done + int(n), self.total)
        now = self._clock()
        if self.done >= self.total or now - self._drawn >= 0.1:
            self._drawn = now
            self._draw(final=self.done >= self.total)

    def line(self) -> str:
        """The progress line drawn.

        Returns
        -------
        str
            ``[####    ] 412/1000 files (12 done before)  35.1/s  1 s left``.
        """
        total = max(self.total, 1)
        filled = int(self.width * self.done / total)
        elapsed = self._clock() - self._t0
        new = self.done - self.already
        rate = new / elapsed if elapsed > 0 and new > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        before = f" ({self.already} done before)" if self.already else ""
        eta = "" if self.done >= self.total else (f"  {_duration(left)} left" if left == left else "  -- left")
        return (f"[{'#' * filled}{' ' * (self.width - filled)}] {self.done}/{self.total} {self.unit}{before}"
                f"  {rate:.3g}/s{eta}")

    def _draw(self, final: bool) -> None:
        if not self.enabled:
            return
        print("\r" + self.line() + "   ", end="\n" if final else "", file=self.stream, flush=True)


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
