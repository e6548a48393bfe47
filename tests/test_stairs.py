"""Stairs and single steps made from a real level walk (`gaitrt_train.stairs`), checked
against what stair gait is: the feet stand on treads one riser apart, the pelvis rises one
riser a step, a footfall advances one tread, the cadence drops to stair cadence (published:
about 80 to 105 steps/min), stance stays about 60 to 70% of the cycle, and the labels cover
the stairs with undecided margins."""

from __future__ import annotations

import numpy as np
import pytest

from gaitrt.frames import resample_recording
from gaitrt.joins import up_vector
from gaitrt.labels import UNLABELLED

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

from gaitrt_train.stairs import MATERIALS, PLACES, STOP_S, StairSpec, draw_spec, fallback_places, make_stairs  # noqa: E402

DT = 1 / 120


@pytest.fixture(scope="module")
def walk(bandai_walk):
    rec, _ = resample_recording(bandai_walk, 120.0)
    return rec, np.array(["walk"] * len(rec), dtype=object)


def _footfalls(rec):
    """(start, end, foot, lowest height, mean position) of every stance, found by speed
    alone (the treads are at other heights)."""
    up = up_vector(rec)
    out = []
    for k, foot in enumerate((rec.left, rec.right)):
        slow = np.linalg.norm(np.gradient(foot, DT, axis=0), axis=1) < 1.0
        edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            if (b - a) * DT >= 0.1:
                out.append((a, b, k, float(np.min(foot[a:b] @ up)), foot[a:b].mean(0)))
    return sorted(out, key=lambda z: z[0]), up


@pytest.mark.parametrize("material", MATERIALS)
@pytest.mark.parametrize("direction", [1, -1])
def test_a_staircase_from_a_real_walk_has_the_gait_of_stairs(walk, direction, material):
    rec, labels = walk
    spec = StairSpec(direction, 5, 0.17, 0.28, slow=1.2, approach_s=1.0)
    st = make_stairs(rec, labels, spec, material=material)
    assert st is not None
    out = st.recording
    falls, up = _footfalls(out)
    ground = falls[0][3]
    levels = np.array([z[3] - ground for z in falls]) / (direction * spec.riser)
    assert np.allclose(levels, np.round(levels), atol=0.06)  # every stance on a tread (within 1 cm)
    assert sorted(set(np.round(levels).astype(int))) == list(range(spec.steps + 1))  # every tread used
    rise = np.median(out.base[-60:] @ up) - np.median(out.base[:60] @ up)
    assert rise == pytest.approx(direction * spec.steps * spec.riser, abs=0.03)
    on = np.flatnonzero(st.labels == spec.label)
    a, b = on[0], on[-1]
    assert np.array_equal(on, np.arange(a, b + 1))  # one run of stairs
    assert set(st.labels[a - 24 : a]) == {UNLABELLED} and set(st.labels[b + 1 : b + 25]) == {UNLABELLED}
    # The first landing on a tread, which a detection delay counts from: the first stance
    # one riser off the floor starts then (found here by speed alone, the ankle slowing
    # under 1 m/s; the synthesis also wants it near its stance height: about 0.1 s later).
    first_tread = next(z for z in falls if abs(z[3] - ground) > spec.riser / 2)
    assert 0 <= out.metadata["first_tread_s"] - out.t[first_tread[0]] < 0.15
    inside = [z for z in falls if a <= z[0] <= b]
    flat = lambda p: p - (p @ up) * up  # noqa: E731
    steps = [np.linalg.norm(flat(q[4] - p[4])) for p, q in zip(inside, inside[1:-1])]
    assert np.median(steps) == pytest.approx(spec.tread, abs=0.04)  # a footfall a tread
    cadence = (len(inside) - 1) / ((inside[-1][0] - inside[0][0]) * DT) * 60
    assert 70 < cadence < 110
    stance = [sum(max(0, min(y, b) - max(x, a)) for x, y, k, *_ in falls if k == foot) / (b - a) for foot in (0, 1)]
    assert all(0.55 < s < 0.8 for s in stance)


def test_step_to_step_puts_both_feet_on_every_tread(walk):
    rec, labels = walk
    st = make_stairs(rec, labels, StairSpec(1, 3, 0.17, 0.28, step_to_step=True, slow=1.2, approach_s=1.0))
    falls, _ = _footfalls(st.recording)
    treads = np.round(np.array([z[3] - falls[0][3] for z in falls]) / 0.17).astype(int)
    for k in (1, 2, 3):
        assert {z[2] for z, tr in zip(falls, treads) if tr == k} == {0, 1}  # both feet stood on tread k


