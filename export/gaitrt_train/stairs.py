"""Stairs and single steps made from real level walks (issue 15's training material).

No public recording of stairs could be obtained, so a real straight walk of one person is
turned into a climb or a descent of the same person, footfall by footfall:

1. **Footfalls.** Each foot's stances are found on the raw positions (speed under
   `STANCE_SPEED` m/s and within `STANCE_HEIGHT` m of the foot's lowest height, at least
   `MIN_STANCE_S` long), then ordered in time across both feet.
2. **Treads.** From footfall `k0` (the first after `approach_s` of level walking) the
   footfalls land on successive treads `riser` m higher (ascent) or lower (descent):
   step-over-step, one tread per footfall; step-to-step, the leading foot up a tread and the
   other beside it (two footfalls a tread). After `steps` treads the walk goes on on the
   landing. A single step onto or off a platform is one tread, stepped over. A staircase
   drawn longer than the walk has footfalls for is fitted to it (material 3: as many treads
   as it has, at least MIN_FITTED_STEPS): most shared walks last 3 to 6 s, five to ten
   footfalls, and a draw of 3 to 15 treads left nearly all of CMU's walks without stairs.
3. **Feet.** A foot in stance stands exactly on its tread (its own height motion kept: the
   heel rises at push-off as it did). Between two stances its level changes with a
   smoothstep over the swing: climbing it is lifted in the first 70% of the swing,
   descending it is lowered in the last 70%; and it is raised wherever that would leave it
   below the stairs' surface (`_surface`: the treads one `tread` apart from the first
   riser's edge, a tread's level reached `NOSING_LEAD_M` before its edge when climbing and
   kept as far past it when descending), so the foot goes over every nosing, not through a
   riser (climbing past the tread its other foot stands on it was 8 to 10 cm low without).
4. **Pelvis.** It is carried with the feet: the mean of the two feet's tread levels,
   smoothed over `PELVIS_SMOOTH_S` (zero phase: this is synthesis, not a stream).
5. **Treads are short.** Along the walk's direction every position in the stairs is pressed
   together so that a footfall advances one tread depth (`tread` m) instead of a level step
   (positions beyond the stairs are moved back by what was taken out: nothing jumps); a
   planted foot stays planted, since the mapping is of positions, not of time. With
   material 3 the walk must be straight (MIN_STRAIGHTNESS) only where the stairs are, from
   the last level footfall to the trailing foot's stance on the landing (material 2: the
   whole take; half of Bandai's walks turn somewhere), and a take that turns back onto the
   stairs' line before or after them is cut there (`_level_either_side`), so that no
   position away from the stairs is pressed as if it were on them.
6. **Cadence.** People are slower on stairs: time runs `slow` times slower over the stairs
   (ramped in and out over `RAMP_S`), and the take is put back on its clock.

Per-frame labels: the walk's own labels before the first foot leaves the floor for the
first tread and after the first foot lands on the far landing; in between `stairs-up` /
`stairs-down` (`step-up` / `step-down` for a single step); `MARGIN_S` on each side of the
switch undecided, as the labeller leaves a mode change. The recording's metadata names the
class (`stairs`) and the time the first foot lands on a tread (`first_tread_s`), from which
a detection delay is measured.

7. **Where a single step is.** People step onto or off a platform mid-walk (a curb) but also
   from standing or to stop on it, and the standing before or after is part of what a step
   looks like: a single step is put after `approach_s` of level walking (`at="walk"`), at
   the walk's first landing when it starts from standing (`"start"`: stepped off or onto
   the platform, then walking on), or at its two last landings when it stops in standing
   (`"stop"`: the walk ends on the platform or below it), drawn evenly from the places the
   config names (`[augment] step_places`; default mid-walk only, as the shipped stairs files
   were trained; the README gives what all three did). A take that does not start (stop)
   with both feet standing `STOP_S` cannot carry a start (stop) step (`stair_takes` tries
   the other end, then mid-walk: `fallback_places`). Most shared walks start and end
   walking (cut from longer captures): about one step in five lands at a start or a stop.

Parameters (`StairSpec`, drawn per take by `draw_spec`): risers 0.15 to 0.20 m (single
steps 0.15 to 0.25 m), treads 0.25 to 0.32 m, 3 to 15 steps, step-over-step or
step-to-step, cadence 1.1 to 1.35 times slower. The published figures the results are
checked against (`tests/test_stairs.py`): stair cadence about 80 to 105 steps/min against
100 to 120 on the level, stance about 60 to 66% of the gait cycle, the pelvis rising one
riser per step.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gaitrt.frames import resample_recording
from gaitrt.joins import up_vector
from gaitrt.labelling import true_runs
from gaitrt.labels import UNLABELLED
from gaitrt.recording import Recording

# The stairs material's versions (`[augment] stairs_material`, in the cache name): 2 = the
# nosings cleared and reversed climbs labelled descents (`augment.REVERSED_LABELS`), the
# whole take straight; 3 = straight only where the stairs are (a take cut where it turns
# back), staircases fitted to short walks (measured better on held-out walkers over two
# seeds: README, "Stairs material 3").
MATERIALS = (2, 3)
DEFAULT_MATERIAL = 3
STANCE_SPEED = 1.0
STANCE_HEIGHT = 0.08
MIN_STANCE_S = 0.1
PELVIS_SMOOTH_S = 0.25
RAMP_S = 0.5
MARGIN_S = 0.2
MIN_STRAIGHTNESS = 0.9  # displacement over path length where the stairs are: the pressing works along one line
MIN_STAIRS_PATH_M = 0.5  # the pelvis's path over the stairs (from the last level footfall to the landing)
MIN_FITTED_STEPS = 3  # the fewest treads a staircase fitted to a short walk gets (material 3)
MIN_LEVEL_S = 0.5  # level walking kept before the first lift-off and after the landing, when a take is cut
NOSING_LEAD_M = 0.03  # a swinging foot is at a tread's level this far before its edge (climbing) or past it (descending)
NOSING_RAMP_M = 0.08  # ... reached over this distance (lead and ramp under half the shortest tread)
SWING_FADE = 0.15  # share of a swing at each end over which that requirement fades in and out
PLACES = ("walk", "start", "stop")  # where a single step may be put (module doc, step 7)
DEFAULT_PLACES = ("walk",)
STOP_S = 0.5  # a walk starts from (stops in) standing when the feet stand this long before (after) it


@dataclass(frozen=True)
class StairSpec:
    direction: int  # +1 up, -1 down
    steps: int  # treads climbed or descended
    riser: float  # m
    tread: float  # m
    step_to_step: bool = False
    slow: float = 1.2  # cadence on the stairs: time runs this much slower
    approach_s: float = 1.0
    at: str = "walk"  # a single step: "walk" (a curb, mid-walk), "start" or "stop" (module doc, step 7)

    @property
    def label(self) -> str:
        kind = "step" if self.steps == 1 else "stairs"
        return f"{kind}-{'up' if self.direction > 0 else 'down'}"


def draw_spec(rng: np.random.Generator, single: bool = False, places: tuple[str, ...] = DEFAULT_PLACES) -> StairSpec:
    """A staircase (or a single step, at one of `places`) of the ranges in the module doc."""
    direction = 1 if rng.uniform() < 0.5 else -1
    if single:
        spec = StairSpec(direction, 1, rng.uniform(0.15, 0.25), rng.uniform(0.25, 0.32), False, rng.uniform(1.0, 1.2), rng.uniform(0.8, 2.0))
        if len(places) == 1:  # no draw: the material of one place is what it was before there were others
            return replace(spec, at=places[0])
        return replace(spec, at=places[int(rng.integers(len(places)))])
    return StairSpec(direction, int(rng.integers(3, 16)), rng.uniform(0.15, 0.20), rng.uniform(0.25, 0.32), bool(rng.uniform() < 0.3), rng.uniform(1.1, 1.35), rng.uniform(0.8, 2.0))


def fallback_places(at: str) -> tuple[str, ...]:
    """Where to put a single step drawn `at` when the walk cannot carry it there, in order:
    the other end of the walk, then mid-walk (module doc, step 7)."""
    return (at,) if at == "walk" else (at, {"start": "stop", "stop": "start"}[at], "walk")


def stances(foot: np.ndarray, up: np.ndarray, dt: float) -> list[tuple[int, int]]:
    """[start, end) frame ranges where the foot bears weight (module doc, step 1)."""
    speed = np.linalg.norm(np.gradient(foot, dt, axis=0), axis=1)
    height = foot @ up
    low = (speed < STANCE_SPEED) & (height < np.percentile(height, 5) + STANCE_HEIGHT)
    return [(a, b) for a, b in true_runs(low) if (b - a) * dt >= MIN_STANCE_S]


def floor_part(p: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Positions (..., 3) with their component along the unit vector `up` taken out."""
    return p - np.multiply.outer(p @ up, up)


