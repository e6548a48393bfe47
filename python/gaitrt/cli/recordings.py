"""Commands on recordings: their features, the labeller's labels, SIMULATED takes."""

from __future__ import annotations

import sys
from pathlib import Path

import click
import numpy as np

from ..errors import GaitrtError
from ..paths import data_dir
from ..sources.read import reader_options_for
from .group import _message, main
from .options import _output_file, reader_options


@main.command()
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), callback=_output_file, help="Write the per-frame features as CSV here (default: to standard output).")
@click.option("--units", type=click.Choice(["si", "body"]), help="SI units, or the body units the models read (default: si, or the --model's).")
@click.option("--model", type=click.Path(dir_okay=False, path_type=Path), help="Compute the features as this exported model reads them: its units and recorded extractor settings (contact thresholds and the like).")
@reader_options
def features(recording: Path, output: Path | None, units: str | None, model: Path | None, **read) -> None:
    """Read RECORDING (Motive CSV, BVH, AMC, TRC or C3D) and compute its 34 features per frame:
    a CSV (t, valid, the features) on standard output or in --output, a summary on stderr."""
    from .. import FEATURE_NAMES, read_recording, recording_features
    from ..features import SUPPORT_DOUBLE, SUPPORT_FLIGHT, SUPPORT_SINGLE, config_for, config_for_model
    from ..model import load_model

    info = load_model(model).info if model is not None else None  # before reading: a bad model file costs nothing
    if info is not None and units is not None and units != info.units:
        raise click.UsageError(f"--units {units}: {model} reads {info.units} units")
    rec = read_recording(recording, **reader_options_for(recording, read))
    config = config_for(rec, units=units or (info.units if info else "si"))
    f, valid = recording_features(rec, config_for_model(info.feature_config, config) if info else config)
    say = lambda text: click.echo(text, err=True)  # noqa: E731
    say(f"{recording}: {len(rec)} frames, {rec.duration_s:.2f} s at {rec.rate_hz:g} Hz ({rec.format}); {int(valid.sum())} valid")
    if valid.any():
        v = f[valid]
        for name in ("base_vel_x", "step_length", "max_foot_height"):
            k = FEATURE_NAMES.index(name)
            say(f"  {name:16s} median {np.median(v[:, k]):+.3f}  range {v[:, k].min():+.3f} .. {v[:, k].max():+.3f}")
        phase = v[:, FEATURE_NAMES.index("support_phase")]
        shares = ", ".join(f"{label} {np.mean(phase == code):.0%}" for code, label in ((SUPPORT_SINGLE, "single"), (SUPPORT_DOUBLE, "double"), (SUPPORT_FLIGHT, "flight")))
        # Contact is kinematic (the foot body's speed and height): a heel that rises before the
        # other foot lands counts as lift-off, so a brisk walk shows some "flight".
        say(f"  support          {shares} (kinematic: from each foot body's speed and height)")
    header = ",".join(["t", "valid", *FEATURE_NAMES])
    table = np.column_stack([rec.t, valid.astype(float), f])
    if output is None:
        np.savetxt(click.get_text_stream("stdout"), table, delimiter=",", header=header, comments="", fmt="%.6g")
        return
    np.savetxt(output, table, delimiter=",", header=header, comments="", fmt="%.6g")
    say(f"wrote {output}")


@main.command()
@click.option("--data", "data_dir", type=click.Path(file_okay=False, path_type=Path), default=data_dir, show_default="$GAITRT_DATA, else ../shared/data", help="Folder with MANIFEST.csv.")
@click.option("-o", "--output", type=click.Path(file_okay=False, path_type=Path), required=True, help="Folder for the label files.")
def label(data_dir: Path, output: Path) -> None:
    """Label every MANIFEST recording frame by frame (rule-based) and write label files."""
    from ..labelling import label_manifest_entry, minutes_per_class, read_manifest
    from ..labels import write_labels

    if not (data_dir / "MANIFEST.csv").is_file():
        raise click.UsageError(f"{data_dir / 'MANIFEST.csv'}: not found (give --data)")
    entries = [e for e in read_manifest(data_dir) if e.label]
    labels, rates = [], []
    with click.progressbar(entries, label="labelling", file=sys.stderr) as bar:
        for entry in bar:
            try:
                rec, _, _, lab = label_manifest_entry(entry)
            except GaitrtError as e:
                click.echo(f"gaitrt: skipped: {_message(e)}", err=True)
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
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True, callback=_output_file, help="Motive CSV to write; labels go beside it (.labels.csv).")
@click.option("--rate", type=float, default=120.0, show_default=True, help="Frame rate, Hz.")
@click.option("--noise-mm", type=float, default=0.0, show_default=True, help="Gaussian position noise per axis, mm.")
@click.option("--gaps", type=int, default=0, show_default=True, help="Number of occlusion gaps.")
@click.option("--drop", type=float, default=0.0, show_default=True, help="Fraction of frames dropped.")
@click.option("--heading", type=float, default=None, help="Initial heading in degrees (default: random from the seed).")
@click.option("--pelvis-height", type=float, default=None, help="The walker's build: pelvis height standing, m (default 0.95; others walk dynamically similar).")
@click.option("--random-build", is_flag=True, help="Draw the build from the seed (pelvis 0.75 to 1.05 m, step width 0.10 to 0.20 m).")
@click.option("--seed", type=int, default=0, show_default=True)
def simulate(script: str, output: Path, rate: float, noise_mm: float, gaps: int, drop: float, heading: float | None, pelvis_height: float | None, random_build: bool, seed: int) -> None:
    """Write a SIMULATED walker take of SCRIPT, e.g. "stand 2s, walk 5s, stairs-up 4s".

    Modes: stand, walk, jog, walk-backward, sideways-left/right, turn-left/right,
    stairs-up/down, step-up/down, squat; settings follow a duration (walk 5s speed=1.5)."""
    from ..simulate import Body, Realism, simulate as run, write_simulated

    if random_build and pelvis_height is not None:
        raise click.UsageError("give --pelvis-height or --random-build, not both")
    body = Body.random(seed) if random_build else Body(pelvis_height=pelvis_height) if pelvis_height is not None else Body()
    rec, labels = run(script, rate_hz=rate, realism=Realism(noise_mm=noise_mm, gaps=gaps, drop_fraction=drop, seed=seed), heading_deg=heading, body=body)
    csv_path, label_path = write_simulated(rec, labels, output)
    click.echo(f"wrote {csv_path} and {label_path}: SIMULATED, {len(rec)} frames, {rec.duration_s:.1f} s at {rate:g} Hz, pelvis {body.pelvis_height:.2f} m")

