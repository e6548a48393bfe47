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


def test_walks_take_their_own_playback_speed():
    """`walk_speed`: a take that only walks and stands (a walk clip's still start and end)
    draws its pace from its own range; a jog and a squat keep theirs."""
    aug = Augmentation(**_PLAIN, speed=(1.1, 1.1), still_speed=(0.8, 0.8), walk_speed=(0.5, 0.5))
    for script, speed in (("stand 1s, walk 3s, stand 1s", 0.5), ("walk 2s, jog 2s", 1.1), ("squat 3s", 0.8)):
        rec, labels = simulate(script, rate_hz=120.0, heading_deg=0.0)
        labels = np.array(["quasi-static" if x == "squat" else x for x in labels], dtype=object)
        a = augment(rec, labels, np.random.default_rng(0), aug)
        assert a.params["speed"] == pytest.approx(speed), script


def test_a_standing_take_may_get_a_staggered_stance_and_a_walk_never():
    aug = Augmentation(scale=(1.0, 1.0), base_up_m=(0.0, 0.0), base_forward_m=(0.0, 0.0), rates_hz=(120.0,), noise_mm=(0.0, 0.0), gaps_per_minute=0.0, stance_m=(0.3, 0.3), stance_probability=1.0)
    for script, moved in (("stand 3s", True), ("walk 3s", False)):
        rec, labels = simulate(script, rate_hz=120.0, heading_deg=0.0)
        a = augment(rec, labels, np.random.default_rng(1), aug)
        assert ("stance_m" in a.params) == moved
        if moved:
            gap = lambda r: np.linalg.norm((r.left - r.right)[100])  # noqa: E731
            assert abs(gap(a.recording) - np.hypot(0.3, gap(rec))) < 0.02


@pytest.mark.parametrize("width", [0.25, -0.08])
def test_a_standing_take_may_stand_wider_or_narrower(width):
    from dataclasses import replace

    aug = Augmentation(scale=(1.0, 1.0), base_up_m=(0.0, 0.0), base_forward_m=(0.0, 0.0), rates_hz=(120.0,), noise_mm=(0.0, 0.0), gaps_per_minute=0.0, stance_m=(0.0, 0.0), stance_probability=1.0)
    rec, labels = simulate("stand 3s", rate_hz=120.0, heading_deg=37.0)
    gap = lambda r: np.linalg.norm((r.left - r.right)[100])  # noqa: E731
    wide = augment(rec, labels, np.random.default_rng(1), replace(aug, stance_width_m=(width, width)))
    assert wide.params["stance_width_m"] == width
    assert gap(wide.recording) == pytest.approx(gap(rec) + width, abs=0.005)  # sideways only, away from (or towards) the other foot
    plain = augment(rec, labels, np.random.default_rng(1), aug)
    assert "stance_width_m" not in plain.params and gap(plain.recording) == pytest.approx(gap(rec), abs=0.005)


def _mirror_expected(features: np.ndarray) -> np.ndarray:
    """A take's features as its mirror image should give them: the feet swapped, the lateral
    components (y) and the rotations about the forward and vertical axes (roll, yaw) negated."""
    names = list(gaitrt.FEATURE_NAMES)
    swap = [names.index(n.replace("left_", "@").replace("right_", "left_").replace("@", "right_")) for n in names]
    negate = np.array([n.endswith("_y") and n != "base_angvel_y" or n in ("base_angvel_x", "base_angvel_z") for n in names])
    return features[:, swap] * np.where(negate, -1.0, 1.0)


def test_a_mirror_image_gives_the_mirrored_features_and_mirrors_back():
    from gaitrt_train.augment import mirrored_take

    rec, labels = simulate("stand 2s, walk 4s, jog 3s, walk 3s", rate_hz=120.0, heading_deg=30.0)
    image, _ = mirrored_take(rec)
    (f0, v0), (f1, v1) = gaitrt.recording_features(rec), gaitrt.recording_features(image)
    assert np.array_equal(v0, v1)
    np.testing.assert_allclose(f1[v1], _mirror_expected(f0)[v0], atol=1e-5)
    back, _ = mirrored_take(image)
    np.testing.assert_allclose(back.left, rec.left, atol=1e-12)
    np.testing.assert_allclose(back.base_quat, rec.base_quat, atol=1e-12)