def smoothstep(x: np.ndarray) -> np.ndarray:
    """0 below 0, 1 above 1, 3x^2 - 2x^3 between."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _levels(n: int, runs: list[tuple[int, int]], level_of: list[float], climbing: bool) -> np.ndarray:
    """Per frame, a foot's tread level: its stance's during a stance, a smoothstep between
    two stances' over the swing (module doc, step 3)."""
    out = np.zeros(n)
    if not runs:
        return out
    out[: runs[0][1]] = level_of[0]
    for (a, b), level in zip(runs, level_of):
        out[a:b] = level
    for (a0, b0), (a1, _), l0, l1 in zip(runs, runs[1:], level_of, level_of[1:]):
        tau = (np.arange(b0, a1) - b0 + 0.5) / max(a1 - b0, 1)
        share = smoothstep(tau / 0.7) if climbing else smoothstep((tau - 0.3) / 0.7)
        out[b0:a1] = l0 + (l1 - l0) * share
    out[runs[-1][0] :] = level_of[-1]
    return out


def _surface(u: np.ndarray, nosings: np.ndarray, spec: StairSpec) -> np.ndarray:
    """The lowest level a swinging foot at pressed positions `u` may have (module doc, step
    3): climbing, a tread's level from NOSING_LEAD_M before its edge (reached over
    NOSING_RAMP_M before that); descending, the tread's level until NOSING_LEAD_M past
    its edge."""
    out = np.zeros_like(u)
    for x in nosings:
        begin = x - NOSING_LEAD_M - NOSING_RAMP_M if spec.direction > 0 else x + NOSING_LEAD_M
        out += spec.direction * spec.riser * smoothstep((u - begin) / NOSING_RAMP_M)
    return out


