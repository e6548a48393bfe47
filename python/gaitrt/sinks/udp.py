"""Mode events as UDP datagrams to a robot controller (`udp://HOST:PORT`)."""

from __future__ import annotations

import socket
import time

from ..errors import ConfigError
from ..runtime import Prediction
from .encoding import encode_event


def parse_udp_url(url: str) -> tuple[str, int]:
    if not url.startswith("udp://"):
        raise ConfigError(f"expected udp://HOST:PORT, got {url!r}")
    host, _, port = url[len("udp://") :].rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"expected udp://HOST:PORT, got {url!r}")
    return host, int(port)


class UdpSink:
    """Each mode event as one JSON datagram (`encoding.encode_event`). A controller that is
    not listening never stops classification."""

    def __init__(self, url: str):
        self.address = parse_udp_url(url)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def __call__(self, p: Prediction) -> None:
        if p.event is not None:
            self.send(encode_event(p.event, time.time()))

    def send(self, line: bytes) -> None:
        try:
            self.sock.sendto(line, self.address)
        except OSError:
            pass

    def close(self) -> None:
        self.sock.close()
