"""The training loop (gaitrt-train, needs PyTorch): the input normalisation, determinism, the
weight average, the schedule, frozen parts, the draws by source, the class weights and the
distilled loss. Whole `gaitrt train` runs and `gaitrt evaluate`: test_training_runs.py.
Windows and splits: test_windows.py; the architectures: test_models.py; the configs:
test_training_config.py; the exported graphs' parity with torch: test_export.py."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gaitrt_train.metrics import scores  # noqa: E402
from gaitrt_train.models import Architecture  # noqa: E402
from gaitrt_train.onnx_export import export_window_model, parity  # noqa: E402

import gaitrt  # noqa: E402
from tcn_setup import SMALL  # noqa: E402

def test_scores_on_a_known_confusion():
    y = np.array([0, 0, 1, 1])
    p = np.array([[0.9, 0.1], [0.4, 0.6], [0.2, 0.8], [0.3, 0.7]])
    s = scores(y, p, ["a", "b"])
    assert s["accuracy"] == 0.75 and s["confusion"] == [[1, 1], [0, 2]]
    assert s["specificity"] == pytest.approx((1.0 + 0.5) / 2) and s["auc"] == 1.0


def test_robust_normalisation_spreads_every_feature_alike_and_bounds_outliers(tmp_path):
    from gaitrt_train.train import ROBUST_CLIP, build_model, fit_normalisation
    from gaitrt_train.windows import Windows

    rng = np.random.default_rng(0)
    scales = np.geomspace(0.01, 100.0, 34)[None, :, None]
    x = (rng.normal(size=(60, 34, 200)) * scales + 3.0).astype(np.float32)
    x[0, :, 5] = 1e4 * scales[0, :, 0]  # one outlier per feature: it sets a min-max span
    w = Windows(x, np.zeros(60, int), np.zeros(60, int), np.full(60, 200), np.full(60, 200))
    lo, hi, clip = fit_normalisation(w, "robust")
    assert clip == ROBUST_CLIP and np.allclose(lo, 3.0, atol=0.05 * scales[0, :, 0])
    m = build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), lo, hi, clip).eval()
    z = m.normalise(torch.from_numpy(x)).numpy()
    assert np.allclose(z[1:].std((0, 2)), 1.0, atol=0.1)  # every feature's spread about one
    assert z.max() == ROBUST_CLIP  # the outlier clipped
    lo, hi, clip = fit_normalisation(w, "minmax")
    assert clip is None and np.allclose(hi, x.max((0, 2)))
    with pytest.raises(gaitrt.errors.ConfigError, match="normalisation"):
        fit_normalisation(w, "zscore")
    # The clip is in the exported graph: an outlier gives the same answer in onnxruntime.
    m = build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), *fit_normalisation(w, "robust")).eval()
    path = export_window_model(m, tmp_path / "robust.onnx", ["a", "b"], 120.0, 200, 30, {})
    assert parity(m, path, x[:4].transpose(0, 2, 1).copy()) <= 1e-4


def test_training_is_deterministic(tmp_path):
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.train import build_model, fit
    from gaitrt_train.windows import Windows

    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 34, 60)).astype(np.float32)
    y = rng.integers(0, 2, 40)
    w = Windows(x, y, np.zeros(40, int), np.full(40, 60), np.full(40, 60))
    losses = []
    for k in range(2):
        torch.manual_seed(0)
        m = build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), x.min((0, 2)), x.max((0, 2)))
        h = fit(m, w, w, 2, TrainSettings(epochs=2, batch=8, threads=1), tmp_path / str(k))
        losses.append(h["train_loss"])
    assert losses[0] == losses[1]


def test_the_weight_average_follows_its_decay_and_is_what_training_keeps(tmp_path):
    from gaitrt.errors import ConfigError
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.train import build_model, fit, weight_average
    from gaitrt_train.windows import Windows

    lin = torch.nn.Linear(1, 1, bias=False)
    avg = weight_average(lin, 0.9)
    seen = []
    for value in (1.0, 3.0, 5.0, 7.0):
        with torch.no_grad():
            lin.weight.fill_(value)
        avg.update_parameters(lin)
        seen.append(float(avg.module.weight))
    # the first copies; then the decay (1 + n) / (10 + n) while below 0.9
    expect = [1.0]
    for n, value in enumerate((3.0, 5.0, 7.0), start=1):
        d = min(0.9, (1 + n) / (10 + n))
        expect.append(expect[-1] * d + value * (1 - d))
    assert seen == pytest.approx(expect)
    for bad in (0.0, 1.0, 1.5):
        with pytest.raises(ConfigError, match="weight_average"):
            weight_average(lin, bad)

    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 34, 60)).astype(np.float32)
    y = rng.integers(0, 2, 40)
    w = Windows(x, y, np.zeros(40, int), np.full(40, 60), np.full(40, 60))
    trained = {}
    for decay in (None, 0.9):
        torch.manual_seed(0)
        m = build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), x.min((0, 2)), x.max((0, 2)))
        fit(m, w, w, 2, TrainSettings(epochs=2, batch=8, threads=1, weight_average=decay), tmp_path / str(decay))
        trained[decay] = m.state_dict()
        saved = torch.load(tmp_path / str(decay) / "checkpoint.pt", weights_only=False)
        assert (saved["average"] is None) == (decay is None)
    # the same batches, so the averaged run's kept weights are not its last ones
    last = torch.load(tmp_path / "0.9" / "checkpoint.pt", weights_only=False)["model"]
    name = next(k for k, _ in m.named_parameters())
    assert not torch.allclose(trained[0.9][name], last[name])


def _noise_and_model():
    """40 windows of noise in two classes and a small TCN for them, seeded."""
    from gaitrt_train.train import build_model
    from gaitrt_train.windows import Windows

    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 34, 60)).astype(np.float32)
    y = rng.integers(0, 2, 40)
    torch.manual_seed(0)
    return Windows(x, y, np.zeros(40, int), np.full(40, 60), np.full(40, 60)), build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), x.min((0, 2)), x.max((0, 2)))


def test_the_cosine_schedule_anneals_every_batch_trains_every_epoch_and_keeps_the_last_weights(tmp_path):
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.train import COSINE_FLOOR, fit

    w, m = _noise_and_model()
    # patience 1 would stop a plateau run after its first worse epoch; cosine trains all four
    settings = TrainSettings(epochs=4, batch=8, threads=1, patience=1, lr=1e-3, schedule="cosine")
    history = fit(m, w, w, 2, settings, tmp_path)
    assert len(history["train_loss"]) == 4 and history["best_epoch"] == 3
    # the rate after each epoch's 5 batches: lr * (floor + (1 - floor) (1 + cos(pi t / T)) / 2)
    floor = 1e-3 * COSINE_FLOOR
    expect = [floor + (1e-3 - floor) * (1 + np.cos(np.pi * 5 * (e + 1) / 20)) / 2 for e in range(4)]
    assert history["lr"] == pytest.approx(expect, rel=1e-6)
    last = torch.load(tmp_path / "checkpoint.pt", weights_only=False)["model"]
    assert all(torch.equal(v, last[k]) for k, v in m.state_dict().items())


def test_frozen_parts_keep_their_weights_and_batch_norm_statistics_while_the_rest_trains(tmp_path):
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.train import fit

    w, m = _noise_and_model()
    before = {k: v.clone() for k, v in m.state_dict().items()}
    fit(m, w, w, 2, TrainSettings(epochs=2, batch=8, threads=1, lr=1e-2, freeze=["input", "blocks"], weight_average=0.9), tmp_path)
    after = m.state_dict()
    held = [k for k in before if k.startswith(("model.input.", "model.blocks."))]
    assert any("running_mean" in k for k in held)  # batch norm statistics are held too, not only weights
    assert all(torch.equal(before[k], after[k]) for k in held)
    assert not torch.equal(before["model.head.0.weight"], after["model.head.0.weight"])
    assert not torch.equal(before["model.head.1.running_mean"], after["model.head.1.running_mean"])
    assert all(p.requires_grad == (not n.startswith(("model.input.", "model.blocks."))) for n, p in m.named_parameters())


def test_the_balanced_draw_gives_each_source_an_equal_share_of_a_class_and_keeps_the_class_shares():
    from gaitrt_train.batches import balanced_draw

    # class 0: 6 windows of source A, 2 of B; class 1: 2 of A only
    y = np.array([0, 0, 0, 0, 0, 0, 0, 0, 1, 1])
    source = np.array(["A"] * 6 + ["B"] * 2 + ["A"] * 2)
    p = balanced_draw(y, source)
    assert p.sum() == pytest.approx(1.0)
    assert p[y == 0].sum() == pytest.approx(0.8) and p[y == 1].sum() == pytest.approx(0.2)  # the classes' shares as before
    assert p[(y == 0) & (source == "A")].sum() == pytest.approx(p[(y == 0) & (source == "B")].sum())  # A's six weigh B's two
    assert len(set(p[(y == 0) & (source == "B")])) == 1  # uniform within a source and class
    with pytest.raises(ValueError, match="one domain per window"):
        balanced_draw(y, source[:-1])


def test_a_tempered_draw_weighs_each_source_by_a_power_of_its_count():
    from gaitrt.errors import ConfigError
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.batches import balanced_draw

    y = np.zeros(20, int)  # one class: 16 windows of source A, 4 of B
    source = np.array(["A"] * 16 + ["B"] * 4)
    share = lambda p: p[source == "A"].sum() / p[source == "B"].sum()  # noqa: E731
    assert share(balanced_draw(y, source, 0.5)) == pytest.approx(2.0)  # sqrt(16) / sqrt(4)
    assert share(balanced_draw(y, source, 1.0)) == pytest.approx(1.0)  # equal shares, the default
    np.testing.assert_allclose(balanced_draw(y, source, 0.0), np.full(20, 0.05))  # as without balance
    with pytest.raises(ConfigError, match="balance_power"):
        TrainSettings(balance="source", balance_power=1.5)


def test_batches_drawn_by_probability_follow_it_and_without_one_are_a_permutation():
    from gaitrt_train.batches import batch_rows as _batches

    rng = np.random.default_rng(0)
    assert sorted(np.concatenate(list(_batches(10, 3, rng))).tolist()) == list(range(10))
    draw = np.array([0.5, 0.3, 0.2, 0.0])
    rows = np.concatenate(list(_batches(4, 64, rng, draw, 20_000)))
    assert len(rows) == 20_000
    assert np.bincount(rows, minlength=4) / 20_000 == pytest.approx(draw, abs=0.015)


def test_a_balanced_training_draws_by_its_windows_sources(tmp_path, monkeypatch):
    from gaitrt_train import train as train_module
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.batches import balanced_draw
    from gaitrt_train.train import build_model, fit
    from gaitrt_train.windows import Windows

    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 34, 60)).astype(np.float32)
    y = rng.integers(0, 2, 40)
    w = Windows(x, y, np.arange(40), np.full(40, 60), np.full(40, 60))
    source = np.where(np.arange(40) < 30, "big", "small")
    seen = []
    real_batches = train_module.batch_rows

    def spy(n, size, rng, draw=None, count=None):
        if rng is not None:  # training's draw (validation goes in order)
            seen.append(draw)
        return real_batches(n, size, rng, draw, count)

    monkeypatch.setattr(train_module, "batch_rows", spy)

    def model():
        return build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), x.min((0, 2)), x.max((0, 2)))

    fit(model(), w, w, 2, TrainSettings(epochs=1, batch=8, threads=1), tmp_path / "uniform")
    fit(model(), w, w, 2, TrainSettings(epochs=1, batch=8, threads=1, balance="source"), tmp_path / "balanced", domains=source)
    assert seen[0] is None and seen[1] == pytest.approx(balanced_draw(y, source))
    with pytest.raises(ValueError, match="needs each training window's domain"):
        fit(model(), w, w, 2, TrainSettings(epochs=1, batch=8, threads=1, balance="source"), tmp_path / "none")


def test_validation_builds_no_autograd_graph():
    # evaluate_loss once ran with gradients on: a graph per validation batch, and a warning.
    import warnings

    from gaitrt_train.losses import class_weights
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.train import build_model, evaluate_loss
    from gaitrt_train.windows import Windows

    rng = np.random.default_rng(0)
    x = rng.normal(size=(12, 34, 60)).astype(np.float32)
    y = rng.integers(0, 2, 12)
    w = Windows(x, y, np.zeros(12, int), np.full(12, 60), np.full(12, 60))
    m = build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), x.min((0, 2)), x.max((0, 2)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loss, acc, f1 = evaluate_loss(m, w, class_weights(y, 2), TrainSettings(), None, None)
    assert np.isfinite(loss) and 0 <= acc <= 1 and 0 <= f1 <= 1


def test_class_weights_are_the_inverse_frequency_to_the_configured_power(tmp_path):
    from gaitrt_train.config import load_experiment_config
    from gaitrt_train.losses import class_weights
    from gaitrt_train.settings import TrainSettings

    y = np.array([0] * 80 + [1] * 16 + [3] * 4)  # class 2 absent
    full = class_weights(y, 4).numpy()
    np.testing.assert_allclose(full, [100 / 80 / 4, 100 / 16 / 4, 0, 100 / 4 / 4], rtol=1e-6)  # the reference
    np.testing.assert_allclose(class_weights(y, 4, 0.5).numpy(), np.sqrt(full), rtol=1e-6)
    np.testing.assert_allclose(class_weights(y, 4, 0.0).numpy(), [1, 1, 0, 1])  # unweighted; an absent class stays out
    for bad in (-0.5, 1.5, float("nan")):
        with pytest.raises(gaitrt.ConfigError, match="class_weight_power"):
            class_weights(y, 4, bad)
        with pytest.raises(gaitrt.ConfigError, match="class_weight_power"):
            TrainSettings(class_weight_power=bad)
    (tmp_path / "tempered.toml").write_text("[train]\nclass_weight_power = 0.5\n")
    assert load_experiment_config(tmp_path / "tempered.toml").train.class_weight_power == 0.5
    (tmp_path / "bad.toml").write_text("[train]\nclass_weight_power = 2\n")
    with pytest.raises(gaitrt.ConfigError, match=r"bad.toml: \[train\] class_weight_power must be between 0 and 1, got 2"):
        load_experiment_config(tmp_path / "bad.toml")


def test_the_distilled_loss_is_the_labels_loss_with_one_hot_teachers_and_mixes_by_its_share():
    from gaitrt_train.losses import distilled_loss

    g = torch.Generator().manual_seed(0)
    logits, y = torch.randn(16, 3, generator=g), torch.randint(0, 3, (16,), generator=g)
    weights = torch.tensor([1.0, 2.0, 5.0])
    hard = torch.nn.functional.cross_entropy(logits, y, weight=weights)
    one_hot = torch.nn.functional.one_hot(y, 3).float()
    assert torch.allclose(distilled_loss(logits, y, one_hot, weights, 0.7), hard)
    uniform = torch.full((16, 3), 1 / 3)
    assert torch.allclose(distilled_loss(logits, y, uniform, weights, 0.0), hard)
    mixed = distilled_loss(logits, y, uniform, weights, 0.5)
    assert torch.allclose(mixed, 0.5 * hard + 0.5 * distilled_loss(logits, y, uniform, weights, 1.0))



def test_label_smoothing_moves_the_training_target_off_one_hot_and_is_checked_as_read(tmp_path):
    from gaitrt_train.config import load_experiment_config
    from gaitrt_train.losses import Objective, batch_loss
    from gaitrt_train.settings import TrainSettings
    from gaitrt_train.train import build_model

    rng = np.random.default_rng(0)
    x = torch.tensor(rng.normal(size=(8, 34, 60)), dtype=torch.float32)
    y = torch.tensor(rng.integers(0, 2, 8))
    m = build_model(34, ["a", "b"], Architecture(kind="tcn", **SMALL), np.zeros(34), np.ones(34)).eval()
    weights = torch.tensor([1.0, 3.0])
    plain, logits = batch_loss(m, x, y, weights, False, None)
    smoothed, _ = batch_loss(m, x, y, weights, False, None, smoothing=0.2)
    expected = torch.nn.functional.cross_entropy(logits, y, weight=weights, label_smoothing=0.2)
    assert torch.allclose(smoothed, expected) and not torch.allclose(smoothed, plain)
    assert torch.allclose(Objective(m, weights, False, None)(x, y, None), plain)  # 0: the reference's one-hot loss
    assert torch.allclose(Objective(m, weights, False, None, smoothing=0.2)(x, y, None), smoothed)
    (tmp_path / "smooth.toml").write_text("[train]\nlabel_smoothing = 0.1\n")
    assert load_experiment_config(tmp_path / "smooth.toml").train.label_smoothing == 0.1
    assert TrainSettings().label_smoothing == 0.0
    for bad in (-0.1, 1.0, True, "0.1"):
        with pytest.raises(gaitrt.ConfigError, match="label_smoothing must be from 0 up to"):
            TrainSettings(label_smoothing=bad)
