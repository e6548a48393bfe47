"""Live input on loopback: the NatNet replay server and client agree with the recording
frame by frame, speak NatNet as Motive does, and survive broken packets and floods
(`gaitrt serve`, the live output side: test_serve.py)."""

from __future__ import annotations

import json
import socket
import struct
import threading

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

import gaitrt
from gaitrt.cli import main
from conftest import data_path
from gaitrt.sources.natnet import Encoder, NatNetError, RigidBody, ServerInfo, decode_frame, decode_model_names, split_packet
from gaitrt.sources.natnet_client import NatNetSource
from gaitrt.sources.natnet_replay import NatNetReplay


def occluded(rec):
    valid = rec.valid.copy()
    valid[40:55, 1] = False
    nan = lambda a, k: np.where(valid[:, [k]], a, np.nan)  # noqa: E731
    return gaitrt.Recording(t=rec.t, base=rec.base, left=nan(rec.left, 1), right=rec.right, base_quat=rec.base_quat, valid=valid, rate_hz=rec.rate_hz)


def _served(server, client, spacing_s):
    """Every frame `client` gets while `server` streams the recording once (as Motive does), then both closed."""
    sender = threading.Thread(target=server.serve, kwargs={"realtime": False, "spacing_s": spacing_s})
    sender.start()
    frames = list(client.frames())
    sender.join()
    server.close()
    client.close()
    return frames


@pytest.mark.parametrize("mode", ["unicast", "multicast"])
@pytest.mark.parametrize("version", [(3, 0), (3, 1), (4, 0), (4, 1)])
def test_the_natnet_client_gets_the_recording_frame_by_frame(hdm05_jog, version, mode):
    # A 4.1 server; the client asks for `version` and gets it, and finds the stream where
    # the server-info says: multicast (joined on loopback, sent with TTL 0) or unicast to it.
    rec = occluded(hdm05_jog)
    server = NatNetReplay(rec, version=(4, 1), multicast="239.255.42.98" if mode == "multicast" else None)
    client = NatNetSource("127.0.0.1", server.port, local="127.0.0.1", idle_s=0.5, version=version)
    assert client.unicast == (mode == "unicast") and (client.unicast or client.data_port == server.data_port)
    frames = _served(server, client, 0.0002)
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


@pytest.mark.parametrize("multicast", [None, "239.255.42.97"])
def test_stream_natnet_classifies_the_live_stream(hdm05_jog, multicast):
    server = NatNetReplay(hdm05_jog, version=(4, 1), multicast=multicast)
    # The client listens before it asks for the model definitions: once they are answered,
    # every frame sent is received (no guessing how long start-up takes).
    sender = threading.Thread(target=lambda: server.described.wait(60) and server.serve(realtime=False, spacing_s=0.001))
    sender.start()
    r = CliRunner().invoke(main, ["stream", f"natnet://127.0.0.1:{server.port}", "--interface", "127.0.0.1", "--idle-s", "1", "--json"])
    sender.join()
    server.close()
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout.splitlines()[-1])
    assert summary["frames"] == len(hdm05_jog) and summary["latency"]["frames"] == len(hdm05_jog)
    assert summary["natnet"]["mode"] == ("unicast" if multicast is None else f"multicast {multicast}:{server.data_port}")


def test_stream_natnet_without_a_server_fails_in_one_line():
    r = CliRunner().invoke(main, ["stream", "natnet://127.0.0.1:9", "--multicast", "none", "--data-port", "0"])
    assert r.exit_code == 2 and "no answer" in r.output and "Traceback" not in r.output


def test_a_natnet_stream_that_delivers_nothing_fails_and_says_why():
    rec = gaitrt.read_recording(data_path("hdm05_subset/HDM_bd_jogLeftCircle4StepsRstart_001_120.amc"))
    server = NatNetReplay(rec, version=(4, 1))  # answers the handshake, but no frame is sent
    r = CliRunner().invoke(main, ["stream", f"natnet://127.0.0.1:{server.port}", "--multicast", "none", "--idle-s", "0.5", "--json"])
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


