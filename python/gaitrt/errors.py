"""The errors gaitrt raises on bad input. The CLI turns them into one-line messages."""

from __future__ import annotations

from ._features import FeatureError

__all__ = ["GaitrtError", "ReadError", "FeatureError"]


class GaitrtError(Exception):
    """Base of gaitrt's own errors (bad files, bad labels, bad models)."""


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
