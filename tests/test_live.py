"""Live input and output on loopback: the NatNet replay server and client agree with the
recording frame by frame; `gaitrt serve` answers JSON and binary clients, drops and counts
bad messages, and survives a client that disconnects."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import threading
import time

import numpy as np
import pytest
from click.testing import CliRunner

import gaitrt
from gaitrt.cli import main
from gaitrt.features import live_config
from gaitrt.frames import recording_frames
from gaitrt.serve.messages import BINARY, MAX_MESSAGE, MessageError, decode, encode_binary, encode_json
from conftest import data_path
from gaitrt.sources.natnet import Encoder, NatNetError, RigidBody, decode_frame, decode_model_names, split_packet
from gaitrt.sources.natnet_client import NatNetSource
from gaitrt.sources.natnet_replay import NatNetReplay
from gaitrt.serve.server import FrameServer
from gaitrt.model import bundled_model_path
from gaitrt.runtime import Classifier


def occluded(rec):
    valid = rec.valid.copy()
    valid[40:55, 1] = False
    nan = lambda a, k: np.where(valid[:, [k]], a, np.nan)  # noqa: E731
    return gaitrt.Recording(t=rec.t, base=rec.base, left=nan(rec.left, 1), right=rec.right, base_quat=rec.base_quat, valid=valid, rate_hz=rec.rate_hz)


@pytest.mark.parametrize("version", [(3, 0), (3, 1), (4, 0), (4, 1)])
def test_the_natnet_client_gets_the_recording_frame_by_frame(hdm05_jog, version):
    rec = occluded(hdm05_jog)
    server = NatNetReplay(rec, version=version)
    client = NatNetSource("127.0.0.1", server.port, data_port=0, multicast=None, idle_s=0.5)
    sender = threading.Thread(target=server.stream_to, args=(("127.0.0.1", client.data_port),), kwargs={"realtime": False, "spacing_s": 0.0002})
    sender.start()
    frames = list(client.frames())
    sender.join()
    server.close()
    client.close()
    assert client.version == version and client.bodies == {"base": "Waist", "left": "LeftFoot", "right": "RightFoot"}
    assert len(frames) == len(rec)
    valid = np.array([f.valid for f in frames])
    assert np.array_equal(valid, rec.valid)
    for name in ("base", "left", "right"):
        got = np.array([getattr(f, name) for f in frames])
        ok = rec.valid[:, ("base", "left", "right").index(name)]
        assert np.max(np.abs(got[ok] - getattr(rec, name)[ok])) < 1e-6  # float32 on the wire
    assert np.allclose([f.t for f in frames], rec.t - rec.t[0], atol=1e-9)


def test_a_broken_natnet_packet_is_an_error_not_a_crash():
    data = Encoder((4, 1), {}).frame(1, 0.5, [RigidBody(1, (0, 1, 0), (0, 0, 0, 1), True)])
    _, payload = split_packet(data)
    with pytest.raises(NatNetError):
        decode_frame(payload[:30], (4, 1))
    with pytest.raises(NatNetError, match="not supported"):
        decode_frame(payload, (2, 9))


def test_a_real_motive_model_definition_reply_gives_its_rigid_body_names():
    # Motive 2.1 (NatNet 3.0) sends markerset descriptions before the rigid body, with no
    # sizes: they used to stop the decoder ("description type 0 ... no size").
    packet = (data_path("natnet") / "python_natnet" / "modeldef_packet_v3.bin").read_bytes()
    _, payload = split_packet(packet)
    assert decode_model_names(payload, (3, 0)) == {2: "RaceQuad"}
    for version in ((3, 0), (4, 0), (4, 1)):  # the replay server's, markersets first as Motive's
        _, payload = split_packet(Encoder(version, {1: "Waist", 2: "LeftFoot"}).model())
        assert decode_model_names(payload, version) == {1: "Waist", 2: "LeftFoot"}


def test_a_natnet_description_with_a_negative_size_is_an_error():
    # Found by benches/fuzz_inputs.py: the size was skipped backwards and struct.error escaped.
    payload = struct.pack("<iii", 1, 5, -64)  # one description, type 5, "size" -64 (4.1 layout)
    with pytest.raises(NatNetError, match="negative size"):
        decode_model_names(payload, (4, 1))


def test_stream_natnet_classifies_the_live_stream(hdm05_jog):
    server = NatNetReplay(hdm05_jog, version=(4, 1))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # a free data port
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    # The client binds its data port before it asks for the model definitions: once they
    # are answered, every frame sent is received (no guessing how long start-up takes).
    sender = threading.Thread(target=lambda: server.described.wait(60) and server.stream_to(("127.0.0.1", port), realtime=False, spacing_s=0.001))
    sender.start()
    r = CliRunner().invoke(main, ["stream", f"natnet://127.0.0.1:{server.port}", "--multicast", "none", "--data-port", str(port), "--interface", "127.0.0.1", "--idle-s", "1", "--json"])
    sender.join()
    server.close()
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout.splitlines()[-1])
    assert summary["frames"] == len(hdm05_jog) and summary["latency"]["frames"] == len(hdm05_jog)


def test_stream_natnet_without_a_server_fails_in_one_line():
    r = CliRunner().invoke(main, ["stream", "natnet://127.0.0.1:9", "--multicast", "none", "--data-port", "0"])
    assert r.exit_code == 2 and "no answer" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize(
    "message",
    [b"{", b"[1, 2]", b'{"v": 2, "t": 0}', b'{"v": 1, "t": "now", "base": [0,0,0], "left": [0,0,0], "right": [0,0,0]}', b'{"v": 1, "t": 0, "base": [0,0], "left": [0,0,0], "right": [0,0,0]}', b"GRT1short", b"\xff\xfe"],
)
def test_malformed_messages_are_message_errors(message):
    with pytest.raises(MessageError):
        decode(message)


def test_both_message_forms_round_trip(hdm05_jog):
    frame = next(recording_frames(hdm05_jog))
    for data in (encode_json(frame), encode_binary(frame)):
        back = decode(data)
        assert back.t == frame.t and np.allclose(back.base, frame.base, atol=1e-6) and np.allclose(back.base_quat, frame.base_quat, atol=1e-6)
    assert len(encode_binary(frame)) == BINARY.size


@pytest.fixture()
def served():
    """A FrameServer on loopback in a thread of its own: (ports, server)."""
    config = live_config("y")
    server = FrameServer(lambda: Classifier(bundled_model_path("gaitrt-streaming.onnx"), config=config, input_rate_hz=120.0))
    loop = asyncio.new_event_loop()
    ports: dict = {}
    ready = threading.Event()

    def run():
        asyncio.set_event_loop(loop)
        ports.update(loop.run_until_complete(server.start("127.0.0.1", 0, 0)))
        ready.set()
        loop.run_forever()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    ready.wait(5)
    yield ports, server
    loop.call_soon_threadsafe(loop.stop)
    thread.join(5)
    server.close()


def udp_exchange(port, messages, wait=1.0):
    """Send the messages (paced a little, as a stream would be), then collect the replies."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.setblocking(False)
        replies = []

        def collect():
            while True:
                try:
                    replies.append(s.recv(4096))
                except BlockingIOError:
                    return

        for m in messages:
            s.sendto(m, ("127.0.0.1", port))
            time.sleep(0.0005)
            collect()
        end = time.time() + wait
        while time.time() < end:
            collect()
            time.sleep(0.01)
        return [json.loads(r) for r in replies]


