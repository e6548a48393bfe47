"""Read any supported recording, choosing the reader from the file's content."""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError, OPTION_SYNTAX, ReadError
from ..recording import Recording

FORMATS = ("bvh", "amc", "motive_csv", "trc", "c3d")

# The options each reader takes, with the command line's name for each.
READER_OPTIONS = {
    fmt: {key: OPTION_SYNTAX[key][0].split()[0] for key in keys}
    for fmt, keys in {
        "bvh": ("base", "left", "right", "foot", "scale", "rate_hz"),
        "amc": ("asf", "left", "right", "foot", "rate_hz"),
        "motive_csv": ("base", "left", "right", "markers"),
        "trc": ("markers",),
        "c3d": ("markers",),
    }.items()
}
FORMAT_NAMES = {"bvh": "a BVH file", "amc": "an AMC file", "motive_csv": "a Motive CSV", "trc": "a TRC file", "c3d": "a C3D file"}


def unsupported_options(fmt: str, options: dict) -> list[str]:
    """The given options (not None) that the reader of `fmt` does not take."""
    return [k for k, v in options.items() if v is not None and k not in READER_OPTIONS.get(fmt, {})]


def _is_c3d(head: bytes) -> bool:
    """C3D: the header's second byte is 80, and the parameter section it points to (512-byte
    block `head[0]`) names a processor type (84 Intel, 85 DEC, 86 MIPS) in its fourth byte."""
    if len(head) < 512 or head[1] != 0x50 or head[0] < 2:
        return False
    at = 512 * (head[0] - 1) + 3
    return at < len(head) and head[at] in (84, 85, 86)


def sniff_format(path: str | Path) -> str:
    """The format of a file from its first bytes (the extension only breaks ties)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError as e:
        raise ReadError(path, f"cannot open: {e.strerror or e}") from None
    if not head.strip():
        raise ReadError(path, "the file is empty", 1)
    if _is_c3d(head):
        return "c3d"
    text = head.removeprefix(b"\xef\xbb\xbf").decode("latin-1")
    first = text.lstrip().split(None, 1)[0].upper() if text.strip() else ""
    if first == "HIERARCHY":
        return "bvh"
    if text.startswith("Format Version"):
        return "motive_csv"
    if text.startswith("PathFileType"):
        return "trc"
    lines = [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if lines and lines[0].upper() in (":FULLY-SPECIFIED", ":DEGREES", ":RADIANS"):
        return "amc"
    suffix = path.suffix.lower()
    by_suffix = {".bvh": "bvh", ".amc": "amc", ".csv": "motive_csv", ".trc": "trc", ".c3d": "c3d"}
    if suffix in by_suffix:
        return by_suffix[suffix]
    raise ReadError(path, "not a recognised recording: expected a BVH (HIERARCHY), an AMC (:FULLY-SPECIFIED), a Motive CSV (Format Version,...), a TRC (PathFileType) or a C3D", 1, 1)


def reader_options_for(path: str | Path, given: dict) -> dict:
    """The reader options given (None: not given) that a file's format takes, as its reader
    takes them; one that does not apply is a ReadError naming its command-line flag."""
    options = {k: (str(v) if isinstance(v, Path) else v) for k, v in given.items() if v is not None}
    if str(path).startswith("natnet:"):
        return options
    fmt = sniff_format(path)
    bad = unsupported_options(fmt, options)
    if bad:
        flags = ", ".join(next(flag for table in READER_OPTIONS.values() for key, flag in table.items() if key == b) for b in bad)
        raise ReadError(Path(path), f"{flags} does not apply to {FORMAT_NAMES[fmt]}")
    return options


def read_recording(path: str | Path, *, format: str | None = None, **options: object) -> Recording:
    """Read a recording of the waist and both feet. `format` overrides the content sniffing;
    the other options go to the format's reader (body or joint names, units, ...)."""
    path = Path(path)
    fmt = format or sniff_format(path)
    if fmt == "bvh":
        from .bvh import read_bvh

        return read_bvh(path, **options)  # type: ignore[arg-type]
    if fmt == "amc":
        from .asf_amc import read_amc

        return read_amc(path, **options)  # type: ignore[arg-type]
    if fmt == "motive_csv":
        from .motive_csv import read_motive_csv

        return read_motive_csv(path, **options)  # type: ignore[arg-type]
    if fmt == "trc":
        from .trc import read_trc

        return read_trc(path, **options)  # type: ignore[arg-type]
    if fmt == "c3d":
        from .c3d import read_c3d

        return read_c3d(path, **options)  # type: ignore[arg-type]
    raise ConfigError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
