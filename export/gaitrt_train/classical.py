"""The classical real-time recognizer of the second reference, trained and scored on the same
clips and honest splits as the TCN: per-stride parameters (`gaitrt.classical`), z-scored on
the training strides, feature selection by PCA or a genetic algorithm, and its 12 models.

Models (scikit-learn; MATLAB's presets as the reference used them):
- SVM, one-against-one: linear, quadratic (poly 2), cubic (poly 3), and Gaussian with kernel
  scale sqrt(P)/4 (fine), sqrt(P) (medium), 4 sqrt(P) (coarse), gamma = 1 / scale^2.
- KNN: fine (k=1), medium (k=10), coarse (k=100), cosine (k=10), cubic (Minkowski p=3, k=10),
  weighted (k=10, weights 1/d^2 as MATLAB's squared-inverse).

Genetic algorithm: population 100, 100 generations, 2 elites, tournament selection (size 3),
uniform crossover, bit-flip mutation 1/P, fitness = 10-fold cross-validated error of the
classifier being tuned (ties: fewer features). Seeded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from sklearn.base import clone
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.neighbors import KNeighborsClassifier
from sklearn.svm import SVC


def _inverse_square(d: np.ndarray) -> np.ndarray:
    return 1.0 / np.maximum(d, 1e-12) ** 2


def model_zoo(n_features: int) -> dict:
    scale = math.sqrt(max(n_features, 1))
    gauss = lambda s: SVC(kernel="rbf", gamma=1.0 / (s * s), decision_function_shape="ovo")  # noqa: E731
    return {
        "linear SVM": SVC(kernel="linear", decision_function_shape="ovo"),
        "quadratic SVM": SVC(kernel="poly", degree=2, coef0=1.0, gamma=1.0, decision_function_shape="ovo"),
        "cubic SVM": SVC(kernel="poly", degree=3, coef0=1.0, gamma=1.0, decision_function_shape="ovo"),
        "fine Gaussian SVM": gauss(scale / 4),
        "medium Gaussian SVM": gauss(scale),
        "coarse Gaussian SVM": gauss(scale * 4),
        "fine KNN": KNeighborsClassifier(n_neighbors=1),
        "medium KNN": KNeighborsClassifier(n_neighbors=10),
        "coarse KNN": KNeighborsClassifier(n_neighbors=100),
        "cosine KNN": KNeighborsClassifier(n_neighbors=10, metric="cosine"),
        "cubic KNN": KNeighborsClassifier(n_neighbors=10, metric="minkowski", p=3),
        "weighted KNN": KNeighborsClassifier(n_neighbors=10, weights=_inverse_square),
    }


def sized(model, n_fit: int):
    """A fresh copy of `model` that can fit `n_fit` strides: a KNN asks for at most
    n_fit - 1 neighbours (the coarse KNN's 100 exceed a small fold's strides)."""
    model = clone(model)
    if isinstance(model, KNeighborsClassifier):
        model.set_params(n_neighbors=min(model.n_neighbors, max(1, n_fit - 1)))
    return model


def for_cv(model, y: np.ndarray, folds: int = 10, seed: int = 0):
    """`model` sized for a stratified `folds`-fold CV of labels `y`, and that CV (fewer folds
    when the rarest class has fewer strides than that)."""
    counts = np.bincount(y)
    folds = max(2, min(folds, int(counts[counts > 0].min())))
    return sized(model, int(len(y) * (folds - 1) / folds)), StratifiedKFold(folds, shuffle=True, random_state=seed)


def cv_error(model, x: np.ndarray, y: np.ndarray, folds: int = 10, seed: int = 0) -> float:
    model, cv = for_cv(model, y, folds, seed)
    return 1.0 - float(np.mean(cross_val_score(model, x, y, cv=cv)))


@dataclass
class GAResult:
    mask: np.ndarray
    error: float
    history: list[float]


def genetic_selection(model, x: np.ndarray, y: np.ndarray, population: int = 100, generations: int = 100, elites: int = 2, seed: int = 0, folds: int = 10) -> GAResult:
    """The feature subset (boolean mask) with the lowest cross-validated error."""
    rng = np.random.default_rng(seed)
    p = x.shape[1]
    cache: dict[bytes, float] = {}

    def fitness(mask: np.ndarray) -> float:
        key = np.packbits(mask).tobytes()
        if key not in cache:
            cache[key] = cv_error(model, x[:, mask], y, folds, seed) if mask.any() else 1.0
        return cache[key]

    pop = rng.random((population, p)) < 0.5
    pop[~pop.any(1), rng.integers(p)] = True
    history = []
    for _ in range(generations):
        scores = np.array([fitness(m) + 1e-6 * m.sum() for m in pop])  # ties: fewer features
        order = np.argsort(scores)
        history.append(float(scores[order[0]]))
        nxt = [pop[i].copy() for i in order[:elites]]
        while len(nxt) < population:
            parents = []
            for _ in range(2):
                contenders = rng.integers(population, size=3)
                parents.append(pop[contenders[np.argmin(scores[contenders])]])
            child = np.where(rng.random(p) < 0.5, parents[0], parents[1])
            child ^= rng.random(p) < 1.0 / p
            if not child.any():
                child[rng.integers(p)] = True
            nxt.append(child)
        pop = np.array(nxt)
    best = min(pop, key=lambda m: fitness(m) + 1e-6 * m.sum())
    return GAResult(best, fitness(best), history)


def pca_transform(x_train: np.ndarray, variance: float = 0.95):
    from sklearn.decomposition import PCA

    return PCA(n_components=variance, svd_solver="full").fit(x_train)
