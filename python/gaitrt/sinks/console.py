"""The console: each mode change as a line, and on a terminal a status line."""

from __future__ import annotations

import sys
import time
from typing import IO

from ..runtime import Prediction


class ConsoleSink:
    """Prints each mode change at its time (the same `t` as the JSON event and the API's
    `ModeEvent.t`); on a terminal, a status line redrawn at most 10 times a second: the mode,
    the model's confidence, this frame's latency against the budget, frames over budget so
    far, and how much of the take has played."""

    def __init__(self, out: IO[str] | None = None, status: bool | None = None, total_s: float | None = None, budget_s: float | None = None, latency=None):
        out = out or sys.stdout  # looked up now, not at import (tests and redirections swap it)
        self.out, self.total_s, self.budget_s, self.latency = out, total_s, budget_s, latency
        self.status = out.isatty() if status is None else status
        self._drawn = 0.0
        self._t0: float | None = None

    def __call__(self, p: Prediction) -> None:
        if self._t0 is None:
            self._t0 = p.t
        if p.event is not None:
            self._clear()
            conf = f"  ({p.event.confidence:.0%})" if p.event.mode != "unknown" else ""
            self.out.write(f"{p.event.t:9.4f} s  {p.event.previous:>12s} -> {p.event.mode}{conf}\n")
        if self.status and time.perf_counter() - self._drawn > 0.1:
            self._drawn = time.perf_counter()
            conf = f"{p.probabilities.max():.0%}" if p.probabilities is not None else "-"
            progress = f", {100 * (p.t - self._t0) / self.total_s:3.0f}% played" if self.total_s else ""
            budget = f" of {self.budget_s * 1e3:.2f}" if self.budget_s else ""
            misses = f", {self.latency.misses} over budget" if self.latency is not None else ""
            self.out.write(f"\r  {p.mode:>12s} (confidence {conf:>4s})  latency {p.latency_s * 1e3:.3f}{budget} ms{misses}{progress} ")
            self.out.flush()

    def _clear(self) -> None:
        if self.status:
            self.out.write("\r\033[K")

    def close(self) -> None:
        self._clear()
