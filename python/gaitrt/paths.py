"""Where gaitrt keeps what it makes for the user (the demo take, training's clip cache):
$GAITRT_CACHE, else $XDG_CACHE_HOME/gaitrt, else ~/.cache/gaitrt. Never inside the project."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    default = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "gaitrt"
    return Path(os.environ.get("GAITRT_CACHE", default))
