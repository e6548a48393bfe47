"""The shipped classical recognizer: a distance-weighted KNN (weights 1/d^2, the second
reference's best model) over z-scored, GA-selected per-stride parameters, stored as plain
arrays in a .npz (no scikit-learn needed at run time; tests check it against scikit-learn)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError
from ..features import FEATURE_VERSION


@dataclass(frozen=True)
class StrideKNN:
    classes: list[str]
    columns: np.ndarray  # indices into stride_features.NAMES
    mean: np.ndarray
    std: np.ndarray
    x: np.ndarray  # (n, len(columns)) z-scored training strides
    y: np.ndarray  # (n,) class index
    k: int
    rate_hz: float
    metadata: dict

    def predict_proba(self, strides: np.ndarray) -> np.ndarray:
        """(m, 22) raw stride vectors -> (m, classes) weighted votes, normalised."""
        z = (np.atleast_2d(strides)[:, self.columns] - self.mean) / self.std
        d = np.sqrt(((z[:, None, :] - self.x[None]) ** 2).sum(-1))  # (m, n)
        k = min(self.k, len(self.y))
        nearest = np.argsort(d, axis=1, kind="stable")[:, :k]
        w = 1.0 / np.maximum(np.take_along_axis(d, nearest, 1), 1e-12) ** 2
        votes = np.zeros((len(z), len(self.classes)))
        for i in range(len(z)):
            np.add.at(votes[i], self.y[nearest[i]], w[i])
        return votes / votes.sum(1, keepdims=True)

    def save(self, path: Path) -> Path:
        np.savez(path, classes=np.array(self.classes), columns=self.columns, mean=self.mean, std=self.std, x=self.x, y=self.y, k=self.k, rate_hz=self.rate_hz, feature_version=FEATURE_VERSION, metadata=json.dumps(self.metadata))
        return path


def load_stride_knn(path: str | Path) -> StrideKNN:
    path = Path(path)
    try:
        z = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as e:
        raise ModelError(f"{path}: not a gaitrt classical model ({e})") from None
    if int(z["feature_version"]) != FEATURE_VERSION:
        raise ModelError(f"{path}: the classical model expects features version {int(z['feature_version'])}, this gaitrt computes version {FEATURE_VERSION}")
    return StrideKNN([str(c) for c in z["classes"]], z["columns"], z["mean"], z["std"], z["x"], z["y"], int(z["k"]), float(z["rate_hz"]), json.loads(str(z["metadata"])))
