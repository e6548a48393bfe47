"""The models (gaitrt-train, needs PyTorch): the reference TCN's shape, causality where the
design says so, the head's inputs, causal pooling, and the streaming stepper's start-up."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

from gaitrt_train.models import Architecture, GaitTCN, causal_max, causal_mean, receptive_field  # noqa: E402

from tcn_setup import SMALL, model  # noqa: E402


def test_the_paper_tcn_has_the_reference_shape():
    net = GaitTCN(34, 5)
    assert [b.bn1.num_features for b in net.blocks] == [128, 256, 512]
    assert [b.dilation for b in net.blocks] == [1, 2, 4] and all(b.kernel == 7 for b in net.blocks)
    assert net.input[0].out_channels == 64 and net.head[0].out_features == 2048
    assert net.blocks[0].se.fc1.out_features == 128 // 16
    assert net(torch.zeros(2, 34, 200)).shape == (2, 5)
    assert receptive_field(net.arch) == 1 + 2 * 6 * (1 + 2 + 4)
    assert [b.dilation for b in GaitTCN(34, 5, Architecture(kind="cnn")).blocks] == [1, 1, 1]


@pytest.mark.parametrize("kind, causal", [("tcn", True), ("streaming", True), ("bitcn", False), ("cnn", False)])
def test_causal_convolutions_do_not_see_the_future(kind, causal):
    net = model(kind).model
    x = torch.randn(1, 34, 120)
    y = x.clone()
    y[..., 80:] += 5.0
    conv = lambda v: net.blocks[1].conv2(net.blocks[1].conv1(net.input(v)))  # noqa: E731
    with torch.no_grad():
        assert torch.allclose(conv(x)[..., :80], conv(y)[..., :80], atol=1e-6) == causal


def test_only_the_streaming_tcn_is_causal_end_to_end():
    """The window TCN's squeeze-and-excitation averages the whole window: its encodings of
    early frames change with later input. The streaming TCN's causal one does not."""
    x = torch.randn(1, 34, 120)
    y = x.clone()
    y[..., 80:] += 5.0
    with torch.no_grad():
        for kind, causal in (("tcn", False), ("streaming", True)):
            net = model(kind).model
            assert torch.allclose(net.encode(x)[..., :80], net.encode(y)[..., :80], atol=1e-6) == causal


def test_the_now_head_sees_the_last_frames_encoding_beside_the_pooled_ones():
    """`Architecture(now=True)`: the head's input is the window's mean, its maximum and the
    last frame's encoding (where the reference head has the first two only); the streaming
    model's per-frame head the same at every frame."""
    x = torch.randn(2, 34, 200)
    with torch.no_grad():
        net = model("tcn", now=True).model
        h = net.encode(x)
        assert torch.allclose(net(x), net.head(torch.cat([h.mean(-1), h.amax(-1), h[..., -1]], 1)), atol=1e-6)
        stream = model("streaming", now=True, context=50).model
        h = stream.encode(x)
        t = 120
        pooled = torch.cat([h[..., t - 49 : t + 1].mean(-1), h[..., t - 49 : t + 1].amax(-1), h[..., t]], 1)
        assert torch.allclose(stream.per_frame(h)[:, t], stream.head(pooled), atol=1e-5)
    assert net.head[0].in_features == 3 * SMALL["channels"][-1] and model("tcn").model.head[0].in_features == 2 * SMALL["channels"][-1]


def test_input_dropout_blanks_whole_features_in_training_only():
    """`Architecture(input_dropout=p)`: in training, whole (window, feature) rows become zero
    (the median, after the normalisation), unscaled, about a share p of them; in evaluation
    the model is the one without it, and the state (what is exported) has no new entry."""
    torch.manual_seed(1)
    x = torch.randn(64, 34, 50)
    net = model("tcn", input_dropout=0.3).model
    drop = net.feature_dropout.train()
    y = drop(x)
    blank = (y == 0).all(-1)
    assert 0.2 < blank.float().mean() < 0.4
    assert torch.equal(y[~blank], x[~blank])  # the rest untouched, not rescaled
    with torch.no_grad():
        assert torch.equal(net.eval()(x), model("tcn").model(x))
    assert net.state_dict().keys() == model("tcn").model.state_dict().keys()


