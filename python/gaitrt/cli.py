"""The `gaitrt` command line. Errors in input files are one line on stderr, never a traceback."""

from __future__ import annotations

import sys
from pathlib import Path

import click
import numpy as np

from .errors import FeatureError, GaitrtError, ReadError


@click.group()
@click.version_option(package_name="gaitrt")
def main() -> None:
    """Real-time gait mode recognition from waist and foot motion capture."""


@main.command()
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), help="Write per-frame features as CSV.")
def features(recording: Path, output: Path | None) -> None:
    """Read RECORDING (Motive CSV, BVH or AMC) and compute its 34 features per frame."""
    from . import FEATURE_NAMES, read_recording, recording_features

    try:
        rec = read_recording(recording)
        f, valid = recording_features(rec)
    except (ReadError, FeatureError) as e:
        click.echo(f"gaitrt: {e}", err=True)
        sys.exit(2)
    except GaitrtError as e:
        click.echo(f"gaitrt: {e}", err=True)
        sys.exit(1)
    click.echo(f"{recording}: {len(rec)} frames, {rec.duration_s:.2f} s at {rec.rate_hz:g} Hz ({rec.format}); {int(valid.sum())} valid")
    if valid.any():
        v = f[valid]
        for name in ("base_vel_x", "step_length", "max_foot_height"):
            k = FEATURE_NAMES.index(name)
            click.echo(f"  {name:16s} median {np.median(v[:, k]):+.3f}  range {v[:, k].min():+.3f} .. {v[:, k].max():+.3f}")
        phase = v[:, FEATURE_NAMES.index("support_phase")]
        shares = ", ".join(f"{label} {np.mean(phase == code):.0%}" for code, label in ((0, "single"), (1, "double"), (2, "flight")))
        click.echo(f"  support          {shares}")
    if output is not None:
        header = ",".join(["t", "valid", *FEATURE_NAMES])
        table = np.column_stack([rec.t, valid.astype(float), f])
        np.savetxt(output, table, delimiter=",", header=header, comments="", fmt="%.6g")
        click.echo(f"wrote {output}")


@main.command()
@click.option("--data", "data_dir", type=click.Path(file_okay=False, path_type=Path), default=Path("../shared/data"), show_default=True, help="Folder with MANIFEST.csv.")
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), required=True, help="Folder for the label files.")
def label(data_dir: Path, output: Path) -> None:
    """Label every MANIFEST recording frame by frame (rule-based) and write label files."""
    from .labelling import label_manifest_entry, minutes_per_class, read_manifest
    from .labels import write_labels

    if not (data_dir / "MANIFEST.csv").is_file():
        click.echo(f"gaitrt: {data_dir / 'MANIFEST.csv'}: not found (give --data)", err=True)
        sys.exit(2)
    entries = [e for e in read_manifest(data_dir) if e.label]
    labels, rates = [], []
    with click.progressbar(entries, label="labelling", file=sys.stderr) as bar:
        for entry in bar:
            try:
                rec, _, _, lab = label_manifest_entry(entry)
            except (ReadError, FeatureError) as e:
                click.echo(f"gaitrt: skipped: {e}", err=True)
                continue
            target = output / entry.path.relative_to(data_dir).with_suffix(".labels.csv")
            target.parent.mkdir(parents=True, exist_ok=True)
            write_labels(target, rec.t, lab, comment=f"gaitrt rule-based labels for {entry.path.name} (manifest: {entry.proposal})")
            labels.append(lab)
            rates.append(rec.rate_hz)
    click.echo(f"wrote {len(labels)} label files under {output}")
    for name, minutes in minutes_per_class(labels, rates).items():
        click.echo(f"  {name:14s} {minutes:6.2f} min")


@main.command()
@click.argument("script")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True, help="Motive CSV to write; labels go beside it (.labels.csv).")
@click.option("--rate", type=float, default=120.0, show_default=True, help="Frame rate, Hz.")
@click.option("--noise-mm", type=float, default=0.0, show_default=True, help="Gaussian position noise per axis, mm.")
@click.option("--gaps", type=int, default=0, show_default=True, help="Number of occlusion gaps.")
@click.option("--drop", type=float, default=0.0, show_default=True, help="Fraction of frames dropped.")
@click.option("--heading", type=float, default=None, help="Initial heading in degrees (default: random from the seed).")
@click.option("--seed", type=int, default=0, show_default=True)
def simulate(script: str, output: Path, rate: float, noise_mm: float, gaps: int, drop: float, heading: float | None, seed: int) -> None:
    """Write a SIMULATED walker take of SCRIPT, e.g. "stand 2s, walk 5s, stairs-up 4s".

    Modes: stand, walk, jog, walk-backward, sideways-left/right, turn-left/right,
    stairs-up/down, step-up/down, squat; settings follow a duration (walk 5s speed=1.5)."""
    from .simulate import Realism, simulate as run, write_simulated

    try:
        rec, labels = run(script, rate_hz=rate, realism=Realism(noise_mm=noise_mm, gaps=gaps, drop_fraction=drop, seed=seed), heading_deg=heading)
    except ValueError as e:
        click.echo(f"gaitrt: {e}", err=True)
        sys.exit(2)
    csv_path, label_path = write_simulated(rec, labels, output)
    click.echo(f"wrote {csv_path} and {label_path}: SIMULATED, {len(rec)} frames, {rec.duration_s:.1f} s at {rate:g} Hz")


if __name__ == "__main__":
    main()
