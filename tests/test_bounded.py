"""Bounded work per frame, whatever arrives: time jumps forward and back, duplicates, NaN and
absurd values cost a few model steps at most, and clean input afterwards is classified as
from a fresh start; `serve` keeps a bounded table of senders."""

from __future__ import annotations

import json
import time
from functools import lru_cache

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, rule

from gaitrt import read_recording
from gaitrt.cli import main
from gaitrt.features import live_config
from gaitrt.frames import Frame, Resampler, recording_frames
from gaitrt.frames.guard import ACCEPT, DROP, NEW_STREAM, order, sanitize
from gaitrt.sources import write_motive_csv
from gaitrt.serve.messages import encode_json
from gaitrt.serve.senders import Limits, Senders
from gaitrt.serve.server import FrameServer
from gaitrt.model import bundled_model_path, load_model
from gaitrt.runtime import Classifier
from conftest import HDM05_JOG, data_path

RATE = 120.0
MAX_TICKS = int(0.1 * RATE) + 2  # the resampler's bound for one push (max_hole_s * rate + 2)


def _frame(t, base=(0.0, 1.0, 0.0), quat=None, valid=(True, True, True)):
    return Frame(t, np.array(base, float), np.array([0.1, 0.05, 0.0]), np.array([-0.1, 0.05, 0.0]), None if quat is None else np.array(quat, float), np.array(valid))


def test_a_hole_of_any_length_is_one_invalid_tick_and_a_new_clock():
    for hole in (0.2, 1e3, 1e12):
        r = Resampler(RATE)
        r.push(_frame(0.0))
        ticks = r.push(_frame(hole))
        assert len(ticks) == 2 and not ticks[0].valid.any() and ticks[1].t == hole
        after = r.push(_frame(hole + 1 / RATE))
        assert len(after) == 1 and after[0].t == pytest.approx(hole + 1 / RATE, abs=1e-3)  # on the new clock


def test_the_order_rules():
    assert order(1.0, None) == ACCEPT and order(2.0, 1.0) == ACCEPT and order(1e12, 1.0) == ACCEPT
    assert order(1.0, 1.0) == DROP and order(0.5, 1.0) == DROP and order(float("nan"), 1.0) == DROP and order(float("inf"), None) == DROP
    assert order(-5.0, 1.0) == NEW_STREAM


def test_unusable_bodies_are_marked_not_tracked():
    frame, marked = sanitize(_frame(0.0, base=(np.nan, 1.0, 0.0)))
    assert marked == 1 and list(frame.valid) == [False, True, True]
    frame, marked = sanitize(_frame(0.0, base=(1e9, 1.0, 0.0)))
    assert marked == 1 and not frame.valid[0]
    frame, marked = sanitize(_frame(0.0, quat=(0.0, 0.0, 0.0, 0.0)))
    assert marked == 1 and not frame.valid[0]
    frame, marked = sanitize(_frame(0.0, quat=(0.0, 0.0, 0.0, 1.0)))
    assert marked == 0 and frame.valid.all()


@lru_cache(maxsize=1)
def _model():
    return load_model(bundled_model_path("gaitrt-streaming.onnx"))


@lru_cache(maxsize=1)
def _clean_frames():
    return list(recording_frames(read_recording(data_path(HDM05_JOG))))[:150]


_values = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([np.nan, np.inf, -np.inf, 1e30, -1e30]))


class AdversarialStream(RuleBasedStateMachine):
    """Clean frames, jumps forward (up to 1e12 s) and back, duplicates, non-finite times,
    NaN, inf and absurd values, occlusions, in any order: no push costs more than
    `MAX_TICKS` model steps, nothing raises, and clean input after a new stream reads
    exactly as from a fresh start."""

    def __init__(self):
        super().__init__()
        self.c = Classifier(_model(), config=live_config("y"), input_rate_hz=RATE)
        self.t = 0.0
        self.k = 0

    def _push(self, t, base=None, left=None, right=None, valid=(True, True, True)):
        f = _clean_frames()[self.k % len(_clean_frames())]
        p = self.c.push(t, f.base if base is None else base, f.left if left is None else left, f.right if right is None else right, base_quat=f.base_quat, valid=valid)
        assert p.steps <= MAX_TICKS

    @rule(frames=st.integers(1, 40))
    def clean(self, frames):
        for _ in range(frames):
            self.t += 1 / RATE
            self.k += 1
            self._push(self.t)

    @rule(dt=st.sampled_from([0.05, 0.2, 5.0, 1e2, 1e6, 1e12]))
    def jump_forward(self, dt):
        self.t += dt
        self._push(self.t)

    @rule(dt=st.sampled_from([1e-3, 0.5, 2.0, 1e3, 1e6]))
    def step_back(self, dt):
        self.t -= dt
        self._push(self.t)

    @rule()
    def duplicate(self):
        self._push(self.t)

    @rule(t=st.sampled_from([np.nan, np.inf, -np.inf]))
    def no_finite_time(self, t):
        self._push(t)

    @rule(values=st.lists(_values, min_size=9, max_size=9), valid=st.lists(st.booleans(), min_size=3, max_size=3))
    def bad_values(self, values, valid):
        self.t += 1 / RATE
        self._push(self.t, values[0:3], values[3:6], values[6:9], valid=valid)

    def teardown(self):
        # Clean input well before every time pushed so far: a new stream, read as a fresh one.
        start = min(self.t, 0.0) - 100.0
        clean = [f._replace(t=start + f.t) for f in _clean_frames()]
        fresh = Classifier(_model(), config=live_config("y"), input_rate_hz=RATE)
        got = [self.c.push_frame(f) for f in clean]
        want = [fresh.push_frame(f) for f in clean]
        assert [p.mode for p in got[1:]] == [p.mode for p in want[1:]]
        for a, b in zip(got[1:], want[1:]):
            assert (a.probabilities is None) == (b.probabilities is None)
            if a.probabilities is not None:
                assert np.allclose(a.probabilities, b.probabilities, atol=1e-6)


