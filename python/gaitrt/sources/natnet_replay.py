"""A NatNet replay server built from a recording: answers the client's connect and model
requests on its command port and sends frames of data (three rigid bodies: Waist,
LeftFoot, RightFoot) to a data address, paced by the recording's timestamps or as fast as
the receiver allows. For tests, demos and the soak benchmark; loopback by default."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np

from ..recording import Recording
from .natnet import NAT_CONNECT, NAT_REQUEST_MODELDEF, Encoder, NatNetError, RigidBody, split_packet

NAMES = {1: "Waist", 2: "LeftFoot", 3: "RightFoot"}


class NatNetReplay:
    def __init__(self, recording: Recording, version: tuple[int, int] = (4, 1), host: str = "127.0.0.1", command_port: int = 0):
        self.recording, self.encoder = recording, Encoder(version, dict(NAMES))
        self.command = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.command.bind((host, command_port))
        self.command.settimeout(0.2)
        self.port = self.command.getsockname()[1]
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._stop = threading.Event()
        self.malformed = 0
        self.described = threading.Event()  # set once a client has had the model definitions (it listens from then on)
        self._answer = threading.Thread(target=self._serve_commands, daemon=True)
        self._answer.start()
        self.sent = 0

    def _serve_commands(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self.command.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            try:
                message, _ = split_packet(data)
            except NatNetError:  # a short or garbled datagram must not stop the answering
                self.malformed += 1
                continue
            if message == NAT_CONNECT:
                self.command.sendto(self.encoder.server_info(), addr)
            elif message == NAT_REQUEST_MODELDEF:
                self.command.sendto(self.encoder.model(), addr)
                self.described.set()

    def packets(self, repeat: int = 1):
        rec = self.recording
        q = rec.base_quat if rec.base_quat is not None else np.tile([0.0, 0.0, 0.0, 1.0], (len(rec), 1))
        period = rec.duration_s + 1.0 / rec.rate_hz
        for r in range(repeat):
            for k in range(len(rec)):
                bodies = []
                for rid, pos, quat, ok in ((1, rec.base[k], q[k], rec.valid[k, 0]), (2, rec.left[k], (0, 0, 0, 1), rec.valid[k, 1]), (3, rec.right[k], (0, 0, 0, 1), rec.valid[k, 2])):
                    if ok:
                        x, y, z = (float(v) for v in pos)
                        qx, qy, qz, qw = (float(v) for v in quat)
                        bodies.append(RigidBody(rid, (x, y, z), (qx, qy, qz, qw), True))
                    else:  # Motive keeps an untracked body in the frame, flagged invalid
                        bodies.append(RigidBody(rid, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), False))
                t = float(rec.t[k] - rec.t[0]) + r * period
                yield t, self.encoder.frame(r * len(rec) + k, t, bodies)

    def stream_to(self, address: tuple[str, int], realtime: bool = True, repeat: int = 1, spacing_s: float = 0.0) -> None:
        """Send every frame to `address`; paced by time when `realtime`, else `spacing_s` apart."""
        start = time.perf_counter()
        for t, data in self.packets(repeat):
            if self._stop.is_set():
                return
            if realtime:
                wait = t - (time.perf_counter() - start)
                if wait > 0:
                    time.sleep(wait)
            elif spacing_s:
                time.sleep(spacing_s)
            try:
                self.out.sendto(data, address)
            except OSError:
                if self._stop.is_set():  # closed while sending: the run is over
                    return
                raise
            self.sent += 1

    def close(self) -> None:
        self._stop.set()
        self.command.close()
        self.out.close()
