"""Several trainings averaged into one ONNX file (gaitrt_train.ensemble)."""

from __future__ import annotations

import json

import numpy as np
import pytest

onnx = pytest.importorskip("onnx")
ort = pytest.importorskip("onnxruntime")
pytest.importorskip("gaitrt_train")

from onnx import helper  # noqa: E402

from gaitrt_train.ensemble import averaged, ensemble_runs  # noqa: E402


def _tiny(weights: np.ndarray, classes: str = '["a", "b", "c"]') -> onnx.ModelProto:
    """window (batch, 200, 34) -> mean over time -> linear -> softmax, with gaitrt metadata."""
    nodes = [
        helper.make_node("ReduceMean", ["window"], ["pooled"], axes=[1], keepdims=0),
        helper.make_node("MatMul", ["pooled", "w"], ["logits"]),
        helper.make_node("Softmax", ["logits"], ["probabilities"], axis=1),
    ]
    graph = helper.make_graph(
        nodes,
        "tiny",
        [helper.make_tensor_value_info("window", onnx.TensorProto.FLOAT, ["batch", 200, 34])],
        [helper.make_tensor_value_info("probabilities", onnx.TensorProto.FLOAT, ["batch", 3])],
        [helper.make_tensor("w", onnx.TensorProto.FLOAT, weights.shape, weights.ravel().tolist())],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8)
    helper.set_model_props(model, {"gaitrt.classes": classes, "gaitrt.window": "200"})
    return model


def _run(model: onnx.ModelProto, x: np.ndarray) -> np.ndarray:
    return ort.InferenceSession(model.SerializeToString(), providers=["CPUExecutionProvider"]).run(None, {"window": x})[0]


def test_the_ensemble_outputs_the_mean_of_its_members_probabilities():
    rng = np.random.default_rng(0)
    members = [_tiny(rng.normal(size=(34, 3)).astype(np.float32)) for _ in range(3)]
    x = rng.normal(size=(4, 200, 34)).astype(np.float32)
    together = averaged(members)
    np.testing.assert_allclose(_run(together, x), np.mean([_run(m, x) for m in members], axis=0), atol=1e-6)
    props = {p.key: p.value for p in together.metadata_props}
    assert props["gaitrt.classes"] == '["a", "b", "c"]' and props["gaitrt.ensemble"] == "3"


def test_members_of_other_classes_are_refused():
    w = np.zeros((34, 3), np.float32)
    with pytest.raises(ValueError, match="gaitrt.classes"):
        averaged([_tiny(w), _tiny(w, '["a", "b", "d"]')])


def test_every_run_both_folders_hold_gets_one_averaged_model(tmp_path):
    rng = np.random.default_rng(1)
    for seed in ("s0", "s1"):
        for split in ("group-x", "group-y"):
            run = tmp_path / seed / split / "tcn"
            run.mkdir(parents=True)
            onnx.save(_tiny(rng.normal(size=(34, 3)).astype(np.float32)), run / "gaitrt-tcn.onnx")
            (run / "metrics.json").write_text(json.dumps({"onnx": "gaitrt-tcn.onnx", "model": "TCN", "split": split.replace("-", ":")}))
    (tmp_path / "s1" / "group-y" / "tcn" / "metrics.json").unlink()  # a run only one folder finished
    written = ensemble_runs([tmp_path / "s0", tmp_path / "s1"], tmp_path / "out")
    assert [p.relative_to(tmp_path / "out").parts[0] for p in written] == ["group-x"]
    metrics = json.loads((written[0].parent / "metrics.json").read_text())
    assert metrics["onnx"] == written[0].name and metrics["split"] == "group:x" and metrics["model"] == "TCN x2"


def _streaming_run(folder, seed: int):
    """A small streaming TCN exported (step and offline graphs) into a run folder."""
    torch = pytest.importorskip("torch")
    from gaitrt_train.onnx_export import export_step_model
    from tcn_setup import model

    net = model("streaming", context=200)  # seeded alike: each member moved its own way
    torch.manual_seed(seed)
    with torch.no_grad():
        for weights in net.parameters():
            weights.add_(0.2 * torch.randn_like(weights))
    folder.mkdir(parents=True)
    path = export_step_model(net, folder / "gaitrt-streaming.onnx", ["a", "b", "c", "d"], 120.0, 200, 30, {})
    (folder / "metrics.json").write_text(json.dumps({"onnx": path.name, "model": "Streaming TCN", "split": "recording"}))
    return path


def test_a_streaming_ensemble_steps_its_members_side_by_side_and_its_offline_graph_equals_stepping(tmp_path):
    """The members' caches are the ensemble's (prefixed), each step's probabilities the members'
    mean, and the offline graph beside it gives the same answers and belongs to it."""
    from gaitrt.model import load_model

    members = [_streaming_run(tmp_path / f"s{k}" / "recording" / "streaming", k) for k in range(2)]
    (written,) = ensemble_runs([tmp_path / "s0", tmp_path / "s1"], tmp_path / "out")
    together = load_model(written)
    assert list(together.info.state) == [f"m{k}_{name}" for k in range(2) for name in load_model(members[0]).info.state]
    rows = np.random.default_rng(0).normal(0, 0.5, (400, 34)).astype(np.float32)
    steppers = [load_model(m).stepper() for m in members]
    stepper = together.stepper()
    got = np.stack([stepper.step(r) for r in rows])
    each = np.stack([np.stack([s.step(r) for s in steppers]) for r in rows])  # (frames, members, classes)
    assert np.abs(each[:, 0] - each[:, 1]).max() > 1e-3  # two different members
    want = each.mean(axis=1)
    np.testing.assert_allclose(got, want, atol=1e-6)
    offline = together.offline_pass()  # refused if it did not belong to the step graph
    assert offline is not None
    offline.chunk = 150
    np.testing.assert_allclose(offline.run(rows), got, atol=1e-4)
    assert together.info.metadata["gaitrt.ensemble"] == "2" and "gaitrt.metrics" not in together.info.metadata
