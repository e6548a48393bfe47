"""A kinematic walker: the waist and both feet for a scripted sequence of modes.

SIMULATED DATA. It exists for the bundled demo, for tests and detection-delay runs that need
the truth to the frame, and for stair and step modes no public recording has; it never
enters a headline accuracy figure.

How it moves (Z up, metres, seconds):
- Commands (forward and sideways speed, yaw rate, cadence, pelvis drop) follow each mode's
  values through a first-order lag of `transition_s`, so modes blend smoothly.
- A stride phase advances at cadence / 2 strides per second; the left foot swings when the
  phase's fraction is past the duty factor, the right half a stride later. A swing moves the
  foot from where it lifted to a footprint planned for its landing: the pelvis' predicted
  position then, plus half the distance the pelvis covers during stance ahead, plus half the
  step width to the side. The foot lifts by `clearance` on a sine.
- Stairs: each footprint lands one `rise` above (or below) the other foot, and the planned
  footprint is one `tread` ahead of it (step over step). A step-up or step-down is one step
  by the lead foot and one by the trailing foot to the same level, beside it where the
  pelvis comes to rest, then standing.
- The pelvis is `pelvis_height` above the mean height of the two feet's ground, with a
  vertical bounce at the step frequency; a squat lowers it on a cosine.
- Stopping: with cadence commanded to zero, the walker steps on at the last cadence, at a
  walk's duty factor, until both feet stand side by side under where the pelvis comes to
  rest (its speed falls through the same lag): a foot further than `SETTLED_M` from its
  place there steps to it at its next lift. People end a walk or a run so, in one or two
  steps (Jaeger and Vanitchatchavan 1992); a swing in progress runs on to its landing.
- A squat left part-way rises (or goes on sinking and then rises) at its own pace to
  upright, as people do; it does not spring up through the 0.35 s lag.

The label of each frame is the mode its script segment commands (the truth of a switch is
the commanded time, to the frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ConfigError

ANKLE_HEIGHT = 0.08  # the foot body's height above its ground while standing
SETTLED_M = 0.05  # a stopping foot this close to its resting place takes no more steps


@dataclass(frozen=True)
class Mode:
    """What a mode commands. Speeds in m/s (forward along the heading, sideways to the
    left), yaw rate in rad/s, cadence in steps per minute (0 = no stepping)."""

    forward: float = 0.0
    sideways: float = 0.0
    yaw_rate: float = 0.0
    cadence: float = 0.0
    duty: float = 0.6  # share of a stride a foot is on the ground (< 0.5: flight phases)
    clearance: float = 0.08
    bounce: float = 0.02  # pelvis vertical amplitude, m
    rise: float = 0.0  # per step, for stairs and steps (negative: down)
    tread: float = 0.0  # per step on stairs
    steps: int = 0  # steps before stopping (step-up/down); 0 = unlimited
    squat_depth: float = 0.0
    squat_hz: float = 0.5
    sway: float = 0.0  # postural sway of the pelvis while the feet stand, m (people never stand still)


MODES: dict[str, Mode] = {
    "stand": Mode(sway=0.02),
    "walk": Mode(forward=1.3, cadence=110),
    "jog": Mode(forward=2.6, cadence=165, duty=0.35, clearance=0.14, bounce=0.045),
    "walk-backward": Mode(forward=-0.7, cadence=100, clearance=0.06),
    "sideways-left": Mode(sideways=0.45, cadence=90, clearance=0.06),
    "sideways-right": Mode(sideways=-0.45, cadence=90, clearance=0.06),
    "turn-left": Mode(forward=0.8, yaw_rate=math.radians(40), cadence=100),
    "turn-right": Mode(forward=0.8, yaw_rate=-math.radians(40), cadence=100),
    "stairs-up": Mode(cadence=90, rise=0.17, tread=0.28, clearance=0.06),
    "stairs-down": Mode(cadence=95, rise=-0.17, tread=0.28, clearance=0.05),
    "step-up": Mode(cadence=80, rise=0.2, tread=0.35, steps=2),
    "step-down": Mode(cadence=80, rise=-0.2, tread=0.35, steps=2),
    "squat": Mode(squat_depth=0.35, sway=0.02),
}


@dataclass(frozen=True)
class Segment:
    mode: str
    duration_s: float
    overrides: dict = field(default_factory=dict)

    def settings(self) -> Mode:
        return replace(MODES[self.mode], **self.overrides)


REFERENCE_PELVIS = 0.95  # the default walker's pelvis height, m: MODES are its gait


@dataclass(frozen=True)
class Body:
    """The walker's build. Another `pelvis_height` than the reference walks the script
    dynamically similar to it (Hof 1996): speeds times sqrt(s), cadence over sqrt(s),
    clearance, bounce, sway and squat depth times s, with s the ratio of pelvis heights.
    Stair and step geometry belongs to the world and is kept."""

    pelvis_height: float = REFERENCE_PELVIS  # pelvis body above the floor when standing, m
    step_width: float = 0.14  # between the feet's centres, m

    @classmethod
    def random(cls, seed: int, pelvis_range: tuple[float, float] = (0.75, 1.05)) -> "Body":
        """A build drawn from `seed`: pelvis height in `pelvis_range`, step width 0.10 to 0.20 m."""
        rng = np.random.default_rng([seed, 7])
        return cls(pelvis_height=float(rng.uniform(*pelvis_range)), step_width=float(rng.uniform(0.10, 0.20)))

    def similar(self, mode: "Mode") -> "Mode":
        s = self.pelvis_height / REFERENCE_PELVIS
        if s == 1.0:
            return mode
        r = math.sqrt(s)
        return replace(
            mode, forward=mode.forward * r, sideways=mode.sideways * r, cadence=mode.cadence / r,
            clearance=mode.clearance * s, bounce=mode.bounce * s, sway=mode.sway * s, squat_depth=mode.squat_depth * s,
        )


@dataclass
class _Foot:
    side: float  # +1 left, -1 right
    pos: np.ndarray
    lift: np.ndarray
    target: np.ndarray
    swinging: bool = False
    # Where in the stride its swing started (the duty factor, or later when a mode switch
    # starts it late): a swing runs from there to the landing whatever the mode does meanwhile
    # (it once jumped to its landing in a frame when the duty factor changed under it).
    duty: float = 0.6
    clearance: float = 0.0  # its swing's lift, kept likewise


def parse_script(script: str) -> list[Segment]:
    """`"stand 2s, walk 5s speed=1.4, stairs-up 4s rise=0.15"` as segments. Settings after a
    duration override the mode's (`speed` is `forward`)."""
    segments = []
    for k, part in enumerate(p.strip() for p in script.split(",")):
        if not part:
            continue
        words = part.split()
        if len(words) < 2:
            raise ConfigError(f"segment {k + 1} ({part!r}): expected 'MODE DURATION', e.g. 'walk 5s'")
        name, duration, *rest = words
        if name not in MODES:
            raise ConfigError(f"segment {k + 1}: unknown mode {name!r}; modes: {', '.join(MODES)}")
        try:
            seconds = float(duration.removesuffix("s"))
        except ValueError:
            raise ConfigError(f"segment {k + 1}: expected a duration like '5s', found {duration!r}") from None
        if not seconds > 0:
            raise ConfigError(f"segment {k + 1}: the duration must be positive, found {duration!r}")
        overrides = {}
        for setting in rest:
            key, _, value = setting.partition("=")
            key = {"speed": "forward"}.get(key, key)
            if key not in Mode.__dataclass_fields__ or not value:
                raise ConfigError(f"segment {k + 1}: expected KEY=VALUE with KEY one of speed, {', '.join(Mode.__dataclass_fields__)}, found {setting!r}")
            overrides[key] = type(getattr(Mode(), key))(float(value))
        segments.append(Segment(name, seconds, overrides))
    if not segments:
        raise ConfigError("the script is empty")
    return segments


