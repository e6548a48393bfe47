"""`gaitrt train` and `gaitrt evaluate` (added to the gaitrt command when gaitrt-train is
installed)."""

from __future__ import annotations

import sys
from pathlib import Path

import click


@click.command()
@click.option("--config", "config", type=click.Path(dir_okay=False, exists=True, path_type=Path), required=True, help="Experiment TOML (see export/configs).")
@click.option("-o", "--out", type=click.Path(file_okay=False, path_type=Path), default=Path("runs"), show_default=True, help="Folder for the runs.")
@click.option("--resume", is_flag=True, help="Continue each run from its last checkpoint.")
def train(config: Path, out: Path, resume: bool) -> None:
    """Train and score the models of an experiment config; export each to ONNX."""
    from gaitrt.errors import GaitrtError

    from .experiment import run_experiment

    try:
        run_experiment(config, out, resume=resume)
    except (ValueError, GaitrtError) as e:
        click.echo(f"gaitrt: {e}", err=True)
        sys.exit(2)
    click.echo(f"wrote {out / 'table.md'}")


@click.command()
@click.argument("model", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--data", "data_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("../shared/data"), show_default=True)
@click.option("--split", default="recording", show_default=True, help="Which clips to score: the test part of a split ('recording', 'group:<performer>', 'source:<source>', 'folds:<source>:<k>/<n>'), or 'all'.")
@click.option("--seed", type=int, default=0, show_default=True)
def evaluate(model: Path, data_dir: Path, split: str, seed: int) -> None:
    """Score an exported MODEL (window or streaming ONNX) on the shared recordings."""
    import json

    from gaitrt.errors import GaitrtError

    from .evaluate import evaluate_model

    try:
        metrics = evaluate_model(model, data_dir, split, seed)
    except (ValueError, GaitrtError) as e:
        click.echo(f"gaitrt: {e}", err=True)
        sys.exit(2)
    click.echo(json.dumps({k: v for k, v in metrics.items() if k != "confusion"}, indent=1))


def main() -> None:  # python -m gaitrt_train.cli --config FILE
    train()


if __name__ == "__main__":
    main()
