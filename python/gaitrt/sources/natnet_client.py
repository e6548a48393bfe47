"""A NatNet client that feeds the runtime: `gaitrt stream natnet://HOST`.

It connects as Motive's own clients do: NAT_CONNECT on the server's command port asking for
NatNet `version` (4.1 by default; the server answers with the version it will stream, which
may be older), then the model definitions (every description type parsed or stepped over),
from which it picks the waist and feet by name (the same defaults as the Motive CSV reader,
or `base=`, `left=`, `right=`). Each frame of data becomes a gaitrt `Frame`: Motive's Y-up
world, quaternions x y z w; a body missing from the frame or whose tracking-valid flag is off
is invalid. Time is the frame's timestamp (seconds).

Where frames arrive is what the server-info reply announces, unless told otherwise:
- multicast: the data port and group it names (Motive's defaults 1511 and 239.255.42.99 for
  servers whose reply does not say), joined on the `local` interface;
- unicast (`multicast=None`, or a server announcing unicast): Motive sends the frames to the
  client's command socket, and the client keeps the stream alive with NAT_KEEPALIVE every
  `KEEPALIVE_S` seconds.
Packets that do not decode are counted (`dropped`) and skipped.
"""

from __future__ import annotations

import socket
import struct
import time
from typing import Iterator

import numpy as np

from ..errors import ConfigError, NetworkError
from ..frames import Frame
from ..sources import joints
from .natnet import (
    DEFAULT_DATA_PORT, DEFAULT_GROUP, NAT_FRAMEOFDATA, NAT_KEEPALIVE, NAT_MODELDEF, NAT_REQUEST_MODELDEF, NAT_SERVERINFO, SUPPORTED,
    NatNetError, ServerInfo, connect_request, decode_frame, decode_model_names, decode_server_info, packet, split_packet,
)

RECEIVE_BUFFER = 4 * 1024 * 1024
KEEPALIVE_S = 1.0
RESEND_S = 0.5  # a request unanswered this long is sent again: UDP, and a busy server's full buffer, drop it
AUTO = "auto"  # multicast or unicast, group and data port: as the server announces


