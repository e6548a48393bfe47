"""An archive run on a Ray cluster: one Ray task per file (`run_job`), each writing its
outputs to the output folder, which every node must see (a shared filesystem); rows come
back to the driver as they finish. Ray is the scheduler, retries and placement are its own.

`address`: "local" starts a cluster on this machine bound to 127.0.0.1 (no dashboard, usage
statistics off), for a laptop or a test; anything else is handed to `ray.init(address=...)`:
"auto" for the cluster this machine is a node of (`ray start --head` / `ray start
--address=...`), or "ray://HOST:10001" through Ray Client. Every node needs gaitrt
installed (the same version), and the input paths must be valid on every node.
"""

from __future__ import annotations

import os
from typing import Callable

from ..errors import ConfigError
from .plan import Job
from .pool import Progress
from .task import run_job


def _ray():
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no report leaves the machine unless asked for
    try:
        import ray
    except ImportError:
        raise ConfigError("--ray needs Ray: pip install 'gaitrt[ray]'") from None
    return ray


def start(address: str, workers: int):
    """Connect to (or, for "local", start) a cluster; True when this call started it."""
    ray = _ray()
    if ray.is_initialized():
        return ray, False
    quiet = {"include_dashboard": False, "log_to_driver": False, "configure_logging": True, "logging_level": "warning"}
    if address == "local":
        ray.init(num_cpus=workers, _node_ip_address="127.0.0.1", **quiet)
    else:
        ray.init(address=address, **quiet)
    return ray, True


def run_ray(jobs: list[Job], address: str, *, workers: int = 1, resume: bool = True, progress: bool = True, on_row: Callable[[dict], None] | None = None) -> list[dict]:
    """Every job's row, in the jobs' order."""
    ray, started = start(address, workers)
    bars = Progress(len(jobs), progress)
    try:
        task = ray.remote(num_cpus=1, max_retries=1)(run_job)
        pending = {task.remote(job, None, resume): i for i, job in enumerate(jobs)}
        rows: dict[int, dict] = {}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
            for ref in done:
                row = ray.get(ref)
                rows[pending.pop(ref)] = row
                bars.add_frames(row.get("frames", 0) if row["status"] == "done" else 0)
                bars.done(row)
                if on_row is not None:
                    on_row(row)
        return [rows[i] for i in sorted(rows)]
    finally:
        bars.close()
        if started:
            ray.shutdown()
