"""The SIMULATED walker: gait parameters come out as asked, labels line up with the motion,
realism switches do what they say. Measured through the feature extractor, like real data."""

from __future__ import annotations

import numpy as np
import pytest

import gaitrt
from gaitrt import FEATURE_NAMES
from gaitrt.simulate import Realism, parse_script, simulate, write_simulated

RATE = 120.0


def col(name):
    return FEATURE_NAMES.index(name)


@pytest.fixture(scope="module")
def take():
    rec, labels = simulate("stand 2s, walk 6s, jog 5s, stand 2s, stairs-up 5s, stand 2s, squat 4s, walk-backward 4s", rate_hz=RATE)
    f, v = gaitrt.recording_features(rec)
    return rec, labels, f, v


def settled(labels, mode, skip_s=1.0):
    """Frames of `mode` at least `skip_s` after its segment started (the transition is over)."""
    idx = np.flatnonzero(labels == mode)
    start = idx[0]
    return idx[idx >= start + int(skip_s * RATE)]


def strikes_per_minute(f, frames):
    contact = f[frames, col("left_contact")] > 0.5
    strikes = np.count_nonzero(np.diff(contact.astype(int)) == 1)
    return 2 * strikes / (len(frames) / RATE) * 60  # both feet step: cadence = 2 x left strikes


@pytest.mark.parametrize("mode, speed, cadence", [("walk", 1.3, 110), ("jog", 2.6, 165)])
def test_speed_and_cadence_come_out_as_asked(take, mode, speed, cadence):
    rec, labels, f, v = take
    frames = settled(labels, mode)
    assert np.median(f[frames, col("base_vel_x")]) == pytest.approx(speed, rel=0.03)
    assert strikes_per_minute(f, frames) == pytest.approx(cadence, rel=0.1)
    assert np.median(f[frames, col("step_length")]) == pytest.approx(speed / (cadence / 60), rel=0.05)


def test_stair_rise_and_tread_come_out_of_the_step_metrics(take):
    rec, labels, f, v = take
    frames = settled(labels, "stairs-up")
    assert np.median(f[frames, col("step_height")]) == pytest.approx(0.17, abs=0.01)
    assert np.median(f[frames, col("step_length")]) == pytest.approx(0.28, abs=0.02)


def test_jogging_has_flight_and_walking_double_support(take):
    rec, labels, f, v = take
    phase = f[:, col("support_phase")]
    assert np.mean(phase[settled(labels, "jog")] == 2) > 0.2
    walk = phase[settled(labels, "walk")]
    assert np.mean(walk == 1) > 0.1 and np.mean(walk == 2) == 0


def test_labels_line_up_with_the_motion(take):
    rec, labels, f, v = take
    speed = np.abs(f[:, col("base_vel_x")])
    switch = np.flatnonzero((labels[1:] == "walk") & (labels[:-1] == "stand"))[0] + 1
    assert speed[switch - 1] < 0.05 and speed[switch + int(RATE)] > 0.9  # moving within 1 s of the label
    assert np.all(speed[settled(labels, "stand", skip_s=1.5)[:50]] < 0.1)
    squat = settled(labels, "squat", skip_s=0.0)
    assert rec.base[squat, 1].min() < rec.base[squat[0], 1] - 0.3  # Y-up: the pelvis drops
    assert np.median(f[settled(labels, "walk-backward"), col("base_vel_x")]) < -0.6


