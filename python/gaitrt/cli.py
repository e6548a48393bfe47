"""The `gaitrt` command line.

Errors: every `GaitrtError` (a bad file, option, model or stream) is one line on stderr in
command-line syntax and exit status 2, as click's own usage errors are; a run that went
through but produced nothing (a live stream that delivered no frame) exits 1; anything else
is a bug and keeps its traceback."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import click
import numpy as np

from .errors import GaitrtError, ReadError
from .model import ENGINES
from .paths import data_dir
from .recording import UP_AXES
from .runtime.engines import DEFAULT_HOP
from .runtime.events import DEFAULT_HOLD

EXIT_BAD_INPUT = 2  # a bad file, option, model or stream (click's usage errors use 2 too)
EXIT_FAILED_RUN = 1  # the run went through and produced nothing


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    click.echo(f"gaitrt: warning: {message}", err=True)


PLUGIN_COMMANDS = "gaitrt.commands"  # entry-point group of commands other packages add (gaitrt-train: train, evaluate)
TRAINING_COMMANDS = {
    "train": "Train and score the models of an experiment config; export each to ONNX.",
    "evaluate": "Score an exported model (window or streaming ONNX) on the shared recordings.",
}
TRAINING_EXTRA = "pip install ./export (gaitrt-train, with PyTorch)"


def _plugins() -> dict:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=PLUGIN_COMMANDS)}


def _needs_training_extra(name: str) -> click.Command:
    """`train`/`evaluate` without gaitrt-train: their help says what to install, running them says it too."""

    def run(args: tuple[str, ...]) -> None:
        raise click.UsageError(f"'{name}' needs the training extra: {TRAINING_EXTRA}")

    return click.Command(
        name, callback=run, params=[click.Argument(["args"], nargs=-1, type=click.UNPROCESSED)],
        help=f"{TRAINING_COMMANDS[name]}\n\nNeeds the training extra: {TRAINING_EXTRA}.",
        context_settings={"ignore_unknown_options": True},
    )


class _GaitrtCommands(click.Group):
    """The command group: gaitrt's errors as one line and exit status 2, and the commands of
    other packages (entry points in `PLUGIN_COMMANDS`) imported only when they run or their
    help is asked for, never at start-up."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(_plugins()) | set(TRAINING_COMMANDS))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        command = super().get_command(ctx, name)
        if command is not None:
            return command
        plugin = _plugins().get(name)
        if plugin is not None:
            return plugin.load()
        return _needs_training_extra(name) if name in TRAINING_COMMANDS else None

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list, the plugins' lines from `TRAINING_COMMANDS` (listing loads nothing)."""
        rows = []
        for name in self.list_commands(ctx):
            command = super().get_command(ctx, name)
            limit = formatter.width - 6 - len(name)
            text = command.get_short_help_str(limit) if command is not None else click.utils.make_default_short_help(TRAINING_COMMANDS.get(name, ""), limit)
            if command is None or not command.hidden:
                rows.append((name, text))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx: click.Context):
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _show_warning
                return super().invoke(ctx)
        except GaitrtError as e:
            click.echo(f"gaitrt: {_message(e)}", err=True)
            ctx.exit(EXIT_BAD_INPUT)


@click.group(cls=_GaitrtCommands)
@click.version_option(package_name="gaitrt")
def main() -> None:
    """Real-time gait mode recognition from waist and foot motion capture."""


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


def _read_options(recording: Path, given: dict) -> dict:
    """The reader options the user gave, checked against the file's format (CLI syntax)."""
    from .sources.read import FORMAT_NAMES, READER_OPTIONS, sniff_format, unsupported_options

    options = {k: (str(v) if isinstance(v, Path) else v) for k, v in given.items() if v is not None}
    if str(recording).startswith("natnet:"):
        return options
    fmt = sniff_format(recording)
    bad = unsupported_options(fmt, options)
    if bad:
        flags = ", ".join(next(flag for table in READER_OPTIONS.values() for key, flag in table.items() if key == b) for b in bad)
        raise ReadError(recording, f"{flags} does not apply to {FORMAT_NAMES[fmt]}")
    return options


