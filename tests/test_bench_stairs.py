"""The stairs benchmark's own measure (benches/bench_stairs.py): the SIMULATED delay runs
from the first foot landing on a tread, found on the feet, as for the takes made from real
walks; the walker, mid-stride at the script's switch, lands there later than the switch."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))

from bench_stairs import bootstrap_interval, first_tread_landing, made_rule_labels, stairs_mean, step_phases, steps_by_made_rule, take_confusion  # noqa: E402
from gaitrt.joins import up_vector  # noqa: E402
from gaitrt.labels import UNLABELLED  # noqa: E402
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


def test_the_stairs_mean_is_summed_over_takes_and_its_bootstrap_interval_holds_it():
    classes = ["walk", "stairs-up", "stairs-down", "step-up", "step-down"]
    labels = np.array(["walk", "stairs-up", "stairs-up", "step-up", UNLABELLED, "walk"], dtype=object)
    right = take_confusion(labels, labels, classes)  # every labelled frame read right
    np.testing.assert_array_equal(np.diag(right)[1:], [2, 0, 1, 0])
    assert stairs_mean(right, classes) == 1.0  # over the classes the take holds, as the benchmark's F1 table
    assert np.isnan(stairs_mean(take_confusion(np.array(["walk"], dtype=object), np.array(["walk"], dtype=object), classes), classes))
    wrong = take_confusion(labels, np.array(["walk", "stairs-up", "walk", "stairs-up", "stairs-down", "walk"], dtype=object), classes)
    assert (wrong[1, 1], wrong[:, 1].sum() - wrong[1, 1], wrong[1].sum() - wrong[1, 1]) == (1, 1, 1)  # stairs-up: one right, one step read as stairs, one missed; the unlabelled frame not counted
    cms = np.array([right, wrong] * 10)
    low, high = bootstrap_interval(cms, classes, n=200)
    assert low <= stairs_mean(cms.sum(axis=0), classes) <= high and low < high
    assert bootstrap_interval(cms, classes, cms, n=50) == (0.0, 0.0)  # a model against itself: no difference on any resample


@pytest.mark.parametrize("cls, rise", [("step-up", 0.2), ("step-down", -0.2)])
def test_a_simulated_single_steps_phases_are_found_on_the_feet_and_relabelled_by_the_made_takes_rule(cls, rise):
    rec, labels = simulate(f"walk 2s, {cls} 2s, walk 2s", rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=3), heading_deg=None, body=Body.random(3))
    labels = np.asarray(labels, dtype=object)
    lift, lead, both = step_phases(rec, 2.0, rise)
    assert 2.0 < lift < lead < both < 4.0  # the lead foot lifts after the switch, lands, then the trailing foot joins it
    up, i = up_vector(rec), int(np.searchsorted(rec.t, both))
    floor = [np.median(f[:240] @ up) for f in (rec.left, rec.right)]
    assert all(abs((f[i] @ up - h) - rise) < 0.05 for f, h in zip((rec.left, rec.right), floor))  # both feet a riser up (down) then
    relabelled = made_rule_labels(labels, rec.t, cls, (lift, lead, both))
    t = rec.t
    assert set(relabelled[(t > lift + 0.2) & (t < both - 0.2)]) == {cls}
    assert set(relabelled[(labels == cls) & (t < lift - 0.2)]) <= {"walk"} and set(relabelled[(labels == cls) & (t > both + 0.2)]) == {"stand"}
    assert set(relabelled[np.abs(t - lift) < 0.19]) == {UNLABELLED} and set(relabelled[labels != cls]) <= {"walk", UNLABELLED}
    # a reader that says the step between the lift and both feet landing, and walks otherwise, is right by that rule
    modes = np.where((t >= lift) & (t < both), cls, "walk").astype(object)
    r = steps_by_made_rule([(rec, labels, cls, lead, 2.0)], [modes], ["walk", "stand", cls])
    assert r[cls]["f1"] == 1.0 and r[cls]["script_frames_by_phase"]["lift to both feet landed"]["read_as"] == {cls: 1.0}
    assert r[cls]["script_frames_by_phase"]["standing after"]["read_as"] == {"walk": 1.0}


def test_a_level_walk_has_no_step_phases():
    rec, _ = simulate("walk 6s", rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=3), heading_deg=None, body=Body.random(3))
    assert step_phases(rec, 2.0, 0.2) is None
