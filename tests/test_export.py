"""Export to ONNX (gaitrt-train, needs PyTorch): the window and streaming graphs equal torch
on real data, the streaming export writes its offline graph and it equals stepping, an older
streaming file gets its offline graph from its own run only, and a model of another feature
version is refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gaitrt_train.onnx_export import export_step_model, export_window_model, parity  # noqa: E402

import gaitrt  # noqa: E402
from conftest import BANDAI_WALK, DATA, data_path  # noqa: E402
from tcn_setup import model  # noqa: E402


def real_features(frames: int) -> np.ndarray:
    """At least `frames` model-rate feature frames of real recordings, clip after clip."""
    from gaitrt.frames import resample_recording
    from gaitrt.labelling import read_manifest

    data_path(BANDAI_WALK)
    parts, total = [], 0
    for entry in read_manifest(DATA):
        if entry.label in ("walk", "jog"):
            rec, _ = resample_recording(gaitrt.read_recording(entry.path), 120.0)
            f, _ = gaitrt.recording_features(rec)
            parts.append(f)
            total += len(f)
            if total >= frames:
                break
    return np.concatenate(parts)[:frames]


@pytest.mark.parametrize("now", [False, True])
def test_streaming_onnx_stepped_over_10000_real_frames_equals_the_offline_torch_pass(tmp_path, now):
    net = model("streaming", context=200, now=now)
    path = export_step_model(net, tmp_path / "s.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {})
    assert parity(net, path, real_features(10_000 if not now else 3000)) <= 1e-4


@pytest.mark.parametrize("now", [False, True])
def test_the_streaming_export_writes_its_offline_graph_and_it_equals_stepping(tmp_path, now):
    net = model("streaming", context=200, now=now)
    path = export_step_model(net, tmp_path / "s.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {})
    loaded = gaitrt.model.load_model(path)
    rows = real_features(3000).astype(np.float32)
    stepper = loaded.stepper()
    want = np.stack([stepper.step(r) for r in rows])
    offline = loaded.offline_pass()
    offline.chunk = 1000
    assert np.abs(offline.run(rows) - want).max() <= 1e-4
    assert gaitrt.model.offline_path(path).is_file()


def test_window_onnx_equals_torch_on_real_windows(tmp_path):
    from gaitrt.window import window_ending_at

    f = real_features(3000)
    windows = np.stack([window_ending_at(f, end, 200) for end in range(40, 3000, 97)])
    for kind, now in (("tcn", False), ("tcn", True), ("bitcn", False), ("cnn", False)):
        net = model(kind, now=now)
        path = export_window_model(net, tmp_path / f"{kind}{'-now' if now else ''}.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {"note": "test"})
        assert parity(net, path, windows) <= 1e-4
        info = gaitrt.model.load_model(path).info
        assert info.kind == "window" and info.classes == ["a", "b", "c", "d"] and info.rate_hz == 120.0
        assert info.metadata["gaitrt.note"] == "test"


def test_a_model_of_another_feature_version_is_refused(tmp_path):
    import onnx

    net = model("tcn")
    path = export_window_model(net, tmp_path / "m.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {})
    proto = onnx.load(str(path))
    for p in proto.metadata_props:
        if p.key == "gaitrt.feature_version":
            p.value = "999"
    onnx.save(proto, str(path))
    with pytest.raises(gaitrt.model.ModelError, match="features version 999"):
        gaitrt.model.load_model(path)


def test_an_older_streaming_file_gets_its_offline_graph_from_its_run_and_only_from_it(tmp_path):
    from dataclasses import asdict

    from gaitrt_train.offline_graph import add_offline_graph

    net = model("streaming", context=200)
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.json").write_text(json.dumps({"architecture": asdict(net.model.arch), "support": {c: 1 for c in "abcd"}}))
    torch.save({"best": {"state": net.state_dict()}}, run / "checkpoint.pt")
    path = export_step_model(net, tmp_path / "s.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {}, offline=False)
    assert gaitrt.model.load_model(path).offline_pass() is None
    add_offline_graph(run, path)
    loaded = gaitrt.model.load_model(path)
    rows = real_features(500).astype(np.float32)
    stepper = loaded.stepper()
    assert np.abs(loaded.offline_pass().run(rows) - np.stack([stepper.step(r) for r in rows])).max() <= 1e-4
    other = export_step_model(model("streaming", context=200, kernel=5), tmp_path / "other.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {}, offline=False)
    with pytest.raises(SystemExit, match="not the weights of"):
        add_offline_graph(run, other)


def test_a_model_file_restamped_to_answer_sooner_keeps_its_weights(tmp_path):
    import shutil

    import onnx

    from gaitrt.model import bundled_model_path, load_model
    from gaitrt_train.onnx_export import stamp_answer_from

    path = tmp_path / "m.onnx"
    shutil.copy(bundled_model_path("gaitrt-window.onnx"), path)
    before = onnx.load(str(path)).graph
    stamp_answer_from(path, 12)
    assert load_model(path).info.min_context == 12
    assert onnx.load(str(path)).graph == before  # the same graph and weights
    for bad in (0, 201):
        with pytest.raises(ValueError, match="answers from 1 to 200 frames"):
            stamp_answer_from(path, bad)
