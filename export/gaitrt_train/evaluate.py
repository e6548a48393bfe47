"""Score an exported ONNX model on shared recordings, through onnxruntime only: the window
model on the test windows, the streaming model stepped over each test clip from its first
frame (as the runtime would) and read at each window's last frame."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitrt.model import load_model

from .data import shared_clips
from .metrics import scores
from .windows import make_windows


def evaluate_model(path: Path, data_dir: Path, split: str = "recording", seed: int = 0, mixed_trials: bool = False) -> dict:
    """Scores on the split's test part, the split made over the clips the model was trained
    with (`mixed_trials`: CMU's mixed trials among them, as its `[data]` said)."""
    model = load_model(path)
    info = model.info
    clips = shared_clips(data_dir, info.rate_hz, units=info.units, settings=info.feature_config, mixed_trials=mixed_trials)  # the features the model was trained on
    from .experiment import real_split

    chosen = list(range(len(clips))) if split == "all" else real_split(split, clips, seed)[2]
    subset = [clips[i] for i in chosen]
    windows = make_windows(subset, info.classes, info.window, 50, info.min_context)
    if model.kind == "window":
        session = model.window_session()
        probabilities = np.concatenate([session.run(windows.x[i : i + 256].transpose(0, 2, 1)) for i in range(0, len(windows), 256)])
    else:
        stepper = model.stepper()
        probabilities = np.zeros((len(windows), len(info.classes)), np.float32)
        by_clip: dict[int, dict[int, int]] = {}
        for i, (c, e) in enumerate(zip(windows.clip.tolist(), windows.end.tolist())):
            by_clip.setdefault(c, {})[e] = i  # clip -> {end frame: window}
        for k, clip in enumerate(subset):
            wanted = by_clip.get(k)
            if not wanted:
                continue
            stepper.reset()
            for t, row in enumerate(clip.features):
                p = stepper.step(row)
                if t + 1 in wanted:
                    probabilities[wanted[t + 1]] = p
    metrics = scores(windows.y, probabilities, info.classes)
    metrics.update(model=str(path), split=split, kind=model.kind)
    return metrics
