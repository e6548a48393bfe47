"""bench_people's count of errors by the time since the truth last changed (a late model
errs right after a change, one that misreads a person where the truth never changed) and
its reader that is always right but late."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from bench_people import errors_since_change, finished_runs, kept_epoch, seconds_since_change, seconds_since_decided  # noqa: E402


def test_seconds_since_change_counts_undecided_as_a_truth_and_inf_before_any_change():
    labels = np.array(["stand"] * 3 + [""] * 2 + ["walk"] * 3, dtype=object)
    since = seconds_since_change(labels, 10.0)
    assert np.all(np.isinf(since[:3]))
    assert since[3:] == pytest.approx([0.0, 0.1, 0.0, 0.1, 0.2])
    assert np.all(np.isinf(seconds_since_change(np.array(["walk"] * 4, dtype=object), 10.0)))
    starts_undecided = np.array([""] * 2 + ["walk"] * 2 + ["jog"] * 2, dtype=object)  # a stream's start is no change
    assert list(seconds_since_change(starts_undecided, 10.0)) == pytest.approx([np.inf] * 4 + [0.0, 0.1])


def test_a_late_model_errs_in_the_first_bin_and_a_wrong_one_where_nothing_changed():
    rate = 100.0
    labels = np.array(["stand"] * 200 + ["walk"] * 200, dtype=object)
    since, since_start = seconds_since_change(labels, rate), seconds_since_decided(labels, rate)
    late = labels.copy()
    late[200:220] = "stand"  # 0.2 s late
    late[0:5] = "unknown"  # not answered: not counted
    bins = errors_since_change(labels, late, since, since_start)
    assert bins["0-0.25 s"] == {"frames": 25, "wrong": 20}
    assert bins["stream start"] == {"frames": 95, "wrong": 0} and bins["unchanged"] == {"frames": 100, "wrong": 0}
    assert sum(b["frames"] for b in bins.values()) == 395
    wrong = np.where(labels == "stand", "walk", "stand").astype(object)
    bins = errors_since_change(labels, wrong, since, since_start)
    assert bins["stream start"]["wrong"] + bins["unchanged"]["wrong"] == 200


def test_the_right_but_late_reader_answers_the_truth_of_that_long_ago():
    from bench_people import right_but_late

    labels = np.array(["stand"] * 5 + [""] * 2 + ["walk"] * 5, dtype=object)
    on_time = right_but_late(labels, 10.0, 0.0, 3)
    assert list(on_time) == ["unknown"] * 2 + ["stand"] * 5 + ["walk"] * 5  # an undecided frame keeps the last truth
    late = right_but_late(labels, 10.0, 0.3, 1)
    assert list(late) == ["stand"] * 10 + ["walk"] * 2  # late after the change; the first mode is no change
    starts_undecided = np.array([""] * 2 + ["walk"] * 3, dtype=object)
    assert list(right_but_late(starts_undecided, 10.0, 0.3, 1)) == ["unknown"] * 2 + ["walk"] * 3
    assert list(right_but_late(np.array([""] * 3, dtype=object), 10.0, 0.0, 1)) == ["unknown"] * 3


def test_the_kept_epoch_is_read_from_the_runs_history_one_based(tmp_path):
    import json

    (tmp_path / "history.json").write_text(json.dumps({"train_loss": [1, 0.9, 0.8, 0.7], "val_loss": [1, 0.9, 1.1, 1.2], "best_epoch": 0}))
    assert kept_epoch(tmp_path) == {"kept": 1, "trained": 4}
    assert kept_epoch(tmp_path / "elsewhere") is None  # a run without a history (an ensemble, a re-stamped file)


def test_misreads_are_counted_by_activity_most_wrong_first():
    from bench_people import misreads_by_activity

    truths = [np.array(["stand"] * 4, dtype=object), np.array(["walk"] * 3, dtype=object), np.array(["stand"] * 2, dtype=object)]
    preds = [np.array(["unknown", "stand", "quasi-static", "quasi-static"], dtype=object), np.array(["walk", "jog", "stand"], dtype=object), np.array(["jump", "stand"], dtype=object)]
    out = misreads_by_activity(["bow", "walk", "bow"], truths, preds)
    assert list(out) == ["bow", "walk"]  # the same activity's recordings are summed
    assert out["bow"] == {"frames": 6, "wrong": 3, "misreads": {"stand -> quasi-static": 2, "stand -> jump": 1}}  # unanswered is no misread
    assert out["walk"] == {"frames": 3, "wrong": 2, "misreads": {"walk -> jog": 1, "walk -> stand": 1}}
    assert misreads_by_activity([""], [np.array(["walk"], dtype=object)], [np.array(["jog"], dtype=object)])["?"]["wrong"] == 1


def test_runs_are_scored_over_the_mixed_trials_their_split_was_made_over_unless_asked_for_a_named_split():
    from bench_people import scored_with_mixed_trials

    assert scored_with_mixed_trials("group:bd", True, False, False) and not scored_with_mixed_trials("group:bd", False, False, False)
    assert scored_with_mixed_trials("source:bandai", False, True, False)  # never saw them: scored on them too
    assert not scored_with_mixed_trials("groups:cmu01,cmu02", True, False, True)  # saw them: scored on what a run without them holds out
    assert scored_with_mixed_trials("folds:cmu_subsets:0/2", True, False, True) and not scored_with_mixed_trials("recording", False, True, False)  # other splits: their own clips


def test_only_finished_honest_runs_are_scored_and_none_is_an_error_not_a_traceback(tmp_path):
    import json
    import subprocess

    for run, m in {"recording/tcn": {"onnx": "gaitrt-tcn.onnx"}, "random/tcn": {"onnx": "x.onnx", "leaky": True}, "group-bd/tcn": {}}.items():
        (tmp_path / run).mkdir(parents=True)
        (tmp_path / run / "metrics.json").write_text(json.dumps(m))
    assert finished_runs(tmp_path, "*/*") == [(tmp_path / "recording/tcn/metrics.json", {"onnx": "gaitrt-tcn.onnx"})]  # the leaky split and a run still training are left out
    empty = tmp_path / "empty"
    empty.mkdir()
    done = subprocess.run([sys.executable, str(Path(__file__).resolve().parents[1] / "benches" / "bench_people.py"), str(empty)], capture_output=True, text=True)
    assert done.returncode == 2 and "error: no finished runs under" in done.stderr and "Traceback" not in done.stderr


def test_the_confusion_matrix_counts_answers_outside_the_classes_as_no_answer_and_f1_covers_the_classes_held():
    from bench_people import confusion, per_class_f1, score

    classes = ["stand", "walk", "jog"]
    truth = np.array(["stand", "stand", "walk", "walk", "walk"], dtype=object)
    pred = np.array(["stand", "unknown", "walk", "jog", "stairs-up"], dtype=object)
    cm = confusion(truth, pred, classes)
    np.testing.assert_array_equal(cm, [[1, 0, 0, 1], [0, 1, 1, 1], [0, 0, 0, 0]])
    assert per_class_f1(cm, classes) == {"stand": 2 / 3, "walk": 0.5}  # jog is not in the truth: no F1
    r = score(truth, pred, classes)
    assert r["per_class_f1"] == per_class_f1(cm, classes) and r["confusion"] == cm.tolist() and r["answered"] == 3
