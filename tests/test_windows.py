"""Clips -> labelled windows, and the splits (gaitrt-train): windows never cross clips, the
extra windows after switches train only, and no person, recording or thing made of them is on
two sides of a split. Training itself: test_training.py."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

from gaitrt_train.data import Clip  # noqa: E402
from gaitrt_train.windows import make_windows, split_by_recording, window_ends  # noqa: E402


def test_windows_never_cross_clips_and_short_clips_are_edge_padded():
    def clip(value, n, label):
        return Clip(f"c{value}", "test", f"g{value}", np.full((n, 34), value, np.float32), np.ones(n, bool), np.array([label] * n, dtype=object))

    clips = [clip(1.0, 130, "walk"), clip(2.0, 450, "jog"), clip(3.0, 20, "walk")]
    w = make_windows(clips, ["walk", "jog"], length=200, stride=50, min_context=30)
    for k in range(len(w)):
        assert np.all(w.x[k] == w.x[k, 0, 0])  # one clip's values only, padding included
        assert w.x[k, 0, 0] == w.clip[k] + 1
    assert window_ends(450, 50, 30) == [30, 80, 130, 180, 230, 280, 330, 380, 430, 450]
    assert list(w.y[w.clip == 1]) == [1] * 10 and (w.clip == 2).sum() == 1  # a clip under min_context still gives one window


def test_synthetic_clips_get_extra_windows_after_each_switch_for_training_only():
    from gaitrt_train.experiment import _split
    from gaitrt_train.windows import switch_ends

    labels = np.array(["walk"] * 100 + [""] * 10 + ["stand"] * 40 + ["walk"] * 150, dtype=object)
    # from the switch's first frame, every 10 frames over 25 frames, never past the new run
    assert switch_ends(labels, 10, 25, 30) == [111, 121, 131, 151, 161, 171]
    assert switch_ends(labels, 10, 25, 115) == [121, 131, 151, 161, 171]  # min_context still holds
    assert switch_ends(labels[:100], 10, 25, 30) == []  # no switch, none

    def clip(name, synthetic):
        n = len(labels)
        return Clip(name, "s", name, np.zeros((n, 34), np.float32), np.ones(n, bool), labels.copy(), (name.split("#")[0],), synthetic)

    clips = [clip(f"r{i}", False) for i in range(12)] + [clip(f"r{i}#aug0", True) for i in range(12)]
    plain = make_windows(clips, ["stand", "walk"], 200, 50, 30, "last")
    dense = make_windows(clips, ["stand", "walk"], 200, 50, 30, "last", switch_stride=10, switch_span=25)
    assert not plain.extra.any() and dense.clip[dense.extra].min() >= 12  # real clips: none
    assert dense.extra.sum() == 12 * 6 and len(dense) == len(plain) + 12 * 6
    assert set(dense.end[dense.extra]) == {111, 121, 131, 151, 161, 171}
    assert list(dense.y[dense.extra][:6]) == [0, 0, 0, 1, 1, 1]  # the new class, by the last frame
    for c in clips[12:]:
        c.stairs = True  # made stairs are validated and tested on too: their extra windows are not
    tr, va, te = _split("group:r0", clips, dense, 0)
    assert dense.extra[tr].any() and len(te) and not dense.extra[va].any() and not dense.extra[te].any()
    assert set(dense.clip[te]) == {0, 12}  # the held-out walker's own clip and the stairs made of it, regular windows only


def test_synthetic_clips_get_extra_windows_at_a_streams_start_for_training_only():
    """`start_stride`: ends every stride frames from the first answer over the span, on the
    synthetic clips only, marked extra (the split keeps them out of validation and test)."""
    from gaitrt_train.windows import start_ends

    assert start_ends(300, 10, 120, 12) == [12, 22, 32, 42, 52, 62, 72, 82, 92, 102, 112]
    assert start_ends(40, 10, 120, 12) == [12, 22, 32] and start_ends(300, 0, 120, 12) == []
    labels = np.array(["stand"] * 60 + ["walk"] * 240, dtype=object)
    clips = [Clip(f"r{i}", "s", f"r{i}", np.zeros((300, 34), np.float32), np.ones(300, bool), labels.copy(), (f"r{i}",), i >= 2) for i in range(4)]
    plain = make_windows(clips, ["stand", "walk"], 200, 50, 30, "last")
    dense = make_windows(clips, ["stand", "walk"], 200, 50, 30, "last", start_stride=10, start_span=120, start_from=12)
    assert set(dense.clip[dense.extra]) == {2, 3}  # the real clips: none
    assert sorted(set(dense.end[dense.extra])) == [12, 22, 32, 42, 52, 62, 72, 82, 92, 102, 112]  # none a regular end (30, 80, ...)
    assert len(dense) == len(plain) + 2 * 11
    assert list(dense.y[dense.extra & (dense.end <= 52)]) == [0] * 10 and dense.real[dense.extra].min() == 12


def test_the_split_by_recording_shares_no_recording():
    clips = [Clip(f"r{i}", "s", f"r{i}", np.zeros((10, 34), np.float32), np.ones(10, bool), np.array(["ab"[i % 2]] * 10, dtype=object)) for i in range(40)]
    train, val, test = split_by_recording(clips)
    assert not (set(train) & set(test)) and not (set(val) & set(test)) and not (set(train) & set(val))
    assert {clips[i].majority for i in test} == {"a", "b"}


# --- the leave-one-group-out splits ------------------------------------------------------

def test_synthetic_clips_train_only_when_every_part_is_in_training():
    from gaitrt_train.experiment import _split

    def clip(name, group, parts=(), synthetic=False):
        return Clip(name, "s", group, np.zeros((60, 34), np.float32), np.ones(60, bool), np.array(["walk"] * 60, dtype=object), parts, synthetic)

    real = [clip(f"r{i}", "a" if i < 10 else "b") for i in range(20)]
    synthetic = [clip("r0#aug0", "a", ("r0",), True), clip("r15#aug0", "b", ("r15",), True), clip("r0+r15", "a", ("r0", "r15"), True)]
    clips = real + synthetic
    w = make_windows(clips, ["walk"], length=50, stride=50, min_context=30)
    tr, va, te = _split("group:b", clips, w, 0)
    trained = {clips[k].name for k in w.clip[tr]}
    assert "r0#aug0" in trained and "r15#aug0" not in trained and "r0+r15" not in trained
    assert {clips[k].group for k in w.clip[te]} == {"b"} and not any(clips[k].synthetic for k in w.clip[np.concatenate([va, te])])


def test_several_groups_are_held_out_together_by_name():
    from gaitrt_train.experiment import real_split

    real = [Clip(f"r{i}", "s", "abc"[i % 3], np.zeros((60, 34), np.float32), np.ones(60, bool), np.array(["walk"] * 60, dtype=object)) for i in range(30)]
    tr, va, te = real_split("groups:a,c", real, 0)
    assert {real[k].group for k in te} == {"a", "c"} and {real[k].group for k in tr + va} == {"b"}
    assert sorted(tr + va + te) == list(range(30))


def test_stairs_made_from_held_out_walks_are_validated_and_tested_never_trained():
    from gaitrt_train.experiment import _split

    def clip(name, group, parts=(), synthetic=False, stairs=False):
        c = Clip(name, "s", group, np.zeros((60, 34), np.float32), np.ones(60, bool), np.array(["walk"] * 60, dtype=object), parts, synthetic)
        c.stairs = stairs
        return c

    real = [clip(f"r{i}", "a" if i < 10 else "b") for i in range(20)]
    made = [clip(f"r{i}#stairs-up0", "a" if i < 10 else "b", (f"r{i}",), True, True) for i in range(20)]
    copies = [clip(f"r{i}#stairs-up0#aug0", "a" if i < 10 else "b", (f"r{i}",), True) for i in range(20)]
    clips = real + made + copies
    w = make_windows(clips, ["walk"], length=50, stride=50, min_context=30)
    tr, va, te = _split("group:b", clips, w, 0)
    names = [{clips[k].name for k in w.clip[part]} for part in (tr, va, te)]
    real_names = [{n for n in part if "#" not in n} for part in names]
    for part, own in zip(names, real_names):
        made_here = {n.split("#")[0] for n in part if n.endswith("#stairs-up0")}
        assert made_here <= own  # a walk's stairs sit beside the walk
    assert {n.split("#")[0] for n in names[2] if "#" in n} == real_names[2]  # every held-out walk's stairs tested
    assert any(n.endswith("#stairs-up0") for n in names[1])  # the classes only stairs have are validated on
    assert not any(n.endswith("#aug0") for n in names[1] | names[2])  # augmented copies: training only
    assert not {n.split("#")[0] for n in names[0] if "#" in n} & (real_names[1] | real_names[2])
