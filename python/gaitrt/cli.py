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
    from .io.read import FORMAT_NAMES, READER_OPTIONS, sniff_format, unsupported_options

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
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), callback=_output_file, help="Write per-frame features as CSV.")
@click.option("--units", type=click.Choice(["si", "body"]), default="si", show_default=True, help="SI units, or the body units the models read.")
@reader_options
def features(recording: Path, output: Path | None, units: str, **read) -> None:
    """Read RECORDING (Motive CSV, BVH, AMC, TRC or C3D) and compute its 34 features per frame."""
    from . import FEATURE_NAMES, read_recording, recording_features
    from .features import config_for

    try:
        rec = read_recording(recording, **_read_options(recording, read))
        f, valid = recording_features(rec, config_for(rec, units=units))
    except (ReadError, FeatureError) as e:
        click.echo(f"gaitrt: {_message(e)}", err=True)
        sys.exit(2)
    except GaitrtError as e:
        click.echo(f"gaitrt: {_message(e)}", err=True)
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
        _fail(click.UsageError("give --pelvis-height or --random-build, not both"))
    body = Body.random(seed) if random_build else Body(pelvis_height=pelvis_height) if pelvis_height is not None else Body()
    try:
        rec, labels = run(script, rate_hz=rate, realism=Realism(noise_mm=noise_mm, gaps=gaps, drop_fraction=drop, seed=seed), heading_deg=heading, body=body)
    except ValueError as e:
        click.echo(f"gaitrt: {_message(e)}", err=True)
        sys.exit(2)
    csv_path, label_path = write_simulated(rec, labels, output)
    click.echo(f"wrote {csv_path} and {label_path}: SIMULATED, {len(rec)} frames, {rec.duration_s:.1f} s at {rate:g} Hz, pelvis {body.pelvis_height:.2f} m")


def _model(model: Path | None, engine: str | None, threads: int):
    from .model import BUNDLED, ModelError, bundled_model_path, load_model

    path = model if model is not None else bundled_model_path(BUNDLED[engine or "streaming"])
    loaded = load_model(path, threads=threads)
    if engine is not None and loaded.kind != engine:
        raise ModelError(f"{path}: a {loaded.kind} model cannot run the {engine} engine")
    return loaded


def _classifier(config, rate_hz: float | None, model: Path | None, engine: str | None, threads: int, hold: int, hop: int):
    from .runtime import Classifier

    return Classifier(_model(model, engine, threads), config=config, input_rate_hz=rate_hz, hold=hold, hop=hop)


def _file_classifier(source, *options):
    from .features import config_for

    return _classifier(config_for(source.head), source.head.rate_hz or None, *options)


def _message(e: Exception) -> str:
    """An error as one line, its hints in command-line syntax."""
    return e.render("cli") if isinstance(e, ReadError) else str(e)


def _fail(e: Exception) -> None:
    click.echo(f"gaitrt: {_message(e)}", err=True)
    sys.exit(2)


_engine_options = [
    click.option("--model", type=click.Path(dir_okay=False, path_type=Path), help="An exported gaitrt ONNX model (default: the bundled one)."),
    click.option("--engine", type=click.Choice(["window", "streaming", "classical"]), help="Bundled model to use; default streaming."),
    click.option("--threads", type=int, default=1, show_default=True, help="onnxruntime intra-op threads."),
    click.option("--hold", type=int, default=12, show_default=True, help="Model frames a new mode must lead before it is reported (hysteresis)."),
    click.option("--hop", type=int, default=10, show_default=True, help="Window engine: model frames between window runs."),
]


def engine_options(f):
    for option in reversed(_engine_options):
        f = option(f)
    return f


