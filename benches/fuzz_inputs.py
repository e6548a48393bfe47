"""Coverage-guided fuzzing (atheris, libFuzzer) of everything that reads outside input: the
recording readers (Motive CSV, BVH, AMC for a fixed skeleton, TRC, C3D) followed by the
features; ASF skeletons (`asf`: each input a skeleton, a fixed motion read with it); the
C3D layout checks alone (`c3d-layout`: the project's own part of reading a C3D, which decides
what reaches ezc3d; ezc3d itself runs in a child process, a few inputs a second); the label
files, `gaitrt serve`'s messages and NatNet frame and model packets. A reader may only fail
with its own error (ReadError, FeatureError, MessageError, NatNetError); anything else is a
crash, and the run says so and fails. Prints a table and writes results/fuzz.json
(results/fuzz-quick.json with --quick).

    python benches/fuzz_inputs.py [--quick] [--runs N] [--max-seconds S] [TARGET ...]

Seeds: the first lines of one real file per format from ../shared/data, written to a
corpus folder under /tmp (never into the project); TRC and C3D files of a SIMULATED take
(`gaitrt.simulate.markers`), and frames this script encodes itself.
Each target runs in a process of its own (`--child TARGET`), since libFuzzer exits when done.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import DATA, write

TARGETS = ("csv", "bvh", "amc", "asf", "trc", "c3d", "c3d-layout", "labels", "message", "natnet")
SEED_FILES = {
    "csv": "motive_csv/cmuphyscomp_hmv-s16/sample_optitrack_take.csv",
    "bvh": "bandai_namco_motiondataset/dataset-2/data/dataset-2_walk_normal_001.bvh",
    "amc": "hdm05_subset/HDM_bd_jogLeftCircle4StepsRstart_001_120.amc",
    "asf": "hdm05_subset/HDM_bd.asf",
}
WHOLE_SEEDS = ("asf",)  # seeded with the whole file (a skeleton is short), not its first lines
SEED_LINES = 60
QUICK_RUNS = {"c3d": 50}  # each C3D input is read in a child process (gaitrt/sources/c3d.py): about 0.15 s


def _seeds(target: str, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    if target in SEED_FILES:
        lines = (DATA / SEED_FILES[target]).read_bytes().splitlines(keepends=True)
        if target == "bvh":  # the whole hierarchy and a few frames
            end = next(k for k, line in enumerate(lines) if line.strip().startswith(b"Frame Time")) + 5
            (folder / "seed").write_bytes(b"".join(lines[:end]))
        elif target in WHOLE_SEEDS:
            (folder / "seed").write_bytes(b"".join(lines))
        else:
            (folder / "seed").write_bytes(b"".join(lines[:SEED_LINES]))
    elif target in ("trc", "c3d", "c3d-layout"):
        from gaitrt.simulate import simulate
        from gaitrt.simulate.markers import plug_in_gait_markers, write_c3d, write_trc

        rec, _ = simulate("walk 0.2s", rate_hz=50.0)  # small: libFuzzer cuts inputs to -max_len
        markers = plug_in_gait_markers(rec)
        if target == "trc":
            write_trc(folder / "seed", markers, rec.t, rec.rate_hz)
        else:
            write_c3d(folder / "seed", markers, rec.rate_hz)
    elif target == "labels":
        (folder / "ranges").write_bytes(b"start_s,end_s,label\n0.0,0.5,stand\n0.5,2.0,walk\n")
        (folder / "frames").write_bytes(b"t,label\n0.0,stand\n0.1,walk\n")
    elif target == "message":
        import numpy as np

        from gaitrt.frames import Frame
        from gaitrt.serve.messages import encode_binary, encode_json

        frame = Frame(0.5, np.array([0.0, 1.0, 0.0]), np.array([0.1, 0.05, 0.0]), np.array([-0.1, 0.05, 0.0]), np.array([0.0, 0.0, 0.0, 1.0]), np.ones(3, bool))
        (folder / "json").write_bytes(encode_json(frame))
        (folder / "binary").write_bytes(encode_binary(frame))
    elif target == "natnet":
        from gaitrt.sources.natnet import Encoder, RigidBody

        for version in ((3, 0), (4, 0), (4, 1)):
            enc = Encoder(version, {1: "Waist", 2: "LeftFoot", 3: "RightFoot"})
            bodies = [RigidBody(k, (0.1 * k, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0), True) for k in (1, 2, 3)]
            (folder / f"frame-{version[0]}{version[1]}").write_bytes(bytes([version[0], version[1]]) + enc.frame(7, 0.5, bodies))
            (folder / f"model-{version[0]}{version[1]}").write_bytes(bytes([version[0], version[1]]) + enc.model())
            (folder / f"info-{version[0]}{version[1]}").write_bytes(bytes([version[0], version[1]]) + enc.server_info())


def _target(name: str, scratch: Path):
    """The function atheris calls with each input."""
    from gaitrt import read_recording, recording_features
    from gaitrt.errors import FeatureError, ReadError

    if name in ("csv", "bvh", "amc", "trc", "c3d"):
        path = scratch / f"input.{name}"
        if name == "amc":
            from gaitrt.sources import asf_amc
            from gaitrt.sources.asf_amc import read_amc

            asf = scratch / "skeleton.asf"
            asf.write_bytes((DATA / "hdm05_subset" / "HDM_bd.asf").read_bytes())
            # Every input is a motion for this one valid skeleton, which is not fuzzed: parse it
            # once (read_amc only reads the skeleton), not for each input (eight times the inputs a second).
            skeleton = asf_amc.parse_asf(asf)
            asf_amc.parse_asf = lambda path, text=None: skeleton

        def read(data: bytes) -> None:
            path.write_bytes(data)
            try:
                rec = read_amc(path, asf=asf, rate_hz=120.0) if name == "amc" else read_recording(path, format={"csv": "motive_csv", "bvh": "bvh", "trc": "trc", "c3d": "c3d"}[name])
                if len(rec):
                    recording_features(rec)
            except (ReadError, FeatureError):
                pass

        return read
    if name == "asf":  # each input a skeleton; the same few frames of a real HDM05 motion read with it
        from gaitrt.sources.asf_amc import read_amc

        asf, amc = scratch / "input.asf", scratch / "motion.amc"
        amc.write_bytes(b"".join((DATA / SEED_FILES["amc"]).read_bytes().splitlines(keepends=True)[:SEED_LINES * 4]))

        def skeleton(data: bytes) -> None:
            asf.write_bytes(data)
            try:
                rec = read_amc(amc, asf=asf, rate_hz=120.0)
                if len(rec):
                    recording_features(rec)
            except (ReadError, FeatureError):
                pass

        return skeleton
    if name == "c3d-layout":  # the checks that decide what reaches ezc3d, in this process: a million fit in minutes
        from gaitrt.sources.c3d import check_layout

        path = scratch / "input.c3d"

        def layout(data: bytes) -> None:
            try:
                check_layout(path, data)
            except ReadError:
                pass

        return layout
    if name == "labels":
        import numpy as np

        from gaitrt.labels import read_labels

        path, t = scratch / "input.labels.csv", np.arange(50) / 25.0

        def labels(data: bytes) -> None:
            path.write_bytes(data)
            try:
                read_labels(path, t)
            except ReadError:
                pass

        return labels
    if name == "message":
        from gaitrt.serve.messages import MessageError, decode

        def message(data: bytes) -> None:
            try:
                decode(data)
            except MessageError:
                pass

        return message
    from gaitrt.sources.natnet import NatNetError, decode_frame, decode_model_names, decode_server_info, requested_version, split_packet

    def natnet(data: bytes) -> None:
        if len(data) < 2:
            return
        version = (data[0] % 5, data[1] % 3)
        requested_version(data[2:])  # never raises
        for decode in (decode_frame, decode_model_names, lambda p, v: decode_server_info(p), lambda p, v: split_packet(p)):
            try:
                decode(data[2:], version)
            except NatNetError:
                pass

    return natnet


def child(name: str, runs: int, corpus: Path, max_seconds: int) -> None:
    import atheris

    with tempfile.TemporaryDirectory(dir="/dev/shm" if os.path.isdir("/dev/shm") else None) as scratch:
        with atheris.instrument_imports(include=["gaitrt"]):
            fn = _target(name, Path(scratch))
        atheris.Setup([sys.argv[0], f"-atheris_runs={runs}", "-max_len=16384", "-rss_limit_mb=4096", f"-artifact_prefix={corpus.parent}/", f"-max_total_time={max_seconds}", str(corpus)], fn)
        atheris.Fuzz()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("targets", nargs="*", help=f"any of {', '.join(TARGETS)} (default: all)")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--runs", type=int, default=1_000_000)
    parser.add_argument("--max-seconds", type=int, default=0, help="stop each target after this long (0: no limit)")
    parser.add_argument("--child")
    parser.add_argument("--corpus", type=Path)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.runs, args.corpus, args.max_seconds)
        return
    unknown = set(args.targets) - set(TARGETS)
    if unknown:
        parser.error(f"unknown targets {sorted(unknown)}; choose from {', '.join(TARGETS)}")
    runs = 2_000 if args.quick else args.runs
    results, failed = {}, []
    root = Path(tempfile.mkdtemp(prefix="gaitrt-fuzz-"))
    for name in args.targets or TARGETS:
        corpus = root / name
        _seeds(name, corpus)
        start = time.perf_counter()
        n = min(runs, QUICK_RUNS.get(name, runs)) if args.quick else runs
        proc = subprocess.run([sys.executable, __file__, "--child", name, "--runs", str(n), "--corpus", str(corpus), "--max-seconds", str(args.max_seconds)], capture_output=True, text=True)
        seconds = time.perf_counter() - start
        done = re.search(r"Done (\d+) (?:runs )?in", proc.stderr)
        crashed = proc.returncode != 0
        results[name] = {"runs": int(done.group(1)) if done else None, "seconds": seconds, "crashed": crashed, "corpus_files": len(list(corpus.iterdir()))}
        print(f"{name:8s} {results[name]['runs'] or 0:>10,} runs in {seconds:7.1f} s  {'CRASH' if crashed else 'no crash'}")
        if crashed:
            failed.append(name)
            print("\n".join(proc.stderr.splitlines()[-40:]), file=sys.stderr)
    path = write("fuzz-quick" if args.quick else "fuzz", {"runs_per_target": runs, "targets": results})
    print(f"wrote {path}")
    if failed:
        sys.exit(f"crashes in: {', '.join(failed)}")


if __name__ == "__main__":
    main()
