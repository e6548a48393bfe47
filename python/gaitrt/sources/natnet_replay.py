"""A NatNet replay server built from a recording, which a client cannot tell from Motive for
what it uses. Three rigid bodies (Waist, LeftFoot, RightFoot) on the command port:

- NAT_CONNECT: the version the client asks for is honoured (`natnet.negotiate`: what it
  asks for when served, else the nearest older one; the one multicast stream switches to
  the last client's, as Motive's does), the full server-info reply says it,
  with the clock frequency, data port, multicast flag and group; the client is remembered;
- model definitions (as Motive sends them, markersets first) and single frames on request;
  keep-alives noted; NAT_REQUEST commands answered with a response (0: done); other
  messages with NAT_UNRECOGNIZED_REQUEST; NAT_DISCONNECT forgets the client;
- malformed, truncated or oversized datagrams are counted (`counts`) and never stop it.

`serve()` streams the frames, paced by the recording's timestamps or as fast as asked: to
the multicast group when there is one (sent on the server's own interface with TTL 0, so
nothing leaves the machine), and to every unicast client that connected, at its own
version, until it has been silent (no keep-alive) for `CLIENT_TIMEOUT_S`. `stream_to()`
sends to one fixed address. For tests, demos and the soak benchmark; loopback by default."""

from __future__ import annotations

import socket
import threading
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..recording import Recording
from .natnet import (
    NAT_CONNECT, NAT_DISCONNECT, NAT_KEEPALIVE, NAT_REQUEST, NAT_REQUEST_FRAMEOFDATA, NAT_REQUEST_MODELDEF, NAT_RESPONSE,
    NAT_UNRECOGNIZED_REQUEST, Encoder, NatNetError, RigidBody, negotiate, packet, requested_version, split_packet,
)

NAMES = {1: "Waist", 2: "LeftFoot", 3: "RightFoot"}
CLIENT_TIMEOUT_S = 10.0


@dataclass
class _Client:
    version: tuple[int, int]
    heard: float  # monotonic time of its last message