def test_a_single_step_is_labelled_a_step_and_the_walk_goes_on(walk):
    rec, labels = walk
    st = make_stairs(rec, labels, StairSpec(-1, 1, 0.2, 0.28, slow=1.0, approach_s=1.0))
    assert st.spec.label == "step-down"
    names = set(st.labels.tolist())
    assert names == {"walk", "step-down", UNLABELLED}
    frames = np.count_nonzero(st.labels == "step-down") * DT
    assert 0.3 < frames < 1.5  # from the lift-off of the first foot to both feet down below


def _held(rec, labels, before_s=0.0, after_s=0.0):
    """The walk from a frame to a frame with both feet on the ground, each
    held `before_s` (`after_s`) seconds: a walk that starts (stops) standing, labelled
    stand there."""
    speed = np.maximum(*(np.linalg.norm(np.gradient(f, DT, axis=0), axis=1) for f in (rec.left, rec.right)))
    third = len(rec) // 3  # double support: the frame where the faster foot is slowest
    a = int(np.argmin(speed[:third])) if before_s else 0
    b = len(rec) - third + int(np.argmin(speed[-third:])) if after_s else len(rec) - 1
    head, tail = int(round(before_s / DT)), int(round(after_s / DT))
    index = np.concatenate([np.full(head, a), np.arange(a, b + 1), np.full(tail, b)])
    held = type(rec)(
        t=np.arange(len(index)) * DT, base=rec.base[index], left=rec.left[index], right=rec.right[index], base_quat=rec.base_quat[index],
        valid=rec.valid[index], rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis,
    )
    lab = np.asarray(labels, dtype=object)[index]
    lab[:head], lab[len(index) - tail :] = "stand", "stand"
    return held, lab


@pytest.mark.parametrize("direction", [1, -1])
def test_a_single_step_where_the_walk_stops_ends_standing_on_the_new_level(walk, direction):
    rec, labels = _held(*walk, after_s=1.5)
    st = make_stairs(rec, labels, StairSpec(direction, 1, 0.2, 0.28, slow=1.0, at="stop"))
    assert st is not None and st.recording.metadata["stairs_at"] == "stop"
    out = st.recording  # slow=1: on the walk's own clock, so frame by frame
    for new, old in ((out.left, rec.left), (out.right, rec.right)):  # both feet a riser up (down) from where they walked
        lift = (new - old) @ up_vector(rec)
        assert lift[0] == pytest.approx(0, abs=1e-6) and lift[-1] == pytest.approx(direction * 0.2, abs=1e-6)
    on = np.flatnonzero(st.labels == st.spec.label)
    assert len(on) and np.array_equal(on, np.arange(on[0], on[-1] + 1))
    assert out.t[-1] - out.t[on[-1]] > 1.0  # the standing after it keeps the walk's labels
    assert st.labels[-1] == "stand" and "walk" in set(st.labels[: on[0]].tolist())


@pytest.mark.parametrize("direction", [1, -1])
def test_a_single_step_where_the_walk_starts_is_its_first_step_from_standing(walk, direction):
    rec, labels = _held(*walk, before_s=1.5)
    st = make_stairs(rec, labels, StairSpec(direction, 1, 0.2, 0.28, slow=1.0, at="start"))
    assert st is not None
    out = st.recording  # slow=1: on the walk's own clock, so frame by frame
    for new, old in ((out.left, rec.left), (out.right, rec.right)):  # standing on the old level, walking on the new one
        lift = (new - old) @ up_vector(rec)
        assert lift[0] == pytest.approx(0, abs=1e-6) and lift[-1] == pytest.approx(direction * 0.2, abs=1e-6)
    on = np.flatnonzero(st.labels == st.spec.label)
    assert st.labels[0] == "stand" and 1.5 < out.t[on[0]] < 2.0  # from the first lift-off
    after_hold = [j for j, (a, _, _) in enumerate(st.footfalls) if a > round(1.5 / DT)]
    assert st.first == after_hold[0]  # the first landing after standing is the one on the tread


