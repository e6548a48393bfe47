"""The rule-based labeller for the shared recordings (../shared/data/MANIFEST.csv).

The manifest proposes one label per clip, from its file name. Clips mostly start or end
with the performer standing, so per frame:

1. The proposal maps to a class (`CLASS_OF_PROPOSAL`); `other_kick` and parser-only files
   get no class. Bandai's `dash` (run_fast) joins `jog`: 15 clips, too few alone.
2. A frame is *still* when the pelvis moves under `STILL_BASE` m/s horizontally and both
   feet under `STILL_FOOT` m/s (the extractor's filtered velocities).
3. Locomotion and jump clips (walk, jog, jump): the still runs touching the clip's start or
   end are `stand` (CMU's jump trials stand before and after their jumps) where the pelvis
   stands within `UPRIGHT` of its greatest height above the feet in the clip (lower, a
   crouch before or after a jump, is undecided); still runs inside the clip (a pause) are
   left undecided; `MARGIN_S` of frames on each side of every still run are undecided too
   (the mode is changing there).
   In jump clips only the jump itself is `jump`: each flight (both feet off the ground,
   the extractor's support phase, for at least `FLIGHT_S`) from `TAKEOFF_S` before it to
   `LANDING_S` after it, the apex included (the feet are still there, but in the air). The
   rest of a jump clip (the crouch, the walk-up, the recovery) is undecided: a lowered
   pelvis over planted feet is what a squat looks like too, and three rigid bodies cannot
   tell a crouch that will jump from one that will not before the push-off.
   A jog clip whose feet walk is a walk: when, over its jog frames (at least `RUN_MIN_S` of
   them), both feet are more than `FLOOR_HEIGHT` above the floor on under `RUN_FLIGHT` of
   them and both within it on at least `RUN_DOUBLE`, they are `walk` (a walk has double
   support and no flight, a run no double support). The heights are the recording's own,
   above each foot's floor (its 2nd percentile: the real clips are on level floors), not
   the extractor's support phase, whose speed term takes a shuffling foot for a lifted
   one. Bandai's seven `run_elderly` clips: both feet off on none of their frames, both
   down on 23 to 31%; every other jog clip has both feet off on at least 1.4% or both down
   on at most 11.5%, and a grounded run (never both down) stays `jog`. Walks with flight
   are left as they are: an ankle joint's heel-off lifts it as a flight would.
4. Quasi-static clips (squats, bends to the floor, bows, reaching, throwing): still runs
   where the pelvis is also upright, neither rises nor sinks faster than `STILL_RISE` m/s
   and turns slower than `STILL_TURN` rad/s (a bow pitches it) are `stand` when they touch the clip's start or end or last `STANDING_S`: the
   performer stands before, after or while reaching up or aiming, which a waist and two
   feet cannot tell from Bandai's standing gestures (labelled stand). Shorter ones inside
   the clip are undecided (the turn of a movement), and so are the margins.
5. Standing and quasi-static clips: frames where the pelvis moves faster than `MOVING_BASE`
   m/s (a step away) are undecided. Over that, their real jumps are `jump`: flights whose
   take-off lifts the pelvis faster than `JUMP_RISE` m/s (real jumps 1.4 to 2.5 m/s; the
   feet's flicker of a walking step and a rise onto the toes 0 to 0.3, which stay as the
   rules above say; a small hop, from `HOP_RISE`, undecided). The crouch before a jump or
   hop and the recovery after it (`JUMP_CONTEXT_S`) are undecided, as in a jump clip. A
   performer asked to throw a basketball, squat or wave may jump doing it (HDM05's jump
   shots: flights of 0.3 to 0.6 s after take-offs at 1.2 to 2.2 m/s): in the air is a jump,
   whatever the clip was asked for.
6. CMU's mixed trials get the rule of what they hold (`MIXED_RULES`, by the activities in
   the manifest's notes): navigation (forward, backward, sideways) is a walk; the trials
   done in one place (jumps up to grab, reaching, tiptoeing, balancing; forward jumps and
   turning around) are `IN_PLACE`: the quasi-static rule, its jumps included (standing
   where still and upright, the work elsewhere, a step away undecided, the real jumps
   `jump`). Walks on uneven terrain get no class (they climb).
7. Frames whose features are not valid (start-up, gaps) are undecided.

Undecided is the empty label: it never enters training or scoring.

`read_manifest` reads `MANIFEST.csv` and, when present, `cmu_subsets/MANIFEST.csv` (CMU's
20 subjects; its `mixed` trials by `MIXED_RULES`). Rows whose notes say the header's rate is
suspect (CMU 16_01 and 16_02: "30 Hz" headers on 120 Hz captures, checked by their
vertical motion: 0.28 Hz hops at 30 Hz would be implausibly slow, 1.1 Hz at 120 Hz is a
jump rhythm) are read at `SUSPECT_RATE_HZ`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .features import FEATURE_NAMES, SUPPORT_FLIGHT
from .labels import UNLABELLED
from .recording import Recording

CLASS_OF_PROPOSAL = {
    "stand": "stand",
    "walk": "walk",
    "jog": "jog",
    "run_fast": "jog",
    "quasi-static": "quasi-static",
    "other_hop": "jump",
}
RULES_VERSION = 3  # bump when a rule changes any frame's label: training caches are keyed by it (2: jumps in standing and quasi-static clips; 3: runs whose feet walk)
IN_PLACE = "in-place"  # a mixed trial's rule, not a class: standing, quasi-static work and jumps
# The activities of CMU's mixed trials (the manifest's "mixed:..." notes) -> their rule.
MIXED_RULES = {
    "jump,balance": IN_PLACE,
    "jump-up-to-grab,reach,tiptoe": IN_PLACE,
    "forward-jumps(playground),turn-around": IN_PLACE,
    "walk-forward,backward,sideways": "walk",
}
LOCOMOTION = {"walk", "jog"}
EDGE_STILL = LOCOMOTION | {"jump"}  # clips whose still edges are standing
SUSPECT_RATE_HZ = 120.0
EXTRA_MANIFESTS = ("cmu_subsets/MANIFEST.csv",)
STILL_BASE = 0.15
STILL_FOOT = 0.25
STILL_RISE = 0.1
STILL_TURN = 0.5
MOVING_BASE = 0.3
MARGIN_S = 0.2
UPRIGHT = 0.9
STANDING_S = 0.5
FLIGHT_S = 0.08
TAKEOFF_S = 0.2
LANDING_S = 0.3
JUMP_RISE = 1.0
HOP_RISE = 0.5
# Rule 3's jog clips whose feet walk (module doc): shares of the jog frames, heights above the floor in m.
FLOOR_HEIGHT = 0.04
RUN_FLIGHT = 0.01
RUN_DOUBLE = 0.10
RUN_MIN_S = 1.0
JUMP_CONTEXT_S = (1.0, 0.5)  # undecided before a jump's take-off and after its landing (in place)

_BASE_VEL = [FEATURE_NAMES.index(f"base_vel_{a}") for a in "xy"]
_BASE_RISE = FEATURE_NAMES.index("base_vel_z")
_BASE_TURN = [FEATURE_NAMES.index(f"base_angvel_{a}") for a in "xyz"]
_LEFT_VEL = [FEATURE_NAMES.index(f"left_vel_{a}") for a in "xyz"]
_RIGHT_VEL = [FEATURE_NAMES.index(f"right_vel_{a}") for a in "xyz"]
_FEET_Z = [FEATURE_NAMES.index("left_rel_z"), FEATURE_NAMES.index("right_rel_z")]
_SUPPORT = FEATURE_NAMES.index("support_phase")


@dataclass(frozen=True)
class ManifestEntry:
    path: Path
    source: str
    rate_hz: float
    subject: str
    proposal: str
    direction: str
    notes: str = ""
    activity: str = ""  # what the source asked the performer for (its original label, style dropped: "bow", "depositFloorR")

    @property
    def label(self) -> str | None:
        """The `label_frames` rule of the clip: its class, or a mixed trial's rule."""
        if self.proposal == "mixed":
            return MIXED_RULES.get(self.notes.removeprefix("mixed:"))
        return CLASS_OF_PROPOSAL.get(self.proposal)

    @property
    def read_options(self) -> dict:
        """Options for `read_recording` that this row needs (a corrected rate)."""
        return {"rate_hz": SUSPECT_RATE_HZ} if "rate suspect" in self.notes else {}


