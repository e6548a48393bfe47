"""The shipping guards: a draw's benchmark figures against the bars a shipping rule sets.

    python -m gaitrt_train.guards export/shipping-guards.toml --people P.json --delay D.json --scripts S.json --placement PL.json
    python -m gaitrt_train.guards export/stairs-guards.toml --people P.json --stairs ST.json

A shipping rule names its guards before the draw trains (docs/shipping.md); this reads each
guard's figure from the benchmark result it lives in and says met or missed, so that no
figure is read from the wrong run by hand (SHIP-18 and -19 read placement on the quick
run, which moves by two points between files that the full run puts level). Exit status 0
when every guard is met, 1 when any is missed or its result was not given: an unmeasured
guard is not met.

The results: `--people` bench_people.py on the draw's training folder (the recording split),
`--delay` suite.py --delay-only --delay-model (the draw's streaming file), `--scripts`
bench_invariance.py --only scripts --only sweep, `--placement` bench_invariance.py --only
placement without --quick, `--stairs` bench_stairs.py on the draw's folder with `--model` its
streaming file (a model of the stairs label set: export/stairs-guards.toml).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from statistics import mean
from typing import Callable

from gaitrt.errors import ConfigError
from gaitrt.labels import STAIRS_CLASSES

from .config import check_keys, read_text, read_toml

FULL_PLACEMENT = 6  # recordings per source and class of bench_invariance's full placement run

JOINED, SIMULATED = "streaming, joined real clips", "streaming, SIMULATED switches"


def _read_as(result: dict, kind: str, mode: str) -> float:
    """The share of the first 1.5 s after a `kind` switch read as `mode` (suite.py)."""
    return result["first_1_5_s_read_as"][kind].get(mode, 0.0)


def _sweep_low(scripts: dict, cls: str) -> float:
    return min(scripts["build_sweep"][cls].values())


def _placement_low(placement: dict) -> float:
    per = placement.get("recordings_per_source_and_class", 0)
    if per < FULL_PLACEMENT:
        raise ConfigError(f"the placement result is a quick run ({per} recording(s) per source and class): the guard reads the full run "
                          "(bench_invariance.py --only placement, no --quick)")
    return min(v["agreement"] for v in placement["placement_build_rate"].values())


def _recording_streaming(runs: dict, what: str) -> dict:
    """The one recording-split streaming run of a result's runs (bench_people's folds, bench_stairs's held-out walkers)."""
    streaming = [v for k, v in runs.items() if k.startswith("recording/Streaming")]
    if len(streaming) != 1:
        raise ConfigError(f"the {what} result holds {len(streaming)} recording-split streaming runs, not one")
    return streaming[0]


def _recording_split(people: dict) -> float:
    return _recording_streaming(people["folds"], "people")["macro_f1"]


def _made_stairs(stairs: dict) -> float:
    """Mean F1 of the four stairs classes on the stairs made from the held-out recordings' walks."""
    f1 = _recording_streaming(stairs["held_out_walkers"], "stairs")["per_class_f1"]
    return mean(f1[c] for c in STAIRS_CLASSES)


@dataclass(frozen=True)
class Figure:
    result: str  # which benchmark result it is read from (the option's name)
    read: Callable[[dict], float]
    what: str


# Every figure a guard can bar, by name (the guards file's keys).
FIGURES: dict[str, Figure] = {
    "demo": Figure("scripts", lambda r: r["scripts"]["demo walker"]["agreement"], "demo script, answered frames that agree"),
    "random_builds": Figure("scripts", lambda r: mean(v["agreement"] for k, v in r["scripts"].items() if k.startswith("random build")),
                            "random builds (seeds 0 to 9), mean agreement"),
    "sweep_stand": Figure("scripts", lambda r: _sweep_low(r, "stand"), "build sweep, standing right at the worst height"),
    "sweep_walk": Figure("scripts", lambda r: _sweep_low(r, "walk"), "build sweep, walking right at the worst height"),
    "sweep_jog": Figure("scripts", lambda r: _sweep_low(r, "jog"), "build sweep, jogging right at the worst height"),
    "sweep_squat": Figure("scripts", lambda r: _sweep_low(r, "squat"), "build sweep, squatting right at the worst height"),
    "simulated_walk_onset_as_jog": Figure("scripts", lambda r: r["walk_onsets"]["walk_onset_read_as"].get("jog", 0.0),
                                          "SIMULATED walk from standing, first 1.5 s read as jogging"),
    "placement": Figure("placement", _placement_low, "placement, build and rate agreement at the lowest (full run)"),
    "recording_split": Figure("people", _recording_split, "recording split, streaming file's frame macro-F1 (people trained on)"),
    "simulated_median_ms": Figure("delay", lambda r: r["delay"][SIMULATED]["median_ms"], "SIMULATED switches, median delay (ms)"),
    "simulated_false_switches": Figure("delay", lambda r: r["delay"][SIMULATED]["false_switches_per_min"], "SIMULATED switches, false switches a minute"),
    "simulated_detected": Figure("delay", lambda r: r["delay"][SIMULATED]["detected"] / r["delay"][SIMULATED]["switches"],
                                 "SIMULATED switches, share detected"),
    "joined_median_ms": Figure("delay", lambda r: r["delay"][JOINED]["median_ms"], "joined real clips, median delay (ms)"),
    "joined_false_switches": Figure("delay", lambda r: r["delay"][JOINED]["false_switches_per_min"], "joined real clips, false switches a minute"),
    "joined_stand_walk_as_jog": Figure("delay", lambda r: _read_as(r["delay"][JOINED], "stand -> walk", "jog"),
                                       "joined real stand -> walk, first 1.5 s read as jogging"),
    "joined_jog_walk_as_jog": Figure("delay", lambda r: _read_as(r["delay"][JOINED], "jog -> walk", "jog"),
                                     "joined real jog -> walk, first 1.5 s read as jogging"),
    # The stairs label set's (export/stairs-guards.toml)
    "made_stairs": Figure("stairs", _made_stairs, "made stairs of the held-out recordings, streaming file, mean F1 of the four classes"),
    "made_stairs_against_shipped": Figure("stairs", lambda r: _recording_streaming(r["held_out_walkers"], "stairs")["against"]["difference_90"][1],
                                          "made stairs minus the shipped stairs file's on the same takes, top of the paired 90% interval (--bootstrap --against)"),
    "simulated_stairs_up": Figure("stairs", lambda r: r["simulated"]["per_class_f1"]["stairs-up"], "SIMULATED stairs-up, F1"),
    "simulated_stairs_down": Figure("stairs", lambda r: r["simulated"]["per_class_f1"]["stairs-down"], "SIMULATED stairs-down, F1"),
    "simulated_stairs_missed": Figure("stairs", lambda r: sum(r["simulated"]["first_step_delay_s"][c]["missed"] for c in ("stairs-up", "stairs-down")),
                                      "SIMULATED staircases never read as stairs (takes)"),
    "read_as_stairs": Figure("people", lambda r: _recording_streaming(r["folds"], "people")["read_as_stairs"],
                             "recording split, real level frames read as stairs (share)"),
}
RESULTS = ("people", "delay", "scripts", "placement", "stairs")


