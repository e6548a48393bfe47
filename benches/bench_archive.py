"""Whole archives: `gaitrt classify FOLDER -o OUT` over the real CMU subset (every BVH file)
with 1 and 2 local worker processes and as Ray tasks on a local cluster (loopback) with 1 and
2 workers: files/s, frames/s, the cluster's start-up, and Ray's overhead per file measured on
40 one-second SIMULATED takes. Then DDP training steps (benches/ddp_steps.py under torchrun):
one process with 1 and 2 threads, two processes with 1 thread each. Prints a table and
writes results/archive.json.

    python benches/bench_archive.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import DATA, ROOT, write
from gaitrt.archive import JobSettings, expand_inputs, plan_jobs, run_local


def _local(inputs: list[Path], workers: int, out: Path) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    jobs = plan_jobs(inputs, out, JobSettings())
    t0 = time.perf_counter()
    rows = run_local(jobs, workers, resume=False, progress=False)
    return _figures(f"local, {workers} process{'es' if workers > 1 else ''}", rows, time.perf_counter() - t0)


def _ray(inputs: list[Path], workers: int, out: Path) -> dict:
    from gaitrt.archive.ray_tasks import run_ray, start

    shutil.rmtree(out, ignore_errors=True)
    jobs = plan_jobs(inputs, out, JobSettings())
    t0 = time.perf_counter()
    ray, _ = start("local", workers)
    started = time.perf_counter() - t0
    try:
        t1 = time.perf_counter()
        rows = run_ray(jobs, "local", workers=workers, resume=False, progress=False)
        result = _figures(f"Ray local cluster, {workers} worker{'s' if workers > 1 else ''}", rows, time.perf_counter() - t1)
    finally:
        ray.shutdown()
    return {**result, "cluster_start_s": started}


def _figures(what: str, rows: list[dict], seconds: float) -> dict:
    frames = sum(r.get("frames", 0) for r in rows)
    failed = sum(r["status"] == "failed" for r in rows)
    row = {"what": what, "files": len(rows), "failed": failed, "frames": frames, "seconds": seconds, "files_per_s": len(rows) / seconds, "frames_per_s": frames / seconds}
    print(f"{what:34s} {len(rows):4d} files {frames:8,d} frames  {seconds:7.2f} s  {row['files_per_s']:6.2f} files/s  {row['frames_per_s']:8,.0f} frames/s")
    return row


def _tiny_takes(folder: Path, n: int) -> list[Path]:
    from gaitrt.simulate import simulate, write_simulated

    folder.mkdir(parents=True, exist_ok=True)
    rec, labels = simulate("walk 1s")
    for i in range(n):
        write_simulated(rec, labels, folder / f"tiny{i:03d}.csv")
    return expand_inputs([folder])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ddp(processes: int, threads: int, steps: int) -> dict:
    env = {**os.environ, "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": str(threads)}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc-per-node", str(processes), "--master-addr", "127.0.0.1", "--master-port", str(_free_port()), str(ROOT / "benches" / "ddp_steps.py"), str(steps), str(threads)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900, check=True)
    row = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"DDP: {processes} process(es) x {threads} thread(s), batch {row['batch']}: {row['ms_per_step']:.0f} ms per step")
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    inputs = expand_inputs([DATA / "cmu_subsets"])
    if args.quick:
        inputs = inputs[:4]
    scratch = Path(tempfile.mkdtemp(prefix="gaitrt-archive-"))
    result: dict = {"inputs": f"{len(inputs)} CMU BVH files", "local": [], "ray": []}
    try:
        for workers in (1, 2):
            result["local"].append(_local(inputs, workers, scratch / f"local{workers}"))
        try:
            import ray  # noqa: F401

            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            for workers in (1,) if args.quick else (1, 2):
                result["ray"].append(_ray(inputs, workers, scratch / f"ray{workers}"))
            tiny = _tiny_takes(scratch / "tiny", 8 if args.quick else 40)
            local_tiny = _local(tiny, 1, scratch / "tiny-local")
            ray_tiny = _ray(tiny, 1, scratch / "tiny-ray")
            result["ray_overhead_per_file_s"] = (ray_tiny["seconds"] - local_tiny["seconds"]) / len(tiny)
            result["tiny"] = {"local": local_tiny, "ray": ray_tiny}
            print(f"Ray overhead per file (one worker, {len(tiny)} one-second takes): {result['ray_overhead_per_file_s'] * 1e3:.1f} ms")
        except ImportError:
            print("Ray not installed (pip install 'gaitrt[ray]'): skipped")
        try:
            import torch  # noqa: F401

            steps = 3 if args.quick else 20
            result["ddp"] = [_ddp(1, 1, steps), _ddp(1, 2, steps), _ddp(2, 1, steps)]
        except ImportError:
            print("PyTorch not installed (gaitrt-train): DDP skipped")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"wrote {write('archive-quick' if args.quick else 'archive', result)}")


if __name__ == "__main__":
    main()