def _clear_nosings(timed: np.ndarray, u: np.ndarray, runs: list[tuple[int, int]], nosings: np.ndarray, spec: StairSpec) -> np.ndarray:
    """A foot's timed levels raised, in every swing, to the stairs' surface under it: the
    foot goes over each nosing, not through the riser. Faded in and out over the swing's
    first and last SWING_FADE share so that a foot standing near an edge does not jump."""
    out = timed.copy()
    for (_, b0), (a1, _) in zip(runs, runs[1:]):
        if a1 <= b0:
            continue
        tau = (np.arange(b0, a1) - b0 + 0.5) / (a1 - b0)
        fade = smoothstep(tau / SWING_FADE) * smoothstep((1 - tau) / SWING_FADE)
        need = np.maximum(_surface(u[b0:a1], nosings, spec) - timed[b0:a1], 0.0)
        out[b0:a1] += fade * need
    return out


def _smooth(x: np.ndarray, frames: int) -> np.ndarray:
    """Zero-phase moving average (edges held)."""
    if frames < 2:
        return x
    padded = np.concatenate([np.full(frames, x[0]), x, np.full(frames, x[-1])])
    kernel = np.ones(frames) / frames
    once = np.convolve(padded, kernel, mode="same")
    return np.convolve(once, kernel, mode="same")[frames:-frames]


def _first_stair_footfall(falls: list[tuple[int, int, int]], t: np.ndarray, spec: StairSpec) -> int | None:
    """The index in `falls` of the first footfall on a tread (module doc, steps 2 and 7), or
    None when the walk cannot carry the step there."""
    first_stance = {}
    for j, (_, _, foot) in enumerate(falls):
        first_stance.setdefault(foot, j)
    landings = [j for j in range(len(falls)) if j not in first_stance.values()]  # after a swing
    if spec.at == "start":  # the first landing, after standing STOP_S on both feet
        if not landings or t[falls[first_stance[falls[landings[0]][2]]][1]] - t[0] < STOP_S:
            return None
        return landings[0]
    if spec.at == "stop":  # the two last landings, one per foot, then standing STOP_S
        first = len(falls) - 2
        if first not in landings or falls[first][2] == falls[-1][2] or t[falls[-1][1] - 1] - t[falls[-1][0]] < STOP_S:
            return None
        return first
    return next((j for j, (a, _, _) in enumerate(falls) if t[a] - t[0] >= spec.approach_s and j > 0), None)