@pytest.fixture(scope="module")
def turn_and_image():
    """The features of a real Bandai walk turning left and of its mirror image."""
    from gaitrt_train.augment import mirrored_take

    from conftest import data_path

    rec = gaitrt.read_recording(data_path("bandai_namco_motiondataset/dataset-2/data/dataset-2_walk-turn-left_active_001.bvh"))
    return gaitrt.recording_features(rec), gaitrt.recording_features(mirrored_take(rec)[0])


def test_a_real_take_with_its_pelvis_rolling_mirrors_too(turn_and_image):
    """A Bandai walk turning left (the base rolls and pitches as people do): every feature
    but the step metrics (below) is the mirror of the original's."""
    (f0, v0), (f1, v1) = turn_and_image
    names = list(gaitrt.FEATURE_NAMES)
    steps = [names.index(n) for n in ("step_length", "step_height")]
    other = [k for k in range(len(names)) if k not in steps]
    assert np.array_equal(v0, v1) and np.abs(f0[v0][:, names.index("base_angvel_x")]).max() > 0.5  # it does roll
    np.testing.assert_allclose(f1[v1][:, other], _mirror_expected(f0)[v0][:, other], atol=2e-4)


@pytest.mark.xfail(strict=True, reason="known: when both feet come to rest in the same frame the right foot's step wins (extractor.rs), so a mirror image can keep the other foot's step; fixing it changes the features (a FEATURE_VERSION)")
def test_the_step_metrics_of_a_mirror_image_are_the_mirrored_ones(turn_and_image):
    (f0, v0), (f1, v1) = turn_and_image
    np.testing.assert_allclose(f1[v1], _mirror_expected(f0)[v0], atol=2e-4)


def test_augmentation_may_mirror_a_take_and_keeps_its_labels():
    rec, labels = simulate("stand 2s, walk 4s", rate_hz=120.0, heading_deg=0.0)
    a = augment(rec, labels, np.random.default_rng(0), Augmentation(**_PLAIN, mirror_probability=1.0))
    assert a.params["mirrored"] == 1.0 and list(a.labels) == list(labels)
    a_heading = a.params["heading_rad"]
    kept = augment(rec, labels, np.random.default_rng(0), Augmentation(**_PLAIN))
    assert kept.params["mirrored"] == 0.0
    # the image's left foot walks where the original's right foot's image does (same turn)
    from gaitrt.joins import up_vector, yaw_quat
    from gaitrt.sources.rotations import quat_rotate

    turn = yaw_quat(up_vector(rec), a_heading)
    image_of_right = quat_rotate(turn, rec.right * np.array([-1.0, 1.0, 1.0]))
    np.testing.assert_allclose(a.recording.left, image_of_right, atol=1e-9)


def test_a_late_start_drops_the_drawn_time_at_most_half_the_take():
    from gaitrt_train.augment import late_start

    rec, labels = simulate("stand 2s, walk 4s", rate_hz=120.0)
    late, late_labels = late_start(rec, labels, np.random.default_rng(0), (1.0, 1.0))
    assert len(late.t) == len(rec.t) - 120 and late.t[0] == rec.t[120]
    np.testing.assert_array_equal(late.base, rec.base[120:])
    np.testing.assert_array_equal(late.base_quat, rec.base_quat[120:])
    np.testing.assert_array_equal(late.valid, rec.valid[120:])
    assert list(late_labels) == list(labels[120:])
    capped, _ = late_start(rec, labels, np.random.default_rng(0), (60.0, 60.0))
    assert len(capped.t) == len(rec.t) - len(rec.t) // 2  # never past half of it