class NatNetReplay:
    def __init__(self, recording: Recording, version: tuple[int, int] = (4, 1), host: str = "127.0.0.1", command_port: int = 0, multicast: str | None = None, data_port: int = 0):
        self.recording, self.version, self.group = recording, version, multicast
        self.multicast_version = version  # the multicast stream's: the last connecting client's
        self.encoders = {version: Encoder(version, dict(NAMES))}
        self.command = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.command.bind((host, command_port))
        self.command.settimeout(0.2)
        self.port = self.command.getsockname()[1]
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if multicast:
            self.out.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(host))
            self.out.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
            self.out.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        self.data_port = data_port or _free_port(host)
        self.clients: dict[tuple[str, int], _Client] = {}
        self._lock = threading.Lock()
        self.counts: Counter[str] = Counter()
        self.described = threading.Event()  # set once a client has had the model definitions (it listens from then on)
        self._last_frame: dict[tuple[int, int], bytes] = {}
        self._stop = threading.Event()
        self.sent = 0
        self._answer = threading.Thread(target=self._serve_commands, daemon=True)
        self._answer.start()

    @property
    def malformed(self) -> int:
        return self.counts["malformed"]

    def _encoder(self, version: tuple[int, int]) -> Encoder:
        if version not in self.encoders:
            self.encoders[version] = Encoder(version, dict(NAMES))
        return self.encoders[version]

    def _version_of(self, addr) -> tuple[int, int]:
        client = self.clients.get(addr)
        return client.version if client is not None else self.version

    def _serve_commands(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self.command.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            try:
                message, payload = split_packet(data)
            except NatNetError:  # a short or garbled datagram must not stop the answering
                self.counts["malformed"] += 1
                continue
            try:
                reply = self._answer_to(message, payload, addr)
                if reply is not None:
                    self.command.sendto(reply, addr)
            except OSError:
                self.counts["send_errors"] += 1

    def _answer_to(self, message: int, payload: bytes, addr) -> bytes | None:
        now = time.monotonic()
        if message == NAT_CONNECT:
            version = negotiate(requested_version(payload), self.version)
            with self._lock:
                self.clients[addr] = _Client(version, now)
                self.multicast_version = version
            self.counts["connects"] += 1
            return self._encoder(version).server_info(self.data_port, self.group)
        with self._lock:
            if addr in self.clients:
                self.clients[addr].heard = now
        if message == NAT_REQUEST_MODELDEF:
            self.described.set()
            return self._encoder(self._version_of(addr)).model()
        if message == NAT_KEEPALIVE:
            self.counts["keepalives"] += 1
            return None
        if message == NAT_REQUEST_FRAMEOFDATA:
            version = self._version_of(addr)
            return self._last_frame.get(version) or next(self._frames(version))[1]
        if message == NAT_REQUEST:
            self.counts["requests"] += 1
            return packet(NAT_RESPONSE, b"\0\0\0\0")
        if message == NAT_DISCONNECT:
            with self._lock:
                self.clients.pop(addr, None)
            return None
        self.counts["unrecognised"] += 1
        return packet(NAT_UNRECOGNIZED_REQUEST, b"")

    def _bodies(self):
        """(time, bodies) of every frame, repeated without end."""
        rec = self.recording
        q = rec.base_quat if rec.base_quat is not None else np.tile([0.0, 0.0, 0.0, 1.0], (len(rec), 1))
        period = rec.duration_s + 1.0 / rec.rate_hz
        r = 0
        while True:
            for k in range(len(rec)):
                bodies = []
                for rid, pos, quat, ok in ((1, rec.base[k], q[k], rec.valid[k, 0]), (2, rec.left[k], (0, 0, 0, 1), rec.valid[k, 1]), (3, rec.right[k], (0, 0, 0, 1), rec.valid[k, 2])):
                    if ok:
                        x, y, z = (float(v) for v in pos)
                        qx, qy, qz, qw = (float(v) for v in quat)
                        bodies.append(RigidBody(rid, (x, y, z), (qx, qy, qz, qw), True))
                    else:  # Motive keeps an untracked body in the frame, flagged invalid
                        bodies.append(RigidBody(rid, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), False))
                yield r * len(rec) + k, float(rec.t[k] - rec.t[0]) + r * period, bodies
            r += 1

    def _frames(self, version: tuple[int, int]):
        encoder = self._encoder(version)
        for number, t, bodies in self._bodies():
            yield t, encoder.frame(number, t, bodies)

    def _paced(self, realtime: bool, repeat: int, spacing_s: float):
        start = time.perf_counter()
        for k, (number, t, bodies) in enumerate(self._bodies()):
            if k >= repeat * len(self.recording) or self._stop.is_set():
                return
            if realtime:
                wait = t - (time.perf_counter() - start)
                if wait > 0:
                    time.sleep(wait)
            elif spacing_s:
                time.sleep(spacing_s)
            yield number, t, bodies

    def _send(self, data: bytes, address) -> bool:
        try:
            self.out.sendto(data, address)
        except OSError:
            if self._stop.is_set():  # closed while sending: the run is over
                return False
            raise
        self.sent += 1
        return True

    def stream_to(self, address: tuple[str, int], realtime: bool = True, repeat: int = 1, spacing_s: float = 0.0, version: tuple[int, int] | None = None) -> None:
        """Send every frame to `address` (at `version`, default the server's); paced by time
        when `realtime`, else `spacing_s` apart."""
        encoder = self._encoder(version or self.version)
        for number, t, bodies in self._paced(realtime, repeat, spacing_s):
            if not self._send(encoder.frame(number, t, bodies), address):
                return

    def serve(self, realtime: bool = True, repeat: int = 1, spacing_s: float = 0.0) -> None:
        """Stream as Motive does: to the multicast group, and to each live unicast client at
        its version (see the module doc)."""
        for number, t, bodies in self._paced(realtime, repeat, spacing_s):
            now = time.monotonic()
            with self._lock:
                for addr in [a for a, c in self.clients.items() if now - c.heard > CLIENT_TIMEOUT_S]:
                    del self.clients[addr]
                targets = list(self.clients.items())
            encoded: dict[tuple[int, int], bytes] = {}
            for version in {self.multicast_version, *(c.version for _, c in targets)}:
                encoded[version] = self._encoder(version).frame(number, t, bodies)
            self._last_frame = encoded
            if self.group and not self._send(encoded[self.multicast_version], (self.group, self.data_port)):
                return
            if not self.group:
                for addr, client in targets:
                    if not self._send(encoded[client.version], addr):
                        return

    def close(self) -> None:
        self._stop.set()
        self.command.close()
        self.out.close()


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]
