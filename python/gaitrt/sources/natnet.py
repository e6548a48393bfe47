"""OptiTrack NatNet packets: frames of data and model descriptions, NatNet 3.0 to 4.1.

Decoding keeps what gaitrt needs (rigid bodies: id, position, quaternion x y z w, the
tracking-valid flag; the frame number and timestamp; rigid body names from the description
packet) and steps over everything else with the sizes the protocol gives. Encoding writes
the same layouts, so a replay server can stand in for Motive in tests.

Layout (little-endian), as the NatNet SDK's direct depacketization sample reads it:

    packet      message id u16, payload size u16, payload
    frame (7)   frame i32; marker sets: n i32 [4.1+: bytes i32] (name\\0, n i32, n x 3f);
                legacy markers: n i32 [size] n x 3f; rigid bodies: n i32 [size], each
                id i32, pos 3f, quat 4f, mean error f32, params i16 (bit 0: tracking valid);
                skeletons: n i32 [size] (id i32, n i32, rigid bodies); [4.1+: assets n i32,
                size]; labeled markers: n i32 [size] (id i32, pos 3f, size f32, params i16,
                residual f32); force plates and devices: n i32 [size] (id, channels, frames of
                f32); suffix: timecode i32, subframe i32, timestamp f64, 3 x i64 stamps,
                [4+: precision s i32, fraction i32], params i16
    model (5)   n i32; each: type i32 [4.1+: bytes i32]; rigid body (1): name\\0, id i32,
                parent i32, offset 3f, n i32, n x 3f, n x i32 [4+: n names\\0]
    server info (1)  name 256 bytes, app version 4 u8, NatNet version 4 u8; then (Motive
                2.x and later) high-resolution clock frequency u64, data port u16,
                multicast flag u8, multicast group 4 u8: 279 bytes
    connect (0) the client's sender block: name 256 bytes, app version 4 u8, the NatNet
                version it asks for 4 u8 (NatNetLib, 264 bytes; OptiTrack's Python samples
                put "Ping" first and the version at byte 264 or 265)
    keep-alive (10), request model definitions (4), request a frame (6): no payload;
                request (2): a command string, answered by a response (3)
    A frame ends with a 4-byte end-of-data tag after its parameters (real Motive 2.x/3.x).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

from ..errors import NatNetError

NAT_CONNECT, NAT_SERVERINFO, NAT_REQUEST, NAT_RESPONSE, NAT_REQUEST_MODELDEF, NAT_MODELDEF = 0, 1, 2, 3, 4, 5
NAT_REQUEST_FRAMEOFDATA, NAT_FRAMEOFDATA, NAT_MESSAGESTRING, NAT_DISCONNECT, NAT_KEEPALIVE = 6, 7, 8, 9, 10
NAT_UNRECOGNIZED_REQUEST = 100
MAX_PACKET = 65503  # the UDP payload limit NatNet works within
SUPPORTED = ((3, 0), (3, 1), (4, 0), (4, 1))  # the NatNet versions decoded and served
DEFAULT_GROUP, DEFAULT_DATA_PORT = "239.255.42.99", 1511  # Motive's defaults


@dataclass(frozen=True)
class RigidBody:
    id: int
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]  # x, y, z, w
    tracking_valid: bool
    error: float = 0.0


@dataclass(frozen=True)
class FrameOfData:
    frame: int
    timestamp: float
    rigid_bodies: list[RigidBody]


@dataclass
class _Reader:
    data: memoryview
    offset: int = 0

    def take(self, fmt: str):
        size = struct.calcsize(fmt)
        if self.offset + size > len(self.data):
            raise NatNetError(f"packet ends at byte {len(self.data)}, {size} more needed at byte {self.offset}")
        values = struct.unpack_from(fmt, self.data, self.offset)
        self.offset += size
        return values

    def count(self, limit: int = 100_000) -> int:
        (n,) = self.take("<i")
        if not 0 <= n <= limit:
            raise NatNetError(f"implausible count {n} at byte {self.offset - 4}")
        return n

    def name(self) -> str:
        end = bytes(self.data[self.offset :]).find(b"\0")
        if end < 0:
            raise NatNetError(f"unterminated name at byte {self.offset}")
        text = bytes(self.data[self.offset : self.offset + end]).decode("utf-8", "replace")
        self.offset += end + 1
        return text

    def skip(self, n: int) -> None:
        if n < 0:  # a size field read as negative: stepping back would re-read the packet
            raise NatNetError(f"negative size {n} at byte {self.offset}")
        if self.offset + n > len(self.data):
            raise NatNetError(f"packet ends at byte {len(self.data)}, cannot skip {n} at byte {self.offset}")
        self.offset += n


def _has_sizes(version: tuple[int, int]) -> bool:
    return version >= (4, 1)


def _rigid_body(r: _Reader) -> RigidBody:
    rid, x, y, z, qx, qy, qz, qw, err, params = r.take("<i3f4ffh")
    return RigidBody(rid, (x, y, z), (qx, qy, qz, qw), bool(params & 1), err)


def decode_frame(payload: bytes, version: tuple[int, int]) -> FrameOfData:
    """A NAT_FRAMEOFDATA payload (without the 4-byte packet header)."""
    if version < (3, 0):
        raise NatNetError(f"NatNet {version[0]}.{version[1]} is not supported (3.0 to 4.1 are; Motive 1.x streams 2.x)")
    r = _Reader(memoryview(payload))
    sizes = _has_sizes(version)
    (frame,) = r.take("<i")

    def section_count() -> int:
        n = r.count()
        if sizes:
            r.take("<i")
        return n

    for _ in range(section_count()):  # marker sets
        r.name()
        r.skip(12 * r.count())
    r.skip(12 * section_count())  # legacy unlabeled markers
    bodies = [_rigid_body(r) for _ in range(section_count())]
    for _ in range(section_count()):  # skeletons: their bones are rigid bodies too
        r.take("<i")
        bodies += [_rigid_body(r) for _ in range(r.count())]
    if sizes:  # assets (4.1): skipped whole by their byte count
        r.count()
        (size,) = r.take("<i")
        r.skip(size)
    r.skip(26 * section_count())  # labeled markers: id i32, pos 3f, size f32, params i16, residual f32
    for _ in range(2):  # force plates, devices
        for _ in range(section_count()):
            r.take("<i")
            for _ in range(r.count()):
                r.skip(4 * r.count())
    _, _, timestamp = r.take("<iid")
    return FrameOfData(frame, timestamp, bodies)


def _rigid_body_description(r: _Reader, version: tuple[int, int]) -> tuple[int, str]:
    """(id, name) of a rigid body description: name, id, parent, offset, then from 3.0 the
    markers' positions and required labels, and from 4.0 their names."""
    name = r.name()
    rid, _parent = r.take("<ii")
    r.take("<3f")
    if version >= (3, 0):
        n = r.count()
        r.skip(12 * n + 4 * n)
        if version >= (4, 0):
            for _ in range(n):
                r.name()
    return rid, name