class NatNetSource:
    """Frames of the waist and feet from a NatNet server (classify them with
    `gaitrt.features.live_config("y")`, which `config` gives)."""

    def __init__(
        self, host: str, command_port: int = 1510, data_port: int | None = None, multicast: str | None = AUTO, local: str = "0.0.0.0",
        base: str | None = None, left: str | None = None, right: str | None = None, timeout_s: float = 2.0, idle_s: float = 2.0,
        rate_hz: float | None = None, version: tuple[int, int] = SUPPORTED[-1],
    ):
        self.server = (host, command_port)
        self.rate_hz = rate_hz  # the stream's frame rate as the user knows it (NatNet does not say)
        self.expected_duration_s: float | None = None  # live: open-ended
        self.timeout_s, self.idle_s = timeout_s, idle_s
        self.dropped = 0  # packets that did not decode
        self.requests_sent = 0  # connect and model requests, resends included
        self.command = self._socket()
        self.command.bind((local, 0))
        self.info: ServerInfo = self._ask(connect_request(version), NAT_SERVERINFO, decode_server_info)
        self.version = self.info.natnet_version
        if self.version < SUPPORTED[0]:
            raise NetworkError(f"natnet://{host}:{command_port}: the server streams NatNet {self.version[0]}.{self.version[1]}, which gaitrt does not read (3.0 to 4.1; Motive 2.0 and later)")
        self.group = self._group(multicast)
        if self.group is None:  # unicast: frames come to the command socket
            self.data = self.command
        else:
            self.data = self._socket()
            port = data_port if data_port is not None else (self.info.data_port or DEFAULT_DATA_PORT)
            self.data.bind(("", port))
            self.data.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, struct.pack("4s4s", socket.inet_aton(self.group), socket.inet_aton(local)))
        self.data_port = self.data.getsockname()[1]
        names = self._ask(packet(NAT_REQUEST_MODELDEF, b""), NAT_MODELDEF, lambda p: decode_model_names(p, self.version))
        by_name = {v: k for k, v in names.items()}
        chosen = {"base": joints.pick(list(by_name), base, joints.BASE_NAMES), "left": joints.pick(list(by_name), left, joints.LEFT_FOOT_NAMES), "right": joints.pick(list(by_name), right, joints.RIGHT_FOOT_NAMES)}
        missing = [r for r, n in chosen.items() if n is None]
        if missing:
            raise NetworkError(f"natnet://{host}: no rigid body for the {', '.join(missing)}; bodies: {', '.join(by_name) or 'none'}")
        shared = joints.shared_body(chosen)
        if shared:
            raise NetworkError(f"natnet://{host}: {shared} (name a rigid body for each of base, left and right)")
        self.bodies = chosen
        self.ids = [by_name[chosen[r]] for r in ("base", "left", "right")]  # type: ignore[index]

    @staticmethod
    def _socket() -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        # Room for seconds of frames: they queue while the classifier loads and warms up, and
        # the kernel's default (208 KiB, about 1 s of Motive frames) dropped them silently.
        # The kernel caps it at net.core.rmem_max.
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
        return s

    def _group(self, multicast: str | None) -> str | None:
        if multicast != AUTO:
            return multicast
        if self.info.multicast is None:  # an older server that does not say: Motive's default
            return DEFAULT_GROUP
        return self.info.group if self.info.multicast else None

    @property
    def unicast(self) -> bool:
        return self.group is None

    def _ask(self, request: bytes, reply: int, parse):
        """Send `request` to the command port and wait up to `timeout_s` for a `reply` packet
        (other packets, frames of a unicast stream among them, are passed over), sending it
        again every `RESEND_S` without one: a datagram is not sure to arrive, and a server
        whose receive buffer is full (a flood, a stall) drops what comes."""
        deadline = time.monotonic() + self.timeout_s
        resend = 0.0  # when to send (again)
        while (left := deadline - time.monotonic()) > 0:
            if time.monotonic() >= resend:
                self.command.sendto(request, self.server)
                self.requests_sent += 1
                resend = time.monotonic() + RESEND_S
            self.command.settimeout(max(1e-3, min(left, resend - time.monotonic())))
            try:
                data, _ = self.command.recvfrom(65535)
            except socket.timeout:
                continue
            try:
                message, payload = split_packet(data)
                if message == reply:
                    return parse(payload)
            except NatNetError:
                self.dropped += 1
        raise NetworkError(f"natnet://{self.server[0]}:{self.server[1]}: no answer within {self.timeout_s:g} s (is Motive streaming?)")

    @property
    def config(self):
        """Motive's axes: Y up, the base's forward its local +Z, heading from its orientation."""
        from ..features import live_config

        return live_config("y")

    def report(self) -> dict:
        return {"natnet": {"version": ".".join(map(str, self.version)), "mode": "unicast" if self.unicast else f"multicast {self.group}:{self.data_port}", "bodies": self.bodies, "undecoded_packets": self.dropped}}

    def _keep_alive(self) -> None:
        try:
            self.command.sendto(packet(NAT_KEEPALIVE, b""), self.server)
        except OSError:
            pass  # the next one may get through; the stream's silence ends the run

    def frames(self) -> Iterator[Frame]:
        """Frames until the stream has been silent for `idle_s`."""
        nan3, nan4 = np.full(3, np.nan), np.full(4, np.nan)
        self.data.settimeout(min(self.idle_s, KEEPALIVE_S) if self.unicast else self.idle_s)
        heard = alive = time.monotonic()
        while True:
            if self.unicast and time.monotonic() - alive >= KEEPALIVE_S:
                self._keep_alive()
                alive = time.monotonic()
            try:
                data, _ = self.data.recvfrom(65535)
            except socket.timeout:
                if time.monotonic() - heard >= self.idle_s:
                    return
                continue
            try:
                message, payload = split_packet(data)
                if message != NAT_FRAMEOFDATA:
                    continue
                fod = decode_frame(payload, self.version)
            except NatNetError:
                self.dropped += 1
                continue
            heard = time.monotonic()
            found = {b.id: b for b in fod.rigid_bodies}
            parts = [found.get(rid) for rid in self.ids]
            valid = [b is not None and b.tracking_valid for b in parts]
            pos = [np.array(b.position, float) if b is not None and b.tracking_valid else nan3 for b in parts]
            base = parts[0]
            quat = np.array(base.quaternion, float) if base is not None and base.tracking_valid else nan4
            yield Frame(fod.timestamp, pos[0], pos[1], pos[2], quat, np.array(valid))

    def close(self) -> None:
        self.command.close()
        if self.data is not self.command:
            self.data.close()


def parse_natnet_url(url: str) -> tuple[str, int]:
    """`natnet://HOST[:PORT]` as (host, command port); loopback and 1510 when left out."""
    rest = url[len("natnet://") :]
    host, _, port = rest.partition(":")
    if port and not (port.isdigit() and 0 < int(port) < 65536):
        raise ConfigError(f"{url}: the port must be a number from 1 to 65535, got {port!r}")
    return host or "127.0.0.1", int(port) if port else 1510
