"""Where gaitrt finds and keeps things.

- `cache_dir()`: what gaitrt makes for the user (the demo take, training's clip cache):
  $GAITRT_CACHE, else $XDG_CACHE_HOME/gaitrt, else ~/.cache/gaitrt. Never inside the project.
- `data_dir()`: the shared recordings (a folder with MANIFEST.csv) that labelling, training
  and evaluation read: $GAITRT_DATA, else ../shared/data from the current folder."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    default = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "gaitrt"
    return Path(os.environ.get("GAITRT_CACHE", default))


DEFAULT_DATA = Path("../shared/data")


def data_dir() -> Path:
    return Path(os.environ.get("GAITRT_DATA", DEFAULT_DATA))
