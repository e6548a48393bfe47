"""`gaitrt train` and `gaitrt evaluate` end to end (gaitrt-train, needs PyTorch): a config's
runs trained in seconds, exported to ONNX, read back and resumed; a run of no epochs;
distillation from another run's files; the bundled models scored on held-out clips. The
training loop itself: test_training.py."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gaitrt_train.onnx_export import parity  # noqa: E402

from gaitrt.labelling import RULES_VERSION  # noqa: E402
from conftest import DATA, HDM05_JOG, data_path  # noqa: E402

EXPORT = Path(__file__).resolve().parents[1] / "export"


def smoke_text() -> str:
    """export/configs/smoke.toml reading the shared data from where the tests find it."""
    return (EXPORT / "configs" / "smoke.toml").read_text().replace('dir = "../../../shared/data"', f'dir = "{DATA}"')


def test_the_smoke_experiment_runs_the_whole_path_and_resumes(tmp_path):
    from click.testing import CliRunner

    from gaitrt.model import load_model

    from gaitrt_train.config import load_experiment_config

    from gaitrt.cli import main

    data_path(HDM05_JOG)
    config = tmp_path / "smoke.toml"
    text = smoke_text()
    config.write_text(text + "answer_from = 12\n")  # into [export]: the files answer sooner than the windows start
    r = CliRunner().invoke(main, ["train", "--config", str(config), "-o", str(tmp_path / "runs")])
    assert r.exit_code == 0, r.output
    for kind in ("tcn", "streaming"):
        run = tmp_path / "runs" / "recording" / kind
        metrics = json.loads((run / "metrics.json").read_text())
        assert metrics["onnx_parity_max_abs"] <= 1e-4 and not metrics["leaky"]
        assert {"accuracy", "precision", "recall", "f1", "sensitivity", "specificity", "auc", "mcc", "confusion"} <= set(metrics)
        assert (run / "loss.png").exists() and (run / "confusion.png").exists() and (run / f"gaitrt-{kind}.onnx").exists()
        assert load_model(run / f"gaitrt-{kind}.onnx").info.min_context == 12 and metrics["config"]["data"]["min_context"] == 30
        # The run says what it was trained with: the config resolved, defaults filled in.
        assert metrics["config"]["path"] == str(config) and metrics["config"]["train"]["class_weight_power"] == 1.0
        assert metrics["config"]["data"]["classes"] == list(load_experiment_config(config).data.classes)
        # and the software it was trained with (another torch, another model)
        assert metrics["software"]["torch"] == torch.__version__.split("+")[0] and metrics["software"]["python"].count(".") == 2
        assert metrics["label_rules"] == RULES_VERSION  # and the labeller's rules its labels came from
    assert "| recording | TCN |" in (tmp_path / "runs" / "table.md").read_text()
    # A run read back (as shipping and the offline graph do) is the model its ONNX file holds,
    # input clipping and the head's last-frame encoding included.
    from gaitrt_train.runs import load_run
    from gaitrt_train.train import ROBUST_CLIP

    run = tmp_path / "runs" / "recording" / "tcn"
    back, _ = load_run(run)
    assert back.clip == ROBUST_CLIP and back.model.arch.now
    windows = np.random.default_rng(0).normal(0.0, 3.0, (4, 200, back.lo.numel())).astype(np.float32)
    assert parity(back, run / "gaitrt-tcn.onnx", windows) <= 1e-4
    # One more epoch from the checkpoint: the history continues instead of restarting.
    config.write_text(text.replace("epochs = 1", "epochs = 2"))
    r = CliRunner().invoke(main, ["train", "--config", str(config), "-o", str(tmp_path / "runs"), "--resume"])
    assert r.exit_code == 0, r.output
    history = json.loads((tmp_path / "runs" / "recording" / "tcn" / "history.json").read_text())
    assert len(history["train_loss"]) == 2
    shutil.rmtree(tmp_path / "runs")


def test_a_streaming_run_of_no_epochs_exports_its_starting_window_weights_untrained(tmp_path):
    """`[train] epochs = 0` with `[model] init_from`: the window run's weights exported as the
    streaming file, read back as any run, its losses "untrained" in the table."""
    from click.testing import CliRunner

    from gaitrt.cli import main
    from gaitrt_train.runs import load_run

    data_path(HDM05_JOG)
    text = smoke_text()
    (tmp_path / "smoke.toml").write_text(text.replace('kinds = ["tcn", "streaming"]', 'kinds = ["tcn"]'))
    (tmp_path / "raw.toml").write_text('extends = "smoke.toml"\n[model]\nkinds = ["streaming"]\ntag = "raw"\ninit_from = "recording/tcn"\n[train]\nepochs = 0\n')
    for name in ("smoke", "raw"):
        r = CliRunner().invoke(main, ["train", "--config", str(tmp_path / f"{name}.toml"), "-o", str(tmp_path / "runs")])
        assert r.exit_code == 0, r.output
    run = tmp_path / "runs" / "recording" / "streaming-raw"
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["train_loss"] is None and metrics["val_loss"] is None and metrics["epochs_run"] == 0
    assert metrics["onnx_parity_max_abs"] <= 1e-4
    window = torch.load(tmp_path / "runs" / "recording" / "tcn" / "checkpoint.pt", weights_only=False)["best"]["state"]
    streaming, _ = load_run(run)
    assert streaming.model.arch.kind == "streaming"
    assert all(torch.equal(v, window[k]) for k, v in streaming.state_dict().items())
    row = next(line for line in (tmp_path / "runs" / "table.md").read_text().splitlines() if "Streaming" in line)
    assert "| untrained | untrained |" in row
    (tmp_path / "bare.toml").write_text('extends = "smoke.toml"\n[train]\nepochs = 0\n')
    r = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "bare.toml"), "-o", str(tmp_path / "other")])
    assert r.exit_code != 0 and "epochs = 0 exports the weights of [model] init_from untrained" in r.output


def test_evaluate_scores_the_bundled_models_on_held_out_clips():
    from click.testing import CliRunner

    from gaitrt.cli import main
    from gaitrt.model import bundled_model_path

    data_path(HDM05_JOG)
    for name in ("gaitrt-window.onnx", "gaitrt-streaming.onnx"):
        r = CliRunner().invoke(main, ["evaluate", str(bundled_model_path(name)), "--data", str(DATA), "--split", "actor:dg"])
        assert r.exit_code == 0, r.output
        metrics = json.loads(r.stdout)  # the progress bar goes to stderr
        assert metrics["n"] > 20 and metrics["split"] == "actor:dg"
        assert metrics["accuracy"] > 0.5  # five classes: a broken evaluation (misaligned labels, wrong units) scores near chance, 0.2


def test_evaluate_makes_the_split_over_cmus_mixed_trials_when_told_the_model_had_them():
    from click.testing import CliRunner

    from gaitrt.cli import main
    from gaitrt.model import bundled_model_path

    data_path("cmu_subsets/14/14_07.bvh")
    r = CliRunner().invoke(main, ["evaluate", str(bundled_model_path("gaitrt-window.onnx")), "--data", str(DATA), "--split", "groups:cmu14,cmu02", "--mixed-trials"])
    assert r.exit_code == 0, r.output
    with_them = json.loads(r.stdout)
    r = CliRunner().invoke(main, ["evaluate", str(bundled_model_path("gaitrt-window.onnx")), "--data", str(DATA), "--split", "groups:cmu14,cmu02"])
    assert r.exit_code == 0, r.output
    assert with_them["n"] > json.loads(r.stdout)["n"]  # cmu14 has only mixed trials, cmu02 one of four


def test_a_window_model_trains_on_its_teachers_probabilities_of_the_same_split(tmp_path):
    from click.testing import CliRunner

    from gaitrt_train.config import load_experiment_config
    from gaitrt_train.distil import teacher_probabilities
    from gaitrt_train.windows import Windows

    from gaitrt.cli import main
    from gaitrt.errors import ConfigError

    data_path(HDM05_JOG)
    text = smoke_text().replace('kinds = ["tcn", "streaming"]', 'kinds = ["tcn"]')
    (tmp_path / "teacher.toml").write_text(text)
    r = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "teacher.toml"), "-o", str(tmp_path / "teacher")])
    assert r.exit_code == 0, r.output
    # the teacher's probabilities are its exported model's, one row per window, summing to one
    run = tmp_path / "teacher" / "recording" / "tcn"
    metrics = json.loads((run / "metrics.json").read_text())
    classes = metrics["config"]["data"]["classes"]
    x = np.random.default_rng(0).normal(size=(5, 34, 200)).astype(np.float32)
    soft = teacher_probabilities([tmp_path / "teacher"], Path("recording/tcn"), Windows(x, np.zeros(5, int), np.zeros(5, int), np.full(5, 200), np.full(5, 200)), classes)
    assert soft.shape == (5, len(classes)) and np.allclose(soft.sum(1), 1.0, atol=1e-5)
    # the student (paths relative to its config) records what it learnt from
    (tmp_path / "student.toml").write_text(text.replace("[train]", '[train]\nteachers = ["teacher"]\ndistil_weight = 0.5'))
    r = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "student.toml"), "-o", str(tmp_path / "student")])
    assert r.exit_code == 0, r.output
    student = json.loads((tmp_path / "student" / "recording" / "tcn" / "metrics.json").read_text())
    assert student["config"]["train"]["teachers"] == ["teacher"] and student["config"]["train"]["distil_weight"] == 0.5
    # a teacher without the run, a streaming student, a share out of range: clear errors
    (tmp_path / "lost.toml").write_text(text.replace("[train]", '[train]\nteachers = ["nowhere"]'))
    r = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "lost.toml"), "-o", str(tmp_path / "lost")])
    assert r.exit_code != 0 and "nowhere/recording/tcn/metrics.json not found" in r.output and "Traceback" not in r.output
    (tmp_path / "streaming.toml").write_text(text.replace('kinds = ["tcn"]', 'kinds = ["streaming"]').replace("[train]", '[train]\nteachers = ["teacher"]'))
    with pytest.raises(ConfigError, match="teachers are for window models"):
        load_experiment_config(tmp_path / "streaming.toml")
    (tmp_path / "share.toml").write_text(text.replace("[train]", '[train]\nteachers = ["teacher"]\ndistil_weight = 1.5'))
    with pytest.raises(ConfigError, match="distil_weight must be between 0 and 1"):
        load_experiment_config(tmp_path / "share.toml")
    shutil.rmtree(tmp_path / "teacher"), shutil.rmtree(tmp_path / "student")