# --- NatNet as Motive speaks it ------------------------------------------------------------

def test_a_real_motive_server_info_and_connect_request_decode_to_their_known_values():
    from gaitrt.sources.natnet import decode_server_info, requested_version

    _, info = split_packet((data_path("natnet") / "python_natnet" / "serverinfo_packet_v3.bin").read_bytes())
    assert decode_server_info(info) == ServerInfo("Motive", (2, 1, 0, 0), (3, 0), 3312787, 1511, True, "239.255.42.99")
    message, connect = split_packet((data_path("natnet") / "python_natnet" / "connect_packet_v3.bin").read_bytes())
    assert message == 0 and requested_version(connect) == (3, 0)  # NatNetLib's sender block
    assert requested_version(bytes([80, 105, 110, 103] + [0] * 260 + [4, 1, 0, 0])) == (4, 1)  # OptiTrack's Python samples
    assert requested_version(bytes([80, 105, 110, 103] + [0] * 261 + [4, 0, 0, 0, 0])) == (4, 0)
    assert requested_version(b"Ping\0") is None


def test_the_replay_server_announces_what_motive_does_and_ends_frames_as_motive_does(hdm05_jog):
    from gaitrt.sources.natnet import Encoder, decode_server_info

    _, info = split_packet(Encoder((4, 1)).server_info(1511, "239.255.42.99"))
    assert len(info) == 279 and decode_server_info(info).group == "239.255.42.99"  # as real Motive's, 279 bytes
    real = (data_path("natnet") / "python_natnet" / "mocapframe_packet_v3.bin").read_bytes()
    ours = Encoder((3, 0)).frame(1, 0.5, [RigidBody(2, (0.1, 0.2, 0.3), (0.0, 0.0, 0.0, 1.0), True)])
    assert real[-4:] == ours[-4:] == b"\0\0\0\0"  # the end-of-data tag after the parameters


@pytest.mark.parametrize("version", [(3, 0), (3, 1), (4, 0), (4, 1)])
def test_an_independent_decoder_reads_the_replay_servers_frames(version):
    # natnet (PyPI, github.com/TimSchneider42/python-natnet-client): a decoder no one here wrote.
    pytest.importorskip("natnet")
    from natnet.data_frame import DataFrame
    from natnet.packet_buffer import PacketBuffer
    from natnet.server_info import ServerInfo as TheirServerInfo
    from natnet.version import Version

    from gaitrt.sources.natnet import Encoder

    bodies = [RigidBody(k, (0.1 * k, 1.25, -0.5), (0.0, 0.6, 0.0, 0.8), k != 2) for k in (1, 2, 3)]
    encoder = Encoder(version, {1: "Waist", 2: "LeftFoot", 3: "RightFoot"})
    _, payload = split_packet(encoder.frame(4242, 12.5, bodies))
    buffer = PacketBuffer(payload)
    theirs = DataFrame.read_from_buffer(buffer, Version(*version))
    assert theirs.prefix.frame_number == 4242 and theirs.suffix.timestamp == 12.5
    assert [(b.id_num, b.tracking_valid) for b in theirs.rigid_bodies] == [(1, True), (2, False), (3, True)]
    assert np.allclose([b.pos for b in theirs.rigid_bodies], [b.position for b in bodies]) and np.allclose([b.rot for b in theirs.rigid_bodies], [b.quaternion for b in bodies])
    if version < (4, 0):  # it reads no 4.0 precision timestamp; before 4.0 it stops where real Motive's frames do, at the end tag
        assert len(payload) - buffer.pointer == 4
    _, info = split_packet(encoder.server_info())
    their_info = TheirServerInfo.read_from_buffer(PacketBuffer(info), Version(*version))
    assert (their_info.nat_net_protocol_version.major, their_info.nat_net_protocol_version.minor) == version


