"""Predictions for programs and files: JSON lines (one object per mode change, then the run's
summary) and a per-frame CSV."""

from __future__ import annotations

import csv
import sys
import time
from typing import IO

from ..runtime import Prediction
from .encoding import encode_event, encode_summary


class JsonLinesSink:
    def __init__(self, out: IO[str] | None = None):
        self.out = out or sys.stdout

    def __call__(self, p: Prediction) -> None:
        if p.event is not None:
            self.out.write(encode_event(p.event, time.time()).decode())

    def summary(self, summary: dict) -> None:
        self.out.write(encode_summary(summary).decode())


class CsvSink:
    """One row per input frame: t, the reported mode (after the hysteresis: it follows the
    probabilities by `hold` model frames), validity, one probability per class (the model's,
    as they are), latency (0 when classified with the offline graph: no frame waits for its
    own answer there)."""

    def __init__(self, out: IO[str], classes: list[str]):
        self.writer = csv.writer(out, lineterminator="\n")
        self.writer.writerow(["t", "mode", "valid", *[f"p_{c}" for c in classes], "latency_ms"])
        self.n = len(classes)

    def __call__(self, p: Prediction) -> None:
        probs = [f"{v:.6f}" for v in p.probabilities] if p.probabilities is not None else [""] * self.n
        self.writer.writerow([f"{p.t:.6f}", p.mode, int(p.valid), *probs, f"{p.latency_s * 1e3:.4f}"])
