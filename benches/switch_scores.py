"""How a run's reported modes tell the true switches of a labelled recording: the measures of
the delay benchmarks (`suite.py`, `bench_switching.py`, `bench_starts.py`), pure functions of
per-frame truth and reported modes.

- `true_switches`: where the truth becomes another decided class;
- `delays`: from each true switch to the first frame reporting it and keeping it 0.5 s;
- `false_switches`: reported changes to a wrong mode outside 1.5 s after a true switch (and,
  on a joined recording, `false_switches_by_clip`: in which source clip and as what);
- `reads_after_switches`: what each kind of switch ("stand -> walk") is read as over its first 1.5 s;
- `scored_delays`: all of them summed over recordings.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

import gaitrt
from gaitrt.labels import UNLABELLED


def true_switches(truth: np.ndarray, classes: list[str]) -> list[int]:
    """Frames where the truth becomes a class other than the last decided one (undecided
    frames, the empty label, between them are passed over)."""
    out, last = [], None
    for k, label in enumerate(truth):
        if label == UNLABELLED:
            continue
        if last is not None and label != last and label in classes:
            out.append(k)
        last = label
    return out


def delays(modes: list[str], t: np.ndarray, truth: np.ndarray, switches: list[int], keep_s: float = 0.5) -> tuple[list[float], int]:
    """Delay (s) from each true switch to the first frame reporting the new mode and keeping
    it for `keep_s` (or to the segment's end: the truth's next other decided class); None
    when never. Also false switches: reported changes to a mode that is not the truth there,
    where the truth is decided, outside 1.5 s after a true switch."""
    out = []
    for k in switches:
        new = truth[k]
        end = next((j for j in range(k + 1, len(truth)) if truth[j] not in (new, UNLABELLED)), len(truth))
        found = None
        for j in range(k, end):
            if modes[j] == new:
                stay = j
                while stay < end and modes[stay] == new and t[stay] - t[j] < keep_s:
                    stay += 1
                if stay == end or t[stay] - t[j] >= keep_s:
                    found = t[j] - t[k]
                    break
        out.append(found)
    return out, len(false_switches(modes, t, truth, switches))


def false_switches(modes: list[str], t: np.ndarray, truth: np.ndarray, switches: list[int]) -> list[int]:
    """The frames of `delays`' false switches: a reported change to a mode that is not the
    truth there, where the truth is decided, outside 1.5 s after a true switch."""
    return [j for j in range(1, len(modes))
            if modes[j] != modes[j - 1] and modes[j] not in ("unknown", truth[j]) and truth[j] != UNLABELLED
            and not any(0 <= t[j] - t[k] < 1.5 for k in switches)]


def false_switches_by_clip(rec: gaitrt.Recording, modes: list[str], truth: np.ndarray, switches: list[int]) -> dict[str, int]:
    """A joined recording's false switches by the source clip they fell in (`labelled_join`'s
    names and seam) and by what was read: "clip: truth -> mode"; a recording that is no join
    (the SIMULATED walker) by what was read alone. Which real clips and which misreads make the
    figure (session 27's look at it found slow walks read as standing)."""
    clips, seam = rec.metadata.get("clips"), rec.metadata.get("seam_frame")
    where = (lambda j: f"{clips[0] if j < seam else clips[1]}: ") if clips else (lambda j: "")
    return dict(Counter(f"{where(j)}{truth[j]} -> {modes[j]}" for j in false_switches(modes, rec.t, truth, switches)))


def reads_after_switches(modes: list[str], t: np.ndarray, truth: np.ndarray, switches: list[int], span_s: float = 1.5) -> dict[str, dict[str, int]]:
    """What each kind of true switch ("stand -> walk") is read as over its first `span_s`
    (frames by reported mode). The median delay hides a kind of switch that is told late or
    wrongly (a walk from standing read as jogging: a robot told to jog); this shows it."""
    out: dict[str, Counter] = {}
    for k in switches:
        before = next((truth[j] for j in range(k - 1, -1, -1) if truth[j] != UNLABELLED), None)
        until = int(np.searchsorted(t, t[k] + span_s))
        out.setdefault(f"{before} -> {truth[k]}", Counter()).update(modes[k:until])
    return {kind: dict(counts) for kind, counts in out.items()}


def shares(counts: dict[str, dict[str, int]]) -> dict[str, dict[str, float]]:
    return {kind: {m: n / sum(c.values()) for m, n in sorted(c.items(), key=lambda kv: -kv[1])} for kind, c in sorted(counts.items())}


def scored_delays(recs: list[tuple[gaitrt.Recording, np.ndarray]], modes: list[list[str]], classes: list[str]) -> dict:
    """The delays and false switches of each recording's reported modes, summed up."""
    all_delays, false, minutes, missed, by_clip, after = [], 0, 0.0, 0, Counter(), {}
    for (rec, truth), reported in zip(recs, modes):
        switches = true_switches(truth, classes)
        for kind, counts in reads_after_switches(reported, rec.t, truth, switches).items():
            after.setdefault(kind, Counter()).update(counts)
        d, f = delays(reported, rec.t, truth, switches)
        all_delays += [x for x in d if x is not None]
        missed += sum(x is None for x in d)
        false += f
        minutes += rec.duration_s / 60
        by_clip.update(false_switches_by_clip(rec, reported, truth, switches))
    ms = np.array(all_delays) * 1e3
    out = {"switches": len(all_delays) + missed, "detected": len(all_delays), "median_ms": float(np.median(ms)) if len(ms) else None, "p90_ms": float(np.percentile(ms, 90)) if len(ms) else None, "false_switches_per_min": false / max(minutes, 1e-9), "delays_ms": ms.tolist()}
    out["first_1_5_s_read_as"] = shares(after)
    if by_clip:
        out["false_switches_by_clip"] = dict(sorted(by_clip.items(), key=lambda kv: (-kv[1], kv[0])))
    return out


def reads_text(result: dict) -> str:
    """`first_1_5_s_read_as` of a `scored_delays` result in one line: each kind's three most read modes."""
    return "; ".join(f"{kind}: " + " ".join(f"{m} {v:.0%}" for m, v in list(read.items())[:3]) for kind, read in result["first_1_5_s_read_as"].items())
