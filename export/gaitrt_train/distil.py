"""Distillation's second target (`[train] teachers`): the averaged class probabilities that
the same run (SPLIT/MODEL) of other trainings gives every training window. Each teacher is
its own exported model, its normalisation inside, read as the runtime reads it; trained
without the split's held-out people, it passes none of them on."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gaitrt.errors import ConfigError, ModelError
from gaitrt.model import load_model

from .windows import Windows

BATCH = 256


def teacher_probabilities(teachers: list[Path], run: Path, windows: Windows, classes: list[str]) -> np.ndarray:
    """(N, classes): the teachers' mean probabilities of each window (`run`: SPLIT/MODEL)."""
    total = np.zeros((len(windows), len(classes)), np.float32)
    for folder in teachers:
        metrics_path = folder / run / "metrics.json"
        if not metrics_path.is_file():
            raise ConfigError(f"[train] teachers: {metrics_path} not found (every teacher needs the run {run})")
        onnx_path = metrics_path.parent / Path(json.loads(metrics_path.read_text()).get("onnx", "")).name
        try:
            model = load_model(onnx_path)
            session = model.window_session()
        except ModelError as e:
            raise ConfigError(f"[train] teachers: {e}") from None
        if list(model.info.classes) != list(classes):
            raise ConfigError(f"[train] teachers: {onnx_path} knows {list(model.info.classes)}, this training {list(classes)}")
        for start in range(0, len(windows), BATCH):
            total[start : start + BATCH] += session.run(windows.x[start : start + BATCH].transpose(0, 2, 1))  # (N, window, F), as the runtime feeds it
    return total / len(teachers)
