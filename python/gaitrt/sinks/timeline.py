"""A picture of a classified take: the reported mode over time, the class probabilities
beneath it, and the truth beside it when a label file is given (`gaitrt classify FILE
--plot timeline.png`). Needs matplotlib (`pip install 'gaitrt[plot]'`).

`TimelineSink` collects the predictions as they pass; `plot_timeline` draws them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..runtime import Prediction
from ..runtime.events import UNKNOWN

PLOT_EXTRA = "pip install 'gaitrt[plot]' (matplotlib)"


class TimelineSink:
    """Keeps each frame's time, reported mode and probabilities for `plot_timeline`."""

    def __init__(self, classes: list[str]):
        self.classes = list(classes)
        self.t: list[float] = []
        self.modes: list[str] = []
        self.probabilities: list[np.ndarray] = []

    def __call__(self, p: Prediction) -> None:
        self.t.append(p.t)
        self.modes.append(p.mode)
        self.probabilities.append(p.probabilities if p.probabilities is not None else np.full(len(self.classes), np.nan))

    def plot(self, path: str | Path, truth: np.ndarray | None = None, title: str = "") -> Path:
        return plot_timeline(path, np.array(self.t), self.modes, np.array(self.probabilities).reshape(-1, len(self.classes)), self.classes, truth, title)


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")  # files only: no display needed
        import matplotlib.pyplot as plt
    except ImportError:
        raise ConfigError(f"--plot needs matplotlib: {PLOT_EXTRA}") from None
    return plt


def _bands(ax, t: np.ndarray, labels, rows: dict[str, int], colours: dict[str, object], y: float) -> None:
    """Runs of one label as horizontal bars at height `y` (undecided and unknown left blank)."""
    labels = np.asarray(labels, dtype=object)
    change = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    for start, end in zip(np.r_[0, change], np.r_[change, len(labels)]):
        name = labels[start]
        if name in rows:
            stop = t[end] if end < len(t) else t[-1]
            ax.barh(y, stop - t[start], left=t[start], height=0.8, color=colours[name], linewidth=0)


def plot_timeline(path: str | Path, t: np.ndarray, modes, probabilities: np.ndarray, classes: list[str], truth: np.ndarray | None = None, title: str = "") -> Path:
    """Draw the modes (and the truth, when given: one label per frame, "" undecided) over
    time, the class probabilities beneath, and save the figure to `path` (PNG, SVG, PDF)."""
    plt = _pyplot()
    path = Path(path)
    colours = {c: plt.get_cmap("tab10")(k % 10) for k, c in enumerate(classes)}
    rows = {c: k for k, c in enumerate(classes)}
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(11, 5), sharex=True, gridspec_kw={"height_ratios": [1, 2]})
    _bands(top, t, modes, rows, colours, 1.0)
    ticks, names = [1.0], ["gaitrt"]
    if truth is not None:
        _bands(top, t, truth, rows, colours, 0.0)
        ticks, names = [1.0, 0.0], ["gaitrt", "truth"]
    top.set_yticks(ticks, names)
    top.set_ylim(-0.6 if truth is not None else 0.4, 1.6)
    unknown = np.asarray(modes, dtype=object) == UNKNOWN
    if unknown.any():
        top.fill_between(t, 0.6, 1.4, where=unknown, color="0.85", step="post", linewidth=0, label=UNKNOWN)
    for c in classes:
        bottom.plot(t, probabilities[:, rows[c]], color=colours[c], linewidth=1.0, label=c)
    bottom.set_ylim(-0.02, 1.02)
    bottom.set_ylabel("probability")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    top.set_title(title or "gaitrt: mode over time (bars), class probabilities (lines)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
