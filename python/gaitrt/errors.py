"""The errors gaitrt raises on bad input, in one tree. The CLI turns every one of them into a
one-line message (exit 2); anything else that escapes is a bug and keeps its traceback.

    GaitrtError
    +-- ReadError        a recording or label file that cannot be read (file, line, column)
    +-- FeatureError     bad input to the feature extractor (raised by the Rust core)
    +-- ModelError       a model file gaitrt cannot use
    +-- ConfigError      an argument or option value gaitrt cannot use
    +-- NetworkError     a live source that cannot be reached or gives nothing usable
        +-- NatNetError  a NatNet packet that does not decode as its version says
        +-- MessageError a frame message to `gaitrt serve` that does not decode

All but `GaitrtError` and `NetworkError` are also `ValueError`s. A wrong type (a string
where an array belongs) is Python's `TypeError`.
"""

from __future__ import annotations

__all__ = ["GaitrtError", "ReadError", "FeatureError", "ModelError", "ConfigError", "NetworkError", "NatNetError", "MessageError"]


class GaitrtError(Exception):
    """Base of gaitrt's own errors (bad files, bad labels, bad models, bad options)."""


class FeatureError(GaitrtError, ValueError):
    """Bad input to the feature extractor: wrong shapes, bad configuration, or time not increasing."""


class ModelError(GaitrtError, ValueError):
    """A model file gaitrt cannot use (unreadable, missing metadata, other features)."""


class ConfigError(GaitrtError, ValueError):
    """An argument or option value gaitrt cannot use (a rate, a hold, a foot joint, a script, an address)."""


class NetworkError(GaitrtError):
    """A live source that cannot be reached or gives nothing usable (no answer, no such body)."""


class NatNetError(NetworkError, ValueError):
    """A NatNet packet that does not parse as the version says."""


class MessageError(NetworkError, ValueError):
    """A frame message sent to `gaitrt serve` that does not decode."""


# The reader options an error can point to, in each interface's syntax: (command line, Python).
OPTION_SYNTAX = {
    "base": ("--base NAME", "base=..."),
    "left": ("--left NAME", "left=..."),
    "right": ("--right NAME", "right=..."),
    "asf": ("--asf FILE", "asf=..."),
    "rate_hz": ("--rate-hz HZ", "rate_hz=..."),
    "scale": ("--scale METRES_PER_UNIT", "scale=..."),
    "foot": ("--foot ankle|toe", "foot=..."),
    "markers": ('--markers "base=A,B,... left=C,... right=E,..."', 'markers="base=A,B,... left=C,... right=E,..."'),
}


class ReadError(GaitrtError, ValueError):
    """A recording or label file that cannot be read, with where and what was expected.

    `options` names the reader options that would fix it (keys of `OPTION_SYNTAX`, "|"
    between alternatives); the message then ends with how to give them, in Python syntax by default (`str(e)`) and in
    the command line's with `e.render("cli")`."""

    def __init__(self, path: object, message: str, line: int | None = None, column: int | None = None, options: tuple[str, ...] = ()):
        self.path = str(path)
        self.line = line
        self.column = column
        self.message = message
        self.options = tuple(options)
        super().__init__(self.render("python"))

    @property
    def where(self) -> str:
        where = self.path
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return where

    def render(self, interface: str = "python") -> str:
        """The one-line message, its hint in the syntax of `interface` ("python" or "cli")."""
        text = f"{self.where}: {self.message}"
        if not self.options:
            return text
        groups: list[list[str]] = []  # "|" separates alternatives
        current: list[str] = []
        for o in self.options:
            if o == "|":
                groups.append(current)
                current = []
            else:
                current.append(o)
        groups.append(current)
        if interface == "cli":
            ways = [" ".join(OPTION_SYNTAX[o][0] for o in g) for g in groups if g]
        else:
            ways = ["read_recording(path, " + ", ".join(OPTION_SYNTAX[o][1] for o in g) + ")" for g in groups if g]
        return text + " (give " + ", or ".join(ways) + ")"