def _skip_description(r: _Reader, kind: int, version: tuple[int, int]) -> None:
    """Step over a description gaitrt does not use; before 4.1 nothing gives its size, so
    each type's layout is followed (the NatNet SDK's depacketization sample)."""
    if kind == 0:  # markerset: name, marker names
        r.name()
        for _ in range(r.count()):
            r.name()
    elif kind == 3:  # force plate: id, serial, size, origin, 12x12 calibration, 4 corners, types, channel names
        r.take("<i")
        r.name()
        r.skip(4 * (2 + 3 + 144 + 12) + 4 + 4)
        for _ in range(r.count()):
            r.name()
    elif kind == 4:  # device: id, name, serial, type, channel data type, channel names
        r.take("<i")
        r.name()
        r.name()
        r.take("<ii")
        for _ in range(r.count()):
            r.name()
    elif kind == 5:  # camera: name, position, orientation
        r.name()
        r.skip(4 * 7)
    else:
        raise NatNetError(f"unknown description type {kind} in NatNet {version[0]}.{version[1]} at byte {r.offset - 4}")


def decode_model_names(payload: bytes, version: tuple[int, int]) -> dict[int, str]:
    """Rigid body id -> name, from a NAT_MODELDEF payload. Every description type is parsed
    or stepped over: markersets (which Motive always sends), rigid bodies, skeletons (their
    bones are rigid bodies too), force plates, devices, cameras; from 4.1 by its size."""
    r = _Reader(memoryview(payload))
    names: dict[int, str] = {}
    for _ in range(r.count()):
        (kind,) = r.take("<i")
        if _has_sizes(version):
            (size,) = r.take("<i")
            if kind != 1:
                r.skip(size)
                continue
        if kind == 1:
            rid, name = _rigid_body_description(r, version)
            names[rid] = name
        elif kind == 2 and not _has_sizes(version):
            r.name()
            r.take("<i")
            for _ in range(r.count()):
                rid, name = _rigid_body_description(r, version)
                names.setdefault(rid, name)
        else:
            _skip_description(r, kind, version)
    return names