def _rot(yaw: float, v: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _smoothstep(s: float) -> float:
    return s * s * (3.0 - 2.0 * s)


def walk(
    segments: list[Segment],
    rate_hz: float = 120.0,
    body: Body = Body(),
    transition_s: float = 0.35,
) -> dict[str, np.ndarray]:
    """Noise-free Z-up trajectories: `t, base (N,3), base_quat (N,4, xyzw), left, right,
    labels (N,)` for the script. The base's forward axis is its local +x."""
    dt = 1.0 / rate_hz
    n = int(round(sum(s.duration_s for s in segments) * rate_hz))
    out = {k: np.zeros((n, 3)) for k in ("base", "left", "right")}
    quat = np.zeros((n, 4))
    labels = np.empty(n, dtype=object)
    smooth = 1.0 - math.exp(-dt / transition_s)

    yaw, xy = 0.0, np.zeros(2)  # the take is turned to its heading afterwards
    vel = np.zeros(2)  # body-frame forward, sideways
    yaw_rate = cadence = drop = 0.0
    phase = 0.0  # strides; left foot lands at integers, right at half-integers
    bounce = 0.0
    half = body.step_width / 2
    feet = [_Foot(s, np.array([*(_rot(yaw, np.array([0.0, s * half]))), 0.0]), np.zeros(3), np.zeros(3)) for s in (1.0, -1.0)]
    for f in feet:
        f.lift, f.target = f.pos.copy(), f.pos.copy()
    bounds = np.cumsum([0] + [int(round(s.duration_s * rate_hz)) for s in segments])
    squat_clock = ground = sway = gait = 0.0
    squat: Mode | None = None  # the squat in progress, also after its segment
    upright_at = 0
    step_count = 0
    for k in range(n):
        seg_index = int(np.searchsorted(bounds, k, side="right") - 1)
        seg = segments[min(seg_index, len(segments) - 1)]
        mode = body.similar(seg.settings())
        if k == bounds[seg_index]:
            step_count = 0  # steps taken in this segment
        stepping_done = mode.steps and step_count >= mode.steps
        target_cadence = 0.0 if stepping_done else mode.cadence
        on_stairs = mode.tread > 0
        if on_stairs and not stepping_done:
            # On stairs the speed is the tread per step: that keeps feet on the treads.
            target_forward = mode.tread * mode.cadence / 60.0
            target = np.array([target_forward, 0.0])
        else:
            target = np.array([mode.forward, mode.sideways]) if not stepping_done else np.zeros(2)
        vel += smooth * (target - vel)
        yaw_rate += smooth * (mode.yaw_rate - yaw_rate)
        if target_cadence > 0:
            cadence += smooth * (target_cadence - cadence)
        bounce += smooth * (mode.bounce - bounce)
        sway += smooth * (mode.sway - sway)
        if mode.squat_depth:
            squat, squat_clock = mode, squat_clock + dt
            upright_at = math.ceil(squat.squat_hz * squat_clock - 1e-9)  # the cycle count at which it is next upright
        elif squat is not None:  # a squat left part-way: on through its cycle to upright
            squat_clock += dt
            if squat.squat_hz * squat_clock >= upright_at:
                squat, squat_clock = None, 0.0
        drop_target = squat.squat_depth * 0.5 * (1 - math.cos(2 * math.pi * squat.squat_hz * squat_clock)) if squat is not None else 0.0
        drop += smooth * 4 * (drop_target - drop)

        yaw += yaw_rate * dt
        xy = xy + _rot(yaw, vel) * dt
        # Where a stop comes to rest: the commands fall by `smooth` a frame from here.
        ahead_s = dt * (1.0 - smooth) / smooth
        rest_yaw = yaw + yaw_rate * ahead_s
        rest_xy = xy + _rot(yaw, vel) * ahead_s
        place = [rest_xy + _rot(rest_yaw, np.array([0.0, f.side * half])) for f in feet]
        stopping = target_cadence == 0
        unsettled = [stopping and np.linalg.norm((f.target if f.swinging else f.pos)[:2] - p) > SETTLED_M for f, p in zip(feet, place)]
        # Advance the stride phase; stopping, until the feet have reached their resting places.
        any_swing = any(f.swinging for f in feet)
        stepping = target_cadence > 0 or any_swing or any(unsettled)
        if stepping:
            phase += max(cadence, 60.0) / 120.0 * dt
        else:
            cadence += smooth * (0.0 - cadence)

        for i, f in enumerate(feet):
            frac = (phase + 0.5 * i) % 1.0
            stride_s = 120.0 / max(cadence, 60.0)
            duty = f.duty if f.swinging else mode.duty if target_cadence > 0 else 0.6
            in_swing = frac >= duty and (target_cadence > 0 or f.swinging or unsettled[i])
            if in_swing and not f.swinging:
                f.swinging, f.lift, f.duty, f.clearance = True, f.pos.copy(), frac, mode.clearance if target_cadence > 0 else MODES["walk"].clearance
                remaining = (1.0 - frac) * stride_s
                other = feet[1 - i]
                land_yaw = yaw + yaw_rate * remaining
                land_xy = xy + _rot(yaw, vel) * remaining
                ahead = 0.5 * vel * duty * stride_s
                offset = _rot(land_yaw, np.array([ahead[0], ahead[1] + f.side * half]))
                z = other.target[2]
                if mode.rise and not stepping_done and target_cadence > 0:
                    if mode.steps:  # a single step: lead foot off the upper (or lower) foot's level, trail joins it
                        levels = (f.pos[2], other.target[2])
                        z = (max(levels) if mode.rise > 0 else min(levels)) + mode.rise if step_count == 0 else other.target[2]
                    else:
                        z = other.target[2] + mode.rise
                    if on_stairs and mode.steps == 0:
                        # Step over step: one tread beyond the other foot along the heading.
                        fwd = _rot(land_yaw, np.array([1.0, 0.0]))
                        base_xy = other.target[:2] + mode.tread * fwd
                        offset = base_xy - land_xy + _rot(land_yaw, np.array([0.0, f.side * half])) - _rot(land_yaw, np.array([0.0, other.side * half]))
                # A stop's steps, and a single step's trailing foot, land at their resting place.
                closing = stopping or (mode.steps and step_count == mode.steps - 1)
                f.target = np.array([*(place[i] if closing else land_xy + offset), z])
                step_count += 1
            if f.swinging:
                if frac < f.duty and frac < 0.5:  # landed (the phase wrapped)
                    f.swinging, f.pos = False, f.target.copy()
                else:
                    s = min(max((frac - f.duty) / (1.0 - f.duty), 0.0), 1.0)
                    e = _smoothstep(s)
                    top = max(f.lift[2], f.target[2])
                    lift_z = (1 - e) * f.lift[2] + e * f.target[2]
                    arc = math.sin(math.pi * s) * (f.clearance + max(0.0, top - lift_z))
                    f.pos = np.array([*(f.lift[:2] + e * (f.target[:2] - f.lift[:2])), lift_z + arc])

        ground += smooth * (np.mean([f.target[2] if f.swinging else f.pos[2] for f in feet]) - ground)
        moving = cadence > 1.0 and stepping
        gait += smooth * (float(moving) - gait)  # the bounce fades in and out: a stop does not drop the pelvis in one frame
        z = body.pelvis_height + ground - drop + gait * bounce * math.cos(4 * math.pi * phase)
        # Sway: slow, incommensurate sines about the standing pose (sideways, fore-aft, up, yaw).
        tk = k * dt
        sx = sway * (0.6 * math.sin(2 * math.pi * 0.23 * tk) + 0.4 * math.sin(2 * math.pi * 0.71 * tk + 1.0))
        sy = sway * (0.7 * math.sin(2 * math.pi * 0.31 * tk + 2.0) + 0.3 * math.sin(2 * math.pi * 0.97 * tk))
        sway_xy = _rot(yaw, np.array([sx, sy]))
        out["base"][k] = [xy[0] + sway_xy[0], xy[1] + sway_xy[1], z + 0.15 * sway * math.sin(2 * math.pi * 0.43 * tk)]
        out["left"][k] = feet[0].pos + [0, 0, ANKLE_HEIGHT]
        out["right"][k] = feet[1].pos + [0, 0, ANKLE_HEIGHT]
        shown_yaw = yaw + 2.0 * sway * math.sin(2 * math.pi * 0.19 * tk)  # a few degrees of turning to and fro
        quat[k] = [0.0, 0.0, math.sin(shown_yaw / 2), math.cos(shown_yaw / 2)]
        labels[k] = seg.mode
    return {"t": np.arange(n) * dt, "base_quat": quat, "labels": labels, **out}
