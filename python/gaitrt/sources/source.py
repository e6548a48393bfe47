"""Frame sources, the first stage of the flow: a file replayed frame by frame, or a live
NatNet stream (`natnet://HOST[:PORT]`), behind one `Source` protocol and one `open_source`.

A Motive CSV is read as it is replayed (nothing loaded up front, so long takes start at
once); BVH, AMC, TRC and C3D files need the whole file, so they are read first and then
handed out frame by frame."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Protocol

from ..features import FeatureConfig, config_for
from ..frames import Frame, recording_frames
from ..recording import Recording
from .read import read_recording, sniff_format


class Source(Protocol):
    """What the runtime needs of a source: its frames, the extractor settings of its axes,
    its frame rate (for the latency budget; None when unknown) and what it has to report."""

    @property
    def config(self) -> FeatureConfig: ...

    @property
    def rate_hz(self) -> float | None: ...

    @property
    def expected_duration_s(self) -> float | None: ...

    def frames(self) -> Iterator[Frame]: ...

    def report(self) -> dict: ...


@dataclass
class FileSource:
    path: Path
    head: Recording  # the first frames: axes, rate, orientation
    _rest: Iterator[Recording]

    @property
    def rate_hz(self) -> float | None:
        return self.head.rate_hz or None

    @property
    def config(self) -> FeatureConfig:
        """The settings of the recording's axes (up, forward, heading source)."""
        return config_for(self.head)

    def report(self) -> dict:
        return {}

    @property
    def expected_duration_s(self) -> float | None:
        """The whole take's length: the file's own frame count for a Motive CSV (read as it
        goes), else the recording read up front."""
        total = self.head.metadata.get("total_frames")
        if self.head.format == "motive_csv":
            return float(total) / self.head.rate_hz if total and str(total).isdigit() and self.head.rate_hz else None
        return self.head.duration_s

    def frames(self) -> Iterator[Frame]:
        yield from recording_frames(self.head)
        for part in self._rest:
            yield from recording_frames(part)


def open_source(target: str | Path, **options: object) -> Source:
    """The source of `target`: a live stream for `natnet://HOST[:PORT]` (options: those of
    `NatNetSource`), else a recording file (options: those of `read_recording`)."""
    text = str(target)
    if text.startswith("natnet:"):
        from .natnet_client import NatNetSource, parse_natnet_url

        # A Path folds "natnet://host" into "natnet:/host": take what follows the scheme.
        host, port = parse_natnet_url("natnet://" + text.split(":", 1)[1].lstrip("/"))
        return NatNetSource(host, port, **options)  # type: ignore[arg-type]
    return open_file(target, **options)


def open_file(path: str | Path, **options: object) -> FileSource:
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
    return FileSource(path, read_recording(path, **options), iter(()))  # type: ignore[arg-type]  # options checked by the reader