@main.command()
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), callback=_output_file, help="Write the per-frame features as CSV here (default: to standard output).")
@click.option("--units", type=click.Choice(["si", "body"]), default="si", show_default=True, help="SI units, or the body units the models read.")
@reader_options
def features(recording: Path, output: Path | None, units: str, **read) -> None:
    """Read RECORDING (Motive CSV, BVH, AMC, TRC or C3D) and compute its 34 features per frame:
    a CSV (t, valid, the features) on standard output or in --output, a summary on stderr."""
    from . import FEATURE_NAMES, read_recording, recording_features
    from .features import config_for

    rec = read_recording(recording, **_read_options(recording, read))
    f, valid = recording_features(rec, config_for(rec, units=units))
    say = lambda text: click.echo(text, err=True)  # noqa: E731
    say(f"{recording}: {len(rec)} frames, {rec.duration_s:.2f} s at {rec.rate_hz:g} Hz ({rec.format}); {int(valid.sum())} valid")
    if valid.any():
        v = f[valid]
        for name in ("base_vel_x", "step_length", "max_foot_height"):
            k = FEATURE_NAMES.index(name)
            say(f"  {name:16s} median {np.median(v[:, k]):+.3f}  range {v[:, k].min():+.3f} .. {v[:, k].max():+.3f}")
        phase = v[:, FEATURE_NAMES.index("support_phase")]
        shares = ", ".join(f"{label} {np.mean(phase == code):.0%}" for code, label in ((0, "single"), (1, "double"), (2, "flight")))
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
    from .labelling import label_manifest_entry, minutes_per_class, read_manifest
    from .labels import write_labels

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
    from .simulate import Body, Realism, simulate as run, write_simulated

    if random_build and pelvis_height is not None:
        raise click.UsageError("give --pelvis-height or --random-build, not both")
    body = Body.random(seed) if random_build else Body(pelvis_height=pelvis_height) if pelvis_height is not None else Body()
    rec, labels = run(script, rate_hz=rate, realism=Realism(noise_mm=noise_mm, gaps=gaps, drop_fraction=drop, seed=seed), heading_deg=heading, body=body)
    csv_path, label_path = write_simulated(rec, labels, output)
    click.echo(f"wrote {csv_path} and {label_path}: SIMULATED, {len(rec)} frames, {rec.duration_s:.1f} s at {rate:g} Hz, pelvis {body.pelvis_height:.2f} m")


def _classifier(source, model: Path | None, engine: str | None, threads: int, hold: int, hop: int):
    from .runtime import Classifier

    return Classifier.for_source(source, model, engine=engine, threads=threads, hold=hold, hop=hop)


def _message(e: Exception) -> str:
    """An error as one line, its hints in command-line syntax."""
    return e.render("cli") if isinstance(e, ReadError) else str(e)


_engine_options = [
    click.option("--model", type=click.Path(dir_okay=False, path_type=Path), help="An exported gaitrt ONNX model (default: the bundled one)."),
    click.option("--engine", type=click.Choice(list(ENGINES)), help="Bundled model to use; default streaming."),
    click.option("--threads", type=int, default=1, show_default=True, help="onnxruntime intra-op threads."),
    click.option("--hold", type=int, default=DEFAULT_HOLD, show_default=True, help="Model frames a new mode must lead before it is reported (hysteresis: the reported mode follows the probabilities by this much)."),
    click.option("--hop", type=int, default=DEFAULT_HOP, show_default=True, help="Window engine: model frames between window runs."),
]


def engine_options(f):
    for option in reversed(_engine_options):
        f = option(f)
    return f


