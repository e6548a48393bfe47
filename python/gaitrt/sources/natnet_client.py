"""A NatNet client that feeds the runtime: `gaitrt stream natnet://HOST`.

It asks the server (Motive, on its command port) for its NatNet version and the rigid body
descriptions, picks the waist and feet by name (the same defaults as the Motive CSV reader,
or `base=`, `left=`, `right=`), and turns each frame of data into a gaitrt `Frame`: Motive's
Y-up world, quaternions x y z w, a body that is missing from the frame or whose
tracking-valid flag is off is invalid. Time is the frame's timestamp (seconds).

Data arrive on the data port, multicast (join `multicast`, default Motive's 239.255.42.99)
or unicast (`multicast=None`: the data socket listens on `data_port`).
"""

from __future__ import annotations

import socket
import struct
from typing import Iterator

import numpy as np

from ..errors import ConfigError, NetworkError
from ..frames import Frame
from ..sources import joints
from .natnet import NAT_CONNECT, NAT_FRAMEOFDATA, NAT_MODELDEF, NAT_REQUEST_MODELDEF, NAT_SERVERINFO, NatNetError, decode_frame, decode_model_names, packet, server_version, split_packet


RECEIVE_BUFFER = 4 * 1024 * 1024


class NatNetSource:
    """Frames of the waist and feet from a NatNet server (classify them with
    `gaitrt.features.live_config("y")`)."""

    def __init__(self, host: str, command_port: int = 1510, data_port: int = 1511, multicast: str | None = "239.255.42.99", local: str = "0.0.0.0", base: str | None = None, left: str | None = None, right: str | None = None, timeout_s: float = 2.0, idle_s: float = 2.0, rate_hz: float | None = None):
        self.server = (host, command_port)
        self.rate_hz = rate_hz  # the stream's frame rate as the user knows it (NatNet does not say)
        self.expected_duration_s: float | None = None  # live: open-ended
        self.timeout_s, self.idle_s = timeout_s, idle_s
        self.command = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.command.bind((local, 0))
        self.command.settimeout(timeout_s)
        self.data = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.data.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        # Room for seconds of frames: they queue while the classifier loads and warms up, and
        # the kernel's default (208 KiB, about 1 s of Motive frames) dropped them silently.
        # The kernel caps it at net.core.rmem_max.
        self.data.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
        if multicast:
            self.data.bind(("", data_port))
            self.data.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, struct.pack("4s4s", socket.inet_aton(multicast), socket.inet_aton(local)))
        else:
            self.data.bind((local, data_port))
        self.data.settimeout(idle_s)
        self.data_port = self.data.getsockname()[1]
        self.dropped = 0  # packets that did not parse
        self.version = self._ask(NAT_CONNECT, NAT_SERVERINFO, server_version)
        names = self._ask(NAT_REQUEST_MODELDEF, NAT_MODELDEF, lambda p: decode_model_names(p, self.version))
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

    def _ask(self, request: int, reply: int, parse):
        self.command.sendto(packet(request, b""), self.server)
        while True:
            try:
                data, _ = self.command.recvfrom(65535)
            except socket.timeout:
                raise NetworkError(f"natnet://{self.server[0]}:{self.server[1]}: no answer within {self.timeout_s:g} s (is Motive streaming?)") from None
            try:
                message, payload = split_packet(data)
                if message == reply:
                    return parse(payload)
            except NatNetError:
                self.dropped += 1

    @property
    def config(self):
        """Motive's axes: Y up, the base's forward its local +Z, heading from its orientation."""
        from ..features import live_config

        return live_config("y")

    def report(self) -> dict:
        return {"natnet": {"version": ".".join(map(str, self.version)), "bodies": self.bodies, "undecoded_packets": self.dropped}}

    def frames(self) -> Iterator[Frame]:
        """Frames until the stream has been silent for `idle_s`."""
        nan3, nan4 = np.full(3, np.nan), np.full(4, np.nan)
        while True:
            try:
                data, _ = self.data.recvfrom(65535)
            except socket.timeout:
                return
            try:
                message, payload = split_packet(data)
                if message != NAT_FRAMEOFDATA:
                    continue
                fod = decode_frame(payload, self.version)
            except NatNetError:
                self.dropped += 1
                continue
            found = {b.id: b for b in fod.rigid_bodies}
            parts = [found.get(rid) for rid in self.ids]
            valid = [b is not None and b.tracking_valid for b in parts]
            pos = [np.array(b.position, float) if b is not None and b.tracking_valid else nan3 for b in parts]
            base = parts[0]
            quat = np.array(base.quaternion, float) if base is not None and base.tracking_valid else nan4
            yield Frame(fod.timestamp, pos[0], pos[1], pos[2], quat, np.array(valid))

    def close(self) -> None:
        self.command.close()
        self.data.close()


def parse_natnet_url(url: str) -> tuple[str, int]:
    """`natnet://HOST[:PORT]` as (host, command port); loopback and 1510 when left out."""
    rest = url[len("natnet://") :]
    host, _, port = rest.partition(":")
    if port and not (port.isdigit() and 0 < int(port) < 65536):
        raise ConfigError(f"{url}: the port must be a number from 1 to 65535, got {port!r}")
    return host or "127.0.0.1", int(port) if port else 1510
