"""Frame sources: a file replayed frame by frame. A Motive CSV is read as it is replayed
(nothing loaded up front, so long takes start at once); BVH and AMC files are small and
need the whole skeleton, so they are read first and then handed out frame by frame."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from ..frames import Frame, recording_frames
from ..recording import Recording
from .read import read_recording, sniff_format


@dataclass
class FileSource:
    path: Path
    head: Recording  # the first frames: axes, rate, orientation
    _rest: Iterator[Recording]

    @property
    def rate_hz(self) -> float:
        return self.head.rate_hz

    @property
    def expected_duration_s(self) -> float | None:
        """The whole take's length: the file's own frame count for a Motive CSV (read as it
        goes), else the recording read up front."""
        total = self.head.metadata.get("total_frames")
        if self.head.format == "motive_csv":
            return float(total) / self.rate_hz if total and str(total).isdigit() and self.rate_hz else None
        return self.head.duration_s

    def frames(self) -> Iterator[Frame]:
        yield from recording_frames(self.head)
        for part in self._rest:
            yield from recording_frames(part)


def open_source(path: str | Path, **options: object) -> FileSource:
    """A frame source for any supported recording (see `read_recording` for options)."""
    path = Path(path)
    if sniff_format(path) == "motive_csv":
        from .motive_csv import iter_motive_csv

        parts = iter_motive_csv(path, chunk=64, **options)  # type: ignore[arg-type]
        head = next(parts, None)
        if head is None:
            from ..errors import ReadError

            raise ReadError(path, "no data rows after the header")
        return FileSource(path, head, parts)
    return FileSource(path, read_recording(path, **options), iter(()))
