"""Where predictions go (the last stage of the flow): the console, JSON lines, a per-frame
CSV, UDP datagrams to a controller, a timeline picture (`timeline`, with matplotlib);
`encoding` is the wire form they share."""

from .console import ConsoleSink
from .encoding import WIRE_VERSION, encode_event, encode_stats, encode_summary
from .files import CsvSink, JsonLinesSink
from .timeline import TimelineSink, plot_timeline
from .udp import UdpSink, parse_udp_url

__all__ = ["ConsoleSink", "CsvSink", "JsonLinesSink", "TimelineSink", "UdpSink", "WIRE_VERSION", "encode_event", "encode_stats", "encode_summary", "parse_udp_url", "plot_timeline"]
