"""The options the commands share, by stage of the flow: the recording's reader options
(source), the model and engine options (model, runtime), and output files."""

from __future__ import annotations

import functools
from pathlib import Path

import click

from ..model import ENGINES, LABEL_SETS, bundled_model_for
from ..runtime.engines import DEFAULT_HOP
from ..runtime.events import DEFAULT_HOLD


def _output_file(ctx: click.Context, param: click.Parameter, value: Path | None) -> Path | None:
    """An output file whose folder exists: checked before any work, so a typo does not cost
    a whole classification (and a traceback at the end)."""
    if value is not None and not value.parent.is_dir():
        raise click.BadParameter(f"the folder {str(value.parent)!r} does not exist", ctx=ctx, param=param)
    return value



_reader_options = [
    click.option("--base", help="Body or joint standing for the waist (Motive CSV, BVH, natnet://)."),
    click.option("--left", help="Body or joint standing for the left foot."),
    click.option("--right", help="Body or joint standing for the right foot."),
    click.option("--scale", type=float, help="BVH: metres per file unit (default: guessed from the pelvis height)."),
    click.option("--asf", type=click.Path(dir_okay=False, path_type=Path), help="AMC: the skeleton file (default: the one beside it)."),
    click.option("--rate-hz", "rate_hz", type=float, help="BVH/AMC: the frame rate, overriding the header or file name."),
    click.option("--foot", type=click.Choice(["ankle", "toe"]), help="BVH/AMC: which foot joint stands for the foot body (default ankle)."),
    click.option("--markers", help='C3D, TRC, Motive marker CSV: the markers of each body, "base=LASI,RASI,LPSI,RPSI left=LHEE,LTOE right=RHEE,RTOE" (default: a preset by name).'),
]


def reader_options(f):
    """--base/--left/--right, --scale, --asf, --rate-hz, --foot, --markers: the recording's reader options."""
    for option in reversed(_reader_options):
        f = option(f)
    return f


_engine_options = [
    click.option("--model", type=click.Path(dir_okay=False, path_type=Path), help="An exported gaitrt ONNX model (default: the bundled one)."),
    click.option("--label-set", type=click.Choice(list(LABEL_SETS)), help="Bundled model of this label set: stairs (the default: stand, walk, jog, quasi-static, jump, stairs-up, stairs-down, step-up, step-down) or gait (the first five, and the classical baseline; see the model card)."),
    click.option("--engine", type=click.Choice(list(ENGINES)), help="Bundled model to use; default streaming."),
    click.option("--threads", type=int, default=1, show_default=True, help="onnxruntime intra-op threads."),
    click.option("--hold", type=int, default=DEFAULT_HOLD, show_default=True, help="Model frames a new mode must lead before it is reported (hysteresis: the reported mode follows the probabilities by this much)."),
    click.option("--hop", type=int, default=DEFAULT_HOP, show_default=True, help="Window engine: model frames between window runs."),
]


def engine_options(f):
    """--model, --label-set, --engine, --threads, --hold, --hop. The command sees `model`:
    a --label-set becomes its bundled file (`gaitrt.model.bundled_model_for`)."""

    @functools.wraps(f)
    def command(*args, label_set: str | None = None, **kwargs):
        if label_set is not None:
            if kwargs.get("model") is not None:
                raise click.UsageError("give --model or --label-set, not both")
            kwargs["model"] = bundled_model_for(label_set, kwargs.get("engine"))
        return f(*args, **kwargs)

    for option in reversed(_engine_options):
        command = option(command)
    return command



leg_length_option = click.option(
    "--leg-length", "leg_m", type=float,
    help="Metres: the person's leg, the waist body's height above the feet standing tall (a calibration; default: the stream gives it within seconds, a stream that starts crouched then reads upright until the person stands).",
)


def _classifier(source, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, leg_m: float | None = None):
    from ..runtime import Classifier

    classifier = Classifier.for_source(source, model, engine=engine, threads=threads, hold=hold, hop=hop)
    if leg_m is not None:
        try:
            classifier.calibrate(leg_m)
        except ValueError as e:  # FeatureError: out of the leg estimate's bounds
            raise click.BadParameter(str(e).split(": ", 1)[-1], param_hint="'--leg-length'") from None
    return classifier

