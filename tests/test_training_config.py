"""Experiment configs (gaitrt-train): every shipped one loads, an unknown key is named with a
guess, a bad value fails as the file is read naming it, and `gaitrt train` says so in one line."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

import gaitrt  # noqa: E402

EXPORT = Path(__file__).resolve().parents[1] / "export"


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ('monitor = "accuracy"', r"monitor must be 'loss' or 'macro_f1', got 'accuracy'"),
        ('normalisation = "zscore"', r"normalisation must be 'minmax' or 'robust', got 'zscore'"),
        ("weight_average = 1.5", r"weight_average must be a decay between 0 and 1, got 1.5"),
        ("class_weight_power = -1", r"class_weight_power must be between 0 and 1, got -1"),
        ('schedule = "step"', r"schedule must be 'plateau' or 'cosine', got 'step'"),
        ("epochs = -1", r"epochs must be a whole number from 0 \(the starting weights exported untrained\), got -1"),
        ('freeze = ["neck"]', r"freeze names parts of \['input', 'blocks', 'head'\], not all of them; got \['neck'\]"),
        ('freeze = ["head", "blocks", "input"]', r"freeze names parts of .*, not all of them"),
    ],
)
def test_a_bad_training_setting_fails_as_the_config_is_read_naming_the_file(tmp_path, setting, message):
    """Every [train] value is checked by TrainSettings itself, before any data is loaded."""
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "bad.toml").write_text(f"[train]\n{setting}\n")
    with pytest.raises(gaitrt.ConfigError, match=r"bad.toml: \[train\] " + message):
        load_experiment_config(tmp_path / "bad.toml")


def test_the_experiment_config_rejects_an_unknown_key_by_name(tmp_path):
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "base.toml").write_text('[data]\nwindow = 100\n[train]\nepochs = 3\n')
    (tmp_path / "typo.toml").write_text('extends = "base.toml"\n[train]\nepoch = 5\n')
    with pytest.raises(gaitrt.ConfigError, match=r"\[train\] has no setting 'epoch' \(did you mean 'epochs'\?"):
        load_experiment_config(tmp_path / "typo.toml")
    (tmp_path / "table.toml").write_text('[trian]\nepochs = 5\n')
    with pytest.raises(gaitrt.ConfigError, match="no setting 'trian'"):
        load_experiment_config(tmp_path / "table.toml")
    (tmp_path / "aug.toml").write_text('[augment]\ncopies = 1\nscael = [0.9, 1.1]\n')
    with pytest.raises(gaitrt.ConfigError, match=r"\[augment\] has no setting 'scael' \(did you mean 'scale'"):
        load_experiment_config(tmp_path / "aug.toml")
    (tmp_path / "good.toml").write_text('extends = "base.toml"\n[train]\nlr = 1\n[model]\nkinds = ["tcn"]\nchannels = [8, 16]\n')
    cfg = load_experiment_config(tmp_path / "good.toml")
    assert cfg.data.window == 100 and cfg.train.epochs == 3 and cfg.train.lr == 1.0 and isinstance(cfg.train.lr, float)
    assert cfg.model.architecture == {"channels": (8, 16)} and cfg.augment is None
    (tmp_path / "stairs.toml").write_text('[augment]\njoins = 2\nstairs = 3\nsteps = 1\nstarts = 2\nreverse_probability = 0.5\n')
    a = load_experiment_config(tmp_path / "stairs.toml").augment
    assert (a.joins, a.stairs, a.steps, a.starts, a.augmentation.reverse_probability) == (2, 3, 1, 2, 0.5)
    assert a.step_places == ("walk",)
    (tmp_path / "places.toml").write_text('[augment]\nsteps = 1\nstep_places = ["walk", "stop"]\n')
    assert load_experiment_config(tmp_path / "places.toml").augment.step_places == ("walk", "stop")
    assert a.stairs_material == 3  # the latest stairs material unless asked
    (tmp_path / "material.toml").write_text('[augment]\nstairs = 2\nstairs_material = 2\n')
    assert load_experiment_config(tmp_path / "material.toml").augment.stairs_material == 2
    for bad in ("4", "true", '"3"'):
        (tmp_path / "bad_material.toml").write_text(f'[augment]\nstairs_material = {bad}\n')
        with pytest.raises(gaitrt.ConfigError, match=r"bad_material.toml: \[augment\] stairs_material must be one of 2, 3, found"):
            load_experiment_config(tmp_path / "bad_material.toml")
    assert a.join_lead_s is None  # the seams as before unless asked
    (tmp_path / "lead.toml").write_text('[augment]\njoin_lead_s = 0.1\n[data]\nswitch_stride = 10\n')
    led = load_experiment_config(tmp_path / "lead.toml")
    assert led.augment.join_lead_s == 0.1 and led.data.switch_stride == 10 and led.data.switch_span_s == 0.5
    for bad in ("0.5", "-0.1", "true", '"0.1"'):
        (tmp_path / "bad_lead.toml").write_text(f'[augment]\njoin_lead_s = {bad}\n')
        with pytest.raises(gaitrt.ConfigError, match=r"bad_lead.toml: \[augment\] join_lead_s must be seconds from 0 to the blend's 0.4 s, found"):
            load_experiment_config(tmp_path / "bad_lead.toml")
    for bad in ("switch_stride = -1", "switch_stride = 2.5", "switch_span_s = 0"):
        (tmp_path / "bad_switch.toml").write_text(f"[data]\n{bad}\n")
        with pytest.raises(gaitrt.ConfigError, match=r"bad_switch.toml: \[data\] switch_stride must be a whole number of frames \(0: off\)"):
            load_experiment_config(tmp_path / "bad_switch.toml")
    for bad in ("start_stride = -1", "start_stride = 2.5", "start_span_s = 0"):
        (tmp_path / "bad_start.toml").write_text(f"[data]\n{bad}\n")
        with pytest.raises(gaitrt.ConfigError, match=r"bad_start.toml: \[data\] start_stride must be a whole number of frames \(0: off\)"):
            load_experiment_config(tmp_path / "bad_start.toml")
    (tmp_path / "bad_places.toml").write_text('[augment]\nstep_places = ["kerb"]\n')
    with pytest.raises(gaitrt.ConfigError, match=r"bad_places.toml: \[augment\] step_places must be a list of 'walk', 'start', 'stop', found \['kerb'\]"):
        load_experiment_config(tmp_path / "bad_places.toml")
    (tmp_path / "late.toml").write_text('[augment]\nstart_s = [0, 2]\n')
    assert load_experiment_config(tmp_path / "late.toml").augment.augmentation.start_s == (0, 2)
    (tmp_path / "answer.toml").write_text('[export]\nanswer_from = 12\n')
    assert load_experiment_config(tmp_path / "answer.toml").export.answer_from == 12
    assert load_experiment_config(tmp_path / "late.toml").export.answer_from is None  # the file answers from min_context
    for bad in ("0", "201", "1.5"):
        (tmp_path / "bad_answer.toml").write_text(f'[export]\nanswer_from = {bad}\n')
        with pytest.raises(gaitrt.ConfigError, match=r"bad_answer.toml: \[export\] answer_from must be a whole number of frames from 1 to the window \(200\)"):
            load_experiment_config(tmp_path / "bad_answer.toml")
    (tmp_path / "bad_late.toml").write_text('[augment]\nstart_s = [2, 1]\n')
    with pytest.raises(gaitrt.ConfigError, match=r"bad_late.toml: \[augment\] start_s must be \[low, high\] seconds"):
        load_experiment_config(tmp_path / "bad_late.toml")
    (tmp_path / "contact.toml").write_text('[augment]\ncontact_speed = [1, 2]\ncontact_height = [0.05, 0.11]\n')
    drawn = load_experiment_config(tmp_path / "contact.toml").augment.augmentation
    assert (drawn.contact_speed, drawn.contact_height) == ((1.0, 2.0), (0.05, 0.11))
    (tmp_path / "bad_contact.toml").write_text('[augment]\ncontact_height = [0.1, 0.05]\n')
    with pytest.raises(gaitrt.ConfigError, match=r"bad_contact.toml: \[augment\] contact_height must be \[low, high\] with 0 < low <= high"):
        load_experiment_config(tmp_path / "bad_contact.toml")


def test_weight_average_zero_switches_off_a_parents_average(tmp_path):
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "base.toml").write_text('[train]\nweight_average = 0.995\nschedule = "cosine"\n')
    (tmp_path / "off.toml").write_text('extends = "base.toml"\n[train]\nweight_average = 0\nschedule = "plateau"\n')
    assert load_experiment_config(tmp_path / "base.toml").train.weight_average == 0.995
    off = load_experiment_config(tmp_path / "off.toml").train
    assert off.weight_average is None and off.schedule == "plateau"
    (tmp_path / "bool.toml").write_text("[train]\nweight_average = false\n")
    with pytest.raises(gaitrt.ConfigError, match="weight_average must be a decay between 0 and 1, got False"):
        load_experiment_config(tmp_path / "bool.toml")


def test_balance_by_source_is_read_checked_and_switched_off_by_none(tmp_path):
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "base.toml").write_text('[train]\nbalance = "source"\n')
    (tmp_path / "off.toml").write_text('extends = "base.toml"\n[train]\nbalance = "none"\n')
    assert load_experiment_config(tmp_path / "base.toml").train.balance == "source"
    assert load_experiment_config(tmp_path / "off.toml").train.balance is None
    (tmp_path / "bad.toml").write_text('[train]\nbalance = "person"\n')
    with pytest.raises(gaitrt.ConfigError, match=r"bad.toml: \[train\] balance must be 'source' or 'none', got 'person'"):
        load_experiment_config(tmp_path / "bad.toml")


def test_every_shipped_experiment_config_loads():
    from gaitrt_train.config import load_experiment_config

    for path in sorted((EXPORT / "configs").glob("*.toml")):
        load_experiment_config(path)


def test_gaitrt_train_with_a_bad_config_is_one_line_and_exit_2(tmp_path):
    from click.testing import CliRunner

    from gaitrt.cli import main

    (tmp_path / "typo.toml").write_text('[train]\nepoch = 5\n')
    result = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "typo.toml"), "-o", str(tmp_path / "runs")])
    assert result.exit_code == 2 and "no setting 'epoch'" in result.output and "Traceback" not in result.output


def test_the_shipped_files_answer_from_what_the_shipping_config_says():
    from gaitrt_train.config import load_experiment_config
    from gaitrt_train.onnx_export import metadata_of

    from gaitrt.model import bundled_model_path

    want = load_experiment_config(EXPORT / "configs" / "people.toml").export.answer_from
    assert want == 12  # README, "Answering sooner"
    for name in ("gaitrt-streaming.onnx", "gaitrt-streaming.offline.onnx", "gaitrt-window.onnx", "gaitrt-gait-streaming.onnx", "gaitrt-gait-streaming.offline.onnx", "gaitrt-gait-window.onnx"):
        assert int(metadata_of(bundled_model_path(name))["gaitrt.min_context"]) == want, name


def test_climbs_from_the_walks_made_to_stop_need_those_walks(tmp_path):
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "ok.toml").write_text("[augment]\nstarts = 1\nstair_starts = 1\n")
    assert load_experiment_config(tmp_path / "ok.toml").augment.stair_starts == 1
    (tmp_path / "plain.toml").write_text("[augment]\nstarts = 1\n")
    assert load_experiment_config(tmp_path / "plain.toml").augment.stair_starts == 0
    for bad, value in (("alone", "stair_starts = 1"), ("negative", "starts = 1\nstair_starts = -1"), ("text", 'starts = 1\nstair_starts = "one"')):
        (tmp_path / f"{bad}.toml").write_text(f"[augment]\n{value}\n")
        with pytest.raises(gaitrt.ConfigError, match=rf"{bad}.toml: \[augment\] stair_starts must be a count of 0 or more, and needs starts"):
            load_experiment_config(tmp_path / f"{bad}.toml")