def read_manifest(data_dir: str | Path) -> list[ManifestEntry]:
    """The rows of `data_dir/MANIFEST.csv` and of the extra manifests present beside it,
    with paths made absolute."""
    data_dir = Path(data_dir)
    entries = []
    for name in ("MANIFEST.csv", *EXTRA_MANIFESTS):
        if name != "MANIFEST.csv" and not (data_dir / name).exists():
            continue
        with open(data_dir / name, encoding="utf-8") as f:
            entries += [
                ManifestEntry(data_dir / row["file"], row["source"], float(row["rate_hz"] or 0), row["subject"], row["label"], row["direction"], row.get("notes") or "", (row.get("original_label") or "").split("/")[0])
                for row in csv.DictReader(f)
            ]
    return entries


def read_entry(entry: ManifestEntry, **options: object) -> Recording:
    """The recording of a manifest row, read with what the row needs (a corrected rate)."""
    from .sources import read_recording

    return read_recording(entry.path, **{**entry.read_options, **options})


def entries_by_name(data_dir: str | Path) -> dict[str, ManifestEntry]:
    """Manifest rows by their path relative to `data_dir` (the clips' names)."""
    data_dir = Path(data_dir)
    return {str(e.path.relative_to(data_dir)): e for e in read_manifest(data_dir)}


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index ranges where mask is true."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def _flights(t: np.ndarray, features: np.ndarray, valid: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of each flight of at least `FLIGHT_S`."""
    flight = (features[:, _SUPPORT] == SUPPORT_FLIGHT) & valid
    step = t[1] - t[0] if len(t) > 1 else 0.0
    return [(a, b) for a, b in true_runs(flight) if t[b - 1] - t[a] + step >= FLIGHT_S]


