"""python -m gaitrt_train.classical_cli [--data DIR] [-o OUT] [--quick] [--ga POPULATION GENERATIONS]: the
classical baseline's tables (classical.json, classical.md) and its exported KNN."""

from __future__ import annotations

import argparse
from pathlib import Path

from gaitrt.paths import data_dir

from .classical_experiment import run_classical


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", type=Path, default=data_dir(), help="folder with MANIFEST.csv (default: $GAITRT_DATA, else ../shared/data)")
    ap.add_argument("-o", "--out", type=Path, default=Path("runs/classical"))
    ap.add_argument("--quick", action="store_true", help="a subset and a short GA (seconds)")
    ap.add_argument("--ga", type=int, nargs=2, metavar=("POPULATION", "GENERATIONS"), help="the genetic algorithm's size, in every fold and on the recording split (default 100 100, the reference's; 20 5 with --quick)")
    args = ap.parse_args()
    run_classical(args.data.resolve(), args.out, quick=args.quick, ga=tuple(args.ga) if args.ga else None)
    print((args.out / "classical.md").read_text())


if __name__ == "__main__":
    main()
