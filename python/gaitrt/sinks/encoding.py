"""The wire form of what gaitrt reports, as JSON lines of version `WIRE_VERSION`: mode events,
a run's summary and a server's counters. Numbers are rounded to what they mean: times in
seconds to 4 decimals (0.1 ms), milliseconds to 3 (1 us), probabilities to 4; other reals to
6 significant digits."""

from __future__ import annotations

import json
import math
import numbers

WIRE_VERSION = 1


def _rounded(value, key: str = ""):
    if isinstance(value, dict):
        return {k: _rounded(v, str(k)) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_rounded(v, key) for v in value]
    if isinstance(value, numbers.Integral) or not isinstance(value, numbers.Real):
        return value  # integers (and bools) as they are; not a number
    value = float(value)  # numpy floats too
    if not math.isfinite(value):
        return None  # JSON has no NaN or infinity
    if key.endswith("_ms"):
        return round(value, 3)
    if key.endswith("_s") or key in ("t", "sent", "confidence"):
        return round(value, 4)
    return float(f"{value:.6g}")


def rounded(record: dict) -> dict:
    """`record` with every real number rounded by what its key says it is."""
    return _rounded(record)


def _line(record: dict) -> bytes:
    return (json.dumps(rounded({"v": WIRE_VERSION, **record}), default=float) + "\n").encode()


def encode_event(event, sent: float) -> bytes:
    """One mode change: its source time `t` (the input frame that made it), the mode, the
    previous mode, the confidence, and `sent` (wall-clock seconds since the epoch)."""
    return _line({"type": "event", "t": event.t, "mode": event.mode, "previous": event.previous, "confidence": event.confidence, "sent": sent})


def encode_summary(summary: dict) -> bytes:
    """The summary of a run (`gaitrt.runtime.replay`)."""
    return _line({"type": "summary", **summary})


def encode_stats(counts: dict, senders: int) -> bytes:
    """A frame server's counters."""
    return _line({"type": "stats", "counts": counts, "senders": senders})
