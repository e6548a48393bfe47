"""bench_people's count of errors by the time since the truth last changed: a late model
errs right after a change, one that misreads a person where the truth never changed."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from bench_people import errors_since_change, seconds_since_change  # noqa: E402


def test_seconds_since_change_counts_undecided_as_a_truth_and_inf_before_any_change():
    labels = np.array(["stand"] * 3 + [""] * 2 + ["walk"] * 3, dtype=object)
    since = seconds_since_change(labels, 10.0)
    assert np.all(np.isinf(since[:3]))
    assert since[3:] == pytest.approx([0.0, 0.1, 0.0, 0.1, 0.2])
    assert np.all(np.isinf(seconds_since_change(np.array(["walk"] * 4, dtype=object), 10.0)))


def test_a_late_model_errs_in_the_first_bin_and_a_wrong_one_where_nothing_changed():
    rate = 100.0
    labels = np.array(["stand"] * 200 + ["walk"] * 200, dtype=object)
    since = seconds_since_change(labels, rate)
    late = labels.copy()
    late[200:220] = "stand"  # 0.2 s late
    late[0:5] = "unknown"  # not answered: not counted
    bins = errors_since_change(labels, late, since)
    assert bins["0-0.25 s"] == {"frames": 25, "wrong": 20}
    assert bins["unchanged"] == {"frames": 195, "wrong": 0}
    assert sum(b["frames"] for b in bins.values()) == 395
    wrong = np.where(labels == "stand", "walk", "stand").astype(object)
    assert errors_since_change(labels, wrong, since)["unchanged"] == {"frames": 200, "wrong": 200}
