"""Where predictions go: the console (mode changes and a live status line), JSON lines
(one object per event, for programs), and a per-frame CSV."""

from __future__ import annotations

import csv
import json
import sys
import time
from typing import IO

from .live.messages import encode_event
from .runtime import Prediction


class ConsoleSink:
    """Prints each mode change; on a terminal, a status line (mode, confidence, this
    frame's latency against the budget, frames over budget so far, progress) redrawn at
    most 10 times a second."""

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
            self.out.write(f"{p.t - self._t0:8.3f} s  {p.event.previous:>12s} -> {p.event.mode}{conf}\n")
        if self.status and time.perf_counter() - self._drawn > 0.1:
            self._drawn = time.perf_counter()
            conf = f"{p.probabilities.max():.0%}" if p.probabilities is not None else "-"
            progress = f" {100 * (p.t - self._t0) / self.total_s:3.0f}%" if self.total_s else ""
            budget = f"/{self.budget_s * 1e3:.2f}" if self.budget_s else ""
            misses = f", {self.latency.misses} over budget" if self.latency is not None else ""
            self.out.write(f"\r  {p.mode:>12s} {conf:>4s}  latency {p.latency_s * 1e3:.3f}{budget} ms{misses}{progress} ")
            self.out.flush()

    def _clear(self) -> None:
        if self.status:
            self.out.write("\r\033[K")

    def close(self) -> None:
        self._clear()


class JsonLinesSink:
    def __init__(self, out: IO[str] | None = None):
        self.out = out or sys.stdout

    def __call__(self, p: Prediction) -> None:
        if p.event is not None:
            self.out.write(encode_event(p.event, time.time()).decode())

    def summary(self, summary: dict) -> None:
        self.out.write(json.dumps({"type": "summary", **summary}, default=float) + "\n")


class CsvSink:
    """One row per input frame: t, mode, valid, one probability per class, latency."""

    def __init__(self, out: IO[str], classes: list[str]):
        self.writer = csv.writer(out, lineterminator="\n")
        self.writer.writerow(["t", "mode", "valid", *[f"p_{c}" for c in classes], "latency_ms"])
        self.n = len(classes)

    def __call__(self, p: Prediction) -> None:
        probs = [f"{v:.6f}" for v in p.probabilities] if p.probabilities is not None else [""] * self.n
        self.writer.writerow([f"{p.t:.6f}", p.mode, int(p.valid), *probs, f"{p.latency_s * 1e3:.4f}"])
