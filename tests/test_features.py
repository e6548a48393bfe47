"""The Rust feature extractor from Python: batch equals push, an independent reference agrees,
invariance (heading, build, placement), and robustness to glitches (its arguments and the
errors on bad input: test_feature_inputs.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import gaitrt
from gaitrt import FEATURE_NAMES, FeatureConfig, FeatureError, FeatureExtractor, Recording, config_for, extract, recording_features
from reference_features import reference_features


def push_all(rec: Recording, config: FeatureConfig) -> tuple[np.ndarray, np.ndarray]:
    x = FeatureExtractor(config)
    rows, flags = [], []
    for i in range(len(rec)):
        quat = None if rec.base_quat is None else rec.base_quat[i]
        f, ok = x.push(rec.t[i], rec.base[i], rec.left[i], rec.right[i], quat, tuple(rec.valid[i]))
        rows.append(f)
        flags.append(ok)
    return np.array(rows), np.array(flags)


UNITS = [("si", {}), ("body", {}), ("body", {"leg_m": 0.85})]  # the last: a calibrated leg


@pytest.mark.parametrize("units, calibration", UNITS)
@pytest.mark.parametrize("which", ["bandai_walk", "hdm05_jog"])
def test_batch_and_push_agree_on_a_real_recording(which, units, calibration, request):
    rec = request.getfixturevalue(which)
    config = config_for(rec, units=units, **calibration)
    batch, valid = recording_features(rec, config)
    pushed, pushed_valid = push_all(rec, config)
    assert batch.shape == (len(rec), 34) and batch.dtype == np.float32
    assert np.max(np.abs(batch - pushed)) <= 1e-6
    assert np.array_equal(valid, pushed_valid)


@pytest.mark.parametrize("units, calibration", UNITS)
@pytest.mark.parametrize("which", ["bandai_walk", "hdm05_jog"])
def test_an_independent_numpy_reference_agrees(which, units, calibration, request):
    rec = request.getfixturevalue(which)
    features, valid = recording_features(rec, config_for(rec, units=units, **calibration))
    expected, expected_valid = reference_features(rec, units=units, **calibration)
    assert np.array_equal(valid, expected_valid)
    worst = np.abs(features - expected).max(axis=0)
    bad = {FEATURE_NAMES[k]: float(worst[k]) for k in np.flatnonzero(worst > 1e-4)}
    assert not bad, f"features off the reference by more than 1e-4: {bad}"


def test_a_calibrated_leg_reads_a_stream_that_starts_crouched_as_crouched():
    """Uncalibrated, the leg estimate starts at the first frame's height, so a stream that
    starts 0.3 m down reads upright until the person stands; with `leg_m` it reads 0.3 m
    down from the first frame, and both agree once the person has stood."""
    from dataclasses import replace

    from gaitrt.simulate import simulate

    rec, _ = simulate("stand 4s", rate_hz=120.0)
    standing = float(np.median(rec.base[:, 1] - (rec.left[:, 1] + rec.right[:, 1]) / 2))
    base = rec.base.copy()
    base[:120, 1] -= 0.3  # crouched for the first second
    crouched = replace(rec, base=base)
    z = FEATURE_NAMES.index("left_rel_z")
    plain, valid = recording_features(crouched, config_for(crouched, units="body"))
    calibrated, _ = recording_features(crouched, config_for(crouched, units="body", leg_m=standing))
    first = np.flatnonzero(valid)[:30]
    assert np.all(np.abs(plain[first, z]) < 0.03)  # reads upright
    assert np.allclose(calibrated[first, z], 0.3 / standing, atol=0.03)  # reads 0.3 m down (the feet 0.3 m nearer)
    assert np.allclose(plain[-60:, z], calibrated[-60:, z], atol=0.01)  # within 1% of the leg once stood
    with pytest.raises(FeatureError, match="leg_m"):
        FeatureConfig(units="body", leg_m=3.0)


def rotate_about_vertical(rec: Recording, angle: float) -> Recording:
    """The whole recording turned by `angle` about the Y (up) axis."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    h = np.array([0.0, np.sin(angle / 2), 0.0, np.cos(angle / 2)])
    q = rec.base_quat
    # Hamilton product h * q (x, y, z, w).
    hv, hw, qv, qw = h[:3], h[3], q[:, :3], q[:, 3:]
    turned = np.concatenate([hw * qv + qw * hv + np.cross(hv, qv), hw * qw - qv @ hv[:, None]], axis=1)
    return Recording(
        t=rec.t, base=rec.base @ r.T, left=rec.left @ r.T, right=rec.right @ r.T, base_quat=turned,
        valid=rec.valid, rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis,
    )


@pytest.mark.parametrize("units", ["si", "body"])
@pytest.mark.parametrize("angle", [0.7, -2.1, np.pi])
def test_turning_the_whole_recording_leaves_the_features_unchanged(bandai_walk, angle, units):
    config = config_for(bandai_walk, units=units)
    a, _ = recording_features(bandai_walk, config)
    b, _ = recording_features(rotate_about_vertical(bandai_walk, angle), config)
    assert np.max(np.abs(a - b)) <= 1e-4