def test_the_replay_server_answers_requests_keep_alives_and_unknown_messages(hdm05_jog):
    from gaitrt.sources.natnet import NAT_REQUEST, NAT_REQUEST_FRAMEOFDATA, NAT_RESPONSE, NAT_UNRECOGNIZED_REQUEST, packet

    server = NatNetReplay(hdm05_jog, version=(4, 1))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.settimeout(2.0)
        s.sendto(packet(NAT_REQUEST, b"TimelinePlay\0"), ("127.0.0.1", server.port))
        assert split_packet(s.recv(100)) == (NAT_RESPONSE, b"\0\0\0\0")
        s.sendto(packet(NAT_REQUEST_FRAMEOFDATA, b""), ("127.0.0.1", server.port))
        message, payload = split_packet(s.recv(65535))
        assert message == 7 and len(decode_frame(payload, (4, 1)).rigid_bodies) == 3
        s.sendto(packet(55, b""), ("127.0.0.1", server.port))
        assert split_packet(s.recv(100)) == (NAT_UNRECOGNIZED_REQUEST, b"")
    server.close()
    assert server.counts["requests"] == 1 and server.counts["unrecognised"] == 1


def test_a_unicast_client_keeps_the_stream_alive_and_gets_every_frame(hdm05_jog):
    server = NatNetReplay(hdm05_jog, version=(4, 1))
    client = NatNetSource("127.0.0.1", server.port, multicast=None, local="127.0.0.1", idle_s=0.5)
    frames = _served(server, client, 0.006)  # about 1.5 s
    assert len(frames) == len(hdm05_jog) and server.counts["keepalives"] >= 1


def test_the_client_sends_a_request_again_when_the_server_never_saw_it():
    """UDP may lose a request, and a server whose receive buffer a flood has filled drops
    it: the client sends it again (every RESEND_S) until the answer or its timeout. Here a
    server drops the first connect and the first model request it gets."""
    from gaitrt.sources.natnet import NAT_CONNECT, NAT_REQUEST_MODELDEF

    enc = Encoder((4, 1), {1: "Waist", 2: "LeftFoot", 3: "RightFoot"})
    server = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server.bind(("127.0.0.1", 0))
    server.settimeout(10.0)
    seen = {NAT_CONNECT: 0, NAT_REQUEST_MODELDEF: 0}

    def serve():
        while sum(seen.values()) < 4:
            data, client = server.recvfrom(65535)
            message, _ = split_packet(data)
            seen[message] += 1
            if seen[message] > 1:  # the first of each is "lost"
                server.sendto(enc.server_info() if message == NAT_CONNECT else enc.model(), client)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        source = NatNetSource("127.0.0.1", server.getsockname()[1], multicast=None, local="127.0.0.1", timeout_s=5.0)
        assert source.bodies == {"base": "Waist", "left": "LeftFoot", "right": "RightFoot"} and source.requests_sent == 4
        source.close()
    finally:
        thread.join(10.0)
        server.close()


def test_the_replay_server_keeps_serving_through_a_flood_of_malformed_datagrams(hdm05_jog):
    rng = np.random.default_rng(0)
    server = NatNetReplay(hdm05_jog, version=(4, 1))
    real = (data_path("natnet") / "python_natnet" / "modeldef_packet_v3.bin").read_bytes()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for k in range(3000):
            kind = k % 4
            junk = (rng.bytes(int(rng.integers(0, 8))) if kind == 0 else real[: int(rng.integers(0, len(real)))] if kind == 1
                    else b"\x00\x00\xff\xff" + rng.bytes(60000) if kind == 2 else bytes(rng.integers(0, 256, 300, dtype=np.uint8)))
            s.sendto(junk, ("127.0.0.1", server.port))
    # The server works through the flood before it answers the client's request: on a loaded
    # machine that took over 10 s once, so the client waits longer (a bound, not a timing).
    client = NatNetSource("127.0.0.1", server.port, multicast=None, local="127.0.0.1", idle_s=0.3, timeout_s=60.0)
    frames = _served(server, client, 0.0005)
    assert len(frames) == len(hdm05_jog) and server.counts["malformed"] > 100


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=400), version=st.sampled_from([(3, 0), (3, 1), (4, 0), (4, 1)]))
def test_every_natnet_decoder_raises_only_its_documented_error(data, version):
    from gaitrt.sources.natnet import decode_model_names, decode_server_info, requested_version

    requested_version(data)
    for decode in (lambda p: decode_frame(p, version), lambda p: decode_model_names(p, version), decode_server_info, split_packet):
        try:
            decode(data)
        except NatNetError:
            pass