def _level_either_side(bodies, along, start: float, end: float, a0: int, a1: int) -> tuple[int, int]:
    """[lo, hi): the frames of a take that the pressing along the stairs' line maps right
    (step 5): before frame `a0` every body behind the first riser's edge (`start`), after
    `a1` every body past the landing's (`end`). A walk that turns back onto the stairs' line
    beyond them (Bandai's walk in circles) is cut where it does, instead of pressed wrong."""
    ahead = np.zeros(len(bodies[0]), dtype=bool)
    behind = np.zeros(len(bodies[0]), dtype=bool)
    for p in bodies:
        u = along(p)[0]
        ahead |= u > start
        behind |= u < end
    before = np.flatnonzero(ahead[:a0])
    after = np.flatnonzero(behind[a1:])
    return (int(before[-1]) + 1 if len(before) else 0, a1 + int(after[0]) if len(after) else len(bodies[0]))


@dataclass
class StairTake:
    recording: Recording
    labels: np.ndarray
    toes: tuple[np.ndarray, np.ndarray] | None
    spec: StairSpec
    footfalls: list[tuple[int, int, int]]  # (start, end, foot 0 left / 1 right) in the input's frames
    first: int  # the first stair footfall's index in `footfalls`


def make_stairs(recording: Recording, labels: np.ndarray, spec: StairSpec, toes: tuple[np.ndarray, np.ndarray] | None = None, material: int = DEFAULT_MATERIAL) -> StairTake | None:
    """The walk climbed or descended as `spec` says (module doc), or None when the take
    cannot carry it (gaps, a curved path, too few footfalls after the approach). Material 3
    (MATERIALS): the path need be straight only where the stairs are, a take that turns back
    onto them is cut, and a staircase of more treads than the walk has footfalls for gets
    as many as it has (at least MIN_FITTED_STEPS; steps 2 and 5)."""
    if material not in MATERIALS:
        raise ValueError(f"stairs material {material!r}: one of {MATERIALS}")
    local = material >= 3  # straight only where the stairs are, cut where it turns back, fitted to the footfalls
    if not recording.valid.all() or len(recording) < 10:
        return None
    up = up_vector(recording)
    dt = float(np.median(np.diff(recording.t)))
    feet = (recording.left, recording.right)
    per_foot = [stances(f, up, dt) for f in feet]
    falls = sorted((a, b, k) for k in (0, 1) for a, b in per_foot[k])
    flat = lambda p: floor_part(p, up)  # noqa: E731
    first = _first_stair_footfall(falls, recording.t, spec)
    if first is None:
        return None
    per_tread = 2 if spec.step_to_step else 1
    if local and spec.steps > 1:  # as many treads as the walk has footfalls for, down to MIN_FITTED_STEPS
        room = (len(falls) - 2 - first) // per_tread + 1
        if room < MIN_FITTED_STEPS:
            return None
        spec = replace(spec, steps=min(spec.steps, room))
    top = first + (spec.steps - 1) * per_tread  # the first footfall on the far landing
    trailing = top + 1  # the other foot joins it there: the end of the stairs
    if trailing >= len(falls):
        return None
    # Straight where the stairs are (step 5): the pelvis from the last level footfall to the
    # trailing foot's stance on the landing, not the whole take (most walks turn somewhere).
    # Material 2: the whole take.
    path = flat(recording.base[falls[first - 1][0] : falls[trailing][1]] if local else recording.base)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    travel = path[-1] - path[0]
    if length < (MIN_STAIRS_PATH_M if local else 1.0) or np.linalg.norm(travel) < MIN_STRAIGHTNESS * length:
        return None
    # Tread of every footfall (0 before the stairs, `steps` from the landing on).
    tread = [0 if j < first else min((j - first) // per_tread + 1, spec.steps) for j in range(len(falls))]
    level = [spec.direction * spec.riser * k for k in tread]
    climbing = spec.direction > 0
    # Pressing along the walk (step 5): from the first riser's edge (between the last level
    # footfall and the first on a tread) to the landing's, a footfall advances one tread
    # (step-over-step) or half of one (step-to-step: two footfalls a tread).
    d = travel / np.linalg.norm(travel)
    where = lambda j: float(flat(feet[falls[j][2]][falls[j][0]]) @ d)  # noqa: E731
    start = (where(first - 1) + where(first)) / 2
    end = (where(top - 1) + where(top)) / 2 if top > first else start
    level_step = (where(top) - where(first - 1)) / max(top - first + 1, 1)
    press = min(1.0, spec.tread / per_tread / max(level_step, 1e-3))

    def along(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions along the walk, as walked and pressed."""
        u = flat(p) @ d
        return u, np.where(u < start, u, np.where(u < end, start + press * (u - start), u - (1 - press) * (end - start)))

    def moved(p: np.ndarray, offset: np.ndarray) -> np.ndarray:
        u, mapped = along(p)
        return p + np.outer(mapped - u, d) + np.outer(offset, up)

    nosings = start + spec.tread * np.arange(spec.steps)  # tread k's front edge, pressed (k = 1 at `start`)
    offsets = []
    for k in (0, 1):
        mine = [(j, a, b) for j, (a, b, foot) in enumerate(falls) if foot == k]
        runs = [(a, b) for _, a, b in mine]
        timed = _levels(len(recording), runs, [level[j] for j, _, _ in mine], climbing)
        offsets.append(_clear_nosings(timed, along(feet[k])[1], runs, nosings, spec))
    pelvis = _smooth((offsets[0] + offsets[1]) / 2, max(1, int(round(PELVIS_SMOOTH_S / dt))))

    left, right = moved(feet[0], offsets[0]), moved(feet[1], offsets[1])
    base = moved(recording.base, pelvis)
    new_toes = (moved(toes[0], offsets[0]), moved(toes[1], offsets[1])) if toes is not None else None
    # Slower cadence on the stairs (step 6): time stretched between lift-off and landing.
    before = [b for a, b, foot in falls[:first] if foot == falls[first][2]]
    lift = before[-1] if before else falls[first - 1][1]  # the first climbing foot leaves the floor
    land = falls[trailing][0]  # both feet on the far landing
    ramp = max(1, int(round(RAMP_S / dt)))
    weight = np.zeros(len(recording))
    weight[lift:land] = 1.0
    weight = _smooth(weight, ramp)
    t = recording.t[0] + np.concatenate([[0.0], np.cumsum(np.diff(recording.t) * (1 + (spec.slow - 1) * weight[1:]))])
    out_labels = np.asarray(labels, dtype=object).copy()
    out_labels[lift:land] = spec.label
    margin = int(round(MARGIN_S / dt))
    for edge in (lift, land):
        out_labels[max(0, edge - margin) : edge + margin] = UNLABELLED
    lo, hi = _level_either_side(feet + (recording.base,), along, start, end, falls[first - 1][0], falls[trailing][1]) if local else (0, len(t))
    if (lo > 0 and t[lift] - t[lo] < MIN_LEVEL_S) or (hi < len(t) and t[hi - 1] - t[land] < MIN_LEVEL_S):
        return None
    cut = slice(lo, hi)
    if new_toes is not None:
        new_toes = (new_toes[0][cut], new_toes[1][cut])
    t = t[cut]
    stretched = Recording(
        t=t, base=base[cut], left=left[cut], right=right[cut], base_quat=recording.base_quat[cut], valid=recording.valid[cut], rate_hz=recording.rate_hz,
        up=recording.up, forward_axis=recording.forward_axis, source=recording.source, format=recording.format,
        metadata={**recording.metadata, "stairs": spec.label, "stairs_at": spec.at, "first_tread_s": float(t[falls[first][0] - lo])},
    )
    out_labels = out_labels[cut]
    on_clock, carried = resample_recording(stretched, recording.rate_hz, out_labels)
    if new_toes is not None:  # the toes ride along on the same clock
        index = np.clip(np.searchsorted(t, on_clock.t), 1, len(t) - 1)
        w = ((on_clock.t - t[index - 1]) / (t[index] - t[index - 1]))[:, None]
        new_toes = tuple(toe[index - 1] * (1 - w) + toe[index] * w for toe in new_toes)
    return StairTake(on_clock, carried, new_toes, spec, falls, first)