@pytest.mark.parametrize("first, then", [("jog", "stand"), ("jog", "walk"), ("walk", "jog"), ("stand", "jog"), ("jog", "squat"), ("jog", "stairs-down"), ("stairs-up", "stand"), ("walk", "stand")])
def test_a_mode_switch_moves_no_body_faster_than_the_gaits_on_either_side(first, then):
    """A swing in progress when the mode switches runs on to its landing (it used to jump to
    it in one frame, up to 0.7 m: the duty factor changed under it), and the pelvis' bounce
    fades out when the walker stops (it dropped by up to 3 cm in one frame)."""
    def peak(script):
        rec, _ = simulate(script, rate_hz=RATE, up="z")
        feet = max(np.linalg.norm(np.diff(p, axis=0), axis=1).max() for p in (rec.left, rec.right))
        return feet * RATE, np.abs(np.diff(rec.base[:, 2])).max() * RATE

    steady = [peak(f"{m} 4s") for m in (first, then)]
    for offset in range(0, 60, 7):  # the switch at several points of the stride
        feet, rise = peak(f"{first} {3 + offset / RATE}s, {then} 3s")
        assert feet <= 1.25 * max(f for f, _ in steady), (offset, feet, steady)  # the jumps were 2.4 to 9 times
        assert rise <= 1.05 * max(r for _, r in steady) + 0.25, (offset, rise, steady)  # m/s: the stop adds no drop


@pytest.mark.parametrize("moving", ["walk", "jog", "walk-backward", "turn-left", "sideways-right"])
@pytest.mark.parametrize("offset", [0, 23, 41])
def test_a_stop_ends_on_both_feet_side_by_side_under_the_pelvis(moving, offset):
    """People end a walk or a run in one or two steps that bring the feet side by side under
    the body (Jaeger and Vanitchatchavan 1992), wherever in the stride the stop comes. The
    walker used to freeze its feet where they were and let the pelvis drift on: 0.7 to 0.95 m
    between the feet, the pelvis up to 0.5 m ahead of them."""
    rec, labels = simulate(f"{moving} {4 + offset / RATE}s, stand 4s", rate_hz=RATE, up="z")
    stop = np.flatnonzero(labels == "stand")[0]
    left, right, base = rec.left[-1], rec.right[-1], rec.base[-1]
    yaw = 2 * np.arctan2(rec.base_quat[-1, 2], rec.base_quat[-1, 3])
    forward = np.array([np.cos(yaw), np.sin(yaw)])
    apart = left[:2] - right[:2]
    assert abs(apart @ forward) < 0.08  # side by side, not one ahead
    assert 0.08 < np.linalg.norm(apart) < 0.25  # about the step width apart
    assert np.linalg.norm(base[:2] - (left[:2] + right[:2]) / 2) < 0.08  # the pelvis over them
    last_move = max(np.flatnonzero(np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-4).max() for p in (rec.left, rec.right))
    assert (last_move - stop) / RATE < 2.0  # within two strides of the stop (a swing under way runs on to its footprint first)


@pytest.mark.parametrize("step", ["step-up", "step-down"])
def test_a_single_step_ends_with_both_feet_on_the_new_level_side_by_side(step):
    """The trailing foot joins the lead one beside it (it used to land 0.54 m past it)."""
    rec, _ = simulate(f"stand 1s, {step} 3s, stand 2s", rate_hz=RATE, up="z")
    left, right, base = rec.left[-1], rec.right[-1], rec.base[-1]
    assert left[2] == pytest.approx(right[2]) and abs(left[2] - rec.left[0, 2]) == pytest.approx(0.2)
    assert abs(left[0] - right[0]) < 0.08 and np.linalg.norm(base[:2] - (left[:2] + right[:2]) / 2) < 0.08


@pytest.mark.parametrize("squat_s", [2.0, 3.0, 3.5, 6.0])
def test_a_squat_left_at_any_depth_rises_at_the_squats_own_pace(squat_s):
    """A squat stopped at its lowest point rose at up to 3.8 m/s; a person rises as they sank,
    and one left upright does not squat again (at 6 s one did, a rounding in the cycle's end)."""
    steady, _ = simulate("squat 6s", rate_hz=RATE, up="z")
    rec, labels = simulate(f"squat {squat_s}s, stand 3s", rate_hz=RATE, up="z")
    own = np.abs(np.diff(steady.base[:, 2])).max() * RATE
    assert np.abs(np.diff(rec.base[:, 2])).max() * RATE <= 1.1 * own
    assert abs(rec.base[-1, 2] - steady.base[0, 2]) < 0.02  # upright again
    standing = rec.base[labels == "stand", 2]
    if squat_s % 2.0 == 0.0:  # left upright (0.5 Hz): stays so
        assert steady.base[0, 2] - standing.min() < 0.03