@settings(max_examples=300, deadline=None)
@given(cut=st.integers(0, 400), flips=st.lists(st.tuples(st.integers(0, 400), st.integers(0, 255)), max_size=6))
def test_mutated_real_natnet_packets_raise_only_the_documented_error(cut, flips):
    from gaitrt.sources.natnet import decode_model_names, decode_server_info

    for name, decode in (("mocapframe_packet_v3.bin", lambda p: decode_frame(p, (3, 0))), ("modeldef_packet_v3.bin", lambda p: decode_model_names(p, (3, 0))), ("serverinfo_packet_v3.bin", decode_server_info)):
        payload = bytearray((data_path("natnet") / "python_natnet" / name).read_bytes()[4:])
        for at, value in flips:
            if at < len(payload):
                payload[at] = value
        try:
            decode(bytes(payload[: min(cut, len(payload))] if cut < len(payload) else payload))
        except NatNetError:
            pass


def test_every_real_natnet_packet_decodes_to_its_known_values_or_the_documented_error():
    # Motive 2.1 / NatNet 3.0 (python_natnet's captures): the known values of the data README.
    folder = data_path("natnet")
    message, payload = split_packet((folder / "python_natnet" / "mocapframe_packet_v3.bin").read_bytes())
    frame = decode_frame(payload, (3, 0))
    assert message == 7 and frame.frame == 162734 and abs(frame.timestamp - 1356.1167) < 1e-4
    body = frame.rigid_bodies[0]
    assert body.id == 2 and body.tracking_valid
    assert np.allclose(body.position, (0.17444664, 1.4471314, -0.73430401)) and np.allclose(body.quaternion, (-0.0545942, 0.5099482, 0.0437036, -0.8573577))
    _, occluded = split_packet((folder / "python_natnet" / "mocapframe_packet_occluded_v3.bin").read_bytes())
    assert decode_frame(occluded, (3, 0)).rigid_bodies
    for name in ("connect", "discovery", "echorequest", "echoresponse", "requestmodeldef"):
        split_packet((folder / "python_natnet" / f"{name}_packet_v3.bin").read_bytes())  # well-formed packets
    # Motive 1.5-1.9 stream NatNet 2.x, which gaitrt does not read: the documented error, by name.
    for path in sorted((folder / "natnet-decode").glob("*.bin")):
        message, payload = split_packet(path.read_bytes())
        with pytest.raises(NatNetError, match=r"NatNet 2\.\d+ is not supported \(3\.0 to 4\.1 are; Motive 1\.x streams 2\.x\)"):
            decode_frame(payload, (2, 9))


def test_a_natnet_2_server_is_refused_in_one_line(hdm05_jog):
    server = NatNetReplay(hdm05_jog, version=(2, 9))  # as Motive 1.9 would announce itself
    with pytest.raises(gaitrt.NetworkError, match=r"streams NatNet 2\.9, which gaitrt does not read \(3\.0 to 4\.1; Motive 2\.0 and later\)"):
        NatNetSource("127.0.0.1", server.port, multicast=None, local="127.0.0.1")
    server.close()
