"""Label files (both layouts, bad input) and the rule-based labeller."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitrt import ReadError
from gaitrt.labelling import label_frames, read_manifest
from gaitrt.labels import label_ranges, read_labels, write_labels

T = np.arange(100) / 50.0  # 2 s at 50 Hz


def test_ranges_round_trip_through_a_file(tmp_path):
    labels = np.array(["stand"] * 20 + [""] * 5 + ["walk"] * 60 + ["stand"] * 15, dtype=object)
    back = read_labels(write_labels(tmp_path / "a.csv", T, labels), T)
    assert list(back) == list(labels)


def test_a_hand_written_range_file_covers_its_frames(tmp_path):
    path = tmp_path / "hand.csv"
    path.write_text("# by hand\nstart_s,end_s,label\n0,0.5,stand\n0.5,1.98,walk\n")
    lab = read_labels(path, T)
    assert set(lab[:25]) == {"stand"} and set(lab[25:]) == {"walk"}  # the last range takes t == end


def test_per_frame_layout(tmp_path):
    path = tmp_path / "frames.csv"
    path.write_text("t,label\n" + "".join(f"{t:.4f},{'walk' if k > 3 else ''}\n" for k, t in enumerate(T)))
    lab = read_labels(path, T)
    assert lab[0] == "" and lab[4] == "walk"


@pytest.mark.parametrize(
    "text, message, line",
    [
        ("", "empty", 1),
        ("from,to,what\n0,1,walk\n", "expected the header", 1),
        ("start_s,end_s,label\n0,x,walk\n", "expected a time in seconds, found 'x'", 2),
        ("start_s,end_s,label\n0,1\n", "expected 3 cells", 2),
        ("start_s,end_s,label\n1,0.5,walk\n", "is not after", 2),
        ("start_s,end_s,label\n0,1,walk\n0.5,1.5,jog\n", "before the previous one ends", 3),
        ("start_s,end_s,label\n5,6,walk\n", "outside the recording", 2),
        ("start_s,end_s,label\n0,1,walk fast\n", "expected a label word", 2),
        ("t,label\n0,walk\n", "one row per frame", 2),
    ],
)
def test_bad_label_files_name_the_line(tmp_path, text, message, line):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ReadError, match=message) as e:
        read_labels(path, T)
    assert e.value.line == line and str(path) in str(e.value)


def test_label_ranges_leave_unlabelled_stretches_out():
    labels = np.array(["", "", "walk", "walk", ""], dtype=object)
    assert label_ranges(np.arange(5.0), labels) == [(2.0, 4.0, "walk")]


def _features_with_speed(speed):
    from gaitrt import FEATURE_NAMES

    f = np.zeros((len(speed), len(FEATURE_NAMES)), np.float32)
    f[:, FEATURE_NAMES.index("base_vel_x")] = speed
    f[:, FEATURE_NAMES.index("left_vel_x")] = 1.5 * speed
    return f


def test_the_labeller_marks_standing_at_the_ends_of_a_walk_and_leaves_the_edges_undecided():
    t = np.arange(500) / 100.0
    speed = np.where((t > 1.0) & (t < 4.0), 1.2, 0.0)
    lab = label_frames("walk", t, _features_with_speed(speed), np.ones(500, bool))
    assert set(lab[:80]) == {"stand"} and set(lab[420:]) == {"stand"}
    assert set(lab[121:380]) == {"walk"}
    assert set(lab[101:121]) == {""}  # the 0.2 s margin after standing ends


def test_a_jump_clip_stands_at_its_still_ends_only_where_the_pelvis_is_upright():
    from gaitrt import FEATURE_NAMES

    t = np.arange(400) / 100.0
    f = _features_with_speed(np.where((t > 1.5) & (t < 2.5), 1.0, 0.0))
    height = np.where(t < 1.0, 0.6, 0.9)  # a crouch while still at the start, upright at the end
    for side in ("left_rel_z", "right_rel_z"):
        f[:, FEATURE_NAMES.index(side)] = -height
    f[(t > 1.8) & (t < 2.2), FEATURE_NAMES.index("support_phase")] = 2.0  # the flight
    lab = label_frames("jump", t, f, np.ones(400, bool))
    assert set(lab[:90]) == {""}  # crouched: not standing
    assert set(lab[300:]) == {"stand"} and set(lab[171:230]) == {"jump"}


def test_only_the_jump_itself_is_jump_not_the_crouch_before_it_nor_the_walk_up():
    from gaitrt import FEATURE_NAMES

    t = np.arange(500) / 100.0
    f = _features_with_speed(np.where((t > 0.5) & (t < 2.0), 1.0, 0.0))  # a walk-up, then a crouch
    for side in ("left_rel_z", "right_rel_z"):
        f[:, FEATURE_NAMES.index(side)] = -np.where((t > 2.0) & (t < 2.8), 0.6, 0.9)
    flight = (t >= 3.0) & (t < 3.4)
    f[flight, FEATURE_NAMES.index("support_phase")] = 2.0
    f[(t > 3.15) & (t < 3.25), FEATURE_NAMES.index("left_vel_x")] = 0.0  # the apex: still, in the air
    f[(t > 3.15) & (t < 3.25), FEATURE_NAMES.index("base_vel_x")] = 0.0
    f[(t > 4.2) & (t < 4.25), FEATURE_NAMES.index("support_phase")] = 2.0  # 0.05 s: a flicker, not a flight
    lab = label_frames("jump", t, f, np.ones(500, bool))
    assert set(lab[60:190]) == {""} and set(lab[210:270]) == {""}  # the walk-up and the crouch
    assert set(lab[280:370]) == {"jump"}  # take-off (0.2 s before the flight) to landing + 0.3 s
    assert set(lab[375:]) <= {"", "stand"} and "stand" in set(lab[440:])


def test_a_pause_inside_a_walk_is_undecided_and_invalid_frames_are_unlabelled():
    t = np.arange(500) / 100.0
    speed = np.where((t > 2.0) & (t < 3.0), 0.0, 1.2)
    valid = np.ones(500, bool)
    valid[:25] = False
    lab = label_frames("walk", t, _features_with_speed(speed), valid)
    assert "stand" not in set(lab) and set(lab[:25]) == {""} and set(lab[220:280]) == {""}


def test_a_standing_clip_that_steps_away_is_undecided_there():
    t = np.arange(300) / 100.0
    speed = np.where(t > 2.0, 0.8, 0.0)
    lab = label_frames("stand", t, _features_with_speed(speed), np.ones(300, bool))
    assert set(lab[:200]) == {"stand"} and set(lab[201:]) == {""}


def test_a_quasi_static_clip_stands_where_the_pelvis_is_still_and_upright_and_works_where_it_sinks():
    from gaitrt import FEATURE_NAMES

    t = np.arange(600) / 100.0
    f = _features_with_speed(np.zeros(600))
    squat = (t > 1.0) & (t < 2.0)
    height = np.where(squat, 0.9 - 0.4 * np.sin(np.pi * (t - 1.0)), 0.9)  # sinks 0.4 m and rises
    f[:, FEATURE_NAMES.index("base_vel_z")] = np.gradient(height, t)
    for side in ("left_rel_z", "right_rel_z"):
        f[:, FEATURE_NAMES.index(side)] = -height
    turning = (t > 3.0) & (t < 4.0)  # a bow pitches the pelvis
    f[turning, FEATURE_NAMES.index("base_angvel_y")] = 1.0
    reach = (t > 4.5) & (t < 4.8)  # the turn of a movement: too short to be standing
    f[:, FEATURE_NAMES.index("base_vel_x")] = np.where((t > 4.3) & (t < 4.5) | (t > 4.8) & (t < 5.0), 0.2, 0.0)
    lab = label_frames("quasi-static", t, f, np.ones(600, bool))
    assert set(lab[:80]) == {"stand"} and set(lab[220:280]) == {"stand"} and set(lab[520:]) == {"stand"}
    assert set(lab[120:180]) == {"quasi-static"}  # sinking and rising: the work
    assert set(lab[325:375]) == {"quasi-static"}  # turning (the 0.2 s margins are undecided)
    assert "stand" not in set(lab[reach])


def test_a_trial_in_place_is_quasi_static_work_and_standing_with_only_its_real_jumps_as_jump():
    from gaitrt import FEATURE_NAMES
    from gaitrt.labelling import IN_PLACE

    t = np.arange(900) / 100.0
    f = _features_with_speed(np.zeros(900))
    rise, support = FEATURE_NAMES.index("base_vel_z"), FEATURE_NAMES.index("support_phase")
    for side in ("left_rel_z", "right_rel_z"):
        f[:, FEATURE_NAMES.index(side)] = -0.9
    f[(t > 1.0) & (t < 2.0), rise] = 0.3  # rising onto the toes: the feet off the ground, the pelvis slow
    f[(t > 1.4) & (t < 1.6), support] = 2.0
    f[(t > 3.8) & (t < 4.0), rise] = 2.0  # a jump: the pelvis lifted fast at take-off
    f[(t >= 4.0) & (t < 4.3), support] = 2.0
    f[(t > 6.0) & (t < 6.2), rise] = 0.7  # a small hop
    f[(t >= 6.2) & (t < 6.35), support] = 2.0
    lab = label_frames(IN_PLACE, t, f, np.ones(900, bool))
    assert set(lab[:70]) == {"stand"} and set(lab[800:]) == {"stand"}
    assert set(lab[125:175]) == {"quasi-static"}  # the rise onto the toes is the work, not a jump
    assert set(lab[381:460]) == {"jump"}  # take-off (0.2 s ahead) to landing + 0.3 s
    assert set(lab[300:380]) == {""} and set(lab[461:480]) == {""}  # the crouch and the recovery
    assert "jump" not in set(lab[500:]) and set(lab[520:680]) == {""}  # the hop and around it


@pytest.mark.parametrize("label", ["quasi-static", "stand"])
def test_a_real_jump_in_a_standing_or_quasi_static_clip_is_a_jump(label):
    """A performer asked to throw a basketball (HDM05) or wave (Bandai) may jump doing it:
    in the air after a fast take-off is a jump, whatever the clip was asked for."""
    from gaitrt import FEATURE_NAMES

    t = np.arange(600) / 100.0
    f = _features_with_speed(np.zeros(600))
    rise, support = FEATURE_NAMES.index("base_vel_z"), FEATURE_NAMES.index("support_phase")
    for side in ("left_rel_z", "right_rel_z"):
        f[:, FEATURE_NAMES.index(side)] = -0.9
    f[(t > 2.8) & (t < 3.0), rise] = 1.8  # a jump shot's take-off
    f[(t >= 3.0) & (t < 3.4), support] = 2.0  # 0.4 s in the air
    lab = label_frames(label, t, f, np.ones(600, bool))
    assert set(lab[281:370]) == {"jump"}  # take-off (0.2 s ahead) to landing + 0.3 s
    assert set(lab[200:280]) == {""} and set(lab[371:390]) == {""}  # the crouch and the recovery
    assert set(lab[:150]) == {"stand"} and set(lab[450:]) == {"stand"}


def test_the_jump_shots_of_hdm05_are_labelled_jumps():
    from conftest import DATA, data_path

    import gaitrt
    from gaitrt.frames import resample_recording
    from gaitrt.labelling import entries_by_name, read_entry

    def labelled(name):
        data_path(name)
        entry = entries_by_name(DATA)[name]
        rec, _ = resample_recording(read_entry(entry), 120.0)
        f, v = gaitrt.recording_features(rec)
        assert entry.label == "quasi-static"
        return label_frames(entry.label, rec.t, f, v), (f[:, gaitrt.FEATURE_NAMES.index("support_phase")] == 2.0) & v

    lab, in_air = labelled("hdm05_subset/HDM_bd_throwBasketball_003_120.amc")  # a jump shot
    assert in_air.sum() > 50 and set(lab[in_air]) == {"jump"}  # 0.6 s in the air
    lab, in_air = labelled("hdm05_subset/HDM_bd_throwBasketball_001_120.amc")  # a throw from the ground
    assert "jump" not in set(lab) and "quasi-static" in set(lab)


def test_cmu_mixed_trials_get_the_rule_of_what_they_hold_or_none():
    from gaitrt.labelling import IN_PLACE, ManifestEntry

    def row(notes):
        return ManifestEntry(Path("x.bvh"), "cmu_subsets", 120.0, "cmu13", "mixed", "", notes)

    assert row("mixed:jump-up-to-grab,reach,tiptoe").label == IN_PLACE
    assert row("mixed:walk-forward,backward,sideways").label == "walk"
    assert row("mixed:walk-on-uneven-terrain").label is None  # it climbs: no class


def _jog(feet_down, dt=0.01):
    """A jog clip moving at 2.5 m/s from its first frame to its last, and its feet's heights
    above the floor: per frame how many feet are down (2, 1 or 0; the other 10 cm up)."""
    down = np.asarray(feet_down)
    height = np.stack([np.where(down >= 1, 0.01, 0.10), np.where(down >= 2, 0.01, 0.10)], axis=1)
    t = np.arange(len(down)) * dt
    return t, _features_with_speed(np.full(len(down), 2.5)), np.ones(len(down), bool), height


def test_a_jog_clip_whose_feet_walk_is_a_walk():
    stride = [1] * 40 + [2] * 8  # one foot down, then both: the feet take turns, never both off
    t, f, v, height = _jog(stride * 6)
    assert set(label_frames("jog", t, f, v, height)) == {"walk"}
    assert set(label_frames("jog", t, f, v)) == {"jog"}  # without the feet's heights the rule cannot tell


def test_a_jog_clip_that_flies_or_never_has_both_feet_down_stays_a_jog():
    running = [1] * 30 + [0] * 10  # stance, then flight
    grounded = [1] * 40  # a grounded run: one foot down at a time, never both
    flicker = [1] * 30 + [2] * 6 + [1] * 2 + [0] * 1 + [1] * 1  # both down on 15%, both off on 2.5%
    for stride in (running, grounded, flicker):
        assert set(label_frames("jog", *_jog(stride * 6))) == {"jog"}
    assert set(label_frames("jog", *_jog(([1] * 40 + [2] * 8) * 2))) == {"jog"}  # under 1 s of jogging: too little to tell


def test_the_feet_above_their_floor_from_a_recording():
    import warnings
    from dataclasses import replace

    from gaitrt.labelling import feet_above_floor
    from gaitrt.recording import Recording

    n = 200
    t = np.arange(n) / 100.0
    left = np.zeros((n, 3)); right = np.zeros((n, 3))
    left[:, 1] = 0.05 + 0.1 * (np.arange(n) % 20 >= 10)  # Y up: the floor 5 cm below the left foot body
    right[:, 1] = 0.07
    valid = np.ones((n, 3), bool)
    valid[5, 1] = False
    rec = Recording(t=t, base=np.ones((n, 3)), left=left, right=right, base_quat=np.tile([0, 0, 0, 1.0], (n, 1)), valid=valid, rate_hz=100.0, up="y")
    height = feet_above_floor(rec)
    assert np.isnan(height[5, 0]) and np.nanmax(np.abs(height[:, 1])) < 1e-12
    down = (np.arange(n) % 20 < 10) & valid[:, 1]
    assert np.allclose(height[down, 0], 0.0) and np.allclose(height[10, 0], 0.1)
    valid[:, 2] = False  # a foot never tracked: no floor, no heights, and no warning about it
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isnan(feet_above_floor(replace(rec, valid=valid))[:, 1]).all()


def test_bandais_elderly_run_is_a_walk_by_its_feet_and_its_runs_stay_jogs():
    import gaitrt
    from conftest import DATA, data_path
    from gaitrt.labelling import entries_by_name, label_entry_on_clock

    def labelled(name):
        data_path(name)
        entry = entries_by_name(DATA)[name]
        assert entry.label == "jog"
        return label_entry_on_clock(entry, 120.0)[1]

    elderly = labelled("bandai_namco_motiondataset/dataset-2/data/dataset-2_run_elderly_001.bvh")
    assert "jog" not in set(elderly) and np.mean(elderly == "walk") > 0.8
    for name in ("dataset-2_run_normal_001.bvh", "dataset-1_run_sad_001.bvh"):  # a run; a grounded run (no double support)
        lab = labelled(f"bandai_namco_motiondataset/dataset-{name[8]}/data/{name}")
        assert "walk" not in set(lab) and np.mean(lab == "jog") > 0.8


def test_the_labeller_on_real_clips(bandai_walk, hdm05_jog):
    import gaitrt

    for rec, label in ((bandai_walk, "walk"), (hdm05_jog, "jog")):
        f, v = gaitrt.recording_features(rec)
        lab = label_frames(label, rec.t, f, v)
        assert np.mean(lab == label) > 0.85  # both clips move from their first to last frame


def test_the_manifest_reads(tmp_path):
    from conftest import DATA, data_path

    data_path("MANIFEST.csv")
    entries = read_manifest(DATA)
    assert len(entries) > 700 and all(e.path.exists() for e in entries)
    assert {e.label for e in entries} == {"stand", "walk", "jog", "quasi-static", "jump", "in-place", None}  # "in-place": CMU mixed trials


def test_a_manifest_row_names_its_activity_without_the_style():
    from conftest import DATA, data_path

    data_path("MANIFEST.csv")
    by_name = {e.path.name: e for e in read_manifest(DATA)}
    assert by_name["dataset-2_raise-up-both-hands_active_001.bvh"].activity == "raise-up-both-hands"  # Bandai: "activity/style"
    assert by_name["HDM_bd_depositFloorR_001_120.amc"].activity == "depositFloorR"
    assert by_name["02_01.bvh"].activity == "walk"  # CMU's own manifest
