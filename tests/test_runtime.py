"""The runtime: both engines equal their offline references, invalid input gives `unknown`
and recovers, `stream` and `classify` agree, the JSON output holds the latency summary, and
bad input is one line with exit code 2. Uses the bundled models."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

import gaitrt
from gaitrt.cli import main
from gaitrt.frames import recording_frames, resample_recording
from gaitrt.sources import write_motive_csv
from gaitrt.model import BUNDLED, ModelError, bundled_model_path, load_model
from gaitrt.runtime import Classifier, ModeTracker
from gaitrt.simulate import simulate
from gaitrt.window import RingBuffer, edge_pad, window_ending_at
from conftest import HDM05_JOG, data_path


def offline_features(rec, engine="streaming"):
    """The model-rate features of a recording from its first valid frame, in the model's
    body units and extractor settings: what an engine sees."""
    from gaitrt.features import config_for_model

    on_clock, _ = resample_recording(rec, 120.0)
    recorded = load_model(bundled_model_path(f"gaitrt-{engine}.onnx")).info.feature_config
    f, v = gaitrt.recording_features(on_clock, config_for_model(recorded, gaitrt.config_for(on_clock, units="body")))
    first = int(np.argmax(v))
    return f[first:], v[first:]


def run(rec, engine, **options):
    c = Classifier.for_recording(rec, load_model(bundled_model_path(f"gaitrt-{engine}.onnx")), **options)
    return c, [c.push_frame(f) for f in recording_frames(rec)]


def test_the_streaming_engine_equals_the_offline_stepper(bandai_walk):
    rec, _ = resample_recording(bandai_walk, 120.0)
    c, preds = run(rec, "streaming")
    f, v = offline_features(rec)
    assert v.all()
    stepper = load_model(bundled_model_path("gaitrt-streaming.onnx")).stepper()
    want = np.stack([stepper.step(row) for row in f])
    got = [p.probabilities for p in preds if p.probabilities is not None]
    first = c.info.min_context - 1  # answers start once the minimum context is there
    assert len(got) == len(want) - first
    assert np.max(np.abs(np.stack(got) - want[first:])) < 1e-5


def test_the_window_engine_equals_the_offline_windows(hdm05_jog):
    hop = 7
    c, preds = run(hdm05_jog, "window", hop=hop)
    f, _ = offline_features(hdm05_jog, "window")
    session = load_model(bundled_model_path("gaitrt-window.onnx")).window_session()
    answered = [p.probabilities for p in preds if p.probabilities is not None]
    m = c.info.min_context
    for k in range(0, len(answered), 13):
        seen = m + k  # frames in the engine when this answer was given
        last_run = seen - (k % hop)  # the window is rerun every `hop` frames after the first answer
        want = session.run(window_ending_at(f, last_run, c.info.window)[None])[0]
        assert np.max(np.abs(answered[k] - want)) < 1e-5


def test_a_stream_is_never_blind_for_a_whole_window(hdm05_jog):
    c, preds = run(hdm05_jog, "streaming")
    assert c.first_prediction_s is not None and c.first_prediction_s < 0.6
    assert preds[0].mode == "unknown" and preds[-1].mode != "unknown"


def test_invalid_input_gives_unknown_and_recovers():
    rec, _ = simulate("stand 2s, walk 6s", rate_hz=120.0)
    valid = rec.valid.copy()
    valid[400:520] = False  # all bodies lost for 1 s
    lost = gaitrt.Recording(t=rec.t, base=np.where(valid[:, [0]], rec.base, np.nan), left=np.where(valid[:, [1]], rec.left, np.nan), right=np.where(valid[:, [2]], rec.right, np.nan), base_quat=np.where(valid[:, [0]], rec.base_quat, np.nan), valid=valid, rate_hz=120.0, up=rec.up, forward_axis=rec.forward_axis)
    c, preds = run(lost, "streaming")
    modes = [p.mode for p in preds]
    assert "unknown" in modes[420:520] and all(p.probabilities is None for p in preds[430:520])
    recovered = next(k for k in range(520, len(preds)) if preds[k].mode != "unknown")
    assert (recovered - 520) / 120.0 < 0.8  # filters settle, then the minimum context


def test_input_at_240_hz_is_resampled_to_the_model_clock():
    rec, _ = simulate("stand 1s, walk 3s", rate_hz=240.0)
    c, preds = run(rec, "streaming")
    assert c.engine.seen == pytest.approx(len(rec) / 2 - 0.25 * 120 - 1, abs=2)
    assert c.latency.count == len(rec) and c.latency.budget_s == pytest.approx(1 / 240)


def test_mode_tracker_hysteresis():
    tracker = ModeTracker(["a", "b"], hold=3)
    a, b = np.array([0.9, 0.1]), np.array([0.2, 0.8])
    assert tracker.update(0.0, a, True).mode == "a"
    assert tracker.update(0.1, b, True) is None and tracker.update(0.2, b, True) is None
    assert tracker.update(0.3, b, True).mode == "b"
    assert tracker.update(0.4, a, False).mode == "unknown"
    assert tracker.update(0.5, a, True).mode == "a"  # from unknown at once


def test_ring_buffer_windows_match_the_offline_window():
    rows = np.arange(50, dtype=np.float32).reshape(25, 2)
    ring, out = RingBuffer(10, 2), np.zeros((10, 2), np.float32)
    for k, row in enumerate(rows):
        ring.push(row)
        assert np.array_equal(ring.window(out), window_ending_at(rows, k + 1, 10))
    with pytest.raises(ValueError):
        edge_pad(rows[:0], 10)


def test_models_that_do_not_fit_are_refused(tmp_path):
    bad = tmp_path / "x.onnx"
    bad.write_bytes(b"not onnx")
    with pytest.raises(ModelError, match="not a readable ONNX model"):
        load_model(bad)
    with pytest.raises(ModelError, match="no such model"):
        load_model(tmp_path / "missing.onnx")
    with pytest.raises(ModelError, match="runs at 120 Hz"):
        load_model(bundled_model_path("gaitrt-window.onnx"), rate_hz=100.0)


def test_stream_fast_and_classify_agree_on_a_real_recording_through_motive_csv(tmp_path, bandai_walk):
    path = write_motive_csv(bandai_walk, tmp_path / "walk.csv")
    out = tmp_path / "pred.csv"
    r = CliRunner().invoke(main, ["classify", str(path), "-o", str(out)])
    assert r.exit_code == 0, r.output
    rows = out.read_text().splitlines()
    assert len(rows) == len(bandai_walk) + 1
    modes = [line.split(",")[1] for line in rows[1:]]
    r = CliRunner().invoke(main, ["stream", str(path), "--fast", "--json"])
    assert r.exit_code == 0, r.output
    objects = [json.loads(line) for line in r.stdout.splitlines()]
    events, summary = objects[:-1], objects[-1]
    assert summary["type"] == "summary" and summary["frames"] == len(bandai_walk)
    assert {"p50_ms", "p99_ms", "max_ms", "misses"} <= set(summary["latency"])
    replayed = []  # the mode at each frame, rebuilt from the events
    times = np.array([float(line.split(",")[0]) for line in rows[1:]])
    mode, k = "unknown", 0
    for t in times:
        while k < len(events) and events[k]["t"] <= t + 5e-5:  # JSON times are rounded to 0.1 ms
            mode = events[k]["mode"]
            k += 1
        replayed.append(mode)
    assert replayed == modes


def test_the_demo_streams_and_prints_mode_changes():
    r = CliRunner().invoke(main, ["stream", "--demo", "--fast"])
    assert r.exit_code == 0, r.output
    assert "SIMULATED" in r.output and "->" in r.output and "latency per frame" in r.output


@pytest.mark.parametrize("args, message", [(["stream", "missing.csv"], "cannot open"), (["stream"], "give a RECORDING"), (["classify", "missing.bvh", "-o", "x.csv"], "cannot open")])
def test_bad_input_is_one_line_and_exit_code_2(args, message):
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and message in r.output and "Traceback" not in r.output


def test_a_truncated_motive_file_fails_cleanly_mid_stream(tmp_path):
    rec, _ = simulate("walk 2s")
    path = write_motive_csv(rec, tmp_path / "cut.csv")
    text = path.read_text().splitlines()
    text[150] = text[150][:20]
    path.write_text("\n".join(text) + "\n")
    r = CliRunner().invoke(main, ["stream", str(path), "--fast"])
    assert r.exit_code == 2 and ":151:" in r.output and "truncated" in r.output


def decimated(rec, factor):
    keep = slice(None, None, factor)
    q = rec.base_quat[keep] if rec.base_quat is not None else None
    return gaitrt.Recording(t=rec.t[keep], base=rec.base[keep], left=rec.left[keep], right=rec.right[keep], base_quat=q, valid=rec.valid[keep], rate_hz=rec.rate_hz / factor, up=rec.up, forward_axis=rec.forward_axis)


def test_a_120_hz_recording_decimated_to_30_hz_is_classified_the_same():
    """The model has one rate (120 Hz); a 30 Hz source is resampled up to it. Over HDM05
    walks and jogs, the mode at each 30 Hz frame agrees with the full-rate run's."""
    from conftest import DATA
    from gaitrt.labelling import read_manifest

    data_path(HDM05_JOG)
    agree = total = 0
    for entry in read_manifest(DATA):
        if entry.source != "hdm05_subset" or entry.label not in ("walk", "jog"):
            continue
        full = gaitrt.read_recording(entry.path)
        _, a = run(full, "streaming", hold=1)
        _, b = run(decimated(full, 4), "streaming", hold=1)
        modes_full = {round(p.t, 6): p.mode for p in a}
        for p in b:
            m = modes_full.get(round(p.t, 6))
            if m not in (None, "unknown") and p.mode != "unknown":
                total += 1
                agree += m == p.mode
    assert total > 500 and agree / total >= 0.9, f"{agree}/{total}"