@dataclass(frozen=True)
class Bar:
    figure: str
    at_least: float | None = None
    at_most: float | None = None

    def met(self, value: float) -> bool:
        return (self.at_least is None or value >= self.at_least) and (self.at_most is None or value <= self.at_most)

    def text(self) -> str:
        return f">= {self.at_least:g}" if self.at_least is not None else f"<= {self.at_most:g}"


@dataclass(frozen=True)
class Verdict:
    bar: Bar
    value: float | None  # None: its result was not given
    note: str = ""

    @property
    def met(self) -> bool:
        return self.value is not None and self.bar.met(self.value)


def load_bars(path: Path) -> list[Bar]:
    """The guards file: `[guards]` with one inline table per figure, `{ at_least = x }` or `{ at_most = x }`."""
    guards = read_toml(path).get("guards")
    if not isinstance(guards, dict) or not guards:
        raise ConfigError(f"{path}: no [guards] table")
    check_keys(path, "[guards]", guards, FIGURES, noun="figure")
    bars = []
    for name, limit in guards.items():
        ((kind, bound),) = limit.items() if isinstance(limit, dict) and len(limit) == 1 else ((None, None),)
        if kind not in ("at_least", "at_most") or isinstance(bound, bool) or not isinstance(bound, (int, float)):
            raise ConfigError(f"{path}: [guards] {name} must be {{ at_least = NUMBER }} or {{ at_most = NUMBER }}, got {limit!r}")
        bars.append(Bar(name, **{kind: float(bound)}))
    return bars


def judge(bars: list[Bar], results: dict[str, dict]) -> list[Verdict]:
    """Each bar against its figure read from `results` (by result name; a missing one leaves its bars unmeasured)."""
    verdicts = []
    for bar in bars:
        figure = FIGURES[bar.figure]
        if figure.result not in results:
            verdicts.append(Verdict(bar, None, f"no --{figure.result} result given"))
            continue
        try:
            verdicts.append(Verdict(bar, float(figure.read(results[figure.result]))))
        except ConfigError as e:
            verdicts.append(Verdict(bar, None, str(e)))
        except (KeyError, TypeError, ZeroDivisionError) as e:
            verdicts.append(Verdict(bar, None, f"the --{figure.result} result has no such figure ({e!r} missing): another benchmark's output?"))
    return verdicts


def table(verdicts: list[Verdict]) -> str:
    lines = []
    for v in verdicts:
        value = "not measured" if v.value is None else f"{v.value:.4g}"
        lines.append(f"{'met   ' if v.met else 'MISSED'}  {v.bar.figure:28s} {value:>12s}  {v.bar.text():10s}  {FIGURES[v.bar.figure].what}"
                     + (f"  ({v.note})" if v.note else ""))
    missed = sum(not v.met for v in verdicts)
    lines.append(f"{len(verdicts) - missed} of {len(verdicts)} guards met" + (f", {missed} missed" if missed else ": every guard met"))
    return "\n".join(lines)


def _result(path: Path) -> dict:
    try:
        return json.loads(read_text(path))
    except json.JSONDecodeError as e:
        raise ConfigError(f"{path}: line {e.lineno}, column {e.colno}: not JSON ({e.msg})") from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("guards", type=Path, help="the guards file (export/shipping-guards.toml)")
    for name in RESULTS:
        ap.add_argument(f"--{name}", type=Path, help=f"the draw's {name} result (JSON)")
    args = ap.parse_args(argv)
    try:
        bars = load_bars(args.guards)
        results = {name: _result(getattr(args, name)) for name in RESULTS if getattr(args, name)}
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    verdicts = judge(bars, results)
    print(table(verdicts))
    return 0 if all(v.met for v in verdicts) else 1


if __name__ == "__main__":
    sys.exit(main())
