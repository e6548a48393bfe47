"""Walks that start from standing and stop in it, made from real walks (training material).

Almost no shared recording holds a real start or stop of walking: Bandai's and CMU's walks
are cut from longer captures and walk from their first frame to their last (2 of 331 start
slow), HDM05's walks too; the only real starts from rest are HDM05's jogs. Joined takes
(`gaitrt_train.joins`) blend a standing pose into a walk already at full speed within 0.4 s.
A model that never saw a person set off from rest reads the first steps of a walk as jogging
and a stop as something else than standing. So a real walk of one person is made to start
from standing and stop in it, footfall by footfall:

1. **Where.** A double-support frame within `EDGE_S` of the walk's start (both feet in
   stance, `stairs.stances`; the one where the faster foot is slowest) and one within
   `EDGE_S` of its end; the walk between them is kept.
2. **Speed ramps.** Every body's horizontal motion is scaled frame by frame by a weight that
   rises from 0 to 1 over `ramp_up_s` after the start and falls back to 0 over `ramp_down_s`
   before the stop (smoothsteps): the cadence stays the walk's, the first and last steps are
   short and the pelvis accelerates and decelerates as in real gait initiation and
   termination (steady speed within two or three steps, about 1 to 1.5 s); a walk too short
   for both carries none (shortened ramps, tried first, cost the CMU folds: most CMU walks
   are 2.5 to 5 s long). Heights and the
   base orientation are the walk's. A planted foot stays planted (its motion is near zero).
3. **Feet together.** People stand with the feet side by side, `stance_width_m` apart,
   not a step apart and not in the walk's line: each foot's offset from there at the start
   (about the feet's midpoint, across the heading) is taken out until its first swing and
   faded back in over that swing; at the stop, the offset that remains is taken out over
   each foot's last swing (the trailing foot brought beside the other).
4. **Standing.** The start pose is held for `stand_before_s`, the stop pose for
   `stand_after_s`, with a slow postural sway of the base (a few mm, as people never stand
   still), faded in away from the walk.
5. **Labels.** `stand` while held; the walk's own labels from the first lift-off to the last
   landing; `MARGIN_S` on each side of both switches undecided, as the labeller leaves a mode
   change, and undecided between the last landing and rest.

Parameters (`StartStopSpec`, drawn per take by `draw_spec`): standing 1 to 3 s before and
after, ramps 0.8 to 1.6 s, the feet 0.12 to 0.25 m apart standing. Checked in `tests/test_starts.py` (feet planted, the first step
short, speed reached within the ramp, feet side by side when standing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitrt.joins import forward_vector, up_vector
from gaitrt.labels import UNLABELLED
from gaitrt.recording import Recording

from .stairs import floor_part, smoothstep, stances

STARTS_VERSION = 2  # in the cache name of material made with starts and stops (2: short walks carry none)
EDGE_S = 1.5
MARGIN_S = 0.2
SWAY_M = (0.002, 0.006)  # postural sway amplitude of the base while standing
SWAY_HZ = (0.15, 0.5)
SWAY_FADE_S = 0.5


@dataclass(frozen=True)
class StartStopSpec:
    stand_before_s: float = 2.0
    stand_after_s: float = 2.0
    ramp_up_s: float = 1.2
    ramp_down_s: float = 1.2
    stance_width_m: float = 0.18  # between the ankles standing
    sway_seed: int = 0


def draw_spec(rng: np.random.Generator) -> StartStopSpec:
    """A start and a stop in the ranges of the module doc."""
    return StartStopSpec(
        float(rng.uniform(1.0, 3.0)), float(rng.uniform(1.0, 3.0)), float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.12, 0.25)), int(rng.integers(1 << 31))
    )


@dataclass
class StartStopTake:
    recording: Recording
    labels: np.ndarray
    toes: tuple[np.ndarray, np.ndarray] | None
    spec: StartStopSpec
    first_lift: int  # frame of the first lift-off (the output's frames)
    last_landing: int  # frame of the last landing
    rest: int  # first frame of the standing after


def _double_support(runs: list[list[tuple[int, int]]], n: int) -> np.ndarray:
    """Frames where both feet are in stance."""
    masks = []
    for foot_runs in runs:
        mask = np.zeros(n, bool)
        for a, b in foot_runs:
            mask[a:b] = True
        masks.append(mask)
    return masks[0] & masks[1]


def _swing_share(runs: list[tuple[int, int]], n: int, first: bool) -> np.ndarray:
    """0 before a foot's first swing (`first`) or its last one, a smoothstep over that
    swing, 1 after it; all zeros when the foot never swings."""
    swings = [(b0, a1) for (_, b0), (a1, _) in zip(runs, runs[1:]) if a1 > b0]
    out = np.zeros(n)
    if not swings:
        return out
    b0, a1 = swings[0] if first else swings[-1]
    out[b0:a1] = smoothstep((np.arange(b0, a1) - b0 + 0.5) / (a1 - b0))
    out[a1:] = 1.0
    return out


def _standing_feet(left: np.ndarray, right: np.ndarray, forward: np.ndarray, up: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Where the feet stand side by side (`width` apart, across `forward`) about the
    midpoint of `left` and `right`, at their own heights."""
    mid = (left + right) / 2
    across = np.cross(up, forward)
    if (left - right) @ across < 0:  # the left foot stays on the side it is on (any handedness of the axes)
        across = -across
    return (floor_part(mid, up) + across * width / 2 + (left @ up) * up, floor_part(mid, up) - across * width / 2 + (right @ up) * up)


