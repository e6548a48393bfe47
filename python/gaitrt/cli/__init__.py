"""The `gaitrt` command line: the command group and its error handling (`group.py`), the
options the commands share (`options.py`), the commands on recordings (`recordings.py`:
features, label, simulate) and those that run the runtime (`run.py`: stream, classify,
serve). `train` and `evaluate` come from gaitrt-train, as entry points."""

from . import recordings, run  # noqa: F401  (registers the commands)
from .group import main

__all__ = ["main"]
