"""Shipping trained models (gaitrt-train): the model card says which label sets ship, whether
stairs were learned and from what, and compares a set shipped beside the default with it."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

from gaitrt_train.ship import card  # noqa: E402

GAIT = ["stand", "walk"]
STAIRS = ["stairs-up", "stairs-down", "step-up", "step-down"]


def _runs(folder, classes):
    """A training folder as `card` reads it: the recording split's window and streaming runs."""
    run = {"model": "TCN", "split": "recording", "leaky": False, **dict.fromkeys(("train_loss", "val_loss", "accuracy", "precision", "recall", "f1", "mcc"), 0.5),
           "per_class_f1": dict.fromkeys(classes, 0.5), "architecture": {"channels": [8, 16], "kernel": 7, "context": 200}, "parameters": 10}
    for name in ("tcn", "streaming"):
        (folder / "recording" / name).mkdir(parents=True)
        (folder / "recording" / name / "metrics.json").write_text(json.dumps(run))
    (folder / "table.json").write_text(json.dumps({"recording/tcn": run}))
    return folder


@pytest.mark.parametrize("classes", [GAIT, GAIT + STAIRS])
def test_the_model_card_says_whether_stairs_were_learned_and_from_what(tmp_path, classes):
    runs = _runs(tmp_path, classes)
    delay = {"takes": 3, "median": 0.4, "p90": 0.6, "missed": 1}
    stairs = {"simulated": {"model": "/x/gaitrt-streaming.onnx", "takes": 40, "per_class_f1": {c: 0.95 for c in classes}, "first_step_delay_s": {c: delay for c in classes if "-" in c}}}
    (tmp_path / "stairs.json").write_text(json.dumps(stairs))
    text = card(runs, None, "streaming", None, tmp_path / "stairs.json")
    if "stairs-up" in classes:
        assert "no real stairs recording was in training" in text and "| SIMULATED walker, random builds | gaitrt-streaming.onnx | 40 | 0.950 |" in text
        assert "0.40 (1)" in text and "No stairs or steps in the label set" not in text
    else:
        assert "No stairs or steps in the label set" in text and "Stairs and steps (made" not in text


def test_the_model_card_of_a_stairs_set_shipped_beside_compares_it_with_the_default(tmp_path):
    runs = _runs(tmp_path, GAIT)
    fold = lambda f1, **more: {"split": "group:bd", "model": "TCN", "recordings": 3, "frames": 100, "macro_f1": f1, "per_class_f1": {"stand": f1}, "window_macro_f1": f1, **more}  # noqa: E731
    (tmp_path / "people.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold(0.70)}}))
    (tmp_path / "people-stairs.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold(0.60, read_as_stairs=0.05)}}))
    text = card(runs, None, "streaming", tmp_path / "people.json", None, runs, tmp_path / "people-stairs.json")
    assert "--label-set stairs" in text and "no real stairs recording was in training" in text
    assert "| group:bd | 0.700 | 0.600 | 5.0% |" in text and "**0.600** macro-F1 on average against the default's **0.700**" in text
