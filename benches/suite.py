"""The benchmark suite: one command, a JSON file and a Markdown report with figures.

    python benches/suite.py [--quick] [--runs DIR] [--classical DIR]
    python benches/suite.py --delay-only [--delay-model MODEL [--holds 1,12,24,48]]

1. Per-frame latency (p50, p99, p99.9, max) after warm-up, end to end for each engine
   (window, streaming, classical) and the naive window-every-frame run, with 1 and 2
   threads, as fractions of the 120 Hz and 240 Hz budgets, beside the second reference's
   89 ms per recognition; features alone and inference alone.
2. Mode-switch detection delay: joined real clips (below) and the SIMULATED walker's exact
   switches; median and p90 in ms beside the literature's 300 to 650 ms; false switches per
   minute, and on the joined clips which source clip and which misread each false switch was
   (`false_switches_by_clip` in the JSON), and what the first 1.5 s after each kind of switch are read as
   (`first_1_5_s_read_as`: a walk from standing read as jogging is a robot told to jog). `--holds` gives them for each hysteresis hold (a model's probabilities once, the
   runtime's tracker replayed with each hold): how many false switches are flicker that a
   longer hold removes, and what each frame of hold costs in delay.
3. Accuracy: the tables of `gaitrt train` (runs folder) and of the classical baseline.
4. `classify` throughput (frames/s), start-up time, peak memory.
5. Figures: latency histograms, the shipped model's confusion matrix, delay distribution.

Joined clips: a real clip of one mode followed by a real clip of another (stand -> walk,
walk -> jog, jog -> stand, ...), joined by `gaitrt.joins` (the second turned and moved so that
its pelvis and heading continue the first's, every body blended over 0.4 s, so nothing
jumps at the seam; the true switch is the blend's start). A blend is quicker than most real
transitions; the SIMULATED switches (smooth by construction) are given beside them.

Published baselines, cited (not measured here): 89 ms per recognition for the best classical
real-time recognizer (weighted KNN, the second reference); 300 to 650 ms detection delay in
the literature it cites.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from pathlib import Path

import numpy as np

import gaitrt
from _common import DATA, RESULTS, machine, model_file, write
from bench_runtime import end_to_end, features_alone, inference_alone
from gaitrt.features import FEATURE_NAMES, recording_features
from gaitrt.frames import recording_frames
from gaitrt.joins import join, join_labels
from gaitrt.labels import UNLABELLED
from gaitrt.model import BUNDLED, bundled_model_path, load_model
from gaitrt.runtime import Classifier
from gaitrt.runtime.events import DEFAULT_HOLD, ModeTracker
from gaitrt.simulate import Realism, simulate
from switch_scores import kinds_text, reads_text, scored_delays

PUBLISHED = {"classical_recognition_ms": 89.0, "literature_delay_ms": [300.0, 650.0]}
ENGINES = BUNDLED
SUPPORT_PHASE = FEATURE_NAMES.index("support_phase")


# --- detection delay (the measures: switch_scores.py) --------------------------------

def run_delays(engine: str, recs: list[tuple[gaitrt.Recording, np.ndarray]], path: Path | None = None) -> dict:
    model = load_model(path or bundled_model_path(ENGINES[engine]))
    modes, classes, phases = [], [], []
    for rec, _ in recs:
        c = Classifier.for_recording(rec, model)  # the default hysteresis, as the command line
        modes.append([c.push_frame(f).mode for f in recording_frames(rec)])
        phases.append(recording_features(rec, c.config)[0][:, SUPPORT_PHASE])  # the feet as the model's extractor sees them
        classes = c.classes
    return scored_delays(recs, modes, classes, phases)


def run_hold_sweep(recs: list[tuple[gaitrt.Recording, np.ndarray]], path: Path, holds: list[int]) -> dict:
    """`run_delays` of one model for each hysteresis in `holds`: the probabilities of one run
    (hold 1) fed again to the runtime's own `ModeTracker` with each hold, which is what a
    classifier with that hold reports (a recording at the model's rate: one tick a frame)."""
    model = load_model(path)
    traces, classes = [], []
    for rec, _ in recs:
        c = Classifier.for_recording(rec, model, hold=1)
        predictions = [c.push_frame(f) for f in recording_frames(rec)]
        if any(p.steps > 1 for p in predictions):
            raise ValueError("the hold sweep replays one model tick per input frame; resample the recording to the model's rate")
        traces.append(predictions)
        classes = c.classes
    out = {}
    for hold in holds:
        modes = []
        for predictions in traces:
            tracker = ModeTracker(classes, hold)
            modes.append([])
            for p in predictions:
                if p.steps:
                    tracker.update(p.t, p.probabilities, p.valid)
                modes[-1].append(tracker.mode)
        out[hold] = scored_delays(recs, modes, classes)
    return out


def joined_real(quick: bool) -> list[tuple[gaitrt.Recording, np.ndarray]]:
    """Pairs of real clips of different modes, joined, with per-frame truth from the labeller."""
    from gaitrt.labelling import read_manifest

    by_label: dict[str, list] = {}
    for e in read_manifest(DATA):
        if e.label in ("stand", "walk", "jog") and e.source == "bandai_namco_motiondataset" and e.direction in ("upper_body_gesture", "forward"):
            by_label.setdefault(e.label, []).append(e)
    pairs = [("stand", "walk"), ("walk", "jog"), ("jog", "walk"), ("walk", "stand"), ("stand", "jog"), ("jog", "stand")]
    rng = np.random.default_rng(0)
    return [labelled_join(*(by_label[x][rng.integers(len(by_label[x]))] for x in (a_label, b_label))) for a_label, b_label in pairs * (1 if quick else 5)]


def labelled_join(a_entry, b_entry, rate_hz: float = 120.0) -> tuple[gaitrt.Recording, np.ndarray]:
    """Two manifest clips joined (`gaitrt.joins`), the truth the labeller's per frame (as every
    accuracy figure's), the blend labelled as what follows it (as `bench_switching.py`)."""
    from gaitrt.labelling import label_entry_on_clock

    (a, la), (b, lb) = label_entry_on_clock(a_entry, rate_hz), label_entry_on_clock(b_entry, rate_hz)
    rec, seam = join(a, b)  # the switch is at the seam, where the blend into b starts
    rec.metadata.update(clips=[a_entry.path.name, b_entry.path.name], seam_frame=seam.a_end)  # for false_switches_by_clip
    first = seam.b_start + seam.blend_frames
    return rec, join_labels(la, lb, seam, lb[first] if first < len(lb) else UNLABELLED)


def simulated_switches(quick: bool) -> list[tuple[gaitrt.Recording, np.ndarray]]:
    script = "stand 4s, walk 6s, jog 6s, walk 5s, stand 4s, squat 5s, stand 4s" if quick else "stand 4s, walk 8s, jog 6s, walk 6s, stand 5s, squat 6s, stand 4s, jog 6s, stand 5s, walk 8s, stand 4s"
    out = []
    for seed in range(1 if quick else 4):
        rec, labels = simulate(script, rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=seed), heading_deg=None)
        labels = np.array(["quasi-static" if x == "squat" else x for x in labels], dtype=object)
        out.append((rec, labels))
    return out