def test_late_starts_change_only_where_each_copy_begins():
    from dataclasses import replace

    from gaitrt_train.data import Take, synthetic_clips

    rec, labels = simulate("stand 2s, walk 4s", rate_hz=120.0)
    take = Take("walker", "sim", "a", rec, labels)
    aug = Augmentation(**_PLAIN, copies=2)
    plain = synthetic_clips([take], aug, 0, 0, 120.0, use_cache=False)
    late = synthetic_clips([take], replace(aug, start_s=(1.0, 2.0)), 0, 0, 120.0, use_cache=False)
    assert [c.name for c in late] == [c.name for c in plain]
    for p, q in zip(plain, late):
        dropped = len(p.labels) - len(q.labels)
        assert 110 <= dropped <= 250  # 1 to 2 s of the 120 Hz copy (its first frames settle either way)
        assert list(q.labels[-300:]) == list(p.labels[-300:])  # the same draws, the same copy after its start
        # base velocities, long settled; in body units, and the leg-length estimate started again there: within 0.1%
        np.testing.assert_allclose(q.features[-100:, :6], p.features[-100:, :6], rtol=1e-3, atol=1e-5)


def test_a_late_start_range_is_checked():
    from gaitrt.errors import ConfigError

    with pytest.raises(ConfigError, match="start_s"):
        Augmentation(start_s=(2.0, 1.0))
    with pytest.raises(ConfigError, match="start_s"):
        Augmentation(start_s=(-1.0, 1.0))


def test_contact_thresholds_are_drawn_in_their_ranges_and_not_at_all_when_off():
    from gaitrt_train.augment import contact_settings

    rng = np.random.default_rng(0)
    assert contact_settings(Augmentation(), rng) == {}
    assert rng.uniform() == np.random.default_rng(0).uniform()  # no draw when off: older material draws as before
    aug = Augmentation(contact_speed=(1.0, 2.0), contact_height=(0.05, 0.11))
    drawn = [contact_settings(aug, rng) for _ in range(200)]
    speeds, heights = np.array([d["contact_speed"] for d in drawn]), np.array([d["contact_height"] for d in drawn])
    assert speeds.min() >= 1.0 and speeds.max() <= 2.0 and heights.min() >= 0.05 and heights.max() <= 0.11
    assert abs(np.median(speeds) - np.sqrt(2.0)) < 0.1  # log-uniform: the median at the geometric mean


def test_drawn_contact_thresholds_change_only_a_copys_contact_features():
    from dataclasses import replace

    from gaitrt.features import FEATURE_NAMES
    from gaitrt_train.data import TRAINING_FEATURE_SETTINGS, Take, synthetic_clips

    rec, labels = simulate("stand 2s, walk 4s, jog 3s", rate_hz=120.0)
    take = Take("walker", "sim", "a", rec, labels)
    aug = Augmentation(**_PLAIN, copies=2)
    plain = synthetic_clips([take], aug, 0, 0, 120.0, use_cache=False)
    speed, height = TRAINING_FEATURE_SETTINGS["contact_speed"], TRAINING_FEATURE_SETTINGS["contact_height"]
    same = synthetic_clips([take], replace(aug, contact_speed=(speed, speed), contact_height=(height, height)), 0, 0, 120.0, use_cache=False)
    drawn = synthetic_clips([take], replace(aug, contact_speed=(0.8, 0.8), contact_height=(0.05, 0.05)), 0, 0, 120.0, use_cache=False)
    base = [FEATURE_NAMES.index(n) for n in ("base_vel_x", "base_vel_y", "base_vel_z", "base_acc_z")]
    contact = [FEATURE_NAMES.index(n) for n in ("left_contact", "right_contact")]
    for p, s, d in zip(plain, same, drawn):
        np.testing.assert_array_equal(s.features, p.features)  # the training's own thresholds drawn: the very same copy
        assert list(d.labels) == list(p.labels)
        np.testing.assert_array_equal(d.features[:, base], p.features[:, base])  # the same draws of everything else
        assert not np.array_equal(d.features[:, contact], p.features[:, contact])


