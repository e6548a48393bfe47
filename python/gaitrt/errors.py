"""The errors gaitrt raises on bad input. The CLI turns them into one-line messages."""

from __future__ import annotations

from ._features import FeatureError

__all__ = ["GaitrtError", "ReadError", "FeatureError"]


class GaitrtError(Exception):
    """Base of gaitrt's own errors (bad files, bad labels, bad models)."""


class ReadError(GaitrtError, ValueError):
    """A recording or label file that cannot be read, with where and what was expected."""

    def __init__(self, path: object, message: str, line: int | None = None, column: int | None = None):
        self.path = str(path)
        self.line = line
        self.column = column
        self.message = message
        where = self.path
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}")
