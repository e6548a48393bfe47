"""How a run's reported modes tell the true switches of a labelled recording: the measures of
the delay benchmarks (`suite.py`, `bench_switching.py`, `bench_starts.py`), pure functions of
per-frame truth and reported modes.

- `true_switches`: where the truth becomes another decided class;
- `delays`: from each true switch to the first frame reporting it and keeping it 0.5 s;
- `false_switches`: reported changes to a wrong mode outside 1.5 s after a true switch (and,
  on a joined recording, `false_switches_by_clip`: in which source clip and as what);
- `reads_after_switches`: what each kind of switch ("stand -> walk") is read as over its first 1.5 s;
- `feet_onset`: where the feet show a switch (the first foot off after standing, the first flight
  after walking, ...): a SIMULATED walker changes gait over half a second to a second after its
  script's switch, so a delay from the script's time holds the body's own delay too;
- `scored_delays`: all of them summed over recordings, by kind of switch, and, given the support
  phases, also from the feet.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

import gaitrt
from gaitrt.features import SUPPORT_DOUBLE, SUPPORT_FLIGHT
from gaitrt.labelling import true_runs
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


def _before(truth: np.ndarray, k: int) -> str | None:
    """The last decided class before frame k."""
    return next((truth[j] for j in range(k - 1, -1, -1) if truth[j] != UNLABELLED), None)


def _segment_end(truth: np.ndarray, k: int) -> int:
    """The end (exclusive) of the segment a true switch at k starts: the next other decided class."""
    return next((j for j in range(k + 1, len(truth)) if truth[j] not in (truth[k], UNLABELLED)), len(truth))


def delays(modes: list[str], t: np.ndarray, truth: np.ndarray, switches: list[int], keep_s: float = 0.5) -> tuple[list[float], int]:
    """Delay (s) from each true switch to the first frame reporting the new mode and keeping
    it for `keep_s` (or to the segment's end: the truth's next other decided class); None
    when never. Also false switches: reported changes to a mode that is not the truth there,
    where the truth is decided, outside 1.5 s after a true switch."""
    out = []
    for k in switches:
        new = truth[k]
        end = _segment_end(truth, k)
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
        before = _before(truth, k)
        until = int(np.searchsorted(t, t[k] + span_s))
        out.setdefault(f"{before} -> {truth[k]}", Counter()).update(modes[k:until])
    return {kind: dict(counts) for kind, counts in out.items()}


def shares(counts: dict[str, dict[str, int]]) -> dict[str, dict[str, float]]:
    return {kind: {m: n / sum(c.values()) for m, n in sorted(c.items(), key=lambda kv: -kv[1])} for kind, c in sorted(counts.items())}


STILL_S = 0.5  # both feet down this long: the walker has stopped


def feet_onset(phase: np.ndarray, t: np.ndarray, truth: np.ndarray, k: int) -> int | None:
    """The first frame of the segment a true switch at `k` starts where the feet show it, from
    the support phase (the extractor's: single, double, flight): into standing, the start of
    the first `STILL_S` with both feet down; out of standing, the first frame a foot is off;
    walk to jog, the first flight; jog to walk, the first double support. None for switches
    the feet do not show (standing and quasi-static work) or do not show within the segment."""
    before, after, end = _before(truth, k), truth[k], _segment_end(truth, k)
    if after == "stand" and before in ("walk", "jog"):
        still = [a for a, b in true_runs(phase[k:end] == SUPPORT_DOUBLE) if t[k + b - 1] - t[k + a] >= STILL_S]
        return k + int(still[0]) if still else None
    wanted = {("stand", "walk"): phase != SUPPORT_DOUBLE, ("stand", "jog"): phase != SUPPORT_DOUBLE, ("walk", "jog"): phase == SUPPORT_FLIGHT, ("jog", "walk"): phase == SUPPORT_DOUBLE}.get((before, after))
    if wanted is None:
        return None
    hit = np.flatnonzero(wanted[k:end])
    return k + int(hit[0]) if len(hit) else None


def _spread(seconds: list[float]) -> dict:
    ms = np.array(seconds) * 1e3
    return {"n": len(ms), "median_ms": float(np.median(ms)) if len(ms) else None, "p90_ms": float(np.percentile(ms, 90)) if len(ms) else None}


def scored_delays(recs: list[tuple[gaitrt.Recording, np.ndarray]], modes: list[list[str]], classes: list[str], phases: list[np.ndarray] | None = None) -> dict:
    """The delays and false switches of each recording's reported modes, summed up, and by
    kind of switch. With each recording's support phase (`phases`), also the delays from
    where the feet show each switch (`feet_onset`; a figure beside the truth's, which stays
    the delay)."""
    all_delays, false, minutes, missed, by_clip, after = [], 0, 0.0, 0, Counter(), {}
    by_kind: dict[str, list[float]] = {}
    from_feet: dict[str, list[float]] = {}
    for i, ((rec, truth), reported) in enumerate(zip(recs, modes)):
        switches = true_switches(truth, classes)
        for kind, counts in reads_after_switches(reported, rec.t, truth, switches).items():
            after.setdefault(kind, Counter()).update(counts)
        d, f = delays(reported, rec.t, truth, switches)
        for k, x in zip(switches, d):
            kind = f"{_before(truth, k)} -> {truth[k]}"
            if x is not None:
                by_kind.setdefault(kind, []).append(x)
            onset = None if phases is None else feet_onset(phases[i], rec.t, truth, k)
            if x is not None and onset is not None:
                from_feet.setdefault(kind, []).append(x - float(rec.t[onset] - rec.t[k]))
        all_delays += [x for x in d if x is not None]
        missed += sum(x is None for x in d)
        false += f
        minutes += rec.duration_s / 60
        by_clip.update(false_switches_by_clip(rec, reported, truth, switches))
    spread = _spread(all_delays)
    out = {"switches": len(all_delays) + missed, "detected": len(all_delays), "median_ms": spread["median_ms"], "p90_ms": spread["p90_ms"], "false_switches_per_min": false / max(minutes, 1e-9), "delays_ms": (np.array(all_delays) * 1e3).tolist()}
    out["by_kind"] = {kind: _spread(x) for kind, x in sorted(by_kind.items())}
    if phases is not None:
        out["from_feet"] = _spread([x for xs in from_feet.values() for x in xs]) | {"by_kind": {kind: _spread(x) for kind, x in sorted(from_feet.items())}}
    out["first_1_5_s_read_as"] = shares(after)
    if by_clip:
        out["false_switches_by_clip"] = dict(sorted(by_clip.items(), key=lambda kv: (-kv[1], kv[0])))
    return out


def reads_text(result: dict) -> str:
    """`first_1_5_s_read_as` of a `scored_delays` result in one line: each kind's three most read modes."""
    return "; ".join(f"{kind}: " + " ".join(f"{m} {v:.0%}" for m, v in list(read.items())[:3]) for kind, read in result["first_1_5_s_read_as"].items())


def kinds_text(by_kind: dict) -> str:
    """A `by_kind` table of `scored_delays` in one line: each kind's median (ms) and count."""
    return "; ".join(f"{kind} {x['median_ms']:.0f} ({x['n']})" for kind, x in by_kind.items() if x["median_ms"] is not None)
