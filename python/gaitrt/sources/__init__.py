"""Sources, the first stage of the flow: recordings from files (Motive CSV, BVH, ASF/AMC,
TRC, C3D) as `Recording`s, live NatNet streams, `open_source` for either as frames, and the
Motive CSV writer that replays any recording through the native input."""

from .motive_csv import iter_motive_csv
from .motive_csv_writer import write_motive_csv
from .read import read_recording, sniff_format
from .source import FileSource, Source, open_file, open_source

__all__ = ["FileSource", "Source", "iter_motive_csv", "open_file", "open_source", "read_recording", "sniff_format", "write_motive_csv"]
