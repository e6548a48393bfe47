"""The starts benchmark (benches/bench_starts.py): a walk made to start from standing and stop
in it is scored as the suite scores switches, both switches found and each read over its
first 1.5 s."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from gaitrt.frames import resample_recording
from gaitrt.model import bundled_model_path, load_model

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from bench_starts import scored_starts  # noqa: E402
from gaitrt_train.data import Take, start_stop_takes  # noqa: E402


def test_a_made_start_and_stop_is_scored_as_two_switches_each_read_over_its_first_seconds(bandai_walk):
    rec, _ = resample_recording(bandai_walk, 120.0)
    take = Take("walk", "bandai", "a", rec, np.array(["walk"] * len(rec), dtype=object), None, [])
    made = start_stop_takes([take], 1, np.random.default_rng(0))
    assert len(made) == 1
    r = scored_starts(made, load_model(bundled_model_path()))
    assert r["switches"] == 2 and set(r["first_1_5_s_read_as"]) == {"stand -> walk", "walk -> stand"}
    assert all(abs(sum(shares.values()) - 1) < 1e-9 for shares in r["first_1_5_s_read_as"].values())
