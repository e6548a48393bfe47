"""The frame message format of `gaitrt serve`, version 1, in two forms.

JSON lines (UTF-8, one object per line, at most `MAX_MESSAGE` bytes):

    {"v": 1, "t": 12.5, "base": [x, y, z], "quat": [x, y, z, w] or null,
     "left": [x, y, z], "right": [x, y, z], "valid": [true, true, true]}

Binary (little-endian, 68 bytes): magic b"GRT1", version u8 (1), flags u8 (bits 0-2: base,
left, right valid; bit 3: quaternion present), reserved u16 (0), t f64, then 13 f32: base
xyz, quaternion xyzw, left xyz, right xyz.

Positions are metres in the sender's world (`gaitrt serve --up` says which axis is up).
A message that breaks any of this is a `MessageError`: the server counts and drops it.
Mode events go back as JSON lines: {"v": 1, "type": "event", "t", "mode", "previous",
"confidence", "sent"} with `t` the source time of the frame and `sent` the server's clock.
A stats request, {"v": 1, "type": "stats"}, is answered with {"v": 1, "type": "stats",
"counts": {...}, "senders": n}.
"""

from __future__ import annotations

import json
import math
import struct

import numpy as np

from ..errors import MessageError
from ..sinks.encoding import WIRE_VERSION
from ..frames import Frame

VERSION = WIRE_VERSION  # frames in, events out: one wire version
MAX_MESSAGE = 1024
MAGIC = b"GRT1"
BINARY = struct.Struct("<4sBBHd13f")


class StatsRequest:
    """A request for the server's counters."""


def _vector(obj: dict, key: str, n: int) -> np.ndarray:
    value = obj.get(key)
    if not isinstance(value, list) or len(value) != n or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise MessageError(f"'{key}' must be a list of {n} numbers")
    return np.array(value, dtype=float)


def decode(data: bytes) -> Frame | StatsRequest:
    """One frame message, JSON or binary, validated (or a stats request)."""
    if len(data) > MAX_MESSAGE:
        raise MessageError(f"message of {len(data)} bytes exceeds {MAX_MESSAGE}")
    if data.startswith(MAGIC):
        if len(data) != BINARY.size:
            raise MessageError(f"a binary message is {BINARY.size} bytes, got {len(data)}")
        _, version, flags, _, t, *v = BINARY.unpack(data)
        if version != VERSION:
            raise MessageError(f"unsupported version {version}")
        values = np.array(v)
        valid = np.array([bool(flags & 1), bool(flags & 2), bool(flags & 4)])
        frame = Frame(t, values[0:3], values[7:10], values[10:13], values[3:7] if flags & 8 else None, valid)
    else:
        try:
            obj = json.loads(data)
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise MessageError(f"not JSON: {e}") from None
        if not isinstance(obj, dict):
            raise MessageError("a JSON message must be an object")
        if obj.get("v") != VERSION:
            raise MessageError(f"'v' must be {VERSION}")
        if obj.get("type") == "stats":
            return StatsRequest()
        t = obj.get("t")
        if not isinstance(t, (int, float)) or isinstance(t, bool):
            raise MessageError("'t' must be a number (seconds)")
        valid = obj.get("valid", [True, True, True])
        if not isinstance(valid, list) or len(valid) != 3 or not all(isinstance(b, bool) for b in valid):
            raise MessageError("'valid' must be a list of 3 booleans")
        frame = Frame(float(t), _vector(obj, "base", 3), _vector(obj, "left", 3), _vector(obj, "right", 3), None if obj.get("quat") is None else _vector(obj, "quat", 4), np.array(valid))
    if not math.isfinite(frame.t):
        raise MessageError("'t' must be finite")
    return frame


def encode_json(frame: Frame) -> bytes:
    q = None if frame.base_quat is None else [float(v) for v in frame.base_quat]
    obj = {"v": VERSION, "t": frame.t, "base": [float(v) for v in frame.base], "quat": q, "left": [float(v) for v in frame.left], "right": [float(v) for v in frame.right], "valid": [bool(v) for v in frame.valid]}
    return (json.dumps(obj) + "\n").encode()


def encode_binary(frame: Frame) -> bytes:
    flags = sum(1 << k for k, v in enumerate(frame.valid) if v) | (8 if frame.base_quat is not None else 0)
    quat = frame.base_quat if frame.base_quat is not None else np.zeros(4)
    return BINARY.pack(MAGIC, VERSION, flags, 0, frame.t, *frame.base, *quat, *frame.left, *frame.right)
