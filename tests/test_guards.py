"""The shipping guards (gaitrt_train.guards): each figure read from the benchmark result it
lives in, the bars of export/shipping-guards.toml, and what an unmeasured or wrongly
measured guard does (it is not met)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

from gaitrt.errors import ConfigError  # noqa: E402
from gaitrt_train.guards import FIGURES, JOINED, SIMULATED, judge, load_bars, main  # noqa: E402

GUARDS = Path(__file__).resolve().parents[1] / "export" / "shipping-guards.toml"
STAIRS_GUARDS = GUARDS.with_name("stairs-guards.toml")


def _switches(median_ms, false_per_min, detected=40, read_as=None):
    return {"switches": 40, "detected": detected, "median_ms": median_ms, "p90_ms": 2 * median_ms,
            "false_switches_per_min": false_per_min, "first_1_5_s_read_as": read_as or {}}


def _results(placement_per=6, joined_false=2.0):
    """One draw's results in the layouts bench_people, suite.py and bench_invariance write."""
    sweep = {"stand": {"0.75": 1.0, "1.05": 0.99}, "walk": {"0.75": 0.93, "1.05": 0.95},
             "jog": {"0.75": 0.9, "1.05": 0.97}, "squat": {"0.75": 0.6, "1.05": 0.9}}
    scripts = {"demo walker": {"agreement": 0.84}} | {f"random build, seed {s}": {"agreement": 0.8 + s / 100} for s in range(10)}
    made = {"per_class_f1": {"walk": 0.9, "stairs-up": 0.88, "stairs-down": 0.91, "step-up": 0.66, "step-down": 0.5},
            "against": {"model": "gaitrt-stairs-streaming.onnx", "stairs_mean_f1": 0.7475, "difference_90": [-0.047, 0.033]}}
    missed = lambda n: {"takes": 10, "median": 0.3 if n < 10 else None, "p90": None, "missed": n}  # noqa: E731
    return {
        "people": {"folds": {"recording/Streaming TCN (from-tcn)": {"macro_f1": 0.914, "read_as_stairs": 0.001}, "recording/TCN": {"macro_f1": 0.5}}},
        "delay": {"delay": {
            JOINED: _switches(479, joined_false, read_as={"stand -> walk": {"walk": 0.9, "jog": 0.08}, "jog -> walk": {"jog": 0.76}}),
            SIMULATED: _switches(750, 0.0)}},
        "scripts": {"build_sweep": sweep, "scripts": scripts, "walk_onsets": {"walk_onset_read_as": {"walk": 0.6, "stand": 0.4}}},
        "placement": {"recordings_per_source_and_class": placement_per,
                      "placement_build_rate": {"base +15 cm": {"agreement": 0.99}, "feet at heel": {"agreement": 0.98}}},
        "stairs": {"held_out_walkers": {"recording/Streaming TCN (from-tcn)": made, "recording/TCN": {"per_class_f1": dict.fromkeys(made["per_class_f1"], 0.1)}},
                   "simulated": {"per_class_f1": {"stairs-up": 0.73, "stairs-down": 0.74, "step-up": 0.12, "step-down": 0.0},
                                 "first_step_delay_s": {"stairs-up": missed(0), "stairs-down": missed(0), "step-up": missed(7), "step-down": missed(10)}}},
    }


def _value(verdicts, name):
    return next(v for v in verdicts if v.bar.figure == name)


def test_the_guards_in_force_name_known_figures_and_read_each_from_its_result():
    bars = load_bars(GUARDS)
    assert {b.figure for b in bars} | {b.figure for b in load_bars(STAIRS_GUARDS)} == set(FIGURES)  # every figure barred, none unknown
    verdicts = judge(bars, _results())
    assert all(v.met for v in verdicts), [(v.bar.figure, v.value, v.note) for v in verdicts if not v.met]
    assert _value(verdicts, "random_builds").value == pytest.approx(0.845)  # the mean over the ten builds
    assert _value(verdicts, "sweep_squat").value == 0.6  # the worst height
    assert _value(verdicts, "placement").value == 0.98  # the lowest change
    assert _value(verdicts, "recording_split").value == 0.914  # the streaming file, not the window file
    assert _value(verdicts, "simulated_walk_onset_as_jog").value == 0.0  # no jogging read: none of the onset
    assert _value(verdicts, "joined_stand_walk_as_jog").value == 0.08


