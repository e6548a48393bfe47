"""The streams of `gaitrt serve`, one per sender, in bounded memory whoever sends.

A sender (a UDP source address, a TCP connection) gets a classifier of its own on its first
frame, while fewer than `max_senders` streams are open. When the table is full, streams idle
for `idle_s` make room; if none is idle, the newcomer is refused (counted), so a flood of
new or spoofed source ports never displaces a sender that is streaming and never grows the
table. Each sender may send `max_rate_hz` messages per second on average, in bursts of up to
one second's worth (a token bucket); the rest are dropped and counted, so one sender cannot
take another's time.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Hashable

from ..errors import ConfigError
from ..runtime import Classifier


@dataclass(frozen=True)
class Limits:
    max_senders: int = 64
    idle_s: float = 10.0
    max_rate_hz: float = 1000.0

    def __post_init__(self) -> None:
        if self.max_senders < 1 or not self.idle_s > 0 or not self.max_rate_hz > 0:
            raise ConfigError(f"serve limits must be positive: {self}")


@dataclass
class _Stream:
    classifier: Classifier
    last_seen: float
    tokens: float


@dataclass
class Senders:
    make_classifier: Callable[[], Classifier]
    limits: Limits = field(default_factory=Limits)
    clock: Callable[[], float] = time.monotonic
    counts: Counter = field(default_factory=Counter)
    _streams: dict[Hashable, _Stream] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self._streams)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._streams

    def admit(self, key: Hashable) -> Classifier | None:
        """The sender's classifier for one more message, or None when the message is not
        taken (the table is full of active senders, or the sender is over its rate)."""
        now = self.clock()
        stream = self._streams.get(key)
        if stream is None:
            if len(self._streams) >= self.limits.max_senders and not self.evict_idle(now):
                self.counts["refused"] += 1
                return None
            stream = self._streams[key] = _Stream(self.make_classifier(), now, self.limits.max_rate_hz)
            self.counts["senders"] += 1
        burst = self.limits.max_rate_hz  # one second's worth
        stream.tokens = min(burst, stream.tokens + (now - stream.last_seen) * self.limits.max_rate_hz)
        stream.last_seen = now
        if stream.tokens < 1.0:
            self.counts["rate_limited"] += 1
            return None
        stream.tokens -= 1.0
        return stream.classifier

    def evict_idle(self, now: float | None = None) -> int:
        """Forget the senders silent for `idle_s`; how many were forgotten."""
        now = self.clock() if now is None else now
        idle = [key for key, s in self._streams.items() if now - s.last_seen >= self.limits.idle_s]
        for key in idle:
            del self._streams[key]
        self.counts["evicted"] += len(idle)
        return len(idle)

    def forget(self, key: Hashable) -> None:
        self._streams.pop(key, None)
