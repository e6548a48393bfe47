"""Shared fixtures. The real recordings live in ../shared/data (never copied into the
project); GAITRT_DATA points elsewhere. Without them the real-data tests skip, unless
GAITRT_REQUIRE_DATA=1 (CI), where their absence is a failure."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("GAITRT_DATA", ROOT.parent / "shared" / "data"))

BANDAI_WALK = "bandai_namco_motiondataset/dataset-1/data/dataset-1_walk_normal_001.bvh"
HDM05_JOG = "hdm05_subset/HDM_bd_jogLeftCircle4StepsRstart_001_120.amc"


def data_path(relative: str) -> Path:
    path = DATA / relative
    if not path.exists():
        if os.environ.get("GAITRT_REQUIRE_DATA") == "1":
            pytest.fail(f"required test data missing: {path}")
        pytest.skip(f"test data not found: {path} (set GAITRT_DATA)")
    return path


@pytest.fixture(scope="session")
def bandai_walk():
    import gaitrt

    return gaitrt.read_recording(data_path(BANDAI_WALK))


@pytest.fixture(scope="session")
def hdm05_jog():
    import gaitrt

    return gaitrt.read_recording(data_path(HDM05_JOG))