@main.command()
@click.argument("recording", type=click.Path(dir_okay=False, path_type=Path), required=False)
@click.option("--demo", is_flag=True, help="Stream the bundled SIMULATED demo take.")
@click.option("--send", "send", multiple=True, help="Also send each mode event as JSON to udp://HOST:PORT (a robot controller).")
@click.option("--multicast", default="239.255.42.99", show_default=True, help="natnet:// only: multicast group, or 'none' for unicast.")
@click.option("--data-port", type=int, default=1511, show_default=True, help="natnet:// only: the data port.")
@click.option("--interface", default="0.0.0.0", show_default=True, help="natnet:// only: the local address to listen and join the multicast group on (a lab PC with several networks).")
@click.option("--rate", type=float, default=120.0, show_default=True, help="natnet:// only: the stream's frame rate (sets the latency budget).")
@click.option("--idle-s", type=float, default=5.0, show_default=True, help="natnet:// only: stop after this long without frames.")
@click.option("--realtime/--fast", default=True, help="Pace by the recording's timestamps (default) or run as fast as possible.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object per mode change, then a summary object.")
@engine_options
@reader_options
def stream(recording: Path | None, demo: bool, send: tuple[str, ...], multicast: str, data_port: int, interface: str, rate: float, idle_s: float, realtime: bool, as_json: bool, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, **read) -> None:
    """Replay RECORDING (Motive CSV, BVH, AMC, TRC or C3D) as a live stream and print mode changes;
    or, with natnet://HOST[:PORT], classify OptiTrack's live stream."""
    from .io.source import open_source
    from .runtime.replay import replay
    from .sinks import ConsoleSink, JsonLinesSink

    if demo == (recording is not None):
        _fail(click.UsageError("give a RECORDING or --demo"))
    if demo:
        from .simulate import demo_path

        recording = demo_path()
        if not as_json:
            click.echo(f"demo: a SIMULATED take ({recording})")
    names = {k: read[k] for k in ("base", "left", "right") if read[k]}
    live = None  # the NatNet source, for its counts
    try:
        if str(recording).startswith("natnet:"):
            from .live.natnet_client import NatNetSource, parse_natnet_url

            # click hands RECORDING over as a Path, which folds "natnet://" into "natnet:/".
            host, port = parse_natnet_url("natnet://" + str(recording).split(":", 1)[1].lstrip("/"))
            live = NatNetSource(host, port, data_port=data_port, multicast=None if multicast == "none" else multicast, local=interface, idle_s=idle_s, **names)
            from .features import live_config

            classifier = _classifier(live_config("y"), rate, model, engine, threads, hold, hop)
            frames, total = live.frames(), None
            realtime = False  # live frames arrive at their own pace
        else:
            source = open_source(recording, **_read_options(recording, read))
            classifier = _file_classifier(source, model, engine, threads, hold, hop)
            frames, total = source.frames(), source.expected_duration_s
        check = classifier.warmup()
        if not check["fits"]:
            click.echo(f"gaitrt: warning: this model's measured p99 {check['p99_ms']:.2f} ms exceeds the {check['budget_ms']:.2f} ms frame budget", err=True)
        sink = JsonLinesSink() if as_json else ConsoleSink(total_s=total, budget_s=classifier.latency.budget_s, latency=classifier.latency)
        sinks = [sink] + [_udp_event_sink(url) for url in send]
        summary = replay(frames, classifier, realtime=realtime, sinks=sinks)
    except (ReadError, FeatureError, GaitrtError, ValueError) as e:
        _fail(e)
    if live is not None:
        summary["natnet"] = {"version": ".".join(map(str, live.version)), "bodies": live.bodies, "undecoded_packets": live.dropped}
    if as_json:
        sink.summary(summary)  # type: ignore[union-attr]
    else:
        sink.close()  # type: ignore[union-attr]
    if live is not None and (summary["frames"] == 0 or live.dropped):
        said = f"{summary['frames']} frames classified, {live.dropped} packets that did not decode"
        hint = " (nothing arrived: check the data port, --multicast GROUP or none, and that Motive streams rigid bodies)" if summary["frames"] == 0 else ""
        click.echo(f"gaitrt: {'error' if summary['frames'] == 0 else 'warning'}: {recording}: {said}{hint}", err=True)
        if summary["frames"] == 0:
            sys.exit(1)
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
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True, callback=_output_file, help="CSV of per-frame predictions.")
@engine_options
@reader_options
def classify(recording: Path, output: Path, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, **read) -> None:
    """Classify every frame of RECORDING; write t, mode, validity and probabilities as CSV."""
    from .io.source import open_source
    from .runtime.replay import replay
    from .sinks import CsvSink

    try:
        source = open_source(recording, **_read_options(recording, read))
        classifier = _file_classifier(source, model, engine, threads, hold, hop)
        with open(output, "w", newline="") as f:
            summary = replay(source.frames(), classifier, realtime=False, sinks=[CsvSink(f, classifier.classes)])
    except (ReadError, FeatureError, GaitrtError) as e:
        _fail(e)
    click.echo(f"wrote {output}: {summary['frames']} frames")