def test_the_stairs_guards_read_the_streaming_files_made_stairs_and_the_simulated_staircases_not_the_steps():
    verdicts = judge(load_bars(STAIRS_GUARDS), _results())
    assert _value(verdicts, "made_stairs").value == pytest.approx((0.88 + 0.91 + 0.66 + 0.5) / 4)  # the four classes, not walking; the streaming run
    assert _value(verdicts, "simulated_stairs_up").value == 0.73 and _value(verdicts, "simulated_stairs_missed").value == 0  # the steps' misses not counted
    assert _value(verdicts, "read_as_stairs").value == 0.001
    assert _value(verdicts, "made_stairs_against_shipped").value == 0.033  # the top of the paired interval: not measurably worse
    assert all(v.met for v in verdicts), [(v.bar.figure, v.value) for v in verdicts if not v.met]
    results = _results()
    results["stairs"]["simulated"]["first_step_delay_s"]["stairs-down"] = {"takes": 10, "median": 0.3, "p90": 0.5, "missed": 1}
    results["stairs"]["held_out_walkers"]["recording/Streaming TCN (other)"] = {}
    verdicts = judge(load_bars(STAIRS_GUARDS), results)
    assert not _value(verdicts, "simulated_stairs_missed").met
    plain = _results()
    del plain["stairs"]["held_out_walkers"]["recording/Streaming TCN (from-tcn)"]["against"]  # bench_stairs without --bootstrap --against
    assert _value(judge(load_bars(STAIRS_GUARDS), plain), "made_stairs_against_shipped").value is None
    assert _value(verdicts, "made_stairs").value is None and "2 recording-split streaming runs" in _value(verdicts, "made_stairs").note


def test_a_missed_bar_an_unmeasured_guard_and_a_quick_placement_run_are_not_met():
    bars = load_bars(GUARDS)
    results = _results(placement_per=1, joined_false=2.98)
    del results["people"]
    verdicts = {v.bar.figure: v for v in judge(bars, results)}
    assert not verdicts["joined_false_switches"].met and verdicts["joined_false_switches"].value == 2.98
    assert not verdicts["recording_split"].met and "--people" in verdicts["recording_split"].note
    assert not verdicts["placement"].met and "quick run" in verdicts["placement"].note
    assert verdicts["demo"].met


def test_the_command_exits_1_on_a_missed_guard_0_when_every_one_is_met_and_2_on_a_bad_file(tmp_path, capsys):
    paths = {}
    for name, result in _results().items():
        if name == "stairs":  # not read by the shipping guards; placement stays the last option given
            continue
        paths[name] = tmp_path / f"{name}.json"
        paths[name].write_text(json.dumps(result))
    args = [str(GUARDS)] + [a for name, p in paths.items() for a in (f"--{name}", str(p))]
    assert main(args) == 0
    assert "every guard met" in capsys.readouterr().out
    assert main(args[:-2]) == 1  # no placement result: that guard unmeasured
    assert "MISSED  placement" in capsys.readouterr().out
    paths["delay"].write_text('{"delay": ')
    assert main(args) == 2
    err = capsys.readouterr().err
    assert str(paths["delay"]) in err and "line 1, column" in err


@pytest.mark.parametrize("text, says", [
    ("[guards]\ndemmo = { at_least = 0.7 }\n", "did you mean 'demo'"),
    ("[guards]\ndemo = { above = 0.7 }\n", "at_least = NUMBER"),
    ("[guards]\ndemo = 0.7\n", "at_least = NUMBER"),
    ("[guards]\ndemo = { at_least = true }\n", "at_least = NUMBER"),
    ("[guards]\ndemo = { at_least = 0.7, at_most = 0.9 }\n", "at_least = NUMBER"),
    ("[other]\n", "no [guards] table"),
    ("[guards\n", "guards.toml"),
])
def test_a_bad_guards_file_is_a_config_error_naming_the_file(tmp_path, text, says):
    path = tmp_path / "guards.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="guards.toml") as e:
        load_bars(path)
    assert says in str(e.value)


def test_a_result_of_another_benchmark_is_unmeasured_not_a_traceback():
    verdicts = judge(load_bars(GUARDS), {"scripts": {"placement_build_rate": {}}})
    demo = _value(verdicts, "demo")
    assert not demo.met and "another benchmark" in demo.note
