"""Whole archives: many recordings classified into a folder, one output per input and a
summary table, resumable, on local processes (`run_local`) or a Ray cluster (`run_ray`).

    plan_jobs(paths, outdir) -> [Job]  ->  run_job(job) per file (in any worker)  ->  rows  ->  summary table
"""

from .plan import Job, JobSettings, expand_inputs, plan_jobs
from .pool import run_local
from .summary import write_summary
from .task import run_job

__all__ = ["Job", "JobSettings", "expand_inputs", "plan_jobs", "run_job", "run_local", "write_summary"]
