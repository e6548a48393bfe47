"""The Rust feature extractor's arguments from Python: arrays in any layout and dtype, out
arrays filled in place, and the errors on bad input (time going backwards, wrong shapes and
types, malformed frames, bad settings), all in the package's error tree."""

from __future__ import annotations

import numpy as np
import pytest

import gaitrt
from gaitrt import FeatureConfig, FeatureError, FeatureExtractor, config_for, extract, recording_features


def test_time_going_backwards_is_an_error_naming_the_frame(bandai_walk):
    rec = bandai_walk
    t = rec.t.copy()
    t[20] = t[19]
    with pytest.raises(FeatureError, match="frame 20: .*not after"):
        extract(t, rec.base, rec.left, rec.right, base_quat=rec.base_quat)
    x = FeatureExtractor()
    x.push(1.0, [0, 1, 0], [0.1, 0, 0], [-0.1, 0, 0], [0, 0, 0, 1])
    with pytest.raises(FeatureError, match="not after"):
        x.push(0.5, [0, 1, 0], [0.1, 0, 0], [-0.1, 0, 0], [0, 0, 0, 1])
    x.push(1.1, [0, 1, 0], [0.1, 0, 0], [-0.1, 0, 0], [0, 0, 0, 1])  # still usable


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(base=np.zeros((5, 2))), r"base: expected shape \(N, 3\) with N = len\(t\) = 5, got \[5, 2\]"),
        (dict(left=np.zeros((4, 3))), r"left: expected shape \(N, 3\) with N = len\(t\) = 5"),
        (dict(t=np.zeros((5, 1))), r"t: expected shape \(N,\)"),
        (dict(base_quat=np.zeros((5, 3))), r"base_quat: expected shape \(N, 4\)"),
        (dict(valid=np.ones((5, 2), bool)), r"valid: expected shape \(N, 3\)"),
    ],
)
def test_wrong_shapes_say_what_was_expected(change, message):
    args = dict(t=np.arange(5) * 0.01, base=np.zeros((5, 3)), left=np.zeros((5, 3)), right=np.zeros((5, 3)))
    args.update(change)
    with pytest.raises(FeatureError, match=message):
        extract(**args)


def test_wrong_types_are_type_errors():
    z = np.zeros((5, 3))
    with pytest.raises(TypeError, match=r"right: expected a real-valued array"):
        extract(np.arange(5) * 0.01, z, z, [["a", "b", "c"]] * 5)
    with pytest.raises(TypeError, match="t: expected a time"):
        FeatureExtractor().push("soon", [0, 0, 0], [0, 0, 0], [0, 0, 0])
    with pytest.raises(TypeError, match="features is a float64 array"):
        extract(np.arange(5) * 0.01, z, z, z, out=(np.zeros((5, 34)), np.zeros(5, bool)))


def test_feature_errors_belong_to_the_package_error_tree():
    import gaitrt

    assert issubclass(FeatureError, gaitrt.GaitrtError) and issubclass(FeatureError, ValueError)
    with pytest.raises(gaitrt.GaitrtError):
        FeatureConfig(up="x")


def test_arrays_in_any_memory_layout_give_the_same_features(hdm05_jog):
    """Fortran order and strided views are copied to C order; the numbers do not change."""
    rec, config = hdm05_jog, config_for(hdm05_jog)
    expected, ok = recording_features(rec, config)
    wide = lambda a: np.repeat(a, 2, axis=0)[::2]  # noqa: E731 (a strided view, same values)
    f, v = extract(wide(rec.t), np.asfortranarray(rec.base), wide(rec.left), rec.right[:, ::-1][:, ::-1], base_quat=np.asfortranarray(rec.base_quat), valid=wide(rec.valid), config=config)
    assert np.array_equal(f, expected) and np.array_equal(v, ok)
    assert f.flags.c_contiguous and f.flags.writeable and f.flags.owndata