AdversarialStream.TestCase.settings = settings(max_examples=25, stateful_step_count=25, deadline=None)
test_any_input_costs_a_few_model_steps_and_clean_input_then_reads_as_from_a_fresh_start = AdversarialStream.TestCase


@pytest.fixture(scope="module")
def streaming_model():
    return _model()


def test_a_step_back_in_time_starts_a_new_stream_and_says_so(streaming_model, hdm05_jog):
    c = Classifier(streaming_model, config=live_config("y"), input_rate_hz=RATE)
    frames = list(recording_frames(hdm05_jog))
    for f in frames:
        c.push_frame(f)
    assert c.tracker.mode != "unknown"
    p = c.push_frame(frames[0])  # the sender's clock restarted
    assert p.event is not None and p.event.mode == "unknown" and c.counts["new_streams"] == 1
    assert not c.push_frame(frames[0]).event and c.push_frame(frames[0]).dropped  # then a duplicate


def test_classify_on_a_file_with_one_absurd_timestamp_finishes(tmp_path, hdm05_jog):
    t = hdm05_jog.t.copy()
    t[120] = 1e12  # one corrupted time: a hole forward, then a new stream
    rec = type(hdm05_jog)(**{**hdm05_jog.__dict__, "t": t})
    path = tmp_path / "jump.csv"
    write_motive_csv(rec, path)
    out = tmp_path / "out.csv"
    start = time.perf_counter()
    r = CliRunner().invoke(main, ["classify", str(path), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert time.perf_counter() - start < 60  # was hours: the hole was filled tick by tick
    assert len(out.read_text().splitlines()) == len(t) + 1


def test_the_sender_table_is_bounded_and_never_displaces_an_active_sender():
    now = [0.0]
    made = []
    senders = Senders(lambda: made.append(1) or object(), Limits(max_senders=3, idle_s=5.0, max_rate_hz=100.0), clock=lambda: now[0])
    for key in "abc":
        assert senders.admit(key) is not None
    assert senders.admit("d") is None and senders.counts["refused"] == 1 and len(senders) == 3
    now[0] = 6.0
    assert senders.admit("a") is not None  # a keeps streaming
    assert senders.admit("d") is not None and senders.counts["evicted"] == 2  # b and c were idle
    assert len(senders) == 2 and "a" in senders and len(made) == 4


def test_a_sender_over_its_rate_is_limited():
    now = [0.0]
    senders = Senders(lambda: object(), Limits(max_senders=2, idle_s=5.0, max_rate_hz=10.0), clock=lambda: now[0])
    taken = sum(senders.admit("a") is not None for _ in range(50))  # a burst at one instant
    assert taken == 10 and senders.counts["rate_limited"] == 40
    now[0] = 1.0
    assert senders.admit("a") is not None  # a second later it has its rate again


def test_serve_keeps_a_clean_senders_answers_under_a_flood_of_new_senders(streaming_model, hdm05_jog):
    config = live_config("y")
    server = FrameServer(lambda: Classifier(streaming_model, config=config, input_rate_hz=RATE), limits=Limits(max_senders=8))
    frames = list(recording_frames(hdm05_jog))
    alone = FrameServer(lambda: Classifier(streaming_model, config=config, input_rate_hz=RATE))
    want = [line for f in frames for line in alone.handle("clean", encode_json(f))]
    got = []
    for k, f in enumerate(frames):
        got += server.handle("clean", encode_json(f))
        for j in range(20):  # new source ports, a corrupted clock, and garbage
            server.handle(("flood", k, j), encode_json(f._replace(t=1e6 * j)))
            server.handle(("flood", k, j), b"\x00garbage")
    strip = lambda lines: [{k: v for k, v in json.loads(x).items() if k != "sent"} for x in lines]  # noqa: E731
    assert strip(got) == strip(want)
    assert len(server.senders) == 8 and server.stats.counts["refused"] > 0
    reply = server.handle("anyone", b'{"v": 1, "type": "stats"}')
    stats = json.loads(reply[0])
    assert stats["type"] == "stats" and stats["senders"] == 8 and stats["counts"]["malformed"] == 20 * len(frames)