def split_packet(packet: bytes) -> tuple[int, bytes]:
    if len(packet) < 4:
        raise NatNetError(f"a packet of {len(packet)} bytes has no header")
    message, size = struct.unpack_from("<HH", packet)
    if size > len(packet) - 4:
        raise NatNetError(f"header says {size} payload bytes, packet has {len(packet) - 4}")
    return message, packet[4 : 4 + size]


@dataclass(frozen=True)
class ServerInfo:
    """A server-info reply. `data_port`, `multicast` and `group` are None from servers whose
    reply stops after the versions (264 bytes)."""

    application: str
    app_version: tuple[int, int, int, int]
    natnet_version: tuple[int, int]
    clock_hz: int | None = None
    data_port: int | None = None
    multicast: bool | None = None
    group: str | None = None


def decode_server_info(payload: bytes) -> ServerInfo:
    if len(payload) < 264:
        raise NatNetError(f"server info of {len(payload)} bytes, at least 264 expected")
    name = bytes(payload[:256]).split(b"\0", 1)[0].decode("utf-8", "replace")
    app = tuple(payload[256:260])
    natnet = (payload[260], payload[261])
    if len(payload) < 279:
        return ServerInfo(name, app, natnet)  # type: ignore[arg-type]
    clock, port, flag = struct.unpack_from("<QHB", payload, 264)
    group = ".".join(str(b) for b in payload[275:279])
    return ServerInfo(name, app, natnet, clock, port, bool(flag), group)  # type: ignore[arg-type]


def connect_request(version: tuple[int, int], name: str = "gaitrt") -> bytes:
    """NAT_CONNECT as NatNetLib sends it: the sender block with the NatNet version asked for."""
    return packet(NAT_CONNECT, name.encode()[:255].ljust(256, b"\0") + bytes([0, 1, 0, 0, version[0], version[1], 0, 0]))


def requested_version(payload: bytes) -> tuple[int, int] | None:
    """The NatNet version a NAT_CONNECT asks for, in any of the layouts clients send, or
    None (a bare "Ping": the server's own)."""
    for at in (260, 264, 265):
        if len(payload) >= at + 2 and 2 <= payload[at] <= 9:
            return payload[at], payload[at + 1]
    return None


def negotiate(requested: tuple[int, int] | None, server: tuple[int, int]) -> tuple[int, int]:
    """The version to serve a client: what it asks for when this server speaks it, else the
    newest supported one not newer than what it asks for (the oldest supported for older
    clients), never newer than the server's own."""
    usable = [v for v in SUPPORTED if v <= server]
    if requested is None or not usable:  # a bare "Ping", or a server older than every supported version
        return server
    fitting = [v for v in usable if v <= requested]
    return max(fitting) if fitting else min(usable)


