"""The classical recognizer: strides on real walking, the genetic algorithm on a toy problem
with a known best subset, the 12 models, the shipped KNN against scikit-learn, and the
stride-wise engine in a stream."""

from __future__ import annotations

import numpy as np
import pytest

import gaitrt
from gaitrt.classical import STRIDE_FEATURES, StrideKNN, segment_strides, stride_table
from gaitrt.frames import recording_frames, resample_recording
from gaitrt.simulate import simulate


def strides_of(rec):
    on_clock, _ = resample_recording(rec, 120.0)
    f, v = gaitrt.recording_features(on_clock)
    return f, segment_strides(f, v, 120.0)


def test_strides_on_a_real_walk_have_a_plausible_count_and_cadence(bandai_walk):
    f, strides = strides_of(bandai_walk)
    table = stride_table(f, strides, 120.0)
    # 6.5 s of walking at about 1.2 m/s: 5 or 6 left strides of about 1.1 s.
    assert 4 <= len(strides) <= 6
    cadence = table[:, STRIDE_FEATURES.index("cadence")]
    assert np.all((cadence > 90) & (cadence < 130))
    stance = table[:, STRIDE_FEATURES.index("stance_s")] / table[:, STRIDE_FEATURES.index("stride_s")]
    assert np.all((stance > 0.3) & (stance < 0.75))


def test_strides_on_the_walker_match_its_cadence():
    rec, _ = simulate("walk 12s", rate_hz=120.0)
    f, strides = strides_of(rec)
    cadence = stride_table(f, strides, 120.0)[:, STRIDE_FEATURES.index("cadence")]
    assert len(strides) >= 9 and np.median(cadence) == pytest.approx(110, rel=0.03)


def test_standing_gives_no_strides_and_a_dropped_strike_is_not_a_stride():
    rec, _ = simulate("stand 5s", rate_hz=120.0)
    assert strides_of(rec)[1] == []
    f = np.zeros((600, 34), np.float32)
    left, right = gaitrt.FEATURE_NAMES.index("left_contact"), gaitrt.FEATURE_NAMES.index("right_contact")
    for start in (10, 130, 250, 490):  # strikes every 1 s, one missing (370): a 2 s gap
        f[start : start + 60, left] = 1.0
        f[start + 60 : start + 120, right] = 1.0
    strides = segment_strides(f, np.ones(600, bool), 120.0)
    assert [(s.start, s.end) for s in strides] == [(10, 130), (130, 250)]  # 250..490 spans a missed strike


def test_the_genetic_algorithm_finds_the_informative_pair():
    pytest.importorskip("sklearn")  # the training extra's classical models; the stride tests above need none of it
    from gaitrt_train.classical import genetic_selection, model_zoo

    rng = np.random.default_rng(0)
    n = 240
    y = rng.integers(0, 4, n)  # two bits: feature 2 carries one, feature 5 the other
    x = rng.normal(size=(n, 8)) * 3.0
    x[:, 2] = y % 2 + rng.normal(size=n) * 0.05
    x[:, 5] = y // 2 + rng.normal(size=n) * 0.05
    result = genetic_selection(model_zoo(8)["weighted KNN"], x, y, population=30, generations=20, seed=1, folds=5)
    assert set(np.flatnonzero(result.mask)) == {2, 5}  # either alone leaves half the classes; noise only hurts
    assert result.error < 0.01 and result.history[-1] <= result.history[0]


def test_every_model_fits_and_predicts():
    pytest.importorskip("sklearn")  # the training extra's classical models; the stride tests above need none of it
    from gaitrt_train.classical import model_zoo

    rng = np.random.default_rng(1)
    y = np.repeat([0, 1, 2], 60)
    x = rng.normal(size=(180, 4)) + y[:, None] * 2.0
    zoo = model_zoo(4)
    assert len(zoo) == 12
    for name, model in zoo.items():
        accuracy = np.mean(model.fit(x, y).predict(x) == y)
        assert accuracy > (0.3 if name == "coarse KNN" else 0.6), name  # chance is 0.33


def test_the_shipped_knn_equals_scikit_learn():
    pytest.importorskip("sklearn")  # the training extra's classical models; the stride tests above need none of it
    from gaitrt_train.classical import model_zoo

    rng = np.random.default_rng(2)
    x = rng.normal(size=(150, len(STRIDE_FEATURES)))
    y = rng.integers(0, 3, 150)
    cols = np.array([0, 3, 7])
    mean, std = x[:, cols].mean(0), x[:, cols].std(0)
    z = (x[:, cols] - mean) / std
    knn = StrideKNN(["a", "b", "c"], cols, mean, std, z, y, 10, 120.0, {})
    ref = model_zoo(3)["weighted KNN"].fit(z, y)
    queries = rng.normal(size=(40, len(STRIDE_FEATURES)))
    assert np.array_equal(knn.predict_proba(queries).argmax(1), ref.predict((queries[:, cols] - mean) / std))


