"""Scores of a classifier: the paper's Table I (accuracy, macro precision, recall, F1) and
the second reference's Table 1 (sensitivity, specificity, AUC, MCC), per-class F1 and the
confusion matrix. Plain numpy and scikit-learn; no torch."""

from __future__ import annotations

import numpy as np
from sklearn.metrics import confusion_matrix, matthews_corrcoef, precision_recall_fscore_support, roc_auc_score


def scores(y_true: np.ndarray, probabilities: np.ndarray, classes: list[str]) -> dict:
    y_pred = probabilities.argmax(1)
    labels = list(range(len(classes)))
    p, r, f1, support = precision_recall_fscore_support(y_true, y_pred, labels=labels, zero_division=0)
    cm = confusion_matrix(y_true, y_pred, labels=labels)
    present = support > 0
    tn = cm.sum() - cm.sum(0) - cm.sum(1) + np.diag(cm)
    fp = cm.sum(0) - np.diag(cm)
    specificity = np.where(tn + fp > 0, tn / np.maximum(tn + fp, 1), 0.0)
    auc = _auc(y_true, probabilities, np.flatnonzero(present))
    return {
        "n": int(len(y_true)),
        "accuracy": float(np.mean(y_pred == y_true)) if len(y_true) else float("nan"),
        "precision": float(p[present].mean()),
        "recall": float(r[present].mean()),
        "f1": float(f1[present].mean()),
        "sensitivity": float(r[present].mean()),
        "specificity": float(specificity[present].mean()),
        "auc": auc,
        "mcc": float(matthews_corrcoef(y_true, y_pred)) if len(y_true) else float("nan"),
        "per_class_f1": {c: float(f1[i]) for i, c in enumerate(classes) if present[i]},
        "support": {c: int(support[i]) for i, c in enumerate(classes)},
        "confusion": cm.tolist(),
    }


def _auc(y_true: np.ndarray, probabilities: np.ndarray, present: np.ndarray) -> float:
    """Macro one-vs-rest AUC over the classes present (binary AUC when there are two)."""
    if len(present) < 2:
        return float("nan")
    p = probabilities[:, present]
    p = p / np.maximum(p.sum(1, keepdims=True), 1e-12)
    keep = np.isin(y_true, present)
    if len(present) == 2:
        return float(roc_auc_score(y_true[keep] == present[1], p[keep, 1]))
    return float(roc_auc_score(y_true[keep], p[keep], multi_class="ovr", average="macro", labels=present))


def loss_text(value: float | None) -> str:
    """A run's loss in a table; None: no epoch trained (`[train] epochs = 0`, the starting weights as they are)."""
    return "untrained" if value is None else f"{value:.3f}"
