"""An archive run on this machine: the jobs on `workers` processes (in this process when 1),
with a progress bar over files and one over frames (workers report every few thousand
frames through a queue). Ctrl-C starts no new file and lets the running ones finish; every
output is written whole or not at all, so the next run resumes."""

from __future__ import annotations

import multiprocessing
import queue as queues
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable

from tqdm import tqdm

from .plan import Job
from .task import run_job

_progress_queue = None  # a worker's end of the frames queue


def _start_worker(q) -> None:
    global _progress_queue
    _progress_queue = q
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle: it lets running files finish


def _run_in_worker(job: Job, resume: bool) -> dict:
    q = _progress_queue
    return run_job(job, (lambda n: q.put(n)) if q is not None else None, resume)


class Progress:
    """Two bars on stderr: files done (with the failures counted) and frames classified."""

    def __init__(self, total_files: int, enabled: bool = True):
        self.files = tqdm(total=total_files, unit="file", desc="files", disable=not enabled, position=0)
        self.frames = tqdm(unit="frame", unit_scale=True, desc="frames", disable=not enabled, position=1)
        self.failed = 0

    def add_frames(self, n: int) -> None:
        self.frames.update(n)

    def done(self, row: dict) -> None:
        self.failed += row["status"] == "failed"
        if row["status"] == "skipped":
            self.frames.update(row.get("frames", 0))
        self.files.set_postfix(failed=self.failed, refresh=False)
        self.files.update(1)

    def close(self) -> None:
        self.frames.close()
        self.files.close()


def run_local(jobs: list[Job], workers: int = 1, *, resume: bool = True, progress: bool = True, on_row: Callable[[dict], None] | None = None) -> list[dict]:
    """Every job's row, in the jobs' order."""
    bars = Progress(len(jobs), progress)
    rows: dict[int, dict] = {}

    def finished(i: int, row: dict) -> None:
        rows[i] = row
        bars.done(row)
        if on_row is not None:
            on_row(row)

    try:
        if workers <= 1:
            for i, job in enumerate(jobs):
                finished(i, run_job(job, bars.add_frames, resume))
        else:
            ctx = multiprocessing.get_context("spawn")  # no fork of a process that may hold onnxruntime threads
            q = ctx.Queue()
            with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_start_worker, initargs=(q,)) as pool:
                pending = {}
                try:
                    for i, job in enumerate(jobs):
                        pending[pool.submit(_run_in_worker, job, resume)] = i
                    while pending:
                        done, _ = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                        _drain(q, bars)
                        for future in done:
                            finished(pending.pop(future), future.result())
                except KeyboardInterrupt:  # no new file starts; those running finish (their outputs are whole)
                    pool.shutdown(wait=True, cancel_futures=True)
                    raise
                _drain(q, bars)
    finally:
        bars.close()
    return [rows[i] for i in sorted(rows)]


def _drain(q, bars: Progress) -> None:
    while True:
        try:
            bars.add_frames(q.get_nowait())
        except queues.Empty:
            return
