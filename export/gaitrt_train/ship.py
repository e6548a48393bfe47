"""Copy trained models into the package (`python/gaitrt/models/`) with a model card
(`gaitrt_train.card` writes its text).

    python -m gaitrt_train.ship RUNS [--classical DIR] [--streaming RUN] [--people benches/results/people.json]

RUNS is a `gaitrt train` output folder of the default label set (`gaitrt.model.DEFAULT_LABEL_SET`:
the stairs classes); the honest recording-wise runs of the TCN (window engine) and the
streaming TCN are shipped as the default files, with the classical KNN from DIR when given. The
card's figures come from the benchmarks' results named by the options (`--help`), e.g.
`--other-seeds A.json B.json`: the leave-one-group-out folds trained again with other seeds,
their means beside the table's; `--sources` the whole sources held out (`people_loso.toml`), `--other-sources` the same with other seeds, `--streaming-people` the default engine's folds. `--keep-gait CARD` leaves the gait label set's files
as they are (`gaitrt-gait-*`, the classical baseline) and carries their rows and figures over from
CARD, the card they shipped with; `--gait-people` its recipe's folds, compared on the classes both know.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from gaitrt.labels import STAIRS_CLASSES
from gaitrt.model import DEFAULT_LABEL_SET, LABEL_SETS, offline_path

from .card import card
from .offline_graph import add_offline_graph
from .onnx_export import stamp_feature_config

PACKAGE_MODELS = Path(__file__).resolve().parents[2] / "python" / "gaitrt" / "models"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", type=Path)
    ap.add_argument("--classical", type=Path)
    ap.add_argument("--streaming", default="streaming", help="the streaming run's folder under RUNS/recording")
    ap.add_argument("--people", type=Path, help="benches/results/people.json: the frame-level leave-one-group-out figures")
    ap.add_argument("--stairs", type=Path, help="benches/results/stairs.json: the stairs classes' figures (a model that knows them)")
    ap.add_argument("--keep-gait", type=Path, help="the card the gait label set's files shipped with: leave them as they are and carry their rows and figures over")
    ap.add_argument("--gait-people", type=Path, help="bench_people's results of the gait label set's recipe on the same folds as --people (the comparison on the classes both know)")
    ap.add_argument("--delay", type=Path, help="benches/results/delay.json (suite.py --delay-only: the shipped models)")
    ap.add_argument("--delay-model", type=Path, nargs="+", default=(), help="benches/results/delay-model.json (suite.py --delay-only --delay-model: a fold's model; its window and streaming files each)")
    ap.add_argument("--other-seeds", type=Path, nargs="*", default=[], help="bench_people results of the same folds trained with other seeds (every fold in each)")
    ap.add_argument("--sources", type=Path, help="bench_people results of a people_loso.toml training: whole sources held out, a table beside the folds'")
    ap.add_argument("--other-sources", type=Path, nargs="*", default=[], help="bench_people results of the same whole sources held out with other seeds (each source they hold)")
    ap.add_argument("--streaming-people", type=Path, help="bench_people results of the same folds' streaming files, made as the shipped one (--runs-matching '*/streaming*'): the default engine beside the window files")
    ap.add_argument("--draw", type=int, help="which shipping draw of its recipe RUNS is (the card says so and that the ones before it missed their rule)")
    ap.add_argument("--invariance", type=Path, help="benches/results/invariance.json (bench_invariance.py: the shipped streaming model)")
    args = ap.parse_args()
    classes = json.loads((args.runs / "recording" / "tcn" / "metrics.json").read_text()).get("per_class_f1", {})
    if (DEFAULT_LABEL_SET == "stairs") != (set(STAIRS_CLASSES) <= set(classes)):
        raise SystemExit(f"{args.runs}: its classes ({', '.join(classes)}) are not the default label set's ({DEFAULT_LABEL_SET})")
    PACKAGE_MODELS.mkdir(parents=True, exist_ok=True)
    kept = args.keep_gait.read_text() if args.keep_gait else None  # read before anything is written: it may be the package's own card
    _ship_pair(args.runs, args.streaming, LABEL_SETS[DEFAULT_LABEL_SET])
    if args.classical:
        shutil.copy(args.classical / "gaitrt-classical.npz", PACKAGE_MODELS / "gaitrt-classical.npz")
    bundled_knn = PACKAGE_MODELS if (PACKAGE_MODELS / "gaitrt-classical.npz").is_file() else None  # stays when no new one is given
    (PACKAGE_MODELS / "MODEL_CARD.md").write_text(card(args.runs, args.classical or bundled_knn, args.streaming, args.people, args.stairs,
                                                        delay=args.delay, delay_model=args.delay_model, invariance=args.invariance,
                                                        other_seeds=tuple(args.other_seeds), kept_gait=kept, gait_people=args.gait_people, sources=args.sources,
                                                        other_sources=tuple(args.other_sources), streaming_people=args.streaming_people, draw=args.draw))
    print(f"shipped to {PACKAGE_MODELS}")


def _ship_pair(runs: Path, streaming_run: str, files: dict) -> None:
    """A training folder's recording-split window TCN and streaming TCN (with its offline
    graph) into the package under a label set's file names."""
    shutil.copy(runs / "recording" / "tcn" / "gaitrt-tcn.onnx", PACKAGE_MODELS / files["window"])
    stream_run = runs / "recording" / streaming_run
    shutil.copy(stream_run / "gaitrt-streaming.onnx", PACKAGE_MODELS / files["streaming"])
    for name in (files["window"], files["streaming"]):
        stamp_feature_config(PACKAGE_MODELS / name)  # runs exported before the settings were recorded
    if offline_path(stream_run / "gaitrt-streaming.onnx").is_file():
        shutil.copy(offline_path(stream_run / "gaitrt-streaming.onnx"), offline_path(PACKAGE_MODELS / files["streaming"]))
    else:  # a run exported before offline graphs: made from its checkpoint, checked against the file
        add_offline_graph(stream_run, PACKAGE_MODELS / files["streaming"])


if __name__ == "__main__":
    main()
