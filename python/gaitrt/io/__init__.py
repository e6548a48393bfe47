"""Sources: recordings from files (Motive CSV, BVH, ASF/AMC) as `Recording`s, and the
Motive CSV writer that replays any of them through the native input."""

from .motive_csv import iter_motive_csv
from .motive_csv_writer import write_motive_csv
from .read import read_recording, sniff_format

__all__ = ["iter_motive_csv", "read_recording", "sniff_format", "write_motive_csv"]