def test_out_arrays_are_filled_in_place_with_the_same_features(hdm05_jog):
    rec, config = hdm05_jog, config_for(hdm05_jog)
    expected, ok = recording_features(rec, config)
    out = (np.full((len(rec), 34), np.nan, np.float32), np.zeros(len(rec), bool))
    args = (rec.t, rec.base, rec.left, rec.right)
    f, v = extract(*args, base_quat=rec.base_quat, valid=rec.valid, config=config, out=out)
    assert f is out[0] and v is out[1]
    assert np.array_equal(f, expected) and np.array_equal(v, ok)


@pytest.mark.parametrize(
    "make, error, message",
    [
        (lambda n: (np.zeros((n, 34)), np.zeros(n, bool)), TypeError, "features is a float64 array of shape"),
        (lambda n: (np.zeros((n - 1, 34), np.float32), np.zeros(n, bool)), FeatureError, "got shapes"),
        (lambda n: (np.zeros((34, n), np.float32).T, np.zeros(n, bool)), FeatureError, "not C-contiguous"),
        (lambda n: np.zeros((n, 34), np.float32), TypeError, "expected \\(features, valid\\)"),
        (lambda n: (np.zeros((n, 34), np.float32), np.zeros(n, np.int8)), TypeError, "valid is a int8 array"),
        (lambda n: (np.zeros((n, 34), np.float32), np.zeros(2 * n, bool)[::2]), FeatureError, "not C-contiguous"),
    ],
)
def test_bad_out_arrays_say_what_was_expected(make, error, message):
    t, z = np.arange(5) * 0.01, np.zeros((5, 3))
    with pytest.raises(error, match=message):
        extract(t, z, z, z, out=make(5))


def test_read_only_out_is_refused():
    t, z = np.arange(5) * 0.01, np.zeros((5, 3))
    features = np.zeros((5, 34), np.float32)
    features.flags.writeable = False
    with pytest.raises(FeatureError, match="writeable"):
        extract(t, z, z, z, out=(features, np.zeros(5, bool)))


def test_other_dtypes_and_lists_are_accepted():
    t = list(np.arange(5) * 0.01)
    pos = np.zeros((5, 3), dtype=np.float32)
    f, ok = extract(t, pos, pos.astype(np.int64), pos.tolist(), valid=np.ones((5, 3), dtype=np.int8))
    assert f.shape == (5, 34)


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, [0, 0], [0, 0, 0], [0, 0, 0]), "base: expected 3 numbers"),
        ((0.0, [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 1]), "base_quat: expected 4 numbers"),
    ],
)
def test_push_rejects_malformed_frames_with_a_value_error(args, message):
    with pytest.raises(ValueError, match=message):
        FeatureExtractor().push(*args)


def test_bad_configuration_is_a_feature_error():
    with pytest.raises(FeatureError, match="position_cutoff_hz"):
        FeatureConfig(position_cutoff_hz=-1)
    with pytest.raises(FeatureError, match="up must be"):
        FeatureConfig(up="x")
    assert issubclass(FeatureError, ValueError)


def test_config_round_trips_and_reset_starts_over(bandai_walk):
    cfg = FeatureConfig(position_cutoff_hz=4.0, up="z")
    assert cfg.position_cutoff_hz == 4.0 and cfg.up == "z" and cfg.to_dict()["position_cutoff_hz"] == 4.0
    assert FeatureConfig() == FeatureConfig() and FeatureConfig() != cfg
    rec = bandai_walk
    x = FeatureExtractor(config_for(rec))
    first = [x.push(rec.t[i], rec.base[i], rec.left[i], rec.right[i], rec.base_quat[i])[0] for i in range(30)]
    x.reset()
    again = [x.push(rec.t[i], rec.base[i], rec.left[i], rec.right[i], rec.base_quat[i])[0] for i in range(30)]
    assert np.array_equal(np.array(first), np.array(again))
