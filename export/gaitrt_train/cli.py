"""`gaitrt train` and `gaitrt evaluate`: commands of the gaitrt CLI that this package adds
(entry points in the `gaitrt.commands` group, loaded only when they run)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click
from gaitrt.paths import data_dir


@click.command()
@click.option("--config", "config", type=click.Path(dir_okay=False, exists=True, path_type=Path), required=True, help="Experiment TOML (see export/configs).")
@click.option("-o", "--out", type=click.Path(file_okay=False, path_type=Path), default=Path("runs"), show_default=True, help="Folder for the runs.")
@click.option("--resume", is_flag=True, help="Continue each run from its last checkpoint.")
def train(config: Path, out: Path, resume: bool) -> None:
    """Train and score the models of an experiment config; export each to ONNX."""
    from .experiment import run_experiment

    run_experiment(config, out, resume=resume)  # a bad config is a ConfigError: one line from the gaitrt command
    if os.environ.get("RANK", "0") == "0":  # under torchrun only the first process writes
        click.echo(f"wrote {out / 'table.md'}")


@click.command()
@click.argument("model", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--data", "data_dir", type=click.Path(file_okay=False, path_type=Path), default=data_dir, show_default="$GAITRT_DATA, else ../shared/data", help="Folder with MANIFEST.csv.")
@click.option("--split", default="recording", show_default=True, help="Which clips to score: the test part of a split ('recording', 'group:<performer>', 'groups:<p>,<p>', 'source:<source>', 'folds:<source>:<k>/<n>'), or 'all'.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--mixed-trials", is_flag=True, help="The model was trained with `[data] mixed_trials = true`: its splits are made over CMU's mixed trials too.")
def evaluate(model: Path, data_dir: Path, split: str, seed: int, mixed_trials: bool) -> None:
    """Score an exported MODEL (window or streaming ONNX) on the shared recordings."""
    import json

    from .evaluate import evaluate_model

    metrics = evaluate_model(model, data_dir, split, seed, mixed_trials)
    click.echo(json.dumps({k: v for k, v in metrics.items() if k != "confusion"}, indent=1))


def main() -> None:  # python -m gaitrt_train.cli --config FILE: `gaitrt train`, with its error handling
    from gaitrt.cli import main as gaitrt

    gaitrt(["train", *sys.argv[1:]])


if __name__ == "__main__":
    main()
