"""Copy trained models into the package (`python/gaitrt/models/`) with a model card.

    python -m gaitrt_train.ship RUNS [--classical DIR] [--streaming RUN]

RUNS is a `gaitrt train` output folder; the honest recording-wise runs of the TCN (window
engine) and the streaming TCN are shipped, with the classical KNN from DIR when given.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import gaitrt

PACKAGE_MODELS = Path(__file__).resolve().parents[2] / "python" / "gaitrt" / "models"
SOURCES = """- Bandai-Namco-Research-Motiondataset 1 and 2 (BandaiNamcoResearchInc, GitHub), **CC BY-NC 4.0**:
  the models trained on it are for **non-commercial use only**.
- HDM05 motion capture database (Müller, Röder, Clausen, Eberhardt, Krüger, Weber; Univ. Bonn,
  TR CG-2007-2), free for research use."""


def card(runs: Path, classical: Path | None, streaming_run: str = "streaming") -> str:
    table = json.loads((runs / "table.json").read_text())
    honest = [m for m in table.values() if not m["leaky"]]
    leaky = [m for m in table.values() if m["leaky"]]
    window = json.loads((runs / "recording" / "tcn" / "metrics.json").read_text())
    stream = json.loads((runs / "recording" / streaming_run / "metrics.json").read_text())
    classes = list(window["per_class_f1"]) if window.get("per_class_f1") else []
    row = lambda m: f"| {m['model']} | {m['split']}{' (LEAKY)' if m['leaky'] else ''} | {m['train_loss']:.3f} | {m['val_loss']:.3f} | {m['accuracy']:.3f} | {m['precision']:.3f} | {m['recall']:.3f} | {m['f1']:.3f} | {m['mcc']:.3f} |"  # noqa: E731
    lines = [
        "# gaitrt bundled models", "",
        "| file | engine | architecture | parameters |", "|---|---|---|---|",
        f"| gaitrt-streaming.onnx | streaming (default) | causal TCN, channels {stream['architecture']['channels']}, kernel {stream['architecture']['kernel']}, causal SE and pooling over the last {stream['architecture']['context']} frames | {stream['parameters']:,} |",
        f"| gaitrt-window.onnx | window | the paper's TCN, channels {window['architecture']['channels']}, kernel {window['architecture']['kernel']}, window {window['architecture']['context']} | {window['parameters']:,} |",
    ]
    if classical is not None:
        lines.append("| gaitrt-classical.npz | classical | weighted KNN (k=10, 1/d^2) on GA-selected stride parameters | - |")
    lines += [
        "", f"Label set: {', '.join(classes)} (what the shared recordings support: no stairs or steps were available). "
        "Model rate 120 Hz (any input rate is resampled), window 200 frames (1.67 s), answers from 30 frames (0.25 s) of valid input. "
        f"Feature version {gaitrt.FEATURE_VERSION}.", "",
        "## Training data and licences", "", SOURCES, "",
        "Per-frame labels come from the rule-based labeller (`gaitrt label`, `gaitrt/labelling.py`) applied to the manifest's per-clip proposals. "
        "Kicks are left out; Bandai's dash joins jog.", "",
        "## Splits and figures", "",
        "Honest: recording-wise (70/15/15 of the recordings, stratified by class; no recording in two parts; "
        "HDM05 actors are not held out in this split). The paper's random split of overlapping windows leaks and is shown only as such.", "",
        "| model | split | train loss | val loss | accuracy | precision | recall | F1 | MCC |", "|---|---|---|---|---|---|---|---|---|",
        *[row(m) for m in honest], *[row(m) for m in leaky], "",
        "Test windows: 200-frame windows every 50 frames, never across clips, edge-padded at a clip's start; label by majority. "
        "The streaming TCN is read at each window's last frame with up to 200 earlier frames of its clip.", "",
        "## Known limitations (measured: `python benches/bench_confounds.py`, SIMULATED takes)", "",
        "- **Build**: the standing clips are nearly all Bandai performers (pelvis about 0.78 m above the ankles), the quasi-static clips nearly all "
        "HDM05 actors (0.8 to 1.0 m). The model partly separates standing from quasi-static work by build: a simulated person standing with the pelvis "
        "0.84 to 0.88 m high is `stand` (99%), at 0.96 to 1.00 m `quasi-static` (99%). The demo walker is built like the Bandai performers for this reason.",
        "- **Standing after moving**: every standing clip starts from standing, so still feet after steps were never seen: standing after walking is "
        "`stand` only about half the time, and after jogging it stays `walk`. Training on joined clips, or step metrics that return to zero "
        "while the feet stand still, would address both.",
        "- **Simulated squats** are read as `stand`: the quasi-static class is learned from HDM05's squats, bends and reaches, "
        "which differ from the walker's.", "",
        "## Why these", "",
        "The streaming TCN is the default engine: it meets the per-frame budget at 240 Hz input with one new column per layer per frame "
        "(see the README's runtime figures) and its honest accuracy is within a point of the window TCN's. "
        "Widths 32/64/128 (not the paper's 128/256/512) keep training on this 2-core machine to minutes per model and a frame's inference well under 1 ms.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", type=Path)
    ap.add_argument("--classical", type=Path)
    ap.add_argument("--streaming", default="streaming", help="the streaming run's folder under RUNS/recording")
    args = ap.parse_args()
    PACKAGE_MODELS.mkdir(parents=True, exist_ok=True)
    shutil.copy(args.runs / "recording" / "tcn" / "gaitrt-tcn.onnx", PACKAGE_MODELS / "gaitrt-window.onnx")
    shutil.copy(args.runs / "recording" / args.streaming / "gaitrt-streaming.onnx", PACKAGE_MODELS / "gaitrt-streaming.onnx")
    if args.classical:
        shutil.copy(args.classical / "gaitrt-classical.npz", PACKAGE_MODELS / "gaitrt-classical.npz")
    (PACKAGE_MODELS / "MODEL_CARD.md").write_text(card(args.runs, args.classical, args.streaming))
    print(f"shipped to {PACKAGE_MODELS}")


if __name__ == "__main__":
    main()
