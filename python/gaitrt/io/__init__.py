"""Sources: recordings from files (Motive CSV, BVH, ASF/AMC) as `Recording`s."""

from .read import read_recording, sniff_format

__all__ = ["read_recording", "sniff_format"]