def test_the_classical_engine_decides_at_each_stride(tmp_path):
    from gaitrt.runtime import Classifier

    rec, _ = simulate("walk 6s, jog 6s", rate_hz=120.0)
    f, strides = strides_of(rec)
    table = stride_table(f, strides, 120.0)
    labels = np.array([0 if s.start < 720 else 1 for s in strides])
    cols = np.array([STRIDE_FEATURES.index("cadence"), STRIDE_FEATURES.index("forward_speed")])
    mean, std = table[:, cols].mean(0), table[:, cols].std(0)
    path = StrideKNN(["walk", "jog"], cols, mean, std, (table[:, cols] - mean) / std, labels, 3, 120.0, {}).save(tmp_path / "k.npz")
    c = Classifier.for_recording(rec, str(path))
    preds = [c.push_frame(fr) for fr in recording_frames(rec)]
    events = [(p.t, p.event.mode) for p in preds if p.event]
    assert [m for _, m in events] == ["walk", "jog"]
    assert 6.0 < events[1][0] < 8.0  # the first jogging stride completes about a stride after the switch
    assert len(c.engine.decision_ms) >= len(strides) - 1


def test_the_bundled_classical_model_runs_from_the_api_and_the_command_line(tmp_path):
    import csv

    from click.testing import CliRunner

    from gaitrt.cli import main
    from gaitrt.runtime import Classifier

    rec, _ = simulate("stand 1s, walk 8s", rate_hz=120.0)
    c = Classifier.for_recording(rec, engine="classical")
    assert c.engine_name == "classical" and c.model.path.name == "gaitrt-classical.npz"
    modes = [c.push_frame(fr).mode for fr in recording_frames(rec)]
    assert set(modes) - {"unknown"} <= set(c.classes) and modes[-1] != "unknown"  # it decides once strides complete
    take = tmp_path / "take.csv"
    assert CliRunner().invoke(main, ["simulate", "walk 8s", "-o", str(take)]).exit_code == 0
    out = tmp_path / "modes.csv"
    r = CliRunner().invoke(main, ["classify", str(take), "--engine", "classical", "-o", str(out)])
    assert r.exit_code == 0, r.output
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert rows[-1]["mode"] in c.classes and "latency_ms" in rows[0]


def test_the_classical_baseline_is_scored_on_groups_it_never_saw():
    pytest.importorskip("sklearn")  # the training extra's classical models
    from types import SimpleNamespace

    from gaitrt_train.classical_experiment import held_out_markdown, leave_group_out

    rng = np.random.default_rng(3)
    clips = [SimpleNamespace(group=g, source="hdm05_subset") for g in ("bd", "bk", "dg") for _ in range(4)]
    clip_of = np.repeat(np.arange(len(clips)), 20)
    y = np.tile(np.repeat([0, 1], 10), len(clips))  # every clip walks and jogs
    x = rng.normal(size=(len(y), 5))
    x[:, 1] += 6.0 * y  # one parameter tells jogging from walking
    x[clip_of >= 8, 4] += 50.0  # and actor dg's strides sit elsewhere on a useless one
    folds = leave_group_out(x, y, clip_of, clips, ["jog", "walk"], folds=("group:bd", "group:dg", "group:nobody"), population=10, generations=3)
    assert list(folds) == ["group:bd", "group:dg"]  # a fold with no strides is left out
    assert folds["group:dg"]["test_strides"] == 80 and folds["group:dg"]["train_strides"] == 160
    assert len(folds["group:bd"]["models"]) == 13  # the 12 models and the GA-selected weighted KNN, fitted on the other actors
    assert folds["group:dg"]["ga_selected"]  # chosen on the other actors' strides
    assert folds["group:bd"]["models"]["linear SVM"]["macro_f1"] > 0.95
    table = "\n".join(held_out_markdown(folds))
    assert "| linear SVM |" in table and "group:dg (80 strides)" in table
    folds["group:bd"]["test_strides"] = 3  # an HDM05 actor's few strides are named, not scored
    table = "\n".join(held_out_markdown(folds))
    assert "group:bd (3 strides)" not in table and "Too few held-out strides to score (fewer than 20): group:bd (3)" in table


def test_the_coarse_knn_fits_a_fold_with_fewer_strides_than_its_neighbours():
    pytest.importorskip("sklearn")  # the training extra's classical models
    from gaitrt_train.classical import model_zoo
    from gaitrt_train.classical_experiment import _table1_row

    # `classical_cli --quick` failed here: the coarse KNN's 100 neighbours in a 60-stride training set
    rng = np.random.default_rng(4)
    y = np.repeat([0, 1], 30)
    x = rng.normal(size=(60, 3)) + y[:, None] * 2.0
    row = _table1_row(model_zoo(3)["coarse KNN"], x, y, x[::6], y[::6], ["jog", "walk"])
    assert 0.0 <= row["test"]["accuracy"] <= 1.0


def test_the_classical_command_passes_the_genetic_algorithm_size(monkeypatch, tmp_path):
    pytest.importorskip("sklearn")  # the training extra's classical models
    import sys

    from gaitrt_train import classical_cli

    seen = {}

    def fake_run(data, out, quick, ga):
        seen.update(data=data, quick=quick, ga=ga)
        (out / "classical.md").parent.mkdir(parents=True, exist_ok=True)
        (out / "classical.md").write_text("table\n")

    monkeypatch.setattr(classical_cli, "run_classical", fake_run)
    monkeypatch.setattr(sys, "argv", ["classical_cli", "--data", str(tmp_path), "-o", str(tmp_path / "out"), "--ga", "50", "20"])
    classical_cli.main()
    assert seen == {"data": tmp_path.resolve(), "quick": False, "ga": (50, 20)}
    monkeypatch.setattr(sys, "argv", ["classical_cli", "--data", str(tmp_path), "-o", str(tmp_path / "out"), "--quick"])
    classical_cli.main()
    assert seen["ga"] is None and seen["quick"]  # the default sizes: 100 x 100, or 20 x 5 with --quick
