"""Walks started from standing and stopped in it, made from a real walk
(`gaitrt_train.starts`), checked against what gait initiation and termination are: the
feet stand side by side before and after, a planted foot stays planted, the first and last
steps are short, the walking speed is reached within the ramp, the cadence is the walk's,
and the labels stand, walk and stand again with undecided switches."""

from __future__ import annotations

import numpy as np
import pytest

from gaitrt.frames import resample_recording
from gaitrt.joins import forward_vector, up_vector
from gaitrt.labels import UNLABELLED

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

from gaitrt_train.starts import StartStopSpec, draw_spec, make_start_stop  # noqa: E402

DT = 1 / 120
SPEC = StartStopSpec(stand_before_s=1.5, stand_after_s=2.0, ramp_up_s=1.2, ramp_down_s=1.0)


@pytest.fixture(scope="module")
def walk(bandai_walk):
    rec, _ = resample_recording(bandai_walk, 120.0)
    return rec, np.array(["walk"] * len(rec), dtype=object)


@pytest.fixture(scope="module")
def made(walk):
    st = make_start_stop(*walk, SPEC)
    assert st is not None
    return st


def _floor(rec, p):
    up = up_vector(rec)
    return p - np.multiply.outer(p @ up, up)


def _speed(rec, p):
    return np.linalg.norm(np.gradient(_floor(rec, p), DT, axis=0), axis=1)


def test_the_take_stands_before_and_after_with_the_feet_side_by_side(made):
    rec = made.recording
    stand_before, stand_after = slice(0, int(1.5 / DT)), slice(len(rec) - int(2.0 / DT), len(rec))
    for part in (stand_before, stand_after):
        assert _speed(rec, rec.base)[part].max() < 0.05  # a postural sway, not a step
        for foot in (rec.left, rec.right):
            assert np.ptp(foot[part], axis=0).max() < 1e-9  # planted
    for i in (0, len(rec) - 1):
        apart = _floor(rec, rec.left[i] - rec.right[i])
        assert abs(apart @ forward_vector(rec, i)) < 0.02  # side by side, not a step apart
        assert np.linalg.norm(apart) == pytest.approx(SPEC.stance_width_m, abs=0.01)


def test_the_walk_between_reaches_the_walks_speed_and_keeps_its_cadence(walk, made):
    rec, t = made.recording, made.recording.t - made.recording.t[0]
    own = np.median(_speed(walk[0], walk[0].base))
    v = _speed(rec, rec.base)
    start = made.first_lift * DT
    steady = (t > start + SPEC.ramp_up_s + 0.3) & (t < made.last_landing * DT - SPEC.ramp_down_s)
    assert steady.any() and np.median(v[steady]) == pytest.approx(own, rel=0.15)
    assert np.median(v[(t > start) & (t < start + 0.3)]) < 0.5 * own  # it sets off slowly
    # The same footfalls as the walk (a cadence kept): every lift-off of the original
    # between the two double supports is one here.
    lifts = lambda p, r: int(np.sum(np.diff((_speed(r, p) > 1.0).astype(int)) == 1))  # noqa: E731
    assert lifts(rec.left, rec) + lifts(rec.right, rec) >= lifts(walk[0].left, walk[0]) + lifts(walk[0].right, walk[0]) - 3


def test_a_planted_foot_stays_planted_and_the_first_step_is_short(walk, made):
    rec = made.recording
    steps = []
    for foot in (rec.left, rec.right):
        slow = _speed(rec, foot) < 0.3
        edges = np.diff(np.concatenate([[0], slow.astype(np.int8), [0]]))
        runs = [(a, b) for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)) if (b - a) * DT >= 0.15]
        for a, b in runs:
            assert np.linalg.norm(_floor(rec, foot[b - 1] - foot[a])) < 0.04  # no slide while standing on it
        steps += [(a, float(np.linalg.norm(_floor(rec, foot[a] - foot[b0 - 1])))) for (_, b0), (a, _) in zip(runs, runs[1:])]
    steps = [length for _, length in sorted(steps)]
    assert len(steps) >= 4
    assert steps[0] < 0.6 * np.median(steps) and steps[-1] < 0.6 * np.median(steps)  # short first and last steps


def test_labels_stand_walk_stand_with_undecided_switches(made):
    lab = made.labels
    assert lab[0] == "stand" and lab[-1] == "stand"
    kinds = [k for i, k in enumerate(lab) if i == 0 or k != lab[i - 1]]
    assert kinds == ["stand", UNLABELLED, "walk", UNLABELLED, "stand"]
    first_walk = int(np.argmax(lab == "walk"))
    assert first_walk * DT == pytest.approx(made.first_lift * DT + 0.2, abs=0.02)  # the margin after the first lift-off
    assert made.recording.metadata["starts_stops"] is True


def test_the_walks_start_and_stop_are_on_the_takes_own_clock(walk):
    rec, labels = walk
    later = type(rec)(t=rec.t + 10.0, base=rec.base, left=rec.left, right=rec.right, base_quat=rec.base_quat, valid=rec.valid, rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    st = make_start_stop(later, labels, SPEC)
    assert st.recording.metadata["walk_start_s"] == pytest.approx(st.recording.t[st.first_lift])
    assert st.recording.metadata["walk_stop_s"] == pytest.approx(st.recording.t[st.last_landing])


def test_a_take_that_cannot_carry_a_start_and_a_stop_is_refused(walk):
    rec, labels = walk
    short = type(rec)(t=rec.t[:150], base=rec.base[:150], left=rec.left[:150], right=rec.right[:150], base_quat=rec.base_quat[:150], valid=rec.valid[:150], rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    assert make_start_stop(short, labels[:150], SPEC) is None  # 1.25 s: no room for two ramps
    gap = rec.valid.copy()
    gap[100] = False
    gapped = type(rec)(t=rec.t, base=rec.base, left=rec.left, right=rec.right, base_quat=rec.base_quat, valid=gap, rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    assert make_start_stop(gapped, labels, SPEC) is None
    long_ramps = StartStopSpec(ramp_up_s=(len(rec) * DT) / 2, ramp_down_s=(len(rec) * DT) / 2)
    assert make_start_stop(rec, labels, long_ramps) is None  # ramps longer than the walk are not shortened to fit


def test_drawn_starts_and_stops_stay_in_the_documented_ranges():
    rng = np.random.default_rng(0)
    for _ in range(200):
        s = draw_spec(rng)
        assert 1.0 <= s.stand_before_s <= 3.0 and 1.0 <= s.stand_after_s <= 3.0 and 0.8 <= s.ramp_up_s <= 1.6 and 0.8 <= s.ramp_down_s <= 1.6 and 0.12 <= s.stance_width_m <= 0.25


def test_start_stop_takes_come_from_walks_only_keep_their_walker_and_are_never_tested(walk):
    from gaitrt_train.data import Take, start_stop_takes

    rec, labels = walk
    walker = Take("w.bvh", "s", "walker", rec, labels, None, ["w.bvh"])
    stander = Take("s.bvh", "s", "stander", rec, np.array(["stand"] * len(rec), dtype=object), None, ["s.bvh"])
    made = start_stop_takes([walker, stander], 2, np.random.default_rng(0))
    assert len(made) == 2 and all(t.group == "walker" and t.parts == ["w.bvh"] for t in made)
    assert start_stop_takes([walker], 0, np.random.default_rng(0)) == []