def _moved(rec: Recording, *, scale: float = 1.0, base_up: float = 0.0) -> Recording:
    """The recording of a person `scale` times as large (positions times s, time times
    sqrt(s): Hof's dynamic similarity), with the waist body `base_up` metres higher."""
    up = np.array([0.0, base_up, 0.0])
    return Recording(
        t=rec.t * np.sqrt(scale), base=(rec.base + up) * scale, left=rec.left * scale, right=rec.right * scale, base_quat=rec.base_quat,
        valid=rec.valid, rate_hz=rec.rate_hz / np.sqrt(scale), up=rec.up, forward_axis=rec.forward_axis,
    )


def test_body_units_make_a_standing_person_of_any_height_alike(bandai_walk):
    """Quiet standing: a tall and a short person, and a belt 15 cm above the hip joints,
    give feet at zero height in body units, where SI units tell them apart."""
    n = 600
    t = np.arange(n) / 120.0
    for pelvis in (0.75, 0.9, 1.05, 1.05 + 0.15):
        base = np.tile([0.0, pelvis, 0.0], (n, 1))
        left, right = np.tile([0.1, 0.0, 0.0], (n, 1)), np.tile([-0.1, 0.0, 0.0], (n, 1))
        q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
        body, ok = extract(t, base, left, right, base_quat=q, config=FeatureConfig(units="body"))
        si, _ = extract(t, base, left, right, base_quat=q)
        z = FEATURE_NAMES.index("left_rel_z")
        assert abs(body[ok, z]).max() < 1e-6
        assert abs(si[ok, z] + pelvis).max() < 1e-6


def test_body_units_scale_out_the_build_of_a_real_walker(bandai_walk):
    """The same walk by a person 0.85 or 1.15 times as large (dynamically similar) reads
    alike in body units: speeds as Froude-like numbers, lengths in legs; SI does not."""
    config = config_for(bandai_walk, units="body")
    a, va = recording_features(bandai_walk, config)
    cols = [FEATURE_NAMES.index(n) for n in ("base_vel_x", "step_length", "left_rel_x", "left_rel_z", "max_foot_height")]
    for s in (0.85, 1.15):
        b, vb = recording_features(_moved(bandai_walk, scale=s), config)
        ok = va & vb
        # The filters run in seconds, so a slower (taller) walker is filtered a little
        # differently: equal within a few percent of each feature's range, not exactly.
        spread = np.ptp(a[ok][:, cols], axis=0)
        assert np.all(np.median(np.abs(a[ok][:, cols] - b[ok][:, cols]), axis=0) < 0.03 * spread)
        si_a, _ = recording_features(bandai_walk)
        si_b, _ = recording_features(_moved(bandai_walk, scale=s))
        assert abs(np.median(si_a[ok, cols[0]]) - np.median(si_b[ok, cols[0]])) > 0.05


def test_body_units_cancel_a_raised_waist_body(bandai_walk):
    config = config_for(bandai_walk, units="body")
    a, va = recording_features(bandai_walk, config)
    b, vb = recording_features(_moved(bandai_walk, base_up=0.12), config)
    ok = va & vb
    z = [FEATURE_NAMES.index("left_rel_z"), FEATURE_NAMES.index("right_rel_z")]
    # In SI the feet drop by the whole 12 cm; in body units they stay within 2 cm of a leg.
    assert np.median(np.abs(a[ok][:, z] - b[ok][:, z])) < 0.02


def test_turning_the_recording_leaves_feet_heading_features_unchanged(bandai_walk):
    config = FeatureConfig(heading="feet")
    a, _ = recording_features(bandai_walk, config)
    b, _ = recording_features(rotate_about_vertical(bandai_walk, 1.3), config)
    assert np.max(np.abs(a - b)) <= 1e-4


def test_walking_reads_forward_with_plausible_steps(bandai_walk):
    f, valid = recording_features(bandai_walk)
    col = {n: f[valid, i] for i, n in enumerate(FEATURE_NAMES)}
    assert 0.9 < np.median(col["base_vel_x"]) < 1.5  # the clip walks at about 1.2 m/s
    assert abs(np.median(col["base_vel_y"])) < 0.1
    assert 0.4 < np.median(np.abs(col["step_length"])) < 0.9
    assert set(np.unique(col["support_phase"])) <= {0.0, 1.0, 2.0}


def test_no_orientation_falls_back_to_the_feet(bandai_walk):
    rec = bandai_walk
    no_quat = Recording(t=rec.t, base=rec.base, left=rec.left, right=rec.right, base_quat=None, valid=rec.valid, rate_hz=rec.rate_hz)
    assert config_for(no_quat).heading == "feet"
    f, valid = recording_features(no_quat)
    assert np.all(np.isfinite(f))
    assert 0.9 < np.median(f[valid, 0]) < 1.5, "forward speed without orientation"


