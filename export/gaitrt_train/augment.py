"""Augmentation of real recordings: other builds, other rigid-body placements, other set-ups.

Applied to the raw positions before the features (so the Rust extractor sees exactly what
a stream of that person would give), each augmented copy draws, per recording:

- **body scale** `s` (`scale`, about 0.8 to 1.25): positions times `s` and time times
  `sqrt(s)`, Hof's dynamic similarity (a taller person's same gait at the same Froude number);
- **waist body placement** (`base_up_m`, `base_forward_m`): an offset in the base's own axes,
  as a belt worn above the hip joints or a body in front of or behind the pelvis;
- **foot body placement** (`foot_along`, `foot_down_m`): a point on the foot instead of the
  ankle joint, `along` times the ankle-to-toe vector plus `down` metres below that line in
  the foot's sagittal plane (heel about -0.25 and 0.06, mid-foot about 0.5 and 0.04). It
  needs the toe joints (the readers' `foot="toe"`); without them the feet stay at the ankle;
- **stance** (`stance_m`, with probability `stance_probability`, takes whose labelled
  frames are all standing or quasi-static only): one foot set a constant distance ahead of
  or behind where it stands, along the base's heading, as people stand after stopping
  mid-stride or with one foot forward (the take's feet never move, so nothing slides); and
  with `stance_width_m` also sideways, away from the other foot (negative: towards it), as
  people stand with their feet together or wide apart, whatever they do above them
  (HDM05's squats stand wide, its other still takes narrow; held out, Bandai's wide-footed
  standing was read as quasi-static work). Measured with (-0.10, 0.30) on the six
  leave-one-group-out folds, two seeds: mean frame macro-F1 0.730 against 0.740 without it;
  off in every shipped config;
- **heading**: the whole take turned about the vertical;
- **playback speed** (`speed`): time divided by `k`, the same person's gait at another
  cadence and speed (Hof's scaling keeps the Froude number; this changes it, so that speed
  alone does not tell a brisk walk from a slow jog: the pattern of support has to); takes
  whose labelled frames are all standing or quasi-static draw from `still_speed` instead
  when it is set: HDM05's squats last about 1 s a repetition, and people also squat,
  bend and reach at half that pace; takes that only walk and stand (a walk clip with its
  still start and end) draw from `walk_speed` when it is set: people walk from a shuffle
  to a brisk stride, and a walk is a walk at any pace (feet taking turns, never both off
  the ground), which a range as wide as the sources' makes the model learn rather than
  their speeds;
- **the pelvis's bounce** (`bounce`, log-uniform; takes that only walk and stand): the base's
  vertical motion about its 1 s moving average scaled by the drawn factor, the feet left as
  they are. People walk from a glide to a bounce: held out, Bandai's "active" walks (the
  pelvis's vertical speed four times as spread as CMU's walks, as much as CMU's jogs, yet no
  flight and 10% double support) were read as jogging; what tells a walk is the feet taking
  turns, not how much the pelvis rises and falls. Measured with (0.7, 4.0) on the six folds,
  one seed (Rule B1): those walks were read as jogging more, not less, and the six folds
  scored 0.796 against 0.814; off in every shipped config;
- **time reversal** (with probability `reverse_probability`): the take played backwards, a
  forward walk becoming a backward walk (the sources' only backward walks are Bandai's, and
  held out they were read as quasi-static work); a squat, a stand or a hop reversed is still
  one, and the labels are reversed with the frames; a climb reversed is a descent (walked
  backwards), so the stairs and step labels swap up and down (`REVERSED_LABELS`);
- **mirror image** (with probability `mirror_probability`): the take reflected through a
  vertical plane, the left foot becoming the right (`mirrored_take`): a person is nearly
  left-right symmetric and no class depends on the side, but the sources are not (held out,
  on a third of its recordings, Bandai's side steps to the right were read as quasi-static work on 70% of frames, its
  side steps to the left on none; its turns to the left on 20%, to the right on 1%);
- **input rate** (`rates_hz`): the take resampled to one of these before the model clock;
- **noise** (`noise_mm`, standard deviation per coordinate) and **occlusion gaps**
  (`gaps_per_minute`, each `gap_s` long on one random body; under the extractor's 0.1 s
  bridging limit they stay valid, as in a clean Motive take);
- **a late start** (`start_s`, applied by `synthetic_clips` to each copy on the model clock,
  from its own generator: `late_start`): the copy begins this far into its take (never past
  half of it), so that its features, the extractor's filters and its leg-length estimate
  start cold there, as a stream started by someone already walking, jogging or squatting.
  A recording always starts where its capture was cut, so without it every cold start the
  model learns is at that one point of each take; a copy started elsewhere is another one.
- **the contact detector's thresholds** (`contact_speed` m/s and `contact_height` m, each
  log-uniform; applied by `synthetic_clips` when it computes a copy's features, from its own
  generator: `contact_settings`): how much of a walk the extractor sees as double support
  depends on the lab's skeleton and where its foot bodies sit, not on the gait. At the
  training's 1.5 m/s and 8 cm, Bandai's walks at 0.4 to 0.75 body speeds show 38% double
  support, CMU's 16% (and 3% flight), HDM05's slow jogs 13%; held out, CMU's walks were read
  as jogging. Drawn from 1 to 2 m/s and 5 to 11 cm, Bandai's walks span 15 to 59% and CMU's
  3 to 29%, while jogs keep their flight (Bandai 31 to 61%): what tells a jog is then the
  flight, not a lab's share of double support. The runtime keeps the training's thresholds.

The drawn values of each copy are kept with it (`Augmented.params`) for the record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from gaitrt.errors import ConfigError
from gaitrt.frames import resample_recording
from gaitrt.sources.rotations import quat_multiply, quat_rotate
from gaitrt.joins import first_tracked, forward_vector, up_vector, yaw_quat
from gaitrt.placement import base_offset, foot_point
from gaitrt.recording import Recording


@dataclass(frozen=True)
class Augmentation:
    copies: int = 2
    scale: tuple[float, float] = (0.8, 1.25)
    base_up_m: tuple[float, float] = (-0.05, 0.15)
    base_forward_m: tuple[float, float] = (-0.05, 0.05)
    foot_along: tuple[float, float] = (-0.3, 0.55)
    foot_down_m: tuple[float, float] = (0.0, 0.07)
    rates_hz: tuple[float, ...] = (30.0, 60.0, 100.0, 120.0, 240.0)
    noise_mm: tuple[float, float] = (0.0, 2.0)
    gaps_per_minute: float = 4.0
    gap_s: tuple[float, float] = (0.02, 0.08)
    stance_m: tuple[float, float] = (-0.4, 0.4)
    stance_probability: float = 0.5
    stance_width_m: tuple[float, float] = (0.0, 0.0)  # the moved foot's sideways offset too (0, 0: none, and no draw)
    speed: tuple[float, float] = (1.0, 1.0)
    still_speed: tuple[float, float] | None = None  # playback speed of standing and quasi-static takes (None: `speed`)
    walk_speed: tuple[float, float] | None = None  # playback speed of takes that only walk and stand (None: `speed`)
    reverse_probability: float = 0.0
    mirror_probability: float = 0.0
    start_s: tuple[float, float] = (0.0, 0.0)  # each copy begins this far into its take (`late_start`); (0, 0): where it began, no draw
    contact_speed: tuple[float, float] | None = None  # each copy's contact speed threshold (m/s, `contact_settings`); None: the training's, no draw
    contact_height: tuple[float, float] | None = None  # each copy's contact height threshold (m); None: the training's, no draw
    bounce: tuple[float, float] | None = None  # the pelvis's vertical motion about its 1 s mean scaled, takes that only walk and stand (`bounced`); None: no draw

    def __post_init__(self) -> None:
        for name in ("contact_speed", "contact_height", "bounce"):
            span = getattr(self, name)
            if span is None:
                continue
            if len(span) != 2 or not 0.0 < span[0] <= span[1]:
                raise ConfigError(f"[augment] {name} must be [low, high] with 0 < low <= high, got {list(span)}")
            object.__setattr__(self, name, (float(span[0]), float(span[1])))
        if len(self.start_s) != 2 or not 0.0 <= self.start_s[0] <= self.start_s[1]:
            raise ConfigError(f"[augment] start_s must be [low, high] seconds with 0 <= low <= high, got {list(self.start_s)}")
        object.__setattr__(self, "start_s", (float(self.start_s[0]), float(self.start_s[1])))  # TOML's [0, 2] is the same setting as [0.0, 2.0]

    @property
    def starts_late(self) -> bool:
        return self.start_s != (0.0, 0.0)


@dataclass
class Augmented:
    recording: Recording
    labels: np.ndarray
    params: dict = field(default_factory=dict)


STILL_CLASSES = {"stand", "quasi-static"}


def _labelled(labels: np.ndarray) -> set[str]:
    return {str(x) for x in labels if x}


def _still_take(labels: np.ndarray) -> bool:
    labelled = _labelled(labels)
    return bool(labelled) and labelled <= STILL_CLASSES


def _walk_take(labels: np.ndarray) -> bool:
    labelled = _labelled(labels)
    return "walk" in labelled and labelled <= {"walk", "stand"}


def _speed_range(labels: np.ndarray, aug: Augmentation) -> tuple[float, float]:
    """The playback speeds a take draws from: its kind's own range when one is set."""
    if aug.still_speed is not None and _still_take(labels):
        return aug.still_speed
    if aug.walk_speed is not None and _walk_take(labels):
        return aug.walk_speed
    return aug.speed


