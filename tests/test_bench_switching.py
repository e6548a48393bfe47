"""The delay benchmarks' own measures (benches/switch_scores.py, benches/bench_switching.py): a true
switch passes over undecided frames, a reported change where the truth is undecided is not
a false switch, and the change detector studied beside the hold switches sooner the stronger
the evidence."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from bench_switching import cusum_modes, held_modes, split_of  # noqa: E402
from gaitrt.features import SUPPORT_DOUBLE as DOUBLE, SUPPORT_FLIGHT as FLIGHT, SUPPORT_SINGLE as SINGLE  # noqa: E402
from switch_scores import delays, false_switches, false_switches_by_clip, feet_onset, reads_after_switches, scored_delays, true_switches  # noqa: E402

CLASSES = ["stand", "walk", "jog"]


def test_a_true_switch_passes_over_undecided_frames():
    truth = np.array(["stand"] * 5 + [""] * 3 + ["walk"] * 4 + [""] * 2 + ["walk"] * 2 + ["jump"] * 2 + ["jog"] * 3, dtype=object)
    assert true_switches(truth, CLASSES) == [8, 18]  # walk after stand; jog after a class the model lacks; not walk after walk


def test_delays_count_from_the_switch_and_no_false_switch_where_the_truth_is_undecided():
    t = np.arange(200) / 100.0
    truth = np.array(["stand"] * 100 + [""] * 20 + ["walk"] * 80, dtype=object)
    modes = ["stand"] * 110 + ["jog"] * 5 + ["stand"] * 15 + ["walk"] * 70  # a jog reported only where undecided
    found, false = delays(modes, t, truth, true_switches(truth, CLASSES))
    assert np.allclose(found, [0.1])  # walk from frame 130, the switch at 120
    assert false == 0
    modes[50:55] = ["jog"] * 5  # where the truth says stand: false
    assert delays(modes, t, truth, true_switches(truth, CLASSES))[1] == 1


def test_false_switches_are_named_by_the_clip_they_fall_in_and_what_was_read():
    import gaitrt

    n = 400
    t = np.arange(n) / 100.0
    truth = np.array(["stand"] * 150 + ["walk"] * 250, dtype=object)
    modes = ["stand"] * 150 + ["walk"] * 250
    modes[40:60] = ["quasi-static"] * 20  # in the first clip, standing read as quasi-static work
    modes[170:180] = ["jog"] * 10  # within 1.5 s of the true switch: part of telling it, not false
    modes[320:340] = ["jog"] * 20  # in the second clip, 1.7 s after the switch: walking read as jogging
    switches = true_switches(truth, CLASSES + ["quasi-static"])
    assert false_switches(modes, t, truth, switches) == [40, 320]  # the returns to the truth are not false either
    zeros = np.zeros((n, 3))
    rec = gaitrt.Recording(t, zeros, zeros, zeros, None, np.ones((n, 3), bool), 100.0, metadata={"clips": ["a.bvh", "b.bvh"], "seam_frame": 150})
    assert false_switches_by_clip(rec, modes, truth, switches) == {"a.bvh: stand -> quasi-static": 1, "b.bvh: walk -> jog": 1}
    rec.metadata.clear()  # a recording that is no join (the SIMULATED walker): by what was read alone
    assert false_switches_by_clip(rec, modes, truth, switches) == {"stand -> quasi-static": 1, "walk -> jog": 1}


def test_each_kind_of_switch_is_read_over_its_first_one_and_a_half_seconds():
    import gaitrt

    t = np.arange(600) / 100.0
    truth = np.array(["stand"] * 200 + [""] * 10 + ["walk"] * 190 + ["stand"] * 200, dtype=object)
    modes = ["stand"] * 200 + ["jog"] * 60 + ["walk"] * 340  # the walk from standing told as jogging at first
    modes[400:600] = ["walk"] * 50 + ["stand"] * 150  # the stop told 0.5 s late
    switches = true_switches(truth, CLASSES)
    assert switches == [210, 400]
    reads = reads_after_switches(modes, t, truth, switches)
    assert reads == {"stand -> walk": {"jog": 50, "walk": 100}, "walk -> stand": {"walk": 50, "stand": 100}}  # the undecided frames passed over
    zeros = np.zeros((600, 3))
    rec = gaitrt.Recording(t, zeros, zeros, zeros, None, np.ones((600, 3), bool), 100.0)
    summed = scored_delays([(rec, truth), (rec, truth)], [modes, modes], CLASSES)["first_1_5_s_read_as"]
    assert summed["stand -> walk"] == {"walk": 2 / 3, "jog": 1 / 3}  # shares over both recordings, most read first
    assert list(summed["walk -> stand"]) == ["stand", "walk"]


def test_the_feet_show_a_switch_where_the_support_phase_changes_as_that_switch_needs():
    t = np.arange(400) / 100.0
    truth = lambda a, b, n=400: np.array([a] * 100 + [b] * (n - 100), dtype=object)  # noqa: E731  (the switch at frame 100)
    walking = np.array([SINGLE] * 40 + [DOUBLE] * 10, float)
    stopping = np.concatenate([np.tile(walking, 4), [SINGLE] * 20, [DOUBLE] * 180])  # the last step lands at frame 220
    assert feet_onset(stopping, t, truth("walk", "stand"), 100) == 220  # not the short double supports of the walk (0.1 s)
    assert feet_onset(stopping, t, truth("jog", "stand"), 100) == 220
    assert feet_onset(stopping[:260], t, truth("walk", "stand", 260), 100) is None  # never half a second with both feet down
    short = truth("walk", "stand")
    short[250:] = "walk"
    assert feet_onset(stopping, t, short, 100) is None  # nor within the standing segment
    starting = np.concatenate([[DOUBLE] * 130, walking, walking])
    assert feet_onset(starting, t, truth("stand", "walk", 230), 100) == 130  # the first foot off
    running = np.concatenate([[SINGLE] * 85, [FLIGHT] * 10, [SINGLE] * 30])
    assert feet_onset(running, t, truth("walk", "jog", 125), 100) is None  # no flight after the switch
    assert feet_onset(np.concatenate([walking, walking, running]), t, truth("walk", "jog", 225), 100) == 185  # the first flight, not the walk's double support
    assert feet_onset(np.concatenate([walking, walking, walking]), t, truth("jog", "walk", 150), 100) == 140  # the first double support
    assert feet_onset(starting, t, truth("stand", "quasi-static", 230), 100) is None  # the feet do not show it


def test_delays_are_given_by_kind_and_from_where_the_feet_show_the_switch():
    import gaitrt

    t = np.arange(600) / 100.0
    truth = np.array(["stand"] * 200 + ["walk"] * 400, dtype=object)
    modes = ["stand"] * 260 + ["walk"] * 340  # walk reported 0.6 s after the truth's switch
    phase = np.concatenate([[DOUBLE] * 240, np.tile([SINGLE] * 40 + [DOUBLE] * 10, 8)[:360]])  # the first foot off 0.4 s after it
    zeros = np.zeros((600, 3))
    rec = gaitrt.Recording(t, zeros, zeros, zeros, None, np.ones((600, 3), bool), 100.0)
    r = scored_delays([(rec, truth)], [modes], CLASSES, [phase])
    assert r["by_kind"]["stand -> walk"]["n"] == 1 and np.isclose(r["by_kind"]["stand -> walk"]["median_ms"], 600)
    assert r["from_feet"]["n"] == 1 and np.isclose(r["from_feet"]["median_ms"], 200)  # 0.6 s less the 0.4 s the feet took
    assert np.isclose(r["median_ms"], 600)  # the truth's delay stays the figure
    assert "from_feet" not in scored_delays([(rec, truth)], [modes], CLASSES)  # only given the phases


def test_the_change_detector_switches_sooner_on_stronger_evidence_and_the_hold_after_its_frames():
    def run(p_new):
        probs = np.array([[0.9, 0.05, 0.05]] * 10 + [[1 - p_new - 0.02, p_new, 0.02]] * 40)
        ok = np.ones(len(probs), bool)
        modes = cusum_modes(probs, ok, CLASSES, clip=2.0, threshold=12.0)
        return modes.index("walk") - 10 if "walk" in modes else None

    strong, weak = run(0.95), run(0.6)
    assert strong is not None and weak is not None and strong < weak
    assert run(0.3) is None  # never leads: never reported
    probs = np.array([[0.9, 0.05, 0.05]] * 10 + [[0.1, 0.85, 0.05]] * 20)
    held = held_modes(probs, np.ones(30, bool), np.arange(30) / 120.0, CLASSES, 12)
    assert held.index("walk") == 10 + 11  # the 12th frame that walk leads


def test_a_run_folder_names_its_split():
    assert split_of("group-bd") == "group:bd"
    assert split_of("folds-cmu_subsets-0-2") == "folds:cmu_subsets:0/2"
    assert split_of("source-bandai_namco_motiondataset") == "source:bandai_namco_motiondataset"


def test_the_joined_real_clips_truth_is_the_labellers_per_frame():
    """A Bandai standing gesture with three real jumps (`byebye_active_001`) joined to a walk:
    its jumps are `jump` and its fast-moving frames undecided in the truth the delays are
    scored on, as the labeller says, not `stand` throughout (which made a model's right
    `jump` a false switch)."""
    import gaitrt
    from conftest import BANDAI_WALK, DATA, data_path
    from gaitrt.frames import resample_recording
    from gaitrt.labelling import entries_by_name, label_frames, read_entry
    from gaitrt.labels import UNLABELLED
    from suite import labelled_join

    data_path(BANDAI_WALK)
    entries = entries_by_name(DATA)
    wave = entries["bandai_namco_motiondataset/dataset-1/data/dataset-1_byebye_active_001.bvh"]
    rec, truth = labelled_join(wave, entries[BANDAI_WALK])
    a, _ = resample_recording(read_entry(wave), 120.0)
    want = label_frames("stand", a.t, *gaitrt.recording_features(a))
    assert "jump" in set(want) and UNLABELLED in set(want)
    head = next((k for k in range(len(a)) if not np.allclose(rec.base[k], a.base[k])), len(a))  # where the blend into the walk starts
    assert list(truth[:head]) == list(want[:head])
    assert "walk" in set(truth[head:])