@main.command()
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path), required=False)
@click.option("--demo", is_flag=True, help="Stream the bundled SIMULATED demo take.")
@click.option("--send", "send", multiple=True, help="Also send each mode event as JSON to udp://HOST:PORT (a robot controller).")
@click.option("--multicast", default="auto", show_default=True, help="natnet:// only: a multicast group, 'none' for unicast (frames to this client, kept alive), or 'auto': as the server announces.")
@click.option("--data-port", type=int, default=None, help="natnet:// only, multicast: the data port (default: as the server announces, else 1511).")
@click.option("--interface", default="0.0.0.0", show_default=True, help="natnet:// only: the local address to listen and join the multicast group on (a lab PC with several networks).")
@click.option("--rate", type=float, default=120.0, show_default=True, help="natnet:// only: the stream's frame rate (sets the latency budget).")
@click.option("--idle-s", type=float, default=5.0, show_default=True, help="natnet:// only: stop after this long without frames.")
@click.option("--realtime/--fast", default=True, help="Pace by the recording's timestamps (default) or run as fast as possible.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object per mode change, then a summary object.")
@engine_options
@reader_options
def stream(recording: Path | None, demo: bool, send: tuple[str, ...], multicast: str, data_port: int | None, interface: str, rate: float, idle_s: float, realtime: bool, as_json: bool, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, **read) -> None:
    """Replay RECORDING (Motive CSV, BVH, AMC, TRC or C3D) as a live stream and print mode changes;
    or, with natnet://HOST[:PORT], classify OptiTrack's live stream."""
    from .runtime.replay import replay
    from .sinks import ConsoleSink, JsonLinesSink, UdpSink
    from .sources import open_source

    if demo == (recording is not None):
        raise click.UsageError("give a RECORDING or --demo")
    if recording is None:
        from .simulate import demo_path

        recording = demo_path()
    live = str(recording).startswith("natnet:")
    if live:
        names = {k: read[k] for k in ("base", "left", "right") if read[k]}
        source = open_source(recording, data_port=data_port, multicast=None if multicast == "none" else multicast, local=interface, idle_s=idle_s, rate_hz=rate, **names)
        realtime = False  # live frames arrive at their own pace
    else:
        source = open_source(recording, **_read_options(recording, read))
    if demo and not as_json:
        pace = f"plays in real time ({source.expected_duration_s:.0f} s; --fast runs it at once)" if realtime else "run as fast as possible"
        click.echo(f"demo: a SIMULATED take ({recording}), {pace}")
    classifier = _classifier(source, model, engine, threads, hold, hop)
    check = classifier.warmup()
    if not check["fits"]:
        click.echo(f"gaitrt: warning: this model's measured p99 {check['p99_ms']:.2f} ms exceeds the {check['budget_ms']:.2f} ms frame budget", err=True)
    sink = JsonLinesSink() if as_json else ConsoleSink(total_s=source.expected_duration_s, budget_s=classifier.latency.budget_s, latency=classifier.latency)
    summary = replay(source.frames(), classifier, realtime=realtime, sinks=[sink, *(UdpSink(url) for url in send)])
    summary.update(source.report())
    if isinstance(sink, JsonLinesSink):
        sink.summary(summary)
    else:
        sink.close()
    if live and (summary["frames"] == 0 or summary["natnet"]["undecoded_packets"]):
        said = f"{summary['frames']} frames classified, {summary['natnet']['undecoded_packets']} packets that did not decode"
        hint = " (nothing arrived: check the data port, --multicast GROUP or none, and that Motive streams rigid bodies)" if summary["frames"] == 0 else ""
        click.echo(f"gaitrt: {'error' if summary['frames'] == 0 else 'warning'}: {recording}: {said}{hint}", err=True)
        if summary["frames"] == 0:
            sys.exit(EXIT_FAILED_RUN)
    if as_json:
        return
    lat = summary["latency"]
    click.echo(f"{summary['frames']} frames, {summary['duration_s']:.1f} s; engine {summary['engine']} ({Path(summary['model']).name}); first prediction after {summary['first_prediction_s'] or float('nan'):.2f} s")
    for mode, seconds in sorted(summary["time_per_mode_s"].items(), key=lambda kv: -kv[1]):
        click.echo(f"  {mode:14s} {seconds:7.2f} s")
    budget = f", budget {lat['budget_ms']:.2f} ms: {lat['misses']} misses" if lat.get("budget_ms") else ""
    click.echo(f"latency per frame: p50 {lat['p50_ms']:.3f} ms, p99 {lat['p99_ms']:.3f} ms, max {lat['max_ms']:.3f} ms{budget}")


@main.command()
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), callback=_output_file, help="CSV of per-frame predictions.")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), callback=_output_file, help="Draw the modes over time and the probabilities beneath (PNG, SVG or PDF; needs matplotlib).")
@click.option("--labels", "labels_path", type=click.Path(dir_okay=False, exists=True, path_type=Path), help="--plot: the truth to draw beside the modes (default: RECORDING's .labels.csv when there is one).")
@engine_options
@reader_options
def classify(recording: Path, output: Path | None, plot: Path | None, labels_path: Path | None, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, **read) -> None:
    """Classify every frame of RECORDING; write t, the reported mode, validity and the class
    probabilities as CSV (the mode follows the probabilities by --hold model frames: the
    hysteresis), and/or draw them (--plot)."""
    from contextlib import ExitStack
    from typing import Callable

    from .runtime import Prediction

    from .runtime.replay import replay
    from .sinks import CsvSink
    from .sinks.timeline import TimelineSink, _pyplot
    from .sources import open_file

    if output is None and plot is None:
        raise click.UsageError("give -o FILE.csv, --plot FILE.png, or both")
    if plot is not None:
        _pyplot()  # a missing matplotlib is said now, not after the whole classification
    source = open_file(recording, **_read_options(recording, read))
    classifier = _classifier(source, model, engine, threads, hold, hop)
    timeline = TimelineSink(classifier.classes)
    with ExitStack() as files:
        sinks: list[Callable[[Prediction], None]] = [timeline] if plot is not None else []
        if output is not None:
            sinks.append(CsvSink(files.enter_context(open(output, "w", newline="")), classifier.classes))
        summary = replay(source.frames(), classifier, realtime=False, sinks=sinks)
    if output is not None:
        click.echo(f"wrote {output}: {summary['frames']} frames")
    if plot is not None:
        from .labels import read_labels

        beside = recording.with_suffix(".labels.csv")
        labels_path = labels_path or (beside if beside.is_file() else None)
        truth = read_labels(labels_path, np.array(timeline.t)) if labels_path is not None else None
        timeline.plot(plot, truth, title=f"{recording.name}: {summary['engine']} engine" + (f", truth from {labels_path.name}" if labels_path else ""))
        click.echo(f"wrote {plot}" + (f" (truth: {labels_path})" if labels_path else ""))