# Settings added after material was cached: at these values a copy is what it was before
# they existed, and `described` leaves them out so that its cache keeps its name.
LATER_DEFAULTS = {"start_s": (0.0, 0.0), "contact_speed": None, "contact_height": None, "bounce": None}


def described(aug: Augmentation) -> str:
    """The augmentation's repr without the later settings left at their defaults: the name
    of its material in the cache."""
    shown = (f for f in fields(aug) if not (f.name in LATER_DEFAULTS and getattr(aug, f.name) == LATER_DEFAULTS[f.name]))
    return f"{type(aug).__name__}(" + ", ".join(f"{f.name}={getattr(aug, f.name)!r}" for f in shown) + ")"


def contact_settings(aug: Augmentation, rng: np.random.Generator) -> dict[str, float]:
    """The contact thresholds one copy's features are computed with, each drawn
    log-uniform from its range; {} (and no draw) when neither range is set."""
    drawn = {}
    for name in ("contact_speed", "contact_height"):
        if (span := getattr(aug, name)) is not None:
            drawn[name] = float(np.exp(rng.uniform(*np.log(span))))
    return drawn


BOUNCE_MEAN_S = 1.0  # the moving average the bounce is taken about: a stride or more, so the steps' rise and fall is what it scales


def bounced(base: np.ndarray, up: np.ndarray, rate_hz: float, factor: float) -> np.ndarray:
    """The base with its vertical motion about its centred `BOUNCE_MEAN_S` moving average
    (over the tracked frames in reach) scaled by `factor`; untracked frames stay NaN."""
    height = base @ up
    known = np.isfinite(height)
    half = max(1, int(round(BOUNCE_MEAN_S * rate_hz / 2)))
    kernel = np.ones(2 * half + 1)
    total = np.convolve(np.where(known, height, 0.0), kernel, mode="same")
    count = np.convolve(known.astype(float), kernel, mode="same")
    mean = total / np.maximum(count, 1.0)
    return base + ((factor - 1.0) * (height - mean))[:, None] * up


