"""Commands that run the runtime: replay or stream (`stream`), classify a file
(`classify`), serve frames over the network (`serve`)."""

from __future__ import annotations

import sys
from pathlib import Path

import click
import numpy as np

from ..recording import UP_AXES
from ..sources.read import reader_options_for
from .group import EXIT_FAILED_RUN, EXIT_INTERRUPTED, main
from .options import _classifier, _output_file, engine_options, leg_length_option, reader_options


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
@leg_length_option
@engine_options
@reader_options
def stream(recording: Path | None, demo: bool, send: tuple[str, ...], multicast: str, data_port: int | None, interface: str, rate: float, idle_s: float, realtime: bool, as_json: bool, leg_m: float | None, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, **read) -> None:
    """Replay RECORDING (Motive CSV, BVH, AMC, TRC or C3D) as a live stream and print mode changes;
    or, with natnet://HOST[:PORT], classify OptiTrack's live stream."""
    from ..runtime.replay import replay
    from ..sinks import ConsoleSink, JsonLinesSink, UdpSink
    from ..sources import open_source

    if demo == (recording is not None):
        raise click.UsageError("give a RECORDING or --demo")
    if recording is None:
        from ..simulate import demo_path

        recording = demo_path()
    live = str(recording).startswith("natnet:")
    if live:
        names = {k: read[k] for k in ("base", "left", "right") if read[k]}
        source = open_source(recording, data_port=data_port, multicast=None if multicast == "none" else multicast, local=interface, idle_s=idle_s, rate_hz=rate, **names)
        realtime = False  # live frames arrive at their own pace
    else:
        source = open_source(recording, **reader_options_for(recording, read))
    if demo and not as_json:
        pace = f"plays in real time ({source.expected_duration_s:.0f} s; --fast runs it at once)" if realtime else "run as fast as possible"
        click.echo(f"demo: a SIMULATED take ({recording}), {pace}")
    classifier = _classifier(source, model, engine, threads, hold, hop, leg_m)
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
@click.argument("paths", nargs=-1, required=True)
@click.option("-o", "--output", type=click.Path(path_type=Path), help="One recording: the CSV of per-frame predictions. Several, a folder or a glob (quoted): the output folder, one CSV per input (NAME.modes.csv) and summary.csv.")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), callback=_output_file, help="One recording: draw the modes over time and the probabilities beneath (PNG, SVG or PDF; needs matplotlib).")
@click.option("--labels", "labels_path", type=click.Path(dir_okay=False, exists=True, path_type=Path), help="--plot: the truth to draw beside the modes (default: RECORDING's .labels.csv when there is one).")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Several recordings: worker processes on this machine.")
@click.option("--ray", "ray_address", help="Several recordings: run them as Ray tasks, on 'local' (a cluster started on this machine, loopback only) or a cluster's address ('auto', ray://HOST:10001). The output folder must be shared by every node. Needs gaitrt[ray].")
@click.option("--resume/--no-resume", default=True, show_default=True, help="Several recordings: skip those whose output is finished and up to date.")
@click.option("--progress/--no-progress", default=None, help="Progress bars on stderr (default: when it is a terminal).")
@leg_length_option
@engine_options
@reader_options
def classify(paths: tuple[str, ...], output: Path | None, plot: Path | None, labels_path: Path | None, jobs: int, ray_address: str | None, resume: bool, progress: bool | None, leg_m: float | None, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, **read) -> None:
    """Classify every frame of a recording (PATH) or of many (several PATHs, folders, globs);
    write t, the reported mode, validity and the class probabilities as CSV (the mode follows
    the probabilities by --hold model frames: the hysteresis), and/or draw them (--plot).
    The streaming model runs over many frames per call (its offline graph): the same answers
    as frame by frame, faster."""
    one = len(paths) == 1 and not Path(paths[0]).is_dir() and not any(ch in paths[0] for ch in "*?[")  # a file, or a missing one the reader names
    single = one and not (output is not None and (output.is_dir() or str(output).endswith("/"))) and jobs == 1 and ray_address is None
    if single:
        _classify_one(Path(paths[0]), output, plot, labels_path, model, engine, threads, hold, hop, read, leg_m)
        return
    if output is None:
        raise click.UsageError("several recordings: give the output folder, -o FOLDER")
    if leg_m is not None:
        raise click.UsageError("--leg-length calibrates one person: give one PATH")
    if plot is not None or labels_path is not None:
        raise click.UsageError("--plot and --labels draw one recording; give one PATH")
    _classify_many(paths, output, jobs, ray_address, resume, sys.stderr.isatty() if progress is None else progress, model, engine, threads, hold, hop, read)