def _around(t: np.ndarray, runs: list[tuple[int, int]], before: float, after: float) -> np.ndarray:
    """Frames from `before` s ahead of each run's start to `after` s past its end."""
    around = np.zeros(len(t), bool)
    for start, end in runs:
        around |= (t >= t[start] - before) & (t <= t[end - 1] + after)
    return around


def _around_flights(t: np.ndarray, features: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Frames from `TAKEOFF_S` before each flight of at least `FLIGHT_S` to `LANDING_S` after it."""
    return _around(t, _flights(t, features, valid), TAKEOFF_S, LANDING_S) & valid


def feet_above_floor(recording: Recording) -> np.ndarray:
    """(T, 2) heights (m) of the left and right foot above their floor: each foot's 2nd
    percentile over the frames where it is tracked (NaN elsewhere)."""
    from .joins import up_vector

    up = up_vector(recording)
    heights = np.stack([recording.left @ up, recording.right @ up], axis=1)
    heights[~recording.valid[:, 1:]] = np.nan
    floor = [np.nanpercentile(h, 2) if np.isfinite(h).any() else np.nan for h in heights.T]
    return heights - np.asarray(floor)


def _runs_that_walk(dt: float, feet_height: np.ndarray, valid: np.ndarray, out: np.ndarray) -> np.ndarray:
    """`out` (a jog clip's labels, frames `dt` s apart) with its jog frames `walk` if the feet walk there (rule 3)."""
    jog = (out == "jog") & valid & np.isfinite(feet_height).all(axis=1)
    if jog.sum() * dt < RUN_MIN_S:
        return out
    both_off = np.mean((feet_height[jog] > FLOOR_HEIGHT).all(axis=1))
    both_down = np.mean((feet_height[jog] <= FLOOR_HEIGHT).all(axis=1))
    if both_off < RUN_FLIGHT and both_down >= RUN_DOUBLE:
        out = out.copy()
        out[jog] = "walk"
    return out


def _jumps_in_place(t: np.ndarray, features: np.ndarray, valid: np.ndarray, out: np.ndarray) -> np.ndarray:
    """`out` (a standing or quasi-static clip's labels) with the real jumps over it: flights whose
    take-off (`TAKEOFF_S` before them, the flight itself) lifts the pelvis faster than
    `JUMP_RISE`; around them and around smaller hops (from `HOP_RISE`), the crouch and the
    recovery undecided."""
    out = out.copy()
    rise = features[:, _BASE_RISE]
    lift = {(a, b): rise[(t >= t[a] - TAKEOFF_S) & (t <= t[b - 1])].max() for a, b in _flights(t, features, valid)}
    real = [run for run, v in lift.items() if v >= JUMP_RISE]
    out[_around(t, [run for run, v in lift.items() if v >= HOP_RISE], *JUMP_CONTEXT_S)] = UNLABELLED
    out[_around(t, real, TAKEOFF_S, LANDING_S) & valid] = "jump"
    return out


def label_frames(label: str, t: np.ndarray, features: np.ndarray, valid: np.ndarray, feet_height: np.ndarray | None = None) -> np.ndarray:
    """Per-frame labels of a clip whose whole-clip class is `label`, or of a mixed trial
    whose rule is `IN_PLACE` (rules in the module doc). `feet_height` (`feet_above_floor`
    of the recording) is what tells a jog clip whose feet walk; without it a jog clip's
    frames stay `jog`."""
    if label == IN_PLACE:
        label = "quasi-static"
    n = len(t)
    out = np.full(n, label, dtype=object)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    base_speed = np.hypot(*features[:, _BASE_VEL].T)
    foot_speed = np.maximum(np.linalg.norm(features[:, _LEFT_VEL], axis=1), np.linalg.norm(features[:, _RIGHT_VEL], axis=1))
    if label in EDGE_STILL or label == "quasi-static":
        still = (base_speed < STILL_BASE) & (foot_speed < STILL_FOOT) & valid
        margin = int(round(MARGIN_S / dt))
        height = -features[:, _FEET_Z].mean(axis=1)  # the pelvis above the feet (SI)
        upright = height >= UPRIGHT * (height[valid].max() if valid.any() else 0.0)
        if label == "quasi-static":  # squats and bows keep the pelvis over still feet
            turn = np.linalg.norm(features[:, _BASE_TURN], axis=1)
            still &= upright & (np.abs(features[:, _BASE_RISE]) < STILL_RISE) & (turn < STILL_TURN)
        for start, end in true_runs(still):
            touches_edge = start == 0 or end == n or not valid[:start].any() or not valid[end:].any()
            standing = touches_edge or (label == "quasi-static" and (end - start) * dt >= STANDING_S)
            out[start:end] = np.where(upright[start:end], "stand", UNLABELLED) if standing else UNLABELLED
            out[max(0, start - margin) : start] = UNLABELLED
            out[end : end + margin] = UNLABELLED
    if label == "jog" and feet_height is not None:
        out = _runs_that_walk(dt, feet_height, valid, out)
    if label == "jump":
        out = np.where(out == "stand", "stand", UNLABELLED).astype(object)
        out[_around_flights(t, features, valid)] = "jump"
    if label in ("stand", "quasi-static"):
        out[base_speed > MOVING_BASE] = UNLABELLED
        out = _jumps_in_place(t, features, valid, out)  # its jumps are only valid frames
    out[~valid] = UNLABELLED
    return out


def label_manifest_entry(entry: ManifestEntry) -> tuple[Recording, np.ndarray, np.ndarray, np.ndarray]:
    """Read one manifest recording: `(recording, features, valid, labels)`."""
    from .features import recording_features

    recording = read_entry(entry)
    features, valid = recording_features(recording)
    labels = label_frames(entry.label or "", recording.t, features, valid, feet_above_floor(recording)) if entry.label else np.full(len(recording), UNLABELLED, dtype=object)
    return recording, features, valid, labels


def label_entry_on_clock(entry: ManifestEntry, rate_hz: float) -> tuple[Recording, np.ndarray]:
    """One manifest recording resampled to `rate_hz` and its per-frame labels on that clock:
    what training learns from and the benchmarks score against."""
    from .features import recording_features
    from .frames import resample_recording

    on_clock, _ = resample_recording(read_entry(entry), rate_hz)
    return on_clock, label_frames(entry.label or "", on_clock.t, *recording_features(on_clock), feet_above_floor(on_clock))


def minutes_per_class(labels: list[np.ndarray], rates: list[float]) -> dict[str, float]:
    totals: dict[str, float] = {}
    for lab, rate in zip(labels, rates):
        names, counts = np.unique(lab[lab != UNLABELLED].astype(str), return_counts=True)
        for name, count in zip(names, counts):
            totals[str(name)] = totals.get(str(name), 0.0) + float(count) / rate / 60.0
    return dict(sorted(totals.items()))
