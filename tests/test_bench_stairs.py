"""The stairs benchmark's own measure (benches/bench_stairs.py): the SIMULATED delay runs
from the first foot landing on a tread, found on the feet, as for the takes made from real
walks; the walker, mid-stride at the script's switch, lands there later than the switch."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from bench_stairs import first_tread_landing  # noqa: E402
from gaitrt.joins import up_vector  # noqa: E402
from gaitrt.simulate import Body, Realism, simulate  # noqa: E402


@pytest.mark.parametrize("script, rise", [("walk 2s, stairs-up 4s", 0.17), ("walk 2s, stairs-down 4s", -0.17), ("walk 2s, step-up 2s, walk 2s", 0.2)])
def test_the_first_tread_landing_is_found_on_the_feet_after_the_switch(script, rise):
    rec, _ = simulate(script, rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=3), heading_deg=None, body=Body.random(3))
    landing = first_tread_landing(rec, 2.0, rise)
    assert landing is not None and 2.0 < landing < 3.5
    up, i = up_vector(rec), int(np.searchsorted(rec.t, landing))
    feet = [f[i] @ up - np.median(f[: int(2.0 * 120)] @ up) for f in (rec.left, rec.right)]
    assert min(abs(h - rise) for h in feet) < 0.05  # one foot stands a riser up (or down) then


def test_a_level_walk_has_no_tread_landing():
    rec, _ = simulate("walk 6s", rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=3), heading_deg=None, body=Body.random(3))
    assert first_tread_landing(rec, 2.0, 0.17) is None
