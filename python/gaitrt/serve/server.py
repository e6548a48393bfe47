"""`gaitrt serve`: classify frames that arrive over UDP or TCP, and send mode events back.

Each sender is its own stream with its own classifier: a UDP source address, or a TCP
connection, within the bounds of `senders.py` (how many senders, how idle, how fast). Frames
are the messages of `messages.py` (JSON lines or binary; on TCP, JSON lines). A malformed or
oversized message is counted and dropped; it never stops the server. A stats request
(`{"v": 1, "type": "stats"}`) is answered with the counters.
Events go back to the sender (a UDP datagram to its address, a line on its TCP connection)
and to every configured sink. A TCP client that stops reading gets its events dropped
(counted) once `MAX_PENDING` bytes wait for it, so it cannot stall the others; one that
disconnects is forgotten.
"""

from __future__ import annotations

import asyncio
import socket
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable

from ..runtime import Classifier
from ..sinks import UdpSink, encode_event, encode_stats
from .messages import MAX_MESSAGE, MessageError, StatsRequest, decode
from .senders import Limits, Senders

MAX_PENDING = 64 * 1024
RECEIVE_BUFFER = 4 * 1024 * 1024


@dataclass
class ServeStats:
    counts: Counter = field(default_factory=Counter)

    def as_dict(self) -> dict:
        return dict(self.counts)


class FrameServer:
    def __init__(self, make_classifier: Callable[[], Classifier], sinks: list[UdpSink] | None = None, limits: Limits | None = None):
        self.sinks = sinks or []
        self.stats = ServeStats()
        self.senders = Senders(make_classifier, limits or Limits(), counts=self.stats.counts)
        self._servers: list = []

    def handle(self, key: object, data: bytes) -> list[bytes]:
        """One message from sender `key`: the lines to send back (events also go to sinks)."""
        counts = self.stats.counts
        counts["messages"] += 1
        try:
            frame = decode(data)
        except MessageError:
            counts["oversized" if len(data) > MAX_MESSAGE else "malformed"] += 1
            return []
        if isinstance(frame, StatsRequest):
            return [encode_stats(self.stats.as_dict(), len(self.senders))]
        classifier = self.senders.admit(key)
        if classifier is None:
            return []
        prediction = classifier.push_frame(frame)
        if prediction.dropped:  # a duplicate or out-of-order frame
            counts["rejected"] += 1
            return []
        counts["frames"] += 1
        if prediction.event is None:
            return []
        line = encode_event(prediction.event, time.time())
        counts["events"] += 1
        for sink in self.sinks:
            sink.send(line)
        return [line]

    async def start(self, host: str = "127.0.0.1", udp_port: int | None = None, tcp_port: int | None = None) -> dict[str, int]:
        loop = asyncio.get_running_loop()
        ports = {}
        if udp_port is not None:
            transport, _ = await loop.create_datagram_endpoint(lambda: _Udp(self), local_addr=(host, udp_port))
            # Room for a burst of frames while the loop is busy (the default holds ~200 datagrams).
            transport.get_extra_info("socket").setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
            self._servers.append(transport)
            ports["udp"] = transport.get_extra_info("sockname")[1]
        if tcp_port is not None:
            server = await asyncio.start_server(self._tcp_client, host, tcp_port, limit=MAX_MESSAGE + 2)
            self._servers.append(server)
            ports["tcp"] = server.sockets[0].getsockname()[1]
        return ports

    async def _tcp_client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        key = ("tcp", writer.get_extra_info("peername"), id(writer))
        self.stats.counts["tcp_clients"] += 1
        try:
            while True:
                try:
                    line = await reader.readuntil(b"\n")
                except asyncio.LimitOverrunError:
                    self.stats.counts["oversized"] += 1
                    await reader.read(MAX_MESSAGE * 4)  # drop what is buffered of the long line
                    continue
                except asyncio.IncompleteReadError:
                    break
                for out in self.handle(key, line):
                    if writer.transport.get_write_buffer_size() > MAX_PENDING:
                        self.stats.counts["replies_dropped"] += 1
                        continue
                    writer.write(out)
        except (ConnectionError, OSError):
            self.stats.counts["disconnects"] += 1
        finally:
            self.senders.forget(key)
            writer.close()

    def close(self) -> None:
        for s in self._servers:
            s.close()


class _Udp(asyncio.DatagramProtocol):
    def __init__(self, server: FrameServer):
        self.server = server

    def connection_made(self, transport) -> None:
        self.transport = transport

    def datagram_received(self, data: bytes, addr) -> None:
        for out in self.server.handle(("udp", addr), data):
            self.transport.sendto(out, addr)

    def error_received(self, exc) -> None:  # e.g. a client's port closed: ICMP unreachable
        self.server.stats.counts["send_errors"] += 1