def test_a_walk_that_does_not_start_or_stop_standing_carries_a_step_only_mid_walk(walk):
    rec, labels = walk  # the Bandai walk is cut from a longer capture: it walks from its first frame to its last
    for at in ("start", "stop"):
        assert make_stairs(rec, labels, StairSpec(1, 1, 0.2, 0.28, at=at)) is None
        assert fallback_places(at) == (at, {"start": "stop", "stop": "start"}[at], "walk")
    assert make_stairs(rec, labels, StairSpec(1, 1, 0.2, 0.28, at="walk")) is not None
    short, lab = _held(rec, labels, after_s=STOP_S / 2)  # a pause shorter than a stop
    assert make_stairs(short, lab, StairSpec(1, 1, 0.2, 0.28, at="stop")) is None


def test_stair_takes_put_single_steps_where_the_walk_starts_or_stops_when_asked_and_it_can(walk):
    from gaitrt_train.data import Take, stair_takes

    rec, labels = _held(*walk, before_s=1.5, after_s=1.5)
    takes = [Take(f"w{k}.bvh", "s", "walker", rec, labels, None, [f"w{k}.bvh"]) for k in range(12)]
    made = stair_takes(takes, 0, 1, np.random.default_rng(1), places=PLACES)
    assert {t.recording.metadata["stairs_at"] for t in made} == set(PLACES)
    assert {t.recording.metadata["stairs_at"] for t in stair_takes(takes, 0, 1, np.random.default_rng(1))} == {"walk"}  # the default
    plain = stair_takes([Take("w.bvh", "s", "walker", *walk, None, ["w.bvh"])] * 6, 0, 1, np.random.default_rng(1), places=PLACES)
    assert {t.recording.metadata["stairs_at"] for t in plain} == {"walk"}  # every drawn place falls back to mid-walk


