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


if __name__ == "__main__":
    main()
