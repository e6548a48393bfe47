"""Augmentation (gaitrt-train, the data step before the windows): another person, another
placement, another speed and direction, with the labels carried along."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

import gaitrt  # noqa: E402
from gaitrt.simulate import simulate  # noqa: E402
from gaitrt_train.augment import Augmentation, augment  # noqa: E402


def test_augmentation_changes_the_person_and_carries_the_labels():
    rec, labels = simulate("stand 2s, walk 4s", rate_hz=120.0)
    aug = Augmentation(scale=(1.2, 1.2), base_up_m=(0.1, 0.1), base_forward_m=(0.0, 0.0), rates_hz=(120.0,), noise_mm=(0.0, 0.0), gaps_per_minute=0.0)
    out = augment(rec, labels, np.random.default_rng(0), aug).recording
    assert out.duration_s == pytest.approx(rec.duration_s * np.sqrt(1.2), abs=0.02)  # dynamically similar: slower
    lab = augment(rec, labels, np.random.default_rng(0), aug).labels
    assert list(lab[:10]) == ["stand"] * 10 and lab[-1] == "walk"
    height = lambda r: np.median(r.base[:120, 1] - (r.left[:120, 1] + r.right[:120, 1]) / 2)  # noqa: E731
    assert height(out) == pytest.approx(1.2 * (height(rec) + 0.1), abs=0.01)  # raised 10 cm, then scaled


_PLAIN = dict(scale=(1.0, 1.0), base_up_m=(0.0, 0.0), base_forward_m=(0.0, 0.0), rates_hz=(120.0,), noise_mm=(0.0, 0.0), gaps_per_minute=0.0)


def test_a_reversed_walk_walks_backwards_with_its_labels_reversed():
    rec, labels = simulate("stand 2s, walk 4s", rate_hz=120.0, heading_deg=0.0)
    a = augment(rec, labels, np.random.default_rng(0), Augmentation(**_PLAIN, reverse_probability=1.0))
    assert a.params["reversed"] == 1.0
    assert list(a.labels[:10]) == ["walk"] * 10 and list(a.labels[-10:]) == ["stand"] * 10
    assert np.all(np.diff(a.recording.t) > 0) and a.recording.duration_s == pytest.approx(rec.duration_s, abs=0.02)
    forward = lambda r: np.nanmean(gaitrt.recording_features(r)[0][300:500, 0])  # noqa: E731  base_vel_x while walking
    assert forward(rec) > 0.5 and forward(a.recording) < -0.5  # the same facing, travelling backwards
    kept = augment(rec, labels, np.random.default_rng(0), Augmentation(**_PLAIN))
    assert kept.params["reversed"] == 0.0 and list(kept.labels[:10]) == ["stand"] * 10


def test_a_reversed_climb_is_labelled_a_descent():
    from gaitrt.joins import up_vector
    from gaitrt_train.augment import reversed_take

    rec, labels = simulate("walk 2s, stairs-up 5s, walk 2s", rate_hz=120.0, heading_deg=0.0)
    back, back_labels, _ = reversed_take(rec, labels)
    up = up_vector(rec)
    on = back_labels == "stairs-down"
    assert on.sum() == (labels == "stairs-up").sum() and "stairs-up" not in set(back_labels.tolist())
    height = back.base @ up
    assert height[np.flatnonzero(on)[-1]] < height[np.flatnonzero(on)[0]] - 0.3  # the pelvis goes down where it says so
    _, swapped, _ = reversed_take(rec, np.array(["step-down"] * len(rec), dtype=object))
    assert set(swapped.tolist()) == {"step-up"}


def test_playback_speed_shortens_the_take_and_speeds_the_walk():
    rec, labels = simulate("walk 4s", rate_hz=120.0, heading_deg=0.0)
    a = augment(rec, labels, np.random.default_rng(0), Augmentation(**_PLAIN, speed=(1.25, 1.25)))
    assert a.params["speed"] == pytest.approx(1.25) and a.recording.duration_s == pytest.approx(rec.duration_s / 1.25, abs=0.02)
    travelled = lambda r: np.linalg.norm(r.base[-1] - r.base[0])  # noqa: E731
    assert travelled(a.recording) == pytest.approx(travelled(rec), rel=0.02)  # the same path, in less time


def test_still_takes_take_their_own_playback_speed():
    """`still_speed`: a squat played at half its pace (people squat slower than HDM05's
    one-second repetitions); a walk keeps `speed`."""
    aug = Augmentation(**_PLAIN, speed=(1.1, 1.1), still_speed=(0.5, 0.5))
    for script, labels_of, speed in (("squat 4s", "quasi-static", 0.5), ("walk 4s", None, 1.1)):
        rec, labels = simulate(script, rate_hz=120.0, heading_deg=0.0)
        labels = np.array([labels_of] * len(rec), dtype=object) if labels_of else labels
        a = augment(rec, labels, np.random.default_rng(0), aug)
        assert a.params["speed"] == pytest.approx(speed) and a.recording.duration_s == pytest.approx(rec.duration_s / speed, abs=0.02)


def test_a_standing_take_may_get_a_staggered_stance_and_a_walk_never():
    aug = Augmentation(scale=(1.0, 1.0), base_up_m=(0.0, 0.0), base_forward_m=(0.0, 0.0), rates_hz=(120.0,), noise_mm=(0.0, 0.0), gaps_per_minute=0.0, stance_m=(0.3, 0.3), stance_probability=1.0)
    for script, moved in (("stand 3s", True), ("walk 3s", False)):
        rec, labels = simulate(script, rate_hz=120.0, heading_deg=0.0)
        a = augment(rec, labels, np.random.default_rng(1), aug)
        assert ("stance_m" in a.params) == moved
        if moved:
            gap = lambda r: np.linalg.norm((r.left - r.right)[100])  # noqa: E731
            assert abs(gap(a.recording) - np.hypot(0.3, gap(rec))) < 0.02
