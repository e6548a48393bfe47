"""One file of an archive run, in whichever process or machine runs it: read, classify
(`Classifier.classify`: the offline graph where the model has one), write the per-frame CSV
and then the file's summary row, each atomically (a temporary name, then a rename), so an
interrupted run leaves either a finished output or none.

A file that cannot be read or classified gives a row with its error, never an exception:
one bad take does not end an archive run. A finished job is skipped when its row says it
was made from the same input (size and modification time) with the same settings.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict
from pathlib import Path
from typing import Callable

from ..errors import GaitrtError
from ..model import Model, select_model
from .plan import Job, JobSettings

ROW_VERSION = 1
PROGRESS_EVERY = 8192  # frames between progress reports


def _identity(job: Job) -> dict:
    stat = job.input.stat()
    return {"input_size": stat.st_size, "input_mtime_ns": stat.st_mtime_ns, "settings": asdict(job.settings)}


def finished_row(job: Job) -> dict | None:
    """The row of a finished job that needs no rerun, or None."""
    try:
        row = json.loads(job.row_path.read_text())
        same = row.get("v") == ROW_VERSION and row.get("status") == "done" and row.get("identity") == _identity(job) and job.output.is_file()
    except (OSError, ValueError):
        return None
    return {**row, "status": "skipped"} if same else None


def _write_atomically(path: Path, write: Callable[[Path], object]) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


_models: dict[tuple[str | None, str | None, int], Model] = {}  # loaded once per worker process, not once per file


def _model(settings: JobSettings) -> Model:
    key = (settings.model, settings.engine, settings.threads)
    if key not in _models:
        _models[key] = select_model(settings.model, settings.engine, threads=settings.threads)
    return _models[key]


def _classify(job: Job, tmp: Path, progress: Callable[[int], None] | None) -> dict:
    from ..runtime import Classifier
    from ..runtime.replay import replay
    from ..sinks import CsvSink
    from ..sources import open_file
    from ..sources.read import reader_options_for

    s = job.settings
    source = open_file(job.input, **reader_options_for(job.input, s.read))
    options = {k: v for k, v in (("hold", s.hold), ("hop", s.hop)) if v is not None}
    classifier = Classifier.for_source(source, _model(s), **options)
    counted = [0]

    def count(_p) -> None:
        counted[0] += 1
        if progress is not None and counted[0] % PROGRESS_EVERY == 0:
            progress(PROGRESS_EVERY)

    with open(tmp, "w", newline="") as out:
        summary = replay(source.frames(), classifier, realtime=False, sinks=[CsvSink(out, classifier.classes), count], batched=True)
    if progress is not None:
        progress(counted[0] % PROGRESS_EVERY)
    return summary


def run_job(job: Job, progress: Callable[[int], None] | None = None, resume: bool = True) -> dict:
    """Classify one file; its summary row (status done, skipped or failed)."""
    if resume and (finished := finished_row(job)) is not None:
        return finished
    t0 = time.perf_counter()
    row: dict = {"v": ROW_VERSION, "input": str(job.input), "output": str(job.output)}
    try:
        job.output.parent.mkdir(parents=True, exist_ok=True)
        identity = _identity(job)
        result: dict = {}
        _write_atomically(job.output, lambda tmp: result.update(_classify(job, tmp, progress)))
        row.update(
            status="done", frames=result["frames"], duration_s=round(result["duration_s"], 4),
            time_per_mode_s={k: round(v, 4) for k, v in sorted(result["time_per_mode_s"].items())},
            engine=result["engine"], offline_graph=result["offline_graph"], input_counts=result["input"], identity=identity,
        )
    except GaitrtError as e:
        row.update(status="failed", error=str(e))
    except OSError as e:
        row.update(status="failed", error=f"{job.input}: {e.strerror or e}")
    except Exception as e:  # a bug on one file must not end the run; the row names it
        row.update(status="failed", error=f"{job.input}: {type(e).__name__}: {e}")
    row["seconds"] = round(time.perf_counter() - t0, 3)
    if row["status"] == "done":
        _write_atomically(job.row_path, lambda tmp: tmp.write_text(json.dumps(row)))
    else:
        job.row_path.unlink(missing_ok=True)
    return row
