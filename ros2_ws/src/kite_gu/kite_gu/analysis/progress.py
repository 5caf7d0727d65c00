"""A progress bar with an estimate of the time left, for long work (sweeps, graph runs).

Work is counted in *cost* units (for example the expected simulated seconds of each run), so
that the estimate weighs a long run more than a short one: time left = elapsed x (cost left /
cost done). On a terminal the bar is redrawn in place (``\\r``); elsewhere (a log file, a test's
captured stderr) each update is one line::

    [reproduce] [########............] 12/40 done, elapsed 45 s, ~105 s left  (scenario ...)
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, TextIO


def bar(fraction: float, width: int = 20) -> str:
    """``[####....]`` filled to ``fraction`` (clipped to 0..1)."""
    f = min(max(fraction, 0.0), 1.0)
    n = int(round(f * width))
    return "[" + "#" * n + "." * (width - n) + "]"


def duration(seconds: float) -> str:
    """``45 s``, ``3 min 05 s`` or ``1 h 02 min``."""
    s = int(round(max(seconds, 0.0)))
    if s < 100:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class Progress:
    """Progress of ``count`` pieces of work of total cost ``total``.

    Parameters
    ----------
    total : float
        sum of the costs of all pieces (> 0)
    count : int
        number of pieces
    prefix : str
        start of each line, e.g. ``"[reproduce] "``
    stream : text stream, optional
        default ``sys.stderr``
    live : bool, optional
        redraw in place; default: whether ``stream`` is a terminal
    """

    def __init__(
        self,
        total: float,
        count: int,
        prefix: str = "",
        stream: TextIO | None = None,
        live: bool | None = None,
    ):
        self.total = float(total)
        self.count = int(count)
        self.prefix = prefix
        self.stream = stream if stream is not None else sys.stderr
        self.live = self.stream.isatty() if live is None else live
        self.done = 0
        self.done_cost = 0.0
        self.t0 = time.perf_counter()
        self._last = ""

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def left(self) -> float | None:
        """Estimated seconds left, ``None`` before any cost is done."""
        if self.done_cost <= 0.0:
            return None
        return self.elapsed() * max(self.total - self.done_cost, 0.0) / self.done_cost

    def line(self, note: str = "") -> str:
        left = self.left()
        eta = "estimating the time left" if left is None else f"~{duration(left)} left"
        frac = self.done_cost / self.total if self.total > 0 else 1.0
        text = (
            f"{self.prefix}{bar(frac)} {self.done}/{self.count} done, elapsed "
            f"{duration(self.elapsed())}, {eta}"
        )
        return f"{text}  ({note})" if note else text

    def advance(self, cost: float, note: str = "", pieces: int = 1) -> None:
        """``pieces`` of total ``cost`` are done; print the line."""
        self.done += pieces
        self.done_cost += cost
        self._show(self.line(note), final=not self.live)

    def set(self, done_cost: float, note: str = "") -> None:
        """The cost done so far is ``done_cost`` (work measured continuously)."""
        self.done_cost = min(max(done_cost, 0.0), self.total)
        self._show(self.line(note), final=not self.live)

    def refresh(self, note: str = "") -> None:
        """Redraw the line with the current elapsed time (terminals only)."""
        if self.live:
            self._show(self.line(note), final=False)

    def close(self, note: str = "") -> None:
        """End the display (on a terminal: the last line stays, with a newline)."""
        if self.live:
            self._show(self.line(note), final=True)

    def _show(self, text: str, final: bool) -> None:
        if self.live:
            pad = " " * max(len(self._last) - len(text), 0)
            self.stream.write("\r" + text + pad + ("\n" if final else ""))
            self._last = "" if final else text
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def run_parallel(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    jobs: int,
    on_result: Callable[[int, Any], None],
    bar: Progress,
    scheduler: str | None = None,
) -> None:
    """``fn(item)`` for each of ``items`` on ``jobs`` processes of a local Dask cluster, or on
    the Dask cluster at ``scheduler`` (``"tcp://host:port"``), or in this process, in order, if
    ``jobs <= 1`` and no ``scheduler``; ``on_result(index, result)`` as each one finishes, the
    bar redrawn every second while none does, and closed at the end. An exception of ``fn``
    is raised here. ``fn`` must be picklable (a module-level function or a
    ``functools.partial`` of one). See :func:`kite_gu.analysis.sweep.run_sweep`."""
    from kite_gu.analysis.sweep import run_sweep

    run_sweep(fn, items, jobs, on_result, bar, scheduler=scheduler)