def test_serve_answers_a_json_and_a_binary_client_and_drops_bad_messages(served, hdm05_jog):
    ports, server = served
    frames = list(recording_frames(hdm05_jog))
    json_events = udp_exchange(ports["udp"], [encode_json(f) for f in frames])
    bad = [b"{broken", b"x" * (MAX_MESSAGE + 1), b"GRT1" + b"\0" * 10]
    binary_events = udp_exchange(ports["udp"], bad + [encode_binary(f) for f in frames])
    for events in (json_events, binary_events):
        assert events and events[0]["type"] == "event" and events[0]["previous"] == "unknown"
        assert {"t", "mode", "sent", "confidence"} <= set(events[0])
    assert [e["mode"] for e in json_events] == [e["mode"] for e in binary_events]  # the same frames, the same answers
    counts = server.stats.as_dict()
    assert counts["malformed"] == 2 and counts["oversized"] == 1 and counts["frames"] == 2 * len(frames)


def test_serve_survives_a_tcp_client_that_disconnects(served, hdm05_jog):
    ports, server = served
    frames = list(recording_frames(hdm05_jog))
    quitter = socket.create_connection(("127.0.0.1", ports["tcp"]))
    quitter.sendall(b"".join(encode_json(f) for f in frames[:50]))
    quitter.close()  # mid-stream
    with socket.create_connection(("127.0.0.1", ports["tcp"]), timeout=5) as client:
        client.sendall(b"".join(encode_json(f) for f in frames))
        client.shutdown(socket.SHUT_WR)
        received = b""
        while chunk := client.recv(65536):
            received += chunk
    events = [json.loads(line) for line in received.splitlines()]
    assert events and events[0]["mode"] != "unknown"
    assert server.stats.as_dict()["tcp_clients"] == 2


def test_a_natnet_stream_that_delivers_nothing_fails_and_says_why():
    rec = gaitrt.read_recording(data_path("hdm05_subset/HDM_bd_jogLeftCircle4StepsRstart_001_120.amc"))
    server = NatNetReplay(rec, version=(4, 1))  # answers the handshake, but no frame is sent
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    r = CliRunner().invoke(main, ["stream", f"natnet://127.0.0.1:{server.port}", "--multicast", "none", "--data-port", str(port), "--idle-s", "0.5", "--json"])
    server.close()
    assert r.exit_code == 1
    assert "0 frames classified" in r.output and "nothing arrived" in r.output
    assert json.loads(r.stdout.splitlines()[-1])["natnet"]["undecoded_packets"] == 0


def test_the_replay_server_keeps_answering_after_garbage(hdm05_jog):
    server = NatNetReplay(hdm05_jog, version=(4, 1))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for junk in (b"\x01", b"\x00\x00", b"\xff" * 3):  # one 2-byte datagram used to kill its command thread
            s.sendto(junk, ("127.0.0.1", server.port))
        client = NatNetSource("127.0.0.1", server.port, data_port=0, multicast=None, idle_s=0.2)
    assert client.bodies == {"base": "Waist", "left": "LeftFoot", "right": "RightFoot"} and server.malformed == 3
    client.close()
    server.close()
