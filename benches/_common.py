"""Shared by the benchmarks: where the data is, describing the machine, writing results."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("GAITRT_DATA", ROOT.parent / "shared" / "data"))
RESULTS = ROOT / "benches" / "results"


def machine() -> dict:
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def model_file(value: str) -> Path:
    """An argparse type: an exported model that loads, else a usage error naming the file (not a traceback)."""
    import argparse

    from gaitrt.errors import GaitrtError
    from gaitrt.model import load_model

    try:
        load_model(value)
    except GaitrtError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return Path(value)


def result_name(base: str, quick: bool, runs_matching: str = "*/*") -> str:
    """A results name for a benchmark over a runs folder: `base`, `-quick`, and the runs
    pattern when it is not every run (one pattern's results never overwrite another's)."""
    pattern = "" if runs_matching == "*/*" else "-" + "".join(c if c.isalnum() else "_" for c in runs_matching)
    return base + ("-quick" if quick else "") + pattern


def held_out_takes(metrics: dict) -> list:
    """The shared takes of the people a run's split held out (its test recordings), over the
    clips the run's split was made over. Needs the training extra (./export)."""
    from gaitrt_train.data import shared_clips, shared_takes
    from gaitrt_train.experiment import real_split, trained_with_mixed_trials

    mixed = trained_with_mixed_trials(metrics)
    clips, takes = shared_clips(DATA, 120.0, mixed_trials=mixed), {t.name: t for t in shared_takes(DATA, 120.0, mixed_trials=mixed)}
    return [takes[clips[k].name] for k in real_split(metrics["split"], clips, 0)[2]]


def write(name: str, result: dict) -> Path:
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps({"machine": machine(), **result}, indent=2))
    return path


def best_time(fn, runs: int) -> float:
    """The shortest of `runs` timed calls of `fn`, in seconds."""
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def rss_mb() -> float:
    """This process's resident memory now, in MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0