def test_the_heading_does_not_change_the_features():
    script = "stand 1s, walk 3s, turn-left 3s"
    a, _ = simulate(script, heading_deg=0.0)
    b, _ = simulate(script, heading_deg=137.0)
    fa, va = gaitrt.recording_features(a)
    fb, vb = gaitrt.recording_features(b)
    assert np.array_equal(va, vb)
    assert np.max(np.abs(fa - fb)) < 1e-3


def test_noise_gaps_and_drops_appear_as_configured():
    script = "stand 1s, walk 9s"
    clean, _ = simulate(script)
    noisy, _ = simulate(script, realism=Realism(noise_mm=2.0, seed=3))
    assert np.std(noisy.left - clean.left) * 1000 == pytest.approx(2.0, rel=0.1)
    gappy, _ = simulate(script, realism=Realism(gaps=4, gap_s=(0.1, 0.1), seed=5))
    runs = sum(np.count_nonzero(np.diff(np.concatenate([[1], gappy.valid[:, k].astype(int), [1]])) == -1) for k in range(3))
    assert 1 <= runs <= 4 and np.isnan(gappy.base[~gappy.valid[:, 0]]).all()
    dropped, labels = simulate(script, realism=Realism(drop_fraction=0.05, seed=7))
    assert len(dropped) == len(labels) == pytest.approx(0.95 * len(clean), rel=0.02)
    assert np.diff(dropped.t).max() >= 2 / RATE - 1e-9


def test_a_simulated_take_replays_through_the_motive_path(tmp_path):
    from gaitrt.labels import read_labels

    rec, labels = simulate("stand 1s, stairs-down 3s", rate_hz=240.0, realism=Realism(noise_mm=0.5, gaps=2, seed=1), heading_deg=None)
    csv_path, label_path = write_simulated(rec, labels, tmp_path / "sim.csv")
    back = gaitrt.read_recording(csv_path)
    assert back.rate_hz == 240.0 and np.array_equal(back.valid, rec.valid)
    assert list(read_labels(label_path, back.t)) == list(labels)
    f, v = gaitrt.recording_features(back)
    frames = np.flatnonzero(labels == "stairs-down")[240:]
    assert np.median(f[frames, col("step_height")]) == pytest.approx(-0.17, abs=0.02)


@pytest.mark.parametrize("script, message", [("", "empty"), ("walk", "expected 'MODE DURATION'"), ("fly 2s", "unknown mode"), ("walk 2", "") , ("walk -1s", "positive"), ("walk 2s pace=3", "KEY=VALUE")])
def test_bad_scripts_say_what_is_wrong(script, message):
    if script == "walk 2":  # a bare number is seconds
        assert parse_script(script)[0].duration_s == 2.0
        return
    with pytest.raises(ValueError, match=message):
        parse_script(script)


def test_the_cli_writes_a_take_and_its_labels(tmp_path):
    from click.testing import CliRunner

    from gaitrt.cli import main

    out = tmp_path / "demo.csv"
    result = CliRunner().invoke(main, ["simulate", "stand 1s, walk 2s", "-o", str(out), "--noise-mm", "1"])
    assert result.exit_code == 0 and "SIMULATED" in result.output
    assert out.exists() and out.with_suffix(".labels.csv").exists()
    bad = CliRunner().invoke(main, ["simulate", "moonwalk 2s", "-o", str(out)])
    assert bad.exit_code == 2 and "unknown mode" in bad.output