@main.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to bind (loopback unless told otherwise).")
@click.option("--udp", "udp_port", type=int, default=5005, show_default=True, help="UDP port for frames (JSON or binary); 0 for any free port.")
@click.option("--tcp", "tcp_port", type=int, default=5006, show_default=True, help="TCP port for JSON-lines frames; -1 to disable.")
@click.option("--up", type=click.Choice(list(UP_AXES)), default="y", show_default=True, help="The senders' up axis.")
@click.option("--rate", type=float, default=120.0, show_default=True, help="Expected frame rate (sets the latency budget).")
@click.option("--send", "send", multiple=True, help="Also send every event to udp://HOST:PORT.")
@click.option("--max-senders", type=click.IntRange(min=1), default=64, show_default=True, help="Streams open at once; newcomers beyond it are refused unless a stream is idle.")
@click.option("--idle", "idle_s", type=click.FloatRange(min=0, min_open=True), default=10.0, show_default=True, help="Seconds of silence after which a sender's stream is forgotten.")
@click.option("--max-rate", "max_rate_hz", type=click.FloatRange(min=0, min_open=True), default=1000.0, show_default=True, help="Messages per second a sender may send (bursts of one second's worth).")
@click.option("--log-every", "log_every_s", type=click.FloatRange(min=0, min_open=True), default=60.0, show_default=True, help="Seconds between counter lines on stderr.")
@engine_options
def serve(host: str, udp_port: int, tcp_port: int, up: str, rate: float, send: tuple[str, ...], max_senders: int, idle_s: float, max_rate_hz: float, log_every_s: float, model: Path | None, engine: str | None, threads: int, hold: int, hop: int) -> None:
    """Classify frames sent over UDP or TCP (format in gaitrt/serve/messages.py) and send mode
    events back to each sender, until interrupted. One model is loaded and shared; each
    sender has its own stream state."""
    import asyncio

    from .features import live_config
    from .model import select_model
    from .runtime import Classifier
    from .serve.senders import Limits
    from .serve.server import FrameServer
    from .sinks import UdpSink

    config = live_config(up)
    loaded = select_model(model, engine, threads=threads)
    make = lambda: Classifier(loaded, config=config, input_rate_hz=rate, hold=hold, hop=hop)  # noqa: E731
    make()  # fail now (a bad --hold, say), not at the first frame
    sinks = [UdpSink(url) for url in send]
    server = FrameServer(make, sinks, Limits(max_senders, idle_s, max_rate_hz))

    async def run() -> None:
        ports = await server.start(host, udp_port, None if tcp_port < 0 else tcp_port)
        click.echo(f"gaitrt serve: listening on {host} " + ", ".join(f"{k} {v}" for k, v in ports.items()), err=True)
        tick = min(idle_s, log_every_s)
        logged, since_log = None, 0.0
        while True:
            await asyncio.sleep(tick)
            server.senders.evict_idle()
            since_log += tick
            if since_log >= log_every_s and server.stats.as_dict() != logged:
                logged, since_log = server.stats.as_dict(), 0.0
                click.echo(f"gaitrt serve: {len(server.senders)} senders; {logged}", err=True)

    try:
        asyncio.run(run())
    except KeyboardInterrupt:
        pass
    finally:
        click.echo(f"gaitrt serve: {server.stats.as_dict()}", err=True)


if __name__ == "__main__":
    main()