@pytest.mark.parametrize("heading", ["orientation", "feet"])
def test_walking_backwards_reads_backwards(heading):
    from conftest import data_path

    rec = gaitrt.read_recording(data_path("bandai_namco_motiondataset/dataset-1/data/dataset-1_walk-back_normal_001.bvh"))
    if heading == "feet":
        rec = Recording(t=rec.t, base=rec.base, left=rec.left, right=rec.right, base_quat=None, valid=rec.valid, rate_hz=rec.rate_hz)
    f, valid = recording_features(rec)
    assert -1.2 < np.median(f[valid, 0]) < -0.5  # the walk-back clips move at 0.65 to 1.0 m/s
    assert np.median(f[valid, FEATURE_NAMES.index("step_length")]) < 0


finite = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 40),
    data=st.data(),
)
def test_random_finite_input_gives_finite_output(n, data):
    dt = data.draw(hnp.arrays(np.float64, n, elements=st.floats(1e-4, 0.5)))
    t = np.cumsum(dt)
    base, left, right = (data.draw(hnp.arrays(np.float64, (n, 3), elements=finite)) for _ in range(3))
    quat = data.draw(hnp.arrays(np.float64, (n, 4), elements=st.floats(-1, 1)))
    valid = data.draw(hnp.arrays(np.bool_, (n, 3)))
    heading = data.draw(st.sampled_from(["orientation", "feet"]))
    f, ok = extract(t, base, left, right, base_quat=quat, valid=valid, config=FeatureConfig(heading=heading, up=data.draw(st.sampled_from("yz"))))
    assert f.shape == (n, 34) and ok.shape == (n,)
    assert np.all(np.isfinite(f))


@pytest.mark.parametrize("glitch, heading", [(1e39, "orientation"), (1e39, "feet"), (1e200, "feet")])
def test_a_huge_glitch_gives_finite_features_and_passes(bandai_walk, glitch, heading):
    """One absurd base sample: velocities beyond float32 (once cast to inf, now zeroed) and,
    at 1e200, squares beyond float64 (the feet heading must not turn NaN for good). Once the
    filters have forgotten it, the features are those of the clean recording."""
    rec = bandai_walk
    # 260 s at 30 Hz: the feet heading's pelvis velocity (0.5 Hz low-pass) takes about 150 s
    # to forget 1e200 m/s.
    reps = 40
    t = np.concatenate([rec.t + k * len(rec) / rec.rate_hz for k in range(reps)])
    tile = lambda a: np.tile(a, (reps, 1))  # noqa: E731
    base, left, right, quat = tile(rec.base), tile(rec.left), tile(rec.right), tile(rec.base_quat)
    config = config_for(rec, heading=heading)
    clean, _ = extract(t, base, left, right, base_quat=quat, config=config)
    base = base.copy()
    base[100, :] = glitch
    f, _ = extract(t, base, left, right, base_quat=quat, config=config)
    assert np.all(np.isfinite(f))
    assert np.max(np.abs(f[-200:] - clean[-200:])) < 1e-4


def test_occluded_samples_never_give_nan(bandai_walk):
    rec = bandai_walk
    left, valid = rec.left.copy(), rec.valid.copy()
    left[50:53] = np.nan  # 0.1 s at 30 Hz: bridged
    left[100:130] = np.nan  # 1 s: lost, then restarted
    valid[100:130, 1] = False
    f, ok = extract(rec.t, rec.base, left, rec.right, base_quat=rec.base_quat, valid=valid, config=config_for(rec))
    assert np.all(np.isfinite(f))
    assert ok[52] and not ok[110] and not ok[131] and ok[-1]


def test_feature_names_and_version_are_exported():
    assert len(FEATURE_NAMES) == gaitrt.N_FEATURES == 34
    assert FEATURE_NAMES[-1] == "support_phase" and isinstance(gaitrt.FEATURE_VERSION, int)


def support_shares(pattern: str) -> np.ndarray:
    """Shares of single, double and flight over the valid frames of the matching clips."""
    from conftest import DATA, data_path

    data_path("hdm05_subset")
    phases = []
    for path in sorted(DATA.glob(pattern)):
        f, valid = recording_features(gaitrt.read_recording(path))
        phases.append(f[valid, FEATURE_NAMES.index("support_phase")])
    p = np.concatenate(phases)
    return np.array([np.mean(p == code) for code in (0.0, 1.0, 2.0)])


def test_support_phase_on_real_walking_and_jogging():
    # HDM05 (120 Hz optical mocap). Ground truth from the raw positions, heel or toe still
    # (< 0.3 m/s): sneaking 22% double support, no flight; jogging about 36% flight.
    single, double, flight = support_shares("hdm05_subset/*sneak2Steps*.amc")
    assert 0.12 <= double <= 0.35 and flight <= 0.03, (single, double, flight)
    single, double, flight = support_shares("hdm05_subset/*jogLeftCircle*.amc")
    assert 0.2 <= flight <= 0.55 and double <= 0.15, (single, double, flight)