def _gaps(valid: np.ndarray, rate_hz: float, rng: np.random.Generator, per_minute: float, length_s: tuple[float, float]) -> np.ndarray:
    valid = valid.copy()
    n = len(valid)
    count = rng.poisson(per_minute * n / rate_hz / 60.0)
    for _ in range(count):
        start = int(rng.integers(0, n))
        frames = max(1, int(round(rng.uniform(*length_s) * rate_hz)))
        valid[start : start + frames, int(rng.integers(0, 3))] = False
    return valid


REVERSED_LABELS = {"stairs-up": "stairs-down", "stairs-down": "stairs-up", "step-up": "step-down", "step-down": "step-up"}


def reversed_take(recording: Recording, labels: np.ndarray, toes: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[Recording, np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
    """The take played backwards from its first time on, labels and toes alike (a climb's
    label becoming a descent's)."""
    back = lambda x: np.ascontiguousarray(x[::-1])  # noqa: E731
    t = recording.t[0] + (recording.t[-1] - recording.t[::-1])
    quat = back(recording.base_quat) if recording.base_quat is not None else None
    rec = replace(recording, t=t, base=back(recording.base), left=back(recording.left), right=back(recording.right), base_quat=quat, valid=back(recording.valid))
    swapped = np.array([REVERSED_LABELS.get(x, x) for x in np.asarray(labels).tolist()], dtype=object)
    return rec, back(swapped), (back(toes[0]), back(toes[1])) if toes is not None else None


def mirrored_take(recording: Recording, toes: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[Recording, tuple[np.ndarray, np.ndarray] | None]:
    """The take's mirror image: every position reflected through the vertical plane normal
    to the world's x axis, and the feet (bodies, validity and toes) swapped, since a left foot's
    image is a right foot. The base's orientation R becomes M R D, with M the world's
    reflection and D the base's own one across its sagittal plane (the plane of its forward
    axis and its mean up axis), so that its forward and up axes are the images of the
    original's: as a quaternion, the half turns about both normals, n * q * l."""
    n = np.array([1.0, 0.0, 0.0])  # horizontal whether the world is y-up or z-up
    reflect = lambda x: x - 2.0 * (x @ n)[..., None] * n  # noqa: E731
    quat = recording.base_quat
    if quat is not None:
        up = up_vector(recording)
        conj = quat * np.array([-1.0, -1.0, -1.0, 1.0])
        body_up = np.nanmean(quat_rotate(conj, np.broadcast_to(up, (len(quat), 3))), axis=0)  # the world's up in the base's axes
        forward = np.asarray(recording.forward_axis, float)
        lateral = np.cross(forward, body_up)
        lateral /= np.linalg.norm(lateral)
        quat = quat_multiply(quat_multiply(np.append(n, 0.0), quat), np.append(lateral, 0.0))
    rec = replace(recording, base=reflect(recording.base), left=reflect(recording.right), right=reflect(recording.left), base_quat=quat, valid=np.ascontiguousarray(recording.valid[:, [0, 2, 1]]))
    return rec, (reflect(toes[1]), reflect(toes[0])) if toes is not None else None


def _outward(recording: Recording, i: int, forward: np.ndarray, up: np.ndarray, left: bool) -> np.ndarray:
    """The floor's unit vector across the heading at frame i, pointing away from the other foot."""
    side = np.cross(up, forward)
    side /= np.linalg.norm(side)
    apart = recording.left[i] - recording.right[i]
    if np.dot(apart, side) < 0:
        side = -side  # now from the right foot towards the left
    return side if left else -side


def augment(recording: Recording, labels: np.ndarray, rng: np.random.Generator, aug: Augmentation, toes: tuple[np.ndarray, np.ndarray] | None = None) -> Augmented:
    """One augmented copy of a recording (positions in metres) and its labels carried along."""
    up = up_vector(recording)
    reverse = aug.reverse_probability > 0 and rng.uniform() < aug.reverse_probability  # no draw when off: older configs draw as before
    if reverse:
        recording, labels, toes = reversed_take(recording, labels, toes)
    mirror = aug.mirror_probability > 0 and rng.uniform() < aug.mirror_probability  # no draw when off, as above
    if mirror:
        recording, toes = mirrored_take(recording, toes)
    speeds = _speed_range(labels, aug)
    speed = float(np.exp(rng.uniform(*np.log(speeds)))) if speeds != (1.0, 1.0) else 1.0
    s = float(np.exp(rng.uniform(*np.log(aug.scale))))
    p = {"reversed": float(reverse), "mirrored": float(mirror), "speed": speed, "scale": s, "base_up_m": rng.uniform(*aug.base_up_m), "base_forward_m": rng.uniform(*aug.base_forward_m)}
    left, right = recording.left, recording.right
    source_base = recording.base
    if aug.bounce is not None and _walk_take(labels):  # no draw otherwise: older configs draw as before
        p["bounce"] = float(np.exp(rng.uniform(*np.log(aug.bounce))))
        source_base = bounced(recording.base, up, recording.rate_hz, p["bounce"])
    if _still_take(labels) and rng.uniform() < aug.stance_probability:
        p["stance_m"] = rng.uniform(*aug.stance_m)
        i = first_tracked(recording)
        forward = forward_vector(recording, i)
        shift = p["stance_m"] * forward
        move_left = rng.uniform() < 0.5
        if aug.stance_width_m != (0.0, 0.0):  # no draw when off: older configs draw as before
            p["stance_width_m"] = rng.uniform(*aug.stance_width_m)
            shift = shift + p["stance_width_m"] * _outward(recording, i, forward, up, move_left)
        if move_left:
            left, toes = left + shift, (toes[0] + shift, toes[1]) if toes is not None else None
        else:
            right, toes = right + shift, (toes[0], toes[1] + shift) if toes is not None else None
    if toes is not None:
        p["foot_along"], p["foot_down_m"] = rng.uniform(*aug.foot_along), rng.uniform(*aug.foot_down_m)
        left = foot_point(left, toes[0], up, p["foot_along"], p["foot_down_m"])
        right = foot_point(right, toes[1], up, p["foot_along"], p["foot_down_m"])
    quat = recording.base_quat
    base = base_offset(source_base, quat, up, recording.forward_axis, p["base_up_m"], p["base_forward_m"])
    p["heading_rad"] = rng.uniform(-math.pi, math.pi)
    turn = yaw_quat(up, p["heading_rad"])
    rotate = lambda x: quat_rotate(turn, x) * s  # noqa: E731
    p["noise_mm"] = rng.uniform(*aug.noise_mm)
    noise = lambda x: x + rng.normal(0.0, p["noise_mm"] / 1000.0, x.shape)  # noqa: E731
    valid = _gaps(recording.valid, recording.rate_hz, rng, aug.gaps_per_minute, aug.gap_s)
    hide = lambda x, k: np.where(valid[:, k : k + 1], x, np.nan)  # noqa: E731
    out = Recording(
        t=recording.t * math.sqrt(s) / speed,
        base=hide(noise(rotate(base)), 0),
        left=hide(noise(rotate(left)), 1),
        right=hide(noise(rotate(right)), 2),
        base_quat=quat_multiply(turn, quat) if quat is not None else None,
        valid=valid,
        rate_hz=recording.rate_hz / math.sqrt(s) * speed,
        up=recording.up,
        forward_axis=recording.forward_axis,
        source=recording.source,
        format=recording.format,
        metadata={**recording.metadata, "augmented": True},
    )
    p["rate_hz"] = float(rng.choice(aug.rates_hz))
    out, carried = resample_recording(out, p["rate_hz"], labels)
    return Augmented(out, carried if carried is not None else labels, {k: float(v) for k, v in p.items()})



def late_start(recording: Recording, labels: np.ndarray, rng: np.random.Generator, start_s: tuple[float, float]) -> tuple[Recording, np.ndarray]:
    """The take from a drawn time `start_s` into it on (at most half its frames dropped):
    a stream that starts there sees only what follows."""
    n = len(recording.t)
    k = min(int(rng.uniform(*start_s) * recording.rate_hz), n // 2)
    cut = lambda x: None if x is None else x[k:]  # noqa: E731
    rec = replace(recording, t=recording.t[k:], base=recording.base[k:], left=recording.left[k:], right=recording.right[k:], base_quat=cut(recording.base_quat), valid=recording.valid[k:])
    return rec, labels[k:]