def test_a_contact_threshold_range_is_checked_and_later_settings_keep_the_cache_names():
    from gaitrt.errors import ConfigError
    from gaitrt_train.augment import described

    with pytest.raises(ConfigError, match="contact_speed"):
        Augmentation(contact_speed=(2.0, 1.0))
    with pytest.raises(ConfigError, match="contact_height"):
        Augmentation(contact_height=(0.0, 0.1))
    assert Augmentation(contact_speed=[1, 2]).contact_speed == (1.0, 2.0)
    # material cached before these settings existed is found under the name it had
    aug = Augmentation(copies=3)
    assert described(aug) == repr(aug).replace(", start_s=(0.0, 0.0), contact_speed=None, contact_height=None, bounce=None", "")
    assert "contact_speed=(1.0, 2.0)" in described(Augmentation(contact_speed=(1.0, 2.0)))


def test_the_bounce_scales_the_pelvis_rise_and_fall_about_its_mean_and_keeps_the_feet():
    from gaitrt_train.augment import bounced

    rec, labels = simulate("walk 4s", rate_hz=120.0, heading_deg=0.0)
    up = np.array([0.0, 1.0, 0.0]) if rec.up == "y" else np.array([0.0, 0.0, 1.0])
    height = lambda r: r.base @ up  # noqa: E731
    middle = slice(120, len(rec) - 120)  # a full moving average either side
    base = bounced(rec.base, up, rec.rate_hz, 3.0)
    swing = lambda h: np.std(h[middle] - np.convolve(h, np.ones(121) / 121, mode="same")[middle])  # noqa: E731
    assert swing(base @ up) == pytest.approx(3.0 * swing(height(rec)), rel=0.1)  # the steps' rise and fall three times as large
    assert np.allclose(base - rec.base, 2.0 * (bounced(rec.base, up, rec.rate_hz, 2.0) - rec.base))  # linear in the factor
    assert np.allclose(base - (base @ up)[:, None] * up, rec.base - height(rec)[:, None] * up)  # only the vertical changes
    assert abs(np.mean((base @ up)[middle]) - np.mean(height(rec)[middle])) < 3e-3  # about its mean (the swing is 5 cm)
    assert np.array_equal(bounced(rec.base, up, rec.rate_hz, 1.0), rec.base)
    holed = rec.base.copy()
    holed[200:210] = np.nan
    out = bounced(holed, up, rec.rate_hz, 2.0)
    assert np.isnan(out[200:210]).all() and np.isfinite(out[:200]).all() and np.isfinite(out[210:]).all()


def test_only_walks_are_bounced_and_nothing_is_drawn_when_off():
    aug = Augmentation(**_PLAIN, bounce=(2.5, 2.5))
    for script, drawn in (("stand 1s, walk 3s, stand 1s", True), ("walk 2s, jog 2s", False), ("squat 3s", False)):
        rec, labels = simulate(script, rate_hz=120.0, heading_deg=0.0)
        labels = np.array(["quasi-static" if x == "squat" else x for x in labels], dtype=object)
        a = augment(rec, labels, np.random.default_rng(0), aug)
        assert ("bounce" in a.params) == drawn, script
    rec, labels = simulate("walk 3s", rate_hz=120.0, heading_deg=0.0)
    off = augment(rec, labels, np.random.default_rng(0), Augmentation(**_PLAIN))
    on = augment(rec, labels, np.random.default_rng(0), aug)
    vertical = lambda r, x: getattr(r, x)[:, 1 if r.up == "y" else 2]  # noqa: E731  (the heading drawn after it turns only the floor's axes)
    assert np.allclose(vertical(on.recording, "left"), vertical(off.recording, "left")) and np.allclose(vertical(on.recording, "right"), vertical(off.recording, "right"))
    gap = lambda r: np.linalg.norm(r.left - r.right, axis=1)  # noqa: E731
    assert np.allclose(gap(on.recording), gap(off.recording))  # the feet as they were
    assert np.std(vertical(on.recording, "base")) > 1.5 * np.std(vertical(off.recording, "base"))
    from gaitrt.errors import ConfigError
    from gaitrt_train.augment import described

    with pytest.raises(ConfigError, match="bounce"):
        Augmentation(bounce=(0.0, 2.0))
    assert "bounce=(0.7, 4.0)" in described(Augmentation(bounce=[0.7, 4.0]))