def test_a_take_that_cannot_carry_stairs_is_refused(walk):
    rec, labels = walk
    assert make_stairs(rec, labels, StairSpec(1, 40, 0.17, 0.28), material=2) is None  # more treads than footfalls (3 fits them)
    still = type(rec)(t=rec.t, base=rec.base[:1].repeat(len(rec), 0), left=rec.left[:1].repeat(len(rec), 0), right=rec.right[:1].repeat(len(rec), 0), base_quat=rec.base_quat, valid=rec.valid, rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    assert make_stairs(still, labels, StairSpec(1, 3, 0.17, 0.28)) is None  # nobody walks
    with pytest.raises(ValueError, match=r"stairs material 4: one of \(2, 3\)"):
        make_stairs(rec, labels, StairSpec(1, 3, 0.17, 0.28), material=4)


def test_a_staircase_fitted_to_a_short_walk_gets_the_treads_it_has_footfalls_for(walk):
    rec, labels = walk
    st = make_stairs(rec, labels, StairSpec(1, 40, 0.17, 0.28), material=3)
    assert st is not None and 3 <= st.spec.steps < 40
    falls, up = _footfalls(st.recording)
    levels = np.round(np.array([z[3] - falls[0][3] for z in falls]) / 0.17).astype(int)
    assert levels.max() == st.spec.steps  # the last tread reached, then the landing
    assert make_stairs(rec, labels, StairSpec(1, 1, 0.2, 0.28), material=3).spec.steps == 1  # a single step stays one
    n = len(rec) // 3  # too few footfalls for MIN_FITTED_STEPS treads
    short = type(rec)(t=rec.t[:n], base=rec.base[:n], left=rec.left[:n], right=rec.right[:n], base_quat=rec.base_quat[:n], valid=rec.valid[:n], rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    assert make_stairs(short, labels[:n], StairSpec(1, 40, 0.17, 0.28, approach_s=0.5), material=3) is None


def _turned_back(rec, labels, at: int):
    """The walk up to frame `at`, then back the way it came (the same frames backwards:
    every position continuous, the path retraced over the stairs)."""
    index = np.concatenate([np.arange(at + 1), np.arange(at - 1, -1, -1)])
    t = np.arange(len(index)) / rec.rate_hz
    back = type(rec)(t=t, base=rec.base[index], left=rec.left[index], right=rec.right[index], base_quat=rec.base_quat[index], valid=rec.valid[index], rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    return back, np.asarray(labels, dtype=object)[index]


@pytest.mark.parametrize("direction", [1, -1])
def test_a_walk_that_turns_back_is_cut_where_it_comes_back_over_the_stairs(walk, direction):
    rec, labels = walk
    spec = StairSpec(direction, 3, 0.17, 0.28, slow=1.0, approach_s=1.0)
    straight = make_stairs(rec, labels, spec, material=3)
    ends = straight.footfalls[straight.first + spec.steps][1]  # the trailing foot's stance on the landing ends
    turned, back_labels = _turned_back(rec, labels, min(len(rec) - 1, ends + 60))
    assert make_stairs(turned, back_labels, spec, material=2) is None  # the whole take is not straight
    st = make_stairs(turned, back_labels, spec, material=3)
    assert st is not None
    assert st.recording.t[-1] - st.recording.t[0] < turned.t[-1] - 1.0  # cut where it comes back
    falls, up = _footfalls(st.recording)
    levels = np.array([z[3] - falls[0][3] for z in falls]) / (direction * spec.riser)
    assert np.allclose(levels, np.round(levels), atol=0.06)  # every stance on a tread or a landing, none pressed wrong
    assert np.round(levels).max() == spec.steps and np.all(np.diff(np.round(levels)) >= -1)
    landing = [z[4] for z, lv in zip(falls, np.round(levels)) if lv == spec.steps]
    ahead = landing[0] - falls[0][4]
    ahead -= (ahead @ up) * up
    along = [(p - landing[0]) @ ahead / np.linalg.norm(ahead) for p in landing]
    assert min(along) > -0.1  # no footfall of the walk back stands on the landing's level above the treads


def test_drawn_staircases_stay_in_the_documented_ranges():
    rng = np.random.default_rng(0)
    for _ in range(200):
        s = draw_spec(rng)
        assert 3 <= s.steps <= 15 and 0.15 <= s.riser <= 0.20 and 0.25 <= s.tread <= 0.32 and 1.1 <= s.slow <= 1.35
        one = draw_spec(rng, single=True)
        assert one.steps == 1 and one.label in ("step-up", "step-down") and one.at == "walk"
        assert draw_spec(rng, single=True, places=PLACES).at in PLACES


def test_stair_takes_come_from_walks_only_and_keep_their_walker(walk):
    from gaitrt_train.data import Take, stair_takes

    rec, labels = walk
    walker = Take("w.bvh", "s", "walker", rec, labels, None, ["w.bvh"])
    stander = Take("s.bvh", "s", "stander", rec, np.array(["stand"] * len(rec), dtype=object), None, ["s.bvh"])
    made = stair_takes([walker, stander], 2, 1, np.random.default_rng(0))
    assert made and all(t.group == "walker" and t.parts == ["w.bvh"] for t in made)  # never split from its walker
    kinds = {str(x) for t in made for x in t.labels} - {"walk", UNLABELLED}
    assert kinds and kinds <= {"stairs-up", "stairs-down", "step-up", "step-down"}
    assert stair_takes([walker], 0, 0, np.random.default_rng(0)) == []


@pytest.mark.parametrize("direction", [1, -1])
def test_the_features_show_a_climbed_or_descended_step_soon_after_the_landing(walk, direction):
    import gaitrt
    from gaitrt.features import FEATURE_NAMES
    from gaitrt_train.data import TRAINING_FEATURE_SETTINGS

    rec, labels = walk
    spec = StairSpec(direction, 5, 0.17, 0.28, slow=1.2, approach_s=1.0)
    out = make_stairs(rec, labels, spec).recording
    land = int(np.searchsorted(out.t, out.metadata["first_tread_s"]))
    f, _ = gaitrt.recording_features(out, gaitrt.config_for(out, units="si", **TRAINING_FEATURE_SETTINGS))
    step = f[:, FEATURE_NAMES.index("step_height")]
    assert np.all(np.abs(step[land - 48 : land]) < 0.03)  # level walking before the stairs
    shown = land + np.flatnonzero(direction * step[land:] > spec.riser * 0.8)[0]  # the first footprint on a tread
    assert (shown - land) * DT < 0.4
    assert direction * np.median(step[shown : shown + 120]) == pytest.approx(spec.riser, abs=0.03)  # one riser a step



@pytest.mark.parametrize("direction", [1, -1])
def test_the_swing_foot_goes_over_every_nosing_not_through_the_riser(walk, direction):
    """Foot clearance, step over step: as the swinging ankle crosses a tread's front edge
    (the treads one `tread` apart from half way between the last level footfall and the
    first on a tread) it is at its stance height over the higher of the two treads, or
    above (within 3 cm: an ankle joint, not the sole, and the walk's own swing height). A
    climbing foot passing the tread its other foot stands on was 8 to 10 cm below that
    before the synthesis took the nosings into account."""
    rec, labels = walk
    spec = StairSpec(direction, 6, 0.18, 0.28, slow=1.2, approach_s=1.0)
    out = make_stairs(rec, labels, spec).recording
    falls, up = _footfalls(out)
    ground = falls[0][3]
    tread = [round((z[3] - ground) / (direction * spec.riser)) for z in falls]
    flat = lambda p: p - np.multiply.outer(p @ up, up)  # noqa: E731
    travel = flat(out.base[-1] - out.base[0])
    d = travel / np.linalg.norm(travel)
    first = tread.index(1)
    start = (flat(falls[first - 1][4]) @ d + flat(falls[first][4]) @ d) / 2
    level = lambda k: direction * k * spec.riser  # noqa: E731
    clearances = []
    for foot, position in enumerate((out.left, out.right)):
        u, height = flat(position) @ d, position @ up - ground
        stance = np.median([z[3] - ground for z, k in zip(falls, tread) if z[2] == foot and k == 0])
        for k in range(1, spec.steps + 1):
            edge = start + (k - 1) * spec.tread
            for c in np.flatnonzero((u[:-1] < edge) & (u[1:] >= edge)):
                clearances.append(height[c] - stance - max(level(k - 1), level(k)))
    assert len(clearances) >= 2 * spec.steps - 2  # every foot over (nearly) every edge
    assert min(clearances) > -0.03


@pytest.mark.parametrize("material", MATERIALS)
def test_the_configured_stairs_material_makes_the_training_stairs_and_names_their_cache(monkeypatch, tmp_path, material):
    import gaitrt_train.data as data
    from gaitrt_train.augment import Augmentation

    seen = []
    monkeypatch.setattr(data, "stair_takes", lambda takes, stairs, steps, rng, places, m: seen.append(m) or [])
    monkeypatch.setenv("GAITRT_CACHE", str(tmp_path))
    data.synthetic_clips([], Augmentation(), 0, 0, 120.0, stairs=2, steps=1, stairs_material=material)
    assert seen == [material]
    assert len(list(tmp_path.glob("synthetic-*.pkl"))) == 1
    data.synthetic_clips([], Augmentation(), 0, 0, 120.0, stairs=2, steps=1, stairs_material=5 - material)  # the other material: its own cache
    assert len(list(tmp_path.glob("synthetic-*.pkl"))) == 2


def test_climbs_made_from_walks_that_stop_end_standing_on_the_new_level(walk):
    """`[augment] stair_starts`: staircases and steps made from the made start-stop walks,
    the steps where the walk stops: the feet end a riser (a flight) up or down, standing."""
    from gaitrt_train.data import Take, stair_takes, start_stop_takes

    rec, labels = walk
    started = start_stop_takes([Take("w.bvh", "s", "walker", rec, labels, None, ["w.bvh"])], 1, np.random.default_rng(0))
    assert started and started[0].labels[-1] == "stand"
    made = stair_takes(started, 1, 1, np.random.default_rng(4), ("stop",))
    assert {t.labels[-1] for t in made} == {"stand"} and all(t.group == "walker" for t in made)
    step = [t for t in made if t.name.endswith(("step-up1", "step-down1"))]
    assert step and step[0].recording.metadata["stairs_at"] == "stop"
    for t in made:
        out, up = t.recording, up_vector(t.recording)
        climbed = [(f[-1] - f[0]) @ up for f in (out.left, out.right)]
        assert min(abs(c) for c in climbed) > 0.14 and np.sign(climbed[0]) == np.sign(climbed[1])  # both feet up (down) at the end


def test_climbs_from_walks_that_stop_are_asked_for_by_the_config_and_name_their_cache(monkeypatch, tmp_path):
    import gaitrt_train.data as data
    from gaitrt_train.augment import Augmentation

    seen = []
    monkeypatch.setattr(data, "stair_takes", lambda takes, stairs, steps, rng, places, m: seen.append((stairs, steps, places)) or [])
    monkeypatch.setenv("GAITRT_CACHE", str(tmp_path))
    data.synthetic_clips([], Augmentation(), 0, 0, 120.0, stairs=2, steps=1, starts=1)
    assert seen == [(2, 1, ("walk",))]
    data.synthetic_clips([], Augmentation(), 0, 0, 120.0, stairs=2, steps=1, starts=1, stair_starts=1)
    assert seen[1:] == [(2, 1, ("walk",)), (1, 1, ("stop",))]  # the real walks' climbs, then those of the walks made to stop
    assert len(list(tmp_path.glob("synthetic-*.pkl"))) == 2  # its own cache