def _latency_row(r: dict, engine: str, rate: float, threads: int, naive: dict) -> dict:
    """An end-to-end latency summary set beside the budgets, the naive run and the 89 ms."""
    r.update(what="end to end", engine=engine, rate_hz=rate, threads=threads, p99_of_120hz_budget=r["p99_ms"] / (1e3 / 120), p99_of_240hz_budget=r["p99_ms"] / (1e3 / 240), p99_vs_naive=r["p99_ms"] / naive["p99_ms"], p99_vs_89ms=r["p99_ms"] / PUBLISHED["classical_recognition_ms"])
    print(f"latency {rate:g} Hz, {threads} thread(s), {engine:38s}: p50 {r['p50_ms']:.3f}  p99 {r['p99_ms']:.3f}  p99.9 {r['p999_ms']:.3f}  max {r['max_ms']:.3f} ms, misses {r['misses']}")
    return r


# --- figures -----------------------------------------------------------------------------

def figures(results: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made = []
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for name, r in results["latency_samples"].items():
        ax.hist(np.array(r) * 1e3, bins=80, histtype="step", label=name, log=True)
    ax.axvline(1e3 / 240, color="k", ls="--", lw=0.8, label="240 Hz budget")
    ax.set_xlabel("end-to-end latency per frame (ms)"), ax.set_ylabel("frames"), ax.legend(fontsize=7)
    fig.tight_layout(), fig.savefig(out / "latency_hist.png", dpi=120), plt.close(fig)
    made.append("latency_hist.png")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for key, r in results["delay"].items():
        if r["delays_ms"]:
            ax.hist(r["delays_ms"], bins=30, histtype="step", label=key)
    ax.axvspan(*PUBLISHED["literature_delay_ms"], color="grey", alpha=0.2, label="literature 300-650 ms")
    ax.set_xlabel("detection delay (ms)"), ax.set_ylabel("switches"), ax.legend(fontsize=7)
    fig.tight_layout(), fig.savefig(out / "delay_hist.png", dpi=120), plt.close(fig)
    made.append("delay_hist.png")
    return made


def _ms(value: float | None) -> str:
    return f"{value:.0f}" if value is not None else "-"


def run_all_delays(quick: bool, model: Path | None = None) -> dict:
    """The bundled engines' delays, or with `model` that file's alone (a leave-one-source-out
    fold's model that never saw Bandai, which the joined real clips are made of)."""
    out = {}
    sources = (("joined real clips", joined_real(quick)), ("SIMULATED switches", simulated_switches(quick)))
    for engine in ((load_model(model).kind,) if model else ("streaming", "window", "classical")):
        for source, recs in sources:
            r = run_delays(engine, recs, model)
            out[f"{engine}, {source}"] = r
            print(f"delay {engine:9s} {source:20s}: median {_ms(r['median_ms'])} ms, p90 {_ms(r['p90_ms'])} ms, {r['detected']}/{r['switches']} detected, {r['false_switches_per_min']:.2f} false switches/min")
            print("      first 1.5 s after each kind of switch read as: " + reads_text(r))
            print("      median by kind: " + kinds_text(r["by_kind"]))
            feet = r["from_feet"]
            print(f"      from where the feet show it ({feet['n']} switches): median {_ms(feet['median_ms'])} ms, p90 {_ms(feet['p90_ms'])} ms; " + kinds_text(feet["by_kind"]))
            if r.get("false_switches_by_clip"):
                print("      most false switches: " + ", ".join(f"{key} ({n})" for key, n in list(r["false_switches_by_clip"].items())[:4]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="seconds: short streams, one setting each (CI)")
    ap.add_argument("--runs", type=Path, help="a `gaitrt train` output folder with table.json")
    ap.add_argument("--classical", type=Path, help="the classical baseline's folder with classical.json")
    ap.add_argument("--paper", type=Path, help="a folder with the paper-size gaitrt-window.onnx and gaitrt-streaming.onnx, timed beside the shipped ones")
    ap.add_argument("--delay-only", action="store_true", help="only the detection delays (results/delay.json)")
    ap.add_argument("--delay-model", type=model_file, help="with --delay-only: this model's delays instead of the bundled ones' (results/delay-model.json)")
    ap.add_argument("--holds", type=lambda v: [int(x) for x in v.split(",")], help=f"with --delay-model: the delays and false switches with each of these hysteresis holds, e.g. 1,{DEFAULT_HOLD},24,48 (results/delay-holds.json)")
    args = ap.parse_args()
    if args.holds:
        if not args.delay_model:
            ap.error("--holds needs --delay-model")
        sweep = {}
        for source, recs in (("joined real clips", joined_real(args.quick)), ("SIMULATED switches", simulated_switches(args.quick))):
            for hold, r in run_hold_sweep(recs, args.delay_model, args.holds).items():
                sweep[f"hold {hold}, {source}"] = r
                print(f"hold {hold:3d} {source:20s}: median {_ms(r['median_ms'])} ms, p90 {_ms(r['p90_ms'])} ms, {r['detected']}/{r['switches']} detected, {r['false_switches_per_min']:.2f} false switches/min")
        print(f"wrote {write('delay-holds' + ('-quick' if args.quick else ''), {'model': str(args.delay_model), 'holds': args.holds, 'delay': sweep})}")
        return
    if args.delay_only:
        delay = run_all_delays(args.quick, args.delay_model)
        name = "delay-model" if args.delay_model else "delay"
        print(f"wrote {write(name + ('-quick' if args.quick else ''), {'model': str(args.delay_model or 'bundled'), 'delay': delay})}")
        return
    out = RESULTS / ("suite_quick" if args.quick else "suite")
    out.mkdir(parents=True, exist_ok=True)
    results: dict = {"machine": machine(), "published": PUBLISHED, "quick": args.quick}

    # 1. latency
    script = "stand 2s, walk 4s, jog 3s" if args.quick else "stand 3s, walk 10s, jog 8s, turn-left 5s, walk 6s, stairs-up 5s, stand 3s, walk 10s"
    latency, samples = [], {}
    for rate in ([240.0] if args.quick else [120.0, 240.0]):
        rec, _ = simulate(script, rate_hz=rate, realism=Realism(noise_mm=1.0, seed=2), heading_deg=None)
        latency.append({"what": "features alone", "rate_hz": rate, **features_alone(rec)})
        for threads in ([1] if args.quick else [1, 2]):
            engines = {"naive (window every frame)": ("window", 1), "window": ("window", 10), "streaming": ("streaming", 1), "classical": ("classical", 1)}
            runs = {name: end_to_end(rec, bundled_model_path(ENGINES[engine]), threads, False, hop=hop) for name, (engine, hop) in engines.items()}
            for name, (r, seconds) in runs.items():
                latency.append(_latency_row(r, name, rate, threads, runs["naive (window every frame)"][0]))
                if rate == 240.0 and threads == 1:
                    samples[name] = seconds.tolist()
    for engine in ("window", "streaming"):
        latency.append({"what": "inference alone", "engine": engine, "threads": 1, **inference_alone(bundled_model_path(ENGINES[engine]), 1, False, 400 if args.quick else 2200)})
    if args.paper:  # the paper-size model (128/256/512): the engines at 240 Hz, one and two threads
        rec, _ = simulate(script, rate_hz=240.0, realism=Realism(noise_mm=1.0, seed=2), heading_deg=None)
        for threads in (1, 2):
            engines = {"paper-size naive (window every frame)": ("window", 1), "paper-size window": ("window", 10), "paper-size streaming": ("streaming", 1)}
            runs = {name: end_to_end(rec, args.paper / ENGINES[engine], threads, False, hop=hop)[0] for name, (engine, hop) in engines.items()}
            for name, r in runs.items():
                latency.append(_latency_row(r, name, 240.0, threads, runs["paper-size naive (window every frame)"]))
    results["latency"], results["latency_samples"] = latency, samples

    # 2. detection delay
    results["delay"] = run_all_delays(args.quick)

    # 3. accuracy (from the training and classical runs)
    if args.runs and (args.runs / "table.json").exists():
        results["accuracy"] = json.loads((args.runs / "table.json").read_text())
    if args.classical and (args.classical / "classical.json").exists():
        results["classical"] = json.loads((args.classical / "classical.json").read_text())

    # 4. throughput, start-up, memory
    rec, _ = simulate("walk 20s" if args.quick else "walk 120s", rate_hz=120.0)
    t0 = time.perf_counter()
    c = Classifier.for_recording(rec, bundled_model_path(ENGINES["streaming"]))
    c.warmup()
    startup = time.perf_counter() - t0
    t0 = time.perf_counter()
    for f in recording_frames(rec):
        c.push_frame(f)
    stepped = len(rec) / (time.perf_counter() - t0)
    c = Classifier.for_recording(rec, bundled_model_path(ENGINES["streaming"]))
    t0 = time.perf_counter()
    for _ in c.classify(recording_frames(rec)):  # as `gaitrt classify` runs: the offline graph
        pass
    results["throughput"] = {"classify_frames_per_s": len(rec) / (time.perf_counter() - t0), "stepped_frames_per_s": stepped, "startup_s": startup, "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    print(f"classify {results['throughput']['classify_frames_per_s']:.0f} frames/s (frame by frame {stepped:.0f}), start-up {startup * 1e3:.0f} ms, peak RSS {results['throughput']['peak_rss_mb']:.0f} MB")

    results["figures"] = figures(results, out)
    if args.runs:  # the shipped streaming model's confusion matrix, from its training run
        import shutil

        for run in ("streaming-from-tcn", "streaming"):
            png = args.runs / "recording" / run / "confusion.png"
            if png.exists():
                shutil.copy(png, out / "confusion_shipped.png")
                results["figures"].append("confusion_shipped.png")
                break
    del results["latency_samples"]
    write(str(out.relative_to(RESULTS) / "suite"), results)
    (out / "report.md").write_text(report(results))
    print(f"wrote {out / 'suite.json'} and {out / 'report.md'}")


def report(r: dict) -> str:
    m = r["machine"]
    lines = ["# gaitrt benchmark report", "", f"Machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}. onnxruntime: intra-op threads as listed, sequential execution, spinning off. {'QUICK run (CI): short streams, figures indicative only.' if r['quick'] else ''}", "",
             "## Per-frame latency (end to end: resampling, features, inference, mode tracking)", "", "| input | threads | engine | p50 ms | p99 ms | p99.9 ms | max ms | p99 / 240 Hz budget | p99 / naive | p99 / 89 ms |", "|---|---|---|---|---|---|---|---|---|---|"]
    for x in r["latency"]:
        if x["what"] == "end to end":
            lines.append(f"| {x['rate_hz']:g} Hz | {x['threads']} | {x['engine']} | {x['p50_ms']:.3f} | {x['p99_ms']:.3f} | {x['p999_ms']:.3f} | {x['max_ms']:.3f} | {x['p99_of_240hz_budget']:.3f} | {x['p99_vs_naive']:.3f} | {x['p99_vs_89ms']:.4f} |")
    for x in r["latency"]:
        if x["what"] != "end to end":
            lines.append(f"\n{x['what']} ({x.get('engine', '')} {x.get('rate_hz', '')}): p50 {x['p50_ms']:.4f} ms, p99 {x['p99_ms']:.4f} ms")
    lines += ["", "The classical engine's figure is per frame; the second reference's 89 ms is per recognition (published, not measured here).", "", "## Mode-switch detection delay", "", "| engine, source | switches | detected | median ms | p90 ms | false switches / min | from the feet: median ms | p90 ms |", "|---|---|---|---|---|---|---|---|"]
    for k, x in r["delay"].items():
        fmt = lambda v: "-" if v is None else f"{v:.0f}"  # noqa: E731
        feet = x.get("from_feet", {})
        lines.append(f"| {k} | {x['switches']} | {x['detected']} | {fmt(x['median_ms'])} | {fmt(x['p90_ms'])} | {x['false_switches_per_min']:.2f} | {fmt(feet.get('median_ms'))} | {fmt(feet.get('p90_ms'))} |")
    lines += ["", "Literature (published): 300 to 650 ms. The delay is from the truth's switch: joined real clips blend into the second clip over 0.4 s from it; the SIMULATED walker changes gait over half a second to a second after its script's switch. 'From the feet' times each switch from where the feet first show it (switch_scores.feet_onset: the first foot off after standing, the first flight after walking, the first double support after jogging, the start of half a second with both feet down), beside the truth's delay, which stays the figure.", ""]
    if "accuracy" in r:
        lines += ["## Accuracy (from `gaitrt train`)", "", "| split | model | accuracy | precision | recall | F1 | MCC |", "|---|---|---|---|---|---|---|"]
        for x in r["accuracy"].values():
            lines.append(f"| {x['split']}{' (LEAKY)' if x['leaky'] else ''} | {x['model']} | {x['accuracy']:.3f} | {x['precision']:.3f} | {x['recall']:.3f} | {x['f1']:.3f} | {x['mcc']:.3f} |")
        lines.append("")
    if "classical" in r:
        c = r["classical"]
        lines += ["## Classical baseline (test strides, recording-wise split)", "", "| model | accuracy | specificity | sensitivity | AUC | MCC |", "|---|---|---|---|---|---|"]
        for name, x in c["table1_all_parameters"].items():
            t = x["test"]
            lines.append(f"| {name} | {t['accuracy']:.3f} | {t['specificity']:.3f} | {t['sensitivity']:.3f} | {t['auc']:.3f} | {t['mcc']:.3f} |")
        lines.append("")
    t = r["throughput"]
    lines += ["## Offline", "", f"`classify` {t['classify_frames_per_s']:.0f} frames/s (the streaming model's offline graph, one thread; frame by frame {t.get('stepped_frames_per_s', float('nan')):.0f}); start-up {t['startup_s'] * 1e3:.0f} ms (model load and warm-up); peak RSS {t['peak_rss_mb']:.0f} MB.", "", "## Where gaitrt is behind", "",
              "- Detection delay on joined clips is longer than the literature's 300 to 650 ms whenever the median above exceeds 650 ms; the switch from jogging to walking is the slowest kind. The hysteresis adds 0.1 s; the 200-frame context is not what holds it (a 1.0 s window was slower: docs/experiments.md, 'A 1.0 s window').",
              "- The classical engine can only decide once per stride, and has no class for standing.", "", "Figures: " + ", ".join(r["figures"])]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
