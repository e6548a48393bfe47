"""The offline engine: the streaming model's offline graph run over many frames per call
(`OfflinePass`, `Classifier.classify`) gives what stepping frame by frame gives, on real
recordings and on faulty input, and is refused when it is not the model's."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from conftest import BANDAI_WALK, HDM05_JOG, data_path
from gaitrt.errors import ModelError
from gaitrt.frames import Frame
from gaitrt.model import bundled_model_path, load_model, offline_path
from gaitrt.runtime import Classifier
from gaitrt.sources import open_file

CMU_MIXED = "cmu_subsets/03/03_01.bvh"  # walking on uneven terrain
TOLERANCE = 1e-4  # probabilities, offline graph against stepping (measured: about 1.5e-6)


def _compare(stepped, batched):
    assert len(stepped) == len(batched)
    assert [p.mode for p in stepped] == [p.mode for p in batched]
    assert [p.valid for p in stepped] == [p.valid for p in batched]
    assert [p.dropped for p in stepped] == [p.dropped for p in batched]
    assert [p.steps for p in stepped] == [p.steps for p in batched]
    assert [p.probabilities is None for p in stepped] == [p.probabilities is None for p in batched]
    events = lambda ps: [(p.event.t, p.event.mode, p.event.previous) for p in ps if p.event]  # noqa: E731
    assert events(stepped) == events(batched)
    gaps = [np.abs(a.probabilities - b.probabilities).max() for a, b in zip(stepped, batched) if a.probabilities is not None]
    assert max(gaps, default=0.0) <= TOLERANCE


def test_the_bundled_streaming_model_has_its_offline_graph():
    model = load_model()
    assert offline_path(model.path).is_file() and model.offline_pass() is not None
    assert load_model(bundled_model_path("gaitrt-window.onnx")).offline_pass() is None


@pytest.mark.parametrize("chunk", [1, 5, 333, 2048])
def test_the_offline_graph_equals_the_stepper_at_any_chunk_size(chunk, bandai_walk):
    from gaitrt.features import recording_features

    rows = np.concatenate([recording_features(bandai_walk)[0], np.random.default_rng(0).normal(0, 0.5, (700, 34))]).astype(np.float32)
    model = load_model()
    stepper = model.stepper()
    want = np.stack([stepper.step(r) for r in rows])
    offline = model.offline_pass()
    offline.chunk = chunk
    head = offline.run(rows[:100])  # two calls: the state carries over
    got = np.concatenate([head, offline.run(rows[100:])])
    assert np.abs(got - want).max() <= TOLERANCE


@pytest.mark.parametrize("relative", [BANDAI_WALK, HDM05_JOG, CMU_MIXED])
def test_classify_gives_what_pushing_frame_by_frame_gives_on_real_recordings(relative):
    source = open_file(data_path(relative))
    frames = list(source.frames())
    stepped = Classifier.for_source(source)
    want = [stepped.push_frame(f) for f in frames]
    batched = Classifier.for_source(source)
    got = list(batched.classify(frames, batch=100))  # flushes inside valid runs too
    assert batched.batched
    _compare(want, got)
    assert stepped.first_prediction_s == batched.first_prediction_s and stepped.counts == batched.counts


def _faulty(frames: list[Frame]) -> list[Frame]:
    """A real take with what a bad file or sender gives: an occluded foot, a duplicate, NaN,
    a hole of 1e12 s, and a clock that restarts."""
    n = len(frames)
    out = []
    for i, f in enumerate(frames):
        if n // 6 <= i < n // 6 + 60:
            f = f._replace(valid=np.array([True, False, True]))
        if i == n // 4:
            out.append(f)  # a duplicate follows
        if i == n // 3:
            f = f._replace(base=np.array([np.nan, 1.0, 0.0]))
        if i >= n // 2:
            f = f._replace(t=f.t + 1e12)
        out.append(f)
    restart = [f._replace(t=f.t - frames[0].t) for f in frames[:300]]  # far back in time: a new stream
    return out + restart


def test_classify_keeps_the_validity_and_stream_rules_on_faulty_input():
    source = open_file(data_path(HDM05_JOG))
    frames = _faulty(list(source.frames()))
    stepped = Classifier.for_source(source)
    want = [stepped.push_frame(f) for f in frames]
    batched = Classifier.for_source(source)
    got = list(batched.classify(frames, batch=64))
    _compare(want, got)
    assert stepped.counts == batched.counts
    assert {"bad_values", "dropped_frames", "new_streams", "holes"} <= set(batched.counts)


def test_a_streaming_model_without_an_offline_graph_is_classified_frame_by_frame(tmp_path):
    alone = tmp_path / "streaming.onnx"
    shutil.copy(bundled_model_path(), alone)
    source = open_file(data_path(HDM05_JOG))
    frames = list(source.frames())
    classifier = Classifier.for_source(source, alone)
    got = list(classifier.classify(frames))
    assert not classifier.batched
    _compare([p for p in (lambda c: [c.push_frame(f) for f in frames])(Classifier.for_source(source, alone))], got)


def test_an_offline_graph_of_other_weights_is_refused(tmp_path):
    onnx = pytest.importorskip("onnx")
    model = tmp_path / "streaming.onnx"
    shutil.copy(bundled_model_path(), model)
    proto = onnx.load(str(offline_path(bundled_model_path())))
    for p in proto.metadata_props:
        if p.key == "gaitrt.weights_sha256":
            p.value = "0" * 64
    onnx.save(proto, str(offline_path(model)))
    with pytest.raises(ModelError, match="not the offline graph of streaming.onnx"):
        load_model(model).offline_pass()
