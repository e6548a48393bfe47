"""What makes the models recognise people they never saw: CMU's recordings read, joined
takes continuous at their seams, augmentation that changes the person and not the labels,
leave-one-group-out splits that keep everything of a held-out person out of training, the
simulator's builds, and the runtime reading the units its model was trained on."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gaitrt
from conftest import data_path
from gaitrt.joins import heading, join, join_labels
from gaitrt.simulate import Body, simulate


def _take(script: str, seed: int = 0, body: Body = Body()):
    return simulate(script, rate_hz=120.0, heading_deg=float(seed * 40), body=body)


# --- CMU's files ---------------------------------------------------------------------------

@pytest.mark.parametrize("file, scale", [("cmu_subsets/07/07_01.bvh", 0.0254 / 0.45), ("cmu_subsets/12/12_01.bvh", 0.01)])
def test_cmu_bvh_conversions_read_in_metres(file, scale):
    """cmuconvert writes Acclaim units (the pelvis about 17 high), the daz conversion
    centimetres with joints hip/lFoot/rFoot and no toe joints (the End Site serves)."""
    rec = gaitrt.read_recording(data_path(file))
    assert rec.metadata["scale"] == pytest.approx(scale)
    pelvis = np.nanmedian(rec.base[:, 1] - (rec.left[:, 1] + rec.right[:, 1]) / 2)
    assert 0.6 < pelvis < 1.0
    toe = gaitrt.read_recording(data_path(file), foot="toe")
    reach = np.nanmedian(np.linalg.norm(toe.left - rec.left, axis=1))
    assert 0.08 < reach < 0.2  # a foot's length from ankle to toe


def test_cmu_placeholder_frames_are_occluded_not_read_as_a_pose():
    rec = gaitrt.read_recording(data_path("cmu_subsets/07/07_12.bvh"))
    assert not rec.valid[:2].any() and rec.valid[2:].all()
    assert np.isnan(rec.base[:2]).all() and np.isfinite(rec.base[2:]).all()


def test_cmu_amc_finds_its_skeleton_and_rate_by_the_cmu_naming():
    rec = gaitrt.read_recording(data_path("cmu_subsets/35/35_01.amc"))  # 35.asf beside it, 120 Hz
    assert rec.rate_hz == 120.0
    assert len(rec) == 224


def test_an_amc_file_name_gives_its_rate():
    from pathlib import Path

    from gaitrt.sources.asf_amc import rate_from_name

    assert rate_from_name(Path("HDM_bd_squat1Reps_001_120.amc")) == 120.0
    assert rate_from_name(Path("take_60.amc")) == 60.0  # any name ending in _<rate>, as before CMU's naming
    assert rate_from_name(Path("10_04.amc")) == 120.0  # CMU: subject 10, trial 04, captured at 120 Hz
    assert rate_from_name(Path("walk.amc")) is None


def test_a_bvh_rate_can_be_overridden(tmp_path):
    rec = gaitrt.read_recording(data_path("cmu_subsets/16/16_01.bvh"), rate_hz=120.0)
    assert rec.rate_hz == 120.0 and rec.t[1] == pytest.approx(1 / 120)


def test_the_cmu_manifest_is_read_with_the_main_one():
    from gaitrt.labelling import SUSPECT_RATE_HZ, read_manifest

    entries = read_manifest(data_path("MANIFEST.csv").parent)
    cmu = [e for e in entries if e.source == "cmu_subsets"]
    assert len({e.subject for e in cmu}) == 20
    assert {e.label for e in cmu if e.label} == {"walk", "jog", "jump", "in-place"}
    mixed = [e for e in cmu if e.proposal == "mixed"]
    assert {e.path.name for e in mixed if e.label is None} == {f"03_0{k}.bvh" for k in range(1, 5)}  # walks on uneven terrain: they climb
    assert [e.read_options for e in cmu if "16_0" in e.path.name and e.path.suffix == ".bvh"] == [{"rate_hz": SUSPECT_RATE_HZ}] * 2


def test_the_command_line_names_reader_options_in_its_own_syntax(tmp_path):
    from click.testing import CliRunner

    from gaitrt.cli import main

    amc = str(data_path("cmu_subsets/35/35_01.amc"))
    r = CliRunner().invoke(main, ["features", amc, "--scale", "2"])
    assert r.exit_code == 2 and "--scale does not apply to an AMC file" in r.output
    r = CliRunner().invoke(main, ["features", amc, "--rate-hz", "60"])
    assert r.exit_code == 0 and "at 60 Hz" in r.output


# --- joined takes ----------------------------------------------------------------------------

def test_a_join_is_continuous_in_position_and_heading():
    (a, la), (b, lb) = _take("walk 3s", 0), _take("stand 3s", 3)
    rec, seam = join(a, b)
    assert len(rec) == len(a) + len(b)
    steps = [np.linalg.norm(np.diff(getattr(rec, k), axis=0), axis=1).max() for k in ("base", "left", "right")]
    assert max(steps) < 0.05  # under 6 m/s at 120 Hz: no jump at the seam
    yaw = np.unwrap([heading(rec, i) for i in range(len(rec))])
    assert np.abs(np.diff(yaw)).max() < 0.05
    labels = join_labels(la, lb, seam, "")
    assert labels[len(a) - 1] == "walk" and labels[len(a)] == "" and labels[len(a) + seam.blend_frames] == "stand"
    assert rec.t[len(a)] - rec.t[len(a) - 1] == pytest.approx(1 / 120)


def test_a_joined_take_learns_its_switch_from_the_lead_on_when_asked():
    pytest.importorskip("torch")
    from gaitrt_train.data import Take
    from gaitrt.joins import BLEND_S
    from gaitrt_train.joins import MARGIN_S, join_takes

    (a, la), (b, lb) = _take("walk 3s", 0), _take("stand 3s", 3)
    ta, tb = Take("a", "sim", "p", a, la), Take("b", "sim", "p", b, lb)
    before = join_takes(ta, tb).labels
    blend, margin = int(round(BLEND_S * 120)), int(round(MARGIN_S * 120))
    assert set(before[len(a) : len(a) + blend + margin]) == {""} and before[len(a) + blend + margin] == "stand"
    led = join_takes(ta, tb, lead_s=0.1).labels
    assert set(led[len(a) : len(a) + 12]) == {""} and set(led[len(a) + 12 : len(a) + blend + margin + 1]) == {"stand"}
    assert (led[: len(a)] == before[: len(a)]).all() and (led[len(a) + blend + margin :] == before[len(a) + blend + margin :]).all()
    undecided = lb.copy()
    undecided[:60] = ""  # the new take not decided right after the blend: the seam stays as before
    assert (join_takes(ta, Take("b", "sim", "p", b, undecided), lead_s=0.1).labels == join_takes(ta, Take("b", "sim", "p", b, undecided)).labels).all()


def test_a_join_needs_one_rate():
    a, _ = _take("walk 1s")
    b, _ = simulate("stand 1s", rate_hz=60.0)
    with pytest.raises(ValueError, match="same up axis and rate"):
        join(a, b)


# --- rigid-body placement -------------------------------------------------------------------

def test_a_foot_point_on_the_heel_lies_behind_and_below_the_ankle():
    from gaitrt.placement import foot_point

    ankle, toe = np.array([[0.0, 0.1, 0.0]]), np.array([[0.0, 0.02, 0.15]])  # Y up, foot along +Z
    heel = foot_point(ankle, toe, np.array([0.0, 1.0, 0.0]), -0.25, 0.06)[0]
    assert heel[2] < 0 and heel[1] < ankle[0, 1]
    mid = foot_point(ankle, toe, np.array([0.0, 1.0, 0.0]), 0.5, 0.0)[0]
    assert np.allclose(mid, (ankle[0] + toe[0]) / 2)


def test_a_waist_body_worn_higher_moves_along_its_own_up_axis():
    from gaitrt.placement import base_offset

    tilted = np.array([[np.sin(np.pi / 8), 0.0, 0.0, np.cos(np.pi / 8)]])  # 45 degrees about x
    moved = base_offset(np.zeros((1, 3)), tilted, np.array([0.0, 1.0, 0.0]), (0.0, 0.0, 1.0), 0.1)
    assert np.allclose(moved, [[0.0, 0.1 * np.cos(np.pi / 4), 0.1 * np.sin(np.pi / 4)]])


# --- the simulator's builds ------------------------------------------------------------------

def test_a_larger_simulated_walker_is_dynamically_similar():
    small, _ = _take("walk 6s", body=Body(pelvis_height=0.8))
    large, _ = _take("walk 6s", body=Body(pelvis_height=1.0))
    speed = lambda r: np.median(np.linalg.norm(np.diff(r.base[:, [0, 2]], axis=0), axis=1)[240:]) * 120  # noqa: E731
    assert speed(large) / speed(small) == pytest.approx(math.sqrt(1.0 / 0.8), rel=0.05)
    assert 0.75 <= Body.random(3).pelvis_height <= 1.05 and Body.random(3) == Body.random(3) != Body.random(4)


def test_the_demo_walker_is_the_reference_build():
    from gaitrt.simulate import DEMO_BODY

    assert DEMO_BODY == Body()


# --- the runtime reads its model's units ---------------------------------------------------

def test_the_classifier_takes_the_units_from_its_model():
    from gaitrt.runtime import Classifier

    c = Classifier(config=gaitrt.FeatureConfig(up="z", forward_axis=(1, 0, 0)))
    assert c.config.units == c.info.units == "body"
    assert c.config.up == "z" and c.config.forward_axis == (1.0, 0.0, 0.0)
    from gaitrt.model import BUNDLED, bundled_model_path

    c = Classifier(str(bundled_model_path(BUNDLED["classical"])))
    assert c.config.units == "si"  # the classical strides are in metres and seconds


def test_the_models_contact_settings_give_a_walk_double_support_and_a_run_flight():
    """An ankle joint moves faster than the extractor's default 0.5 m/s and rises more than 4 cm
    while the foot still bears weight: with the defaults a real walk shows flight and no double
    support. With the training's settings (recorded in each model) gait looks like gait."""
    from conftest import BANDAI_WALK
    from gaitrt_train.data import TRAINING_FEATURE_SETTINGS

    phase = gaitrt.FEATURE_NAMES.index("support_phase")

    def shares(relative, **settings):
        rec = gaitrt.read_recording(data_path(relative))
        f, valid = gaitrt.recording_features(rec, gaitrt.config_for(rec, units="body", **settings))
        moving = valid & (np.hypot(f[:, 0], f[:, 1]) > 0.2)  # the walking or running part
        return float(np.mean(f[moving, phase] == 2)), float(np.mean(f[moving, phase] == 1))

    flight, double = shares(BANDAI_WALK)
    assert flight > 0.1 and double < 0.05  # the defaults on an ankle joint
    flight, double = shares(BANDAI_WALK, **TRAINING_FEATURE_SETTINGS)
    assert flight < 0.05 and double > 0.08
    flight, _ = shares("cmu_subsets/09/09_01.bvh", **TRAINING_FEATURE_SETTINGS)
    assert flight > 0.2  # running still has its flight


def test_cmu_mixed_trials_join_the_training_data_only_when_asked_for():
    pytest.importorskip("gaitrt_train")
    from gaitrt_train.data import _entries
    from gaitrt_train.experiment import trained_with_mixed_trials

    data = data_path("MANIFEST.csv").parent
    without, with_them = _entries(data, None), _entries(data, None, mixed_trials=True)
    assert not any(e.proposal == "mixed" for e in without)  # the splits of every model before them
    assert sorted(e.path.name for e in with_them if e.proposal == "mixed") == ["01_01.bvh", "02_04.bvh", "09_12.bvh", "13_10.bvh", "14_07.bvh", "14_08.bvh"]
    assert trained_with_mixed_trials({"config": {"data": {"mixed_trials": True}}})
    assert not trained_with_mixed_trials({"config": {"data": {}}}) and not trained_with_mixed_trials({})  # runs from before