def make_start_stop(recording: Recording, labels: np.ndarray, spec: StartStopSpec, toes: tuple[np.ndarray, np.ndarray] | None = None) -> StartStopTake | None:
    """The walk started from standing and stopped in it as `spec` says (module doc), or None
    when it cannot carry both (gaps, too short, no double support near its ends)."""
    if not recording.valid.all() or len(recording) < 10:
        return None
    up = up_vector(recording)
    dt = float(np.median(np.diff(recording.t)))
    n = len(recording)
    feet = (recording.left, recording.right)
    runs = [stances(f, up, dt) for f in feet]
    if not all(runs):
        return None
    both = _double_support(runs, n)
    speed = np.maximum(*(np.linalg.norm(np.gradient(f, dt, axis=0), axis=1) for f in feet))
    edge = int(round(EDGE_S / dt))
    early = np.flatnonzero(both[:edge])
    late = n - edge + np.flatnonzero(both[-edge:]) if n > edge else np.array([], int)
    if not len(early) or not len(late):
        return None
    k0, k1 = int(early[np.argmin(speed[early])]), int(late[np.argmin(speed[late])])
    t = recording.t - recording.t[k0]
    if t[k1] < spec.ramp_up_s + spec.ramp_down_s:  # too short for both ramps (shortening them cost real CMU walkers: README)
        return None
    # Step 2: the horizontal motion scaled by the ramps' weight.
    keep = slice(k0, k1 + 1)
    w = smoothstep(t[keep] / spec.ramp_up_s) * smoothstep((t[k1] - t[keep]) / spec.ramp_down_s)

    def ramped(p: np.ndarray) -> np.ndarray:
        p = p[keep]
        h = floor_part(p, up)
        steps = np.diff(h, axis=0) * w[1:, None]
        return h[0] + np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)]) + np.multiply.outer(p @ up, up)

    base = ramped(recording.base)
    moved_feet = [ramped(f) for f in feet]
    moved_toes = [ramped(toe) for toe in toes] if toes is not None else None
    local = [[(max(a - k0, 0), min(b - k0, k1 + 1 - k0)) for a, b in r if b > k0 and a <= k1] for r in runs]
    m = k1 + 1 - k0
    # Step 3: feet side by side at the start (until each foot's first swing) and at the stop.
    for i, frame in ((0, k0), (-1, k1)):
        standing = _standing_feet(moved_feet[0][i], moved_feet[1][i], forward_vector(recording, frame), up, spec.stance_width_m)
        for k in (0, 1):
            share = _swing_share(local[k], m, first=True) if i == 0 else 1 - _swing_share(local[k], m, first=False)
            shift = -np.outer(1 - share, moved_feet[k][i] - standing[k])  # the whole offset while standing, none once walking
            moved_feet[k] = moved_feet[k] + shift
            if moved_toes is not None:
                moved_toes[k] = moved_toes[k] + shift
    # Step 4: standing before and after, with a slow sway of the base.
    before, after = int(round(spec.stand_before_s / dt)), int(round(spec.stand_after_s / dt))
    index = np.concatenate([np.zeros(before, int), np.arange(m), np.full(after, m - 1)])
    hold = lambda p: p[index]  # noqa: E731
    out_base = hold(base)
    out_base += _sway(len(index), before, before + m, dt, up, np.random.default_rng(spec.sway_seed))
    quat = recording.base_quat[keep][index] if recording.base_quat is not None else None
    first_lift = before + min(r[0][1] for r in local)  # both feet stand at the start: the first stance to end
    last_landing = before + max(r[-1][0] for r in local)  # and at the stop: the last stance to begin
    rest = before + m
    # Step 5: labels.
    margin = int(round(MARGIN_S / dt))
    walk_labels = np.asarray(labels, dtype=object)[keep]
    out_labels = np.concatenate([np.full(before, "stand", dtype=object), walk_labels, np.full(after, "stand", dtype=object)])
    out_labels[before:first_lift] = "stand"
    out_labels[max(0, first_lift - margin) : first_lift + margin] = UNLABELLED
    out_labels[max(0, last_landing - margin) : rest + margin] = UNLABELLED
    t_out = recording.t[0] + np.arange(len(index)) * dt
    out = Recording(
        t=t_out, base=out_base, left=hold(moved_feet[0]), right=hold(moved_feet[1]), base_quat=quat,
        valid=recording.valid[keep][index], rate_hz=recording.rate_hz, up=recording.up, forward_axis=recording.forward_axis,
        source=recording.source, format=recording.format,
        metadata={**recording.metadata, "starts_stops": True, "walk_start_s": float(t_out[first_lift]), "walk_stop_s": float(t_out[last_landing])},
    )
    out_toes = (hold(moved_toes[0]), hold(moved_toes[1])) if moved_toes is not None else None
    return StartStopTake(out, out_labels, out_toes, spec, first_lift, last_landing, rest)


def _sway(n: int, walk_from: int, walk_to: int, dt: float, up: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A slow horizontal sway of the base (two sines per floor axis) where the take stands,
    faded to nothing over SWAY_FADE_S towards the walk between `walk_from` and `walk_to`."""
    t = np.arange(n) * dt
    axes = [a for a in np.eye(3) if abs(a @ up) < 0.5]
    out = np.zeros((n, 3))
    for axis in axes:
        for _ in range(2):
            out += np.outer(rng.uniform(*SWAY_M) / 2 * np.sin(2 * np.pi * rng.uniform(*SWAY_HZ) * t + rng.uniform(0, 2 * np.pi)), axis)
    i = np.arange(n)
    distance = np.where(i < walk_from, walk_from - i, np.where(i >= walk_to, i - walk_to + 1, 0))
    return out * smoothstep(distance * dt / SWAY_FADE_S)[:, None]