def _classify_one(recording: Path, output: Path | None, plot: Path | None, labels_path: Path | None, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, read: dict, leg_m: float | None = None) -> None:
    from contextlib import ExitStack
    from typing import Callable

    from ..runtime import Prediction

    from ..runtime.replay import replay
    from ..sinks import CsvSink
    from ..sinks.timeline import TimelineSink, _pyplot
    from ..sources import open_file

    if output is None and plot is None:
        raise click.UsageError("give -o FILE.csv, --plot FILE.png, or both")
    if output is not None and not output.parent.is_dir():
        raise click.BadParameter(f"the folder {str(output.parent)!r} does not exist", param_hint="'-o' / '--output'")
    if plot is not None:
        _pyplot()  # a missing matplotlib is said now, not after the whole classification
    source = open_file(recording, **reader_options_for(recording, read))
    classifier = _classifier(source, model, engine, threads, hold, hop, leg_m)
    timeline = TimelineSink(classifier.classes)
    with ExitStack() as files:
        sinks: list[Callable[[Prediction], None]] = [timeline] if plot is not None else []
        if output is not None:
            sinks.append(CsvSink(files.enter_context(open(output, "w", newline="")), classifier.classes))
        summary = replay(source.frames(), classifier, realtime=False, sinks=sinks, batched=True)
    if output is not None:
        click.echo(f"wrote {output}: {summary['frames']} frames")
    if plot is not None:
        from ..labels import read_labels

        beside = recording.with_suffix(".labels.csv")
        labels_path = labels_path or (beside if beside.is_file() else None)
        truth = read_labels(labels_path, np.array(timeline.t)) if labels_path is not None else None
        timeline.plot(plot, truth, title=f"{recording.name}: {summary['engine']} engine" + (f", truth from {labels_path.name}" if labels_path else ""))
        click.echo(f"wrote {plot}" + (f" (truth: {labels_path})" if labels_path else ""))


def _classify_many(paths: tuple[str, ...], outdir: Path, jobs: int, ray_address: str | None, resume: bool, progress: bool, model: Path | None, engine: str | None, threads: int, hold: int, hop: int, read: dict) -> None:
    from ..archive import JobSettings, expand_inputs, plan_jobs, run_local, write_summary
    from ..archive.summary import summary_lines
    from ..model import select_model

    if outdir.exists() and not outdir.is_dir():
        raise click.BadParameter(f"{str(outdir)!r} is a file; several recordings need an output folder", param_hint="'-o' / '--output'")
    settings = JobSettings(model=None if model is None else str(model.resolve()), engine=engine, hold=hold, hop=hop, threads=threads, read={k: (str(v) if isinstance(v, Path) else v) for k, v in read.items() if v is not None})
    select_model(settings.model, engine)  # a bad model or engine is said once, before any file
    inputs = expand_inputs(list(paths), exclude=outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    planned = plan_jobs(inputs, outdir.resolve(), settings)
    try:
        if ray_address is not None:
            from ..archive.ray_tasks import run_ray

            rows = run_ray(planned, ray_address, workers=jobs, resume=resume, progress=progress)
        else:
            rows = run_local(planned, jobs, resume=resume, progress=progress)
    except KeyboardInterrupt:
        click.echo(f"gaitrt: interrupted; the finished outputs in {outdir} are kept, and the same command resumes", err=True)
        sys.exit(EXIT_INTERRUPTED)
    table = write_summary(rows, outdir)
    for line in summary_lines(rows):
        click.echo(line)
    click.echo(f"wrote {table}")
    failed = [r for r in rows if r["status"] == "failed"]
    for r in failed:
        click.echo(f"gaitrt: error: {r['error']}", err=True)
    if failed:
        sys.exit(EXIT_FAILED_RUN)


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

    from ..features import live_config
    from ..model import select_model
    from ..runtime import Classifier
    from ..serve.senders import Limits
    from ..serve.server import FrameServer
    from ..sinks import UdpSink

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

