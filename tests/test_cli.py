"""The command line: output on a real recording, one-line errors and exit codes on bad input."""

from __future__ import annotations

import numpy as np
from click.testing import CliRunner

from conftest import BANDAI_WALK, data_path
from gaitrt.cli import main


def test_features_summarises_and_writes_csv(tmp_path):
    out = tmp_path / "features.csv"
    result = CliRunner().invoke(main, ["features", str(data_path(BANDAI_WALK)), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "195 frames" in result.output and "base_vel_x" in result.output
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape == (195, 36)


def test_an_unreadable_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    result = CliRunner().invoke(main, ["features", str(bad)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "broken.bvh:4" in result.output and "expected an OFFSET value" in result.output
    missing = CliRunner().invoke(main, ["features", str(tmp_path / "nope.csv")])
    assert missing.exit_code == 2 and "cannot open" in missing.output


def test_a_non_numeric_bvh_cell_names_its_line_and_column(tmp_path):
    import pytest

    import gaitrt

    bvh = tmp_path / "cell.bvh"
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 90 0\n0 9x 0\n")
    with pytest.raises(gaitrt.ReadError, match=r"cell.bvh:15:3: expected a number in frame 1, found '9x'"):
        gaitrt.read_recording(bvh, scale=0.01, left="Hips", right="Hips")


def test_hints_are_in_the_syntax_of_the_interface_that_shows_them(tmp_path):
    from gaitrt.errors import ReadError

    e = ReadError(tmp_path / "x.amc", "cannot tell which skeleton", options=("asf",))
    assert str(e).endswith("(give read_recording(path, asf=...))") and e.render("cli").endswith("(give --asf FILE)")
    e = ReadError("f.csv", "no body", 7, options=("base", "left", "right", "|", "markers"))
    assert e.render("cli") == 'f.csv:7: no body (give --base NAME --left NAME --right NAME, or --markers "base=A,B,... left=C,... right=E,...")'
    bvh = tmp_path / "tiny.bvh"  # a pelvis 5 units high: no unit guess applies
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n JOINT LeftFoot\n {\n  OFFSET 1 -5 0\n  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 0 1\n  }\n }\n JOINT RightFoot\n {\n  OFFSET -1 -5 0\n  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 0 1\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 5 0\n0 5 0\n")
    r = CliRunner().invoke(main, ["features", str(bvh)])
    assert r.exit_code == 2 and "(give --scale METRES_PER_UNIT)" in r.output and "read_recording" not in r.output


def test_an_output_into_a_missing_folder_is_a_usage_error_before_any_work(tmp_path):
    wav = data_path(BANDAI_WALK)
    for args in (["classify", str(wav), "-o", str(tmp_path / "no" / "out.csv")], ["features", str(wav), "-o", str(tmp_path / "no" / "f.csv")],
                 ["simulate", "stand 1s", "-o", str(tmp_path / "no" / "take.csv")]):
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 2 and "does not exist" in r.output and "Traceback" not in r.output, args


def test_features_without_output_writes_the_csv_to_stdout_and_the_summary_to_stderr():
    result = CliRunner().invoke(main, ["features", str(data_path(BANDAI_WALK))])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0].startswith("t,valid,base_vel_x") and len(lines) == 196
    assert "195 frames" in result.stderr and "kinematic" in result.stderr and "195 frames" not in result.stdout


def test_features_for_a_model_are_computed_with_its_units_and_settings(tmp_path):
    import gaitrt
    from gaitrt.features import config_for_model
    from gaitrt.model import bundled_model_path, load_model

    path = bundled_model_path()
    info = load_model(path).info
    rec = gaitrt.read_recording(data_path(BANDAI_WALK))
    want, _ = gaitrt.recording_features(rec, config_for_model(info.feature_config, gaitrt.config_for(rec, units=info.units)))
    out = tmp_path / "f.csv"
    r = CliRunner().invoke(main, ["features", str(data_path(BANDAI_WALK)), "--model", str(path), "-o", str(out)])
    assert r.exit_code == 0, r.output
    got = np.loadtxt(out, delimiter=",", skiprows=1)[:, 2:]
    assert np.allclose(got, want, rtol=1e-5, atol=1e-5, equal_nan=True)
    si = gaitrt.recording_features(rec, gaitrt.config_for(rec, units="si"))[0]
    assert not np.allclose(got, si, equal_nan=True)  # the model's units, not the default SI
    clash = CliRunner().invoke(main, ["features", str(data_path(BANDAI_WALK)), "--model", str(path), "--units", "si" if info.units == "body" else "body"])
    assert clash.exit_code == 2 and f"reads {info.units} units" in clash.output
    missing = CliRunner().invoke(main, ["features", str(data_path(BANDAI_WALK)), "--model", str(tmp_path / "none.onnx")])
    assert missing.exit_code != 0 and "no such model file" in missing.output and "Traceback" not in missing.output


def _scripted_take(tmp_path):
    take = tmp_path / "take.csv"
    r = CliRunner().invoke(main, ["simulate", "stand 2s, walk 4s, stand 2s", "-o", str(take), "--seed", "1"])
    assert r.exit_code == 0, r.output
    return take


def test_one_event_has_one_time_in_the_text_the_json_and_the_api(tmp_path):
    import json
    import re

    import gaitrt
    from gaitrt.sources import open_source

    take = _scripted_take(tmp_path)
    text = CliRunner().invoke(main, ["stream", str(take), "--fast"])
    as_json = CliRunner().invoke(main, ["stream", str(take), "--fast", "--json"])
    assert text.exit_code == 0 and as_json.exit_code == 0, text.output + as_json.output
    text_times = [float(m) for m in re.findall(r"^\s*([0-9.]+) s ", text.stdout, re.M)]
    records = [json.loads(line) for line in as_json.stdout.splitlines()]
    json_times = [r["t"] for r in records if r["type"] == "event"]
    source = open_source(take)
    classifier = gaitrt.Classifier.for_source(source)
    api_times = [round(p.event.t, 4) for p in map(classifier.push_frame, source.frames()) if p.event is not None]
    assert len(text_times) >= 2 and text_times == json_times == api_times


def test_the_json_summary_is_versioned_and_its_numbers_rounded_to_what_they_mean(tmp_path):
    import json

    take = _scripted_take(tmp_path)
    result = CliRunner().invoke(main, ["stream", str(take), "--fast", "--json"])
    records = [json.loads(line) for line in result.stdout.splitlines()]
    summary = records[-1]
    assert summary["type"] == "summary" and summary["v"] == 1 and all(r["v"] == 1 for r in records)

    def decimals(x: float) -> int:
        text = repr(x)
        return len(text.split(".")[1]) if "." in text and "e" not in text else 0

    def walk(value, key=""):
        if isinstance(value, dict):
            for k, v in value.items():
                yield from walk(v, k)
        elif isinstance(value, float):
            yield key, value

    for key, value in walk(summary):
        if key.endswith("_ms"):
            assert decimals(value) <= 3, (key, value)
        elif key.endswith("_s"):
            assert decimals(value) <= 4, (key, value)
    assert all(decimals(r["t"]) <= 4 and decimals(r["confidence"]) <= 4 for r in records[:-1])


def test_the_library_and_the_command_line_share_one_hysteresis_default():
    import inspect

    import gaitrt
    from gaitrt.runtime.events import DEFAULT_HOLD

    assert inspect.signature(gaitrt.Classifier).parameters["hold"].default == DEFAULT_HOLD
    assert next(p for p in main.commands["classify"].params if p.name == "hold").default == DEFAULT_HOLD


def test_the_demo_says_it_plays_in_real_time_and_how_to_run_it_at_once(monkeypatch):
    import gaitrt.runtime.replay as replay

    monkeypatch.setattr(replay.time, "sleep", lambda s: None)  # pacing is not what is tested here
    result = CliRunner().invoke(main, ["stream", "--demo"])
    assert result.exit_code == 0, result.output
    assert "plays in real time (72 s; --fast runs it at once)" in result.stdout


def test_one_body_given_for_two_roles_is_refused(tmp_path):
    take = _scripted_take(tmp_path)
    result = CliRunner().invoke(main, ["features", str(take), "--left", "LeftFoot", "--right", "LeftFoot"])
    assert result.exit_code == 2 and "the left and the right are the same body, 'LeftFoot'" in result.output
    assert "--base NAME --left NAME --right NAME" in result.output and "Traceback" not in result.output


def test_bad_option_values_are_one_line_and_exit_2(tmp_path):
    take = _scripted_take(tmp_path)
    for args, said in ((["stream", str(take), "--fast", "--hold", "0"], "hold must be at least 1"),
                       (["stream", str(take), "--fast", "--send", "udp://nowhere"], "expected udp://HOST:PORT"),
                       (["simulate", "fly 2s", "-o", str(tmp_path / "x.csv")], "unknown mode 'fly'"),
                       (["stream", "natnet://127.0.0.1:99999"], "the port must be a number")):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 2 and said in result.output and "Traceback" not in result.output, (args, result.output)


def test_a_bug_is_not_hidden_as_a_bad_input_message(monkeypatch, tmp_path):
    import gaitrt.sources.source as source

    take = _scripted_take(tmp_path)

    def broken(*args, **kwargs):
        raise ValueError("a bug, not the user's input")

    monkeypatch.setattr(source, "open_file", broken)
    result = CliRunner().invoke(main, ["stream", str(take), "--fast"])
    assert result.exit_code == 1 and isinstance(result.exception, ValueError)


def test_classify_plots_the_timeline_with_the_truth_beside_it(tmp_path):
    take = _scripted_take(tmp_path)
    picture = tmp_path / "timeline.png"
    result = CliRunner().invoke(main, ["classify", str(take), "--plot", str(picture)])
    assert result.exit_code == 0, result.output
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "truth: " in result.output
    assert CliRunner().invoke(main, ["classify", str(take)]).exit_code == 2  # neither -o nor --plot


def test_the_timeline_from_the_api(tmp_path):
    import gaitrt
    from gaitrt.sinks import TimelineSink
    from gaitrt.sources import open_source

    source = open_source(_scripted_take(tmp_path))
    classifier = gaitrt.Classifier.for_source(source)
    timeline = TimelineSink(classifier.classes)
    for frame in source.frames():
        timeline(classifier.push_frame(frame))
    assert timeline.plot(tmp_path / "t.svg").read_text().lstrip().startswith("<?xml")


def test_plotting_without_matplotlib_says_what_to_install(monkeypatch, tmp_path):
    import builtins

    take = _scripted_take(tmp_path)
    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    result = CliRunner().invoke(main, ["classify", str(take), "--plot", str(tmp_path / "t.png")])
    assert result.exit_code == 2 and "pip install 'gaitrt[plot]'" in result.output and "Traceback" not in result.output


def test_the_data_folder_defaults_to_gaitrt_data(monkeypatch, tmp_path):
    from gaitrt.paths import DEFAULT_DATA, data_dir

    monkeypatch.delenv("GAITRT_DATA", raising=False)
    assert data_dir() == DEFAULT_DATA
    monkeypatch.setenv("GAITRT_DATA", str(tmp_path))
    assert data_dir() == tmp_path
    result = CliRunner().invoke(main, ["label", "-o", str(tmp_path / "labels")])
    assert result.exit_code == 2 and str(tmp_path / "MANIFEST.csv") in result.output  # it looked where GAITRT_DATA says


def test_the_status_line_labels_its_figures_and_the_classify_help_names_the_hysteresis():
    import io

    from gaitrt.runtime import Prediction
    from gaitrt.runtime.events import ModeEvent
    from gaitrt.sinks import ConsoleSink

    out = io.StringIO()
    sink = ConsoleSink(out, status=True, total_s=10.0, budget_s=0.004)
    sink(Prediction(0.0, "walk", np.array([0.1, 0.9]), True, 0.0005, ModeEvent(0.0, "walk", "unknown", 0.9)))
    text = out.getvalue()
    assert "(confidence  90%)" in text and "latency 0.500 of 4.00 ms" in text and "0% played" in text
    assert "   0.0000 s       unknown -> walk  (90%)" in text  # the event at its time
    helped = CliRunner().invoke(main, ["classify", "--help"])
    assert "hysteresis" in helped.output