def test_drop_inputs_blank_the_named_inputs_together_in_training_only():
    """`Architecture(drop_inputs=names, drop_inputs_chance=p)`: in training, a window's named
    inputs become zero together (all or none), about a share p of the windows, the others
    untouched; in evaluation the model is the one without it, with the same state."""
    from gaitrt import FEATURE_NAMES

    torch.manual_seed(2)
    x = torch.randn(400, 34, 50)
    names = ("base_vel_z", "base_acc_z")
    net = model("tcn", drop_inputs=names, drop_inputs_chance=0.5).model
    y = net.feature_dropout.train()(x)
    idx = [FEATURE_NAMES.index(n) for n in names]
    blank = (y[:, idx] == 0).all(-1)
    assert torch.equal(blank[:, 0], blank[:, 1]) and 0.4 < blank[:, 0].float().mean() < 0.6
    others = [k for k in range(34) if k not in idx]
    assert torch.equal(y[:, others], x[:, others]) and torch.equal(y[~blank[:, 0]], x[~blank[:, 0]])
    with torch.no_grad():
        assert torch.equal(net.eval()(x[:4]), model("tcn").model(x[:4]))
    assert net.state_dict().keys() == model("tcn").model.state_dict().keys()


def test_drop_inputs_reach_the_architecture_from_a_config(tmp_path):
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "c.toml").write_text('[model]\ndrop_inputs = ["base_vel_z", "base_acc_z"]\ndrop_inputs_chance = 0.5\n')
    arch = load_experiment_config(tmp_path / "c.toml").model.architecture
    assert arch["drop_inputs"] == ("base_vel_z", "base_acc_z") and arch["drop_inputs_chance"] == 0.5


@pytest.mark.parametrize(
    "text, message",
    [(f"input_dropout = {v}", "input_dropout must be a chance from 0 to below 1") for v in ("1.0", "-0.1", "true", '"a lot"')]
    + [
        ("drop_inputs_chance = 1.0", "drop_inputs_chance must be a chance from 0 to below 1"),
        ('drop_inputs = ["base_vel_q"]', r"drop_inputs must be a list of the 34 features' names \(gaitrt.FEATURE_NAMES\), got \['base_vel_q'\]"),
        ('drop_inputs = "base_vel_z"', "drop_inputs must be a list"),
    ],
)
def test_a_bad_input_dropout_or_drop_inputs_fails_as_the_config_is_read(tmp_path, text, message):
    import gaitrt
    from gaitrt_train.config import load_experiment_config

    (tmp_path / "bad.toml").write_text(f"[model]\n{text}\n")
    with pytest.raises(gaitrt.ConfigError, match=r"bad.toml: \[model\] " + message):
        load_experiment_config(tmp_path / "bad.toml")


def test_causal_pooling_over_the_available_frames():
    x = torch.randn(2, 3, 50)
    for t in (0, 5, 20, 49):
        lo = max(0, t - 10 + 1)
        assert torch.allclose(causal_mean(x, 10)[..., t], x[..., lo : t + 1].mean(-1), atol=1e-6)
        assert torch.equal(causal_max(x, 10)[..., t], x[..., lo : t + 1].amax(-1))


def test_a_masked_front_is_the_same_as_a_stream_starting_late():
    """Training places short clips at the end of a sequence with the front masked; that must
    be exactly what the runtime's zero-state stepper sees from the clip's first frame."""
    from gaitrt_train.step import StepModel

    net = model("streaming", context=50)
    real = torch.randn(1, 34, 70)
    padded = torch.cat([torch.randn(1, 34, 30) * 7, real], dim=-1)
    mask = torch.cat([torch.zeros(1, 1, 30), torch.ones(1, 1, 70)], dim=-1)
    with torch.no_grad():
        offline = torch.softmax(net.model.sequence(net.normalise(padded), None, mask), -1)[0, 30:]
        step, state, count = StepModel(net).eval(), StepModel(net).initial_state(), torch.zeros(1)
        stepped = []
        for t in range(70):
            p, count, *state = step(real[0, :, t][None], count, *state)
            stepped.append(p[0])
    assert torch.max(torch.abs(torch.stack(stepped) - offline)) < 1e-5
