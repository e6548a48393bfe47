"""The extension's type stubs (python/gaitrt/_features.pyi) match the built module."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_the_stubs_match_the_extension():
    pytest.importorskip("mypy")
    result = subprocess.run([sys.executable, "-m", "mypy.stubtest", "gaitrt._features"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
