"""The runtime's footprint: wheel size, installed size with its dependencies, import time,
start-up to the first answer, and peak RSS while streaming; and what onnxruntime itself
costs. Each timing is a fresh interpreter (best of `--runs`). Prints a table and writes
results/footprint.json (results/footprint-quick.json with --quick).

    python benches/bench_footprint.py [--quick] [--dist dist]

Goals (issue 18): import + first answer under 0.5 s, peak RSS under 80 MB. The first answer
comes after the model's minimum context of valid frames (0.25 s of stream plus the filters'
0.25 s settling), pushed as fast as possible here, so it is the start-up cost alone.
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import json
import subprocess
import sys
import time
from pathlib import Path

from _common import ROOT, write

FIRST_ANSWER = """
import time, resource
t0 = time.perf_counter()
import gaitrt
from gaitrt.runtime import Classifier
t_import = time.perf_counter() - t0
import numpy as np
c = Classifier()
k = 0
while c.push(k / 120.0, (0.0, 1.0, 0.0), (0.1, 0.05, 0.0), (-0.1, 0.05, 0.0), (0.0, 0.0, 0.0, 1.0)).probabilities is None:
    k += 1
print(t_import, time.perf_counter() - t0, k)
"""

STREAM = """
import resource
from gaitrt.sources.source import open_source
from gaitrt.runtime import Classifier
from gaitrt.runtime.replay import replay
from gaitrt.simulate import demo_path
source = open_source(demo_path())
c = Classifier.for_recording(source.head)
c.warmup()
summary = replay(source.frames(), c, realtime=False, sinks=[])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, summary["frames"])
"""

ORT = """
import time, resource
t0 = time.perf_counter()
import onnxruntime
t_import = time.perf_counter() - t0
from gaitrt.model import load_model
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
load_model()
print(t_import, rss0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
"""

BASELINE = "import resource; print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)"


def run(code: str) -> tuple[float, list[float]]:
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    return time.perf_counter() - start, [float(x) for x in out]


def installed_mb(names: list[str]) -> dict[str, float]:
    sizes = {}
    for name in names:
        try:
            dist = md.distribution(name)
        except md.PackageNotFoundError:
            continue
        total = 0
        for f in dist.files or []:
            p = Path(dist.locate_file(f))
            if p.is_file():
                total += p.stat().st_size
        sizes[name] = total / 1e6
    return sizes


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--dist", type=Path, default=ROOT / "dist", help="where tools/build-wheels put the wheel")
    args = ap.parse_args()
    runs = 1 if args.quick else args.runs
    wheels = sorted(args.dist.glob("gaitrt-*.whl")) if args.dist.is_dir() else []
    deps = ["gaitrt", "numpy", "onnxruntime", "click", "coloredlogs", "flatbuffers", "packaging", "protobuf", "sympy", "mpmath", "humanfriendly"]
    sizes = installed_mb(deps)
    firsts = [run(FIRST_ANSWER) for _ in range(runs)]
    wall, (t_import, t_first, frames) = min(firsts, key=lambda r: r[0])
    rss_stream, streamed = run(STREAM)[1]
    ort = [run(ORT)[1] for _ in range(runs)]
    ort_import, rss_before, rss_after = min(ort)
    baseline = run(BASELINE)[1][0]
    result = {
        "wheel": {"file": wheels[-1].name, "mb": wheels[-1].stat().st_size / 1e6} if wheels else None,
        "installed_mb": sizes, "installed_total_mb": sum(sizes.values()),
        "import_s": t_import, "import_and_first_answer_s": t_first, "process_to_first_answer_s": wall, "frames_to_first_answer": int(frames),
        "peak_rss_streaming_mb": rss_stream, "frames_streamed": int(streamed), "python_alone_rss_mb": baseline,
        "onnxruntime": {"import_s": ort_import, "rss_after_imports_mb": rss_before, "rss_with_session_mb": rss_after},
    }
    print(f"wheel: {result['wheel']['file']} {result['wheel']['mb']:.1f} MB" if wheels else "wheel: not built (tools/build-wheels)")
    print("installed: " + ", ".join(f"{k} {v:.1f}" for k, v in sizes.items()) + f" MB; total {result['installed_total_mb']:.0f} MB")
    print(f"import gaitrt.runtime {t_import:.3f} s; import + first answer {t_first:.3f} s ({frames:.0f} frames); whole process {wall:.3f} s")
    print(f"peak RSS streaming the demo ({streamed:.0f} frames): {rss_stream:.1f} MB (python alone {baseline:.1f} MB)")
    print(f"onnxruntime: import {ort_import:.3f} s; RSS {rss_before:.1f} MB after the imports, {rss_after:.1f} MB with the model's session")
    print(f"wrote {write('footprint-quick' if args.quick else 'footprint', result)}")


if __name__ == "__main__":
    main()