# --- encoding (replay servers, tests) --------------------------------------------------

@dataclass
class Encoder:
    version: tuple[int, int] = (4, 1)
    names: dict[int, str] = field(default_factory=dict)

    def _section(self, count: int, body: bytes) -> bytes:
        return struct.pack("<i", count) + (struct.pack("<i", len(body)) if _has_sizes(self.version) else b"") + body

    def frame(self, frame: int, timestamp: float, bodies: list[RigidBody]) -> bytes:
        rb = b"".join(struct.pack("<i3f4ffh", b.id, *b.position, *b.quaternion, b.error, 1 if b.tracking_valid else 0) for b in bodies)
        payload = struct.pack("<i", frame)
        payload += self._section(1, b"all\0" + struct.pack("<i", 1) + struct.pack("<3f", 0.1, 0.2, 0.3))  # one marker set, one marker
        payload += self._section(0, b"")
        payload += self._section(len(bodies), rb)
        payload += self._section(0, b"")  # skeletons
        if _has_sizes(self.version):
            payload += self._section(0, b"")  # assets
        payload += self._section(1, struct.pack("<i3ffhf", 7, 0.0, 0.0, 0.0, 0.01, 0, 0.0))  # a labeled marker
        payload += self._section(0, b"") + self._section(0, b"")
        payload += struct.pack("<iid3q", 0, 0, timestamp, 0, 0, 0)
        if self.version >= (4, 0):
            payload += struct.pack("<ii", 0, 0)
        payload += struct.pack("<hi", 0, 0)  # parameters, end-of-data tag
        return packet(NAT_FRAMEOFDATA, payload)

    def model(self) -> bytes:
        """Model definitions as Motive sends them: a markerset description for each rigid
        body and one named `all` (Motive always sends those), then the rigid bodies."""
        parts = []
        sized = _has_sizes(self.version)
        for name in [*self.names.values(), "all"]:
            desc = name.encode() + b"\0" + struct.pack("<i", 1) + b"m1\0"
            parts.append(struct.pack("<i", 0) + (struct.pack("<i", len(desc)) if sized else b"") + desc)
        for rid, name in self.names.items():
            desc = name.encode() + b"\0" + struct.pack("<ii3fi", rid, -1, 0.0, 0.0, 0.0, 1) + struct.pack("<3f", 0.0, 0.0, 0.0) + struct.pack("<i", 0)
            if self.version >= (4, 0):
                desc += b"m1\0"
            parts.append(struct.pack("<i", 1) + (struct.pack("<i", len(desc)) if _has_sizes(self.version) else b"") + desc)
        return packet(NAT_MODELDEF, struct.pack("<i", len(parts)) + b"".join(parts))

    def server_info(self, data_port: int = DEFAULT_DATA_PORT, group: str | None = DEFAULT_GROUP, clock_hz: int = 10_000_000) -> bytes:
        """The full 279-byte reply: versions, clock frequency, data port, multicast flag and
        group (`group` None: unicast, announced as 0.0.0.0)."""
        head = b"gaitrt replay".ljust(256, b"\0") + bytes([1, 0, 0, 0, self.version[0], self.version[1], 0, 0])
        address = bytes(int(b) for b in (group or "0.0.0.0").split("."))
        return packet(NAT_SERVERINFO, head + struct.pack("<QHB", clock_hz, data_port, 1 if group else 0) + address)


def packet(message: int, payload: bytes) -> bytes:
    if len(payload) > MAX_PACKET:
        raise NatNetError(f"payload of {len(payload)} bytes exceeds {MAX_PACKET}")
    return struct.pack("<HH", message, len(payload)) + payload
