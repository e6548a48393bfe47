"""`gaitrt serve` on loopback: its JSON and binary messages round-trip and malformed ones are
MessageErrors; the server answers JSON and binary clients, drops and counts bad messages, and
survives a TCP client that disconnects."""

from __future__ import annotations

import asyncio
import json
import socket
import threading
import time

import numpy as np
import pytest

from gaitrt.features import live_config
from gaitrt.frames import recording_frames
from gaitrt.model import bundled_model_path
from gaitrt.runtime import Classifier
from gaitrt.serve.messages import BINARY, MAX_MESSAGE, MessageError, decode, encode_binary, encode_json
from gaitrt.serve.server import FrameServer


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
