"""The invariance benchmark's walk onsets (benches/bench_invariance.py): what the first 1.5 s
of a SIMULATED walk from standing are read as, whole and per half second; and the benchmarks
that take a model file name a missing one in a usage error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitrt.model import bundled_model_path, load_model

BENCHES = Path(__file__).resolve().parents[1] / "benches"
sys.path.insert(0, str(BENCHES))

from bench_invariance import answered_counts, walk_onsets  # noqa: E402
from switch_scores import shares  # noqa: E402


def test_answered_counts_take_only_answered_frames_inside_the_span():
    t = np.arange(10) / 10.0
    m = np.array(["unknown", "stand", "stand", "walk", "jog", "walk", "unknown", "walk", "jog", "stand"], dtype=object)
    assert answered_counts(m, t, 0.0, 0.5) == {"stand": 2, "walk": 1, "jog": 1}
    assert answered_counts(m, t, 0.5, 1.0) == {"walk": 2, "jog": 1, "stand": 1}
    assert answered_counts(m, t, 0.6, 0.7) == {}


def test_shares_sum_to_one_and_an_empty_span_has_none():
    assert shares({"span": {"jog": 3, "walk": 1}}) == {"span": {"jog": 0.75, "walk": 0.25}}
    assert shares({"span": {}}) == {"span": {}}


def test_walk_onsets_are_read_whole_and_per_half_second():
    r = walk_onsets(load_model(bundled_model_path()), quick=True)
    assert list(r["walk_onset_read_as_by_half_second"]) == ["0-0.5 s", "0.5-1 s", "1-1.5 s"]
    for read in [r["walk_onset_read_as"], *r["walk_onset_read_as_by_half_second"].values()]:
        assert abs(sum(read.values()) - 1) < 1e-9
    # the whole is the halves' frames pooled: every mode read in a half is read in the whole
    assert set().union(*r["walk_onset_read_as_by_half_second"].values()) == set(r["walk_onset_read_as"])
    assert 0.0 <= r["stop_read_as_stand"] <= 1.0


@pytest.mark.parametrize("bench, option", [("bench_invariance.py", "--model"), ("suite.py", "--delay-model")])
def test_a_model_file_that_is_not_there_is_a_usage_error_naming_it(tmp_path, bench, option):
    missing = tmp_path / "nope.onnx"
    done = subprocess.run([sys.executable, str(BENCHES / bench), option, str(missing), "--quick"], capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    assert str(missing) in done.stderr and "Traceback" not in done.stderr
