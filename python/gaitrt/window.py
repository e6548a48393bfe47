"""The model's input window: the last `length` feature frames, edge-padded at the front when
fewer exist (a stream's start, a clip shorter than the window). Training and the runtime
both build windows here, so a partial window means the same thing to both."""

from __future__ import annotations

import numpy as np


def edge_pad(rows: np.ndarray, length: int, out: np.ndarray | None = None) -> np.ndarray:
    """`rows` (n <= length, F) as a (length, F) window whose first length-n rows repeat
    the first row. Writes into `out` when given (no allocation)."""
    n = len(rows)
    if n == 0 or n > length:
        raise ValueError(f"a window needs 1 to {length} rows, got {n}")
    if out is None:
        out = np.empty((length, rows.shape[1]), dtype=rows.dtype)
    out[length - n :] = rows
    out[: length - n] = rows[0]
    return out


def window_ending_at(features: np.ndarray, end: int, length: int, out: np.ndarray | None = None) -> np.ndarray:
    """The window of `features` (T, F) whose last row is `end - 1`."""
    return edge_pad(features[max(0, end - length) : end], length, out)


class RingBuffer:
    """The last `length` frames, kept twice over so they are always one contiguous slice:
    a push writes two rows in place, a window is a view (no copy, no allocation)."""

    def __init__(self, length: int, width: int, dtype=np.float32):
        self.length = length
        self._data = np.zeros((2 * length, width), dtype=dtype)
        self.reset()

    def reset(self) -> None:
        self._next = 0
        self.count = 0

    def push(self, row: np.ndarray) -> None:
        self._data[self._next] = row
        self._data[self._next + self.length] = row
        self._next = (self._next + 1) % self.length
        self.count = min(self.count + 1, self.length)

    def last(self) -> np.ndarray:
        """The stored frames, oldest first: a (count, width) view."""
        end = self._next + self.length
        return self._data[end - self.count : end]

    def window(self, out: np.ndarray) -> np.ndarray:
        """The edge-padded (length, width) window of the stored frames, written into `out`."""
        return edge_pad(self.last(), self.length, out)