def test_the_latency_log_is_bounded_for_long_streams():
    from gaitrt.runtime import LatencyLog

    log = LatencyLog(budget_s=0.001, cap=1000)
    for k in range(5000):
        log.add(2_000_000 if k == 10 else 1000 + k)  # one 2 ms frame early on
    assert len(log._ns) == 1000 and log.count == 5000 and log.misses == 1
    s = log.summary()
    assert s["frames"] == 5000 and s["percentiles_over_frames"] == 1000 and s["max_ms"] == 2.0
    assert np.array_equal(log.seconds(), (1000 + np.arange(4000, 5000)) / 1e9)  # the latest, in order


def test_the_bundled_models_record_their_feature_settings_and_a_classifier_set_up_otherwise_is_refused():
    import warnings

    import pytest

    import gaitrt
    from gaitrt.features import FeatureConfigWarning

    for engine in ("streaming", "window"):
        recorded = Classifier(engine=engine).info.feature_config
        assert recorded is not None and recorded["heading"] == "orientation" and "up" not in recorded
    with pytest.raises(gaitrt.ModelError, match=r"position_cutoff_hz=3.0 \(trained with 6.0\)"):
        Classifier(config=gaitrt.FeatureConfig(position_cutoff_hz=3.0))
    with pytest.warns(FeatureConfigWarning, match="heading comes from the feet"):
        Classifier(config=gaitrt.FeatureConfig(heading="feet"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Classifier(config=gaitrt.FeatureConfig(up="z", forward_axis=(1.0, 0.0, 0.0)))  # the input's axes are its own business


def test_settings_left_at_their_defaults_follow_the_model_and_changed_ones_are_checked():
    import pytest

    import gaitrt
    from gaitrt.features import check_feature_config, config_for_model

    recorded = {"contact_speed": 1.5, "contact_height": 0.08, "heading": "orientation", "units": "body", "position_cutoff_hz": 6.0}
    c = config_for_model(recorded, gaitrt.FeatureConfig(up="z", heading="feet"))
    assert (c.contact_speed, c.contact_height, c.up, c.heading) == (1.5, 0.08, "z", "feet")  # the model's thresholds, the caller's axes and heading
    assert config_for_model(None, gaitrt.FeatureConfig(contact_speed=0.7)).contact_speed == 0.7  # a model that records nothing changes nothing
    changed = config_for_model(recorded, gaitrt.FeatureConfig(contact_speed=0.7))
    with pytest.raises(gaitrt.ModelError, match=r"contact_speed=0.7 \(trained with 1.5\)"):
        check_feature_config(recorded, changed, "m.onnx")
    for engine in ("streaming", "window"):
        classifier = Classifier(engine=engine)
        given = classifier.config.to_dict()
        assert all(given[k] == v for k, v in classifier.info.feature_config.items() if k != "heading")


def test_a_bundled_model_is_chosen_by_label_set_and_engine():
    from gaitrt.errors import ModelError
    from gaitrt.model import BUNDLED, DEFAULT_LABEL_SET, LABEL_SETS, bundled_model_for, bundled_model_path, select_model

    assert DEFAULT_LABEL_SET == "stairs"  # issue 15: the label set with the stairs is the default since session 38
    assert bundled_model_for() == bundled_model_path(BUNDLED["streaming"]) == bundled_model_for("stairs")
    assert bundled_model_for(None, "window") == bundled_model_for("stairs", "window")
    assert bundled_model_for(None, "classical") == bundled_model_for("gait", "classical")  # the only classical model: the gait set's
    for name, files in LABEL_SETS.items():
        for engine, file in files.items():
            assert bundled_model_for(name, engine).name == file
            model = select_model(None, engine, label_set=name)
            assert model.info.kind == engine and model.path.name == file
            stairs = {"stairs-up", "stairs-down", "step-up", "step-down"} <= set(model.info.classes)
            assert stairs == (name == "stairs"), (name, engine)
    assert "stairs-up" in Classifier().classes and "stairs-up" not in Classifier(label_set="gait").classes
    with pytest.raises(ModelError, match="unknown label set 'stair'"):
        bundled_model_for("stair")
    with pytest.raises(ModelError, match="no bundled classical model"):
        bundled_model_for("stairs", "classical")
    with pytest.raises(ModelError, match="not both"):
        select_model("m.onnx", label_set="stairs")


def test_the_command_line_takes_a_label_set_or_a_model_file():
    from click.testing import CliRunner

    from gaitrt.cli import main

    r = CliRunner().invoke(main, ["stream", "--demo", "--fast", "--label-set", "gait", "--model", "x.onnx"])
    assert r.exit_code == 2 and "give --model or --label-set, not both" in r.output
    r = CliRunner().invoke(main, ["stream", "--demo", "--fast", "--label-set", "stairs", "--engine", "classical"])
    assert r.exit_code != 0 and "no bundled classical model" in r.output and "Traceback" not in r.output


def test_a_calibrated_classifier_reads_a_crouched_start_as_crouched_and_the_model_accepts_it(tmp_path):
    """`Classifier.calibrate`: a leg length given (or measured from a standing take) makes
    the body units start there; the model's recorded settings never hold the person's leg,
    so a calibration is never refused as "other than trained"."""
    from dataclasses import replace

    from gaitrt.features import check_feature_config, model_feature_config, standing_height_m

    stand, _ = simulate("stand 3s", rate_hz=120.0)
    leg = standing_height_m(stand)
    assert 0.8 < leg < 1.0
    base = stand.base.copy()
    base[:120, 1] -= 0.3  # starts 0.3 m down
    crouched = replace(stand, base=base)
    c = Classifier.for_recording(crouched)
    assert c.calibrate(standing=stand) == pytest.approx(leg) and c.config.leg_m == pytest.approx(leg)
    check_feature_config(c.info.feature_config, c.config, "bundled")  # not refused
    assert "leg_m" not in model_feature_config(c.config)
    feet = c.extractor  # the calibrated extractor is the one that runs
    z = gaitrt.FEATURE_NAMES.index("left_rel_z")
    first = [feet.push(crouched.t[i], crouched.base[i], crouched.left[i], crouched.right[i], crouched.base_quat[i])[0][z] for i in range(60)]
    assert np.allclose(first[-10:], 0.3 / leg, atol=0.03)
    with pytest.raises(gaitrt.errors.FeatureError, match="leg_m"):
        c.calibrate(4.0)
    with pytest.raises(TypeError):
        c.calibrate()
    out = tmp_path / "m.csv"
    write_motive_csv(crouched, tmp_path / "crouched.csv")
    r = CliRunner().invoke(main, ["classify", str(tmp_path / "crouched.csv"), "-o", str(out), "--leg-length", f"{leg:.3f}"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(main, ["classify", str(tmp_path / "crouched.csv"), "-o", str(out), "--leg-length", "4"])
    assert r.exit_code == 2 and "--leg-length" in r.output and "leg_m must be" in r.output and "Traceback" not in r.output
    r = CliRunner().invoke(main, ["classify", str(tmp_path / "crouched.csv"), str(tmp_path / "crouched.csv"), "-o", str(tmp_path / "many"), "--leg-length", "0.9"])
    assert r.exit_code == 2 and "one PATH" in r.output
    r = CliRunner().invoke(main, ["stream", "--demo", "--fast", "--leg-length", "0.9"])
    assert r.exit_code == 0, r.output


@pytest.mark.parametrize("engine", ["window", "streaming"])
def test_a_hold_replayed_on_hold_1_predictions_reports_what_a_classifier_with_that_hold_does(engine):
    # benches/suite.py --holds sweeps the hysteresis this way: one run's probabilities, the tracker fed again.
    rec, _ = simulate("stand 1.5s, walk 3s, jog 2s, stand 2s", rate_hz=120.0)
    model = load_model(bundled_model_path(BUNDLED[engine]))
    once = [p for p in Classifier.for_recording(rec, model, hold=1).classify(recording_frames(rec))]
    for hold in (5, 12, 30):
        expected = [p.mode for p in Classifier.for_recording(rec, model, hold=hold).classify(recording_frames(rec))]
        tracker, replayed = ModeTracker(list(model.info.classes), hold), []
        for p in once:
            assert p.steps <= 1
            if p.steps:
                tracker.update(p.t, p.probabilities, p.valid)
            replayed.append(tracker.mode)
        assert replayed == expected and len(set(expected)) > 2