def _udp_event_sink(url: str):
    import time

    from .live.messages import encode_event
    from .live.server import UdpJsonSink

    udp = UdpJsonSink(url)
    return lambda p: udp(encode_event(p.event, time.time())) if p.event is not None else None


@main.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to bind (loopback unless told otherwise).")
@click.option("--udp", "udp_port", type=int, default=5005, show_default=True, help="UDP port for frames (JSON or binary); 0 for any free port.")
@click.option("--tcp", "tcp_port", type=int, default=5006, show_default=True, help="TCP port for JSON-lines frames; -1 to disable.")
@click.option("--up", type=click.Choice(["y", "z"]), default="y", show_default=True, help="The senders' up axis.")
@click.option("--rate", type=float, default=120.0, show_default=True, help="Expected frame rate (sets the latency budget).")
@click.option("--send", "send", multiple=True, help="Also send every event to udp://HOST:PORT.")
@click.option("--max-senders", type=click.IntRange(min=1), default=64, show_default=True, help="Streams open at once; newcomers beyond it are refused unless a stream is idle.")
@click.option("--idle", "idle_s", type=click.FloatRange(min=0, min_open=True), default=10.0, show_default=True, help="Seconds of silence after which a sender's stream is forgotten.")
@click.option("--max-rate", "max_rate_hz", type=click.FloatRange(min=0, min_open=True), default=1000.0, show_default=True, help="Messages per second a sender may send (bursts of one second's worth).")
@click.option("--log-every", "log_every_s", type=click.FloatRange(min=0, min_open=True), default=60.0, show_default=True, help="Seconds between counter lines on stderr.")
@engine_options
def serve(host: str, udp_port: int, tcp_port: int, up: str, rate: float, send: tuple[str, ...], max_senders: int, idle_s: float, max_rate_hz: float, log_every_s: float, model: Path | None, engine: str | None, threads: int, hold: int, hop: int) -> None:
    """Classify frames sent over UDP or TCP (format in gaitrt/live/messages.py) and send mode
    events back to each sender, until interrupted. One model is loaded and shared; each
    sender has its own stream state."""
    import asyncio

    from .features import live_config
    from .live.senders import Limits
    from .live.server import FrameServer, UdpJsonSink
    from .runtime import Classifier

    config = live_config(up)
    try:
        loaded = _model(model, engine, threads)
        make = lambda: Classifier(loaded, config=config, input_rate_hz=rate, hold=hold, hop=hop)  # noqa: E731
        make()  # fail now (a bad --hold, say), not at the first frame
        sinks = [UdpJsonSink(url) for url in send]
    except (GaitrtError, ValueError) as e:
        _fail(e)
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


def _add_training_commands() -> None:
    try:
        from gaitrt_train.cli import evaluate, train
    except ImportError:
        def missing(name: str):
            @main.command(name=name, context_settings={"ignore_unknown_options": True, "allow_extra_args": True}, add_help_option=False)
            def stub() -> None:
                click.echo(f"gaitrt: '{name}' needs the training extra: pip install ./export (gaitrt-train, with PyTorch)", err=True)
                sys.exit(2)

        missing("train")
        missing("evaluate")
        return
    main.add_command(train)
    main.add_command(evaluate)


_add_training_commands()


if __name__ == "__main__":
    main()
