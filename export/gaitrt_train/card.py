"""The model card (`python/gaitrt/models/MODEL_CARD.md`): its text made from a training
folder's results and the benchmarks' JSON (`gaitrt_train.ship` writes it beside the files it
copies). Pure: paths in, text out; a figure not measured says so instead of a number."""

from __future__ import annotations

import json
from pathlib import Path

import gaitrt

from gaitrt.labels import STAIRS_CLASSES as STAIRS

from .card_training import (balance_text, class_weight_text, contact_text, departures, extra_windows_text, head_and_inputs, jumps_in_place_text, mixed_trials_text, runs_that_walk_text, pace_text,
                            run_config, settings_line, starts_text, timing_text, weight_average_text)
from .card_people import absent_text, engine_lines, logo_rows, people_table, provenance_lines, range_line, seeds_lines, sources_lines, verdict
from .guards import JOINED, SIMULATED
from .metrics import loss_text

SOURCES = """- Bandai-Namco-Research-Motiondataset 1 and 2 (BandaiNamcoResearchInc, GitHub), **CC BY-NC 4.0**:
  the models trained on it are for **non-commercial use only**.
- HDM05 motion capture database (Müller, Röder, Clausen, Eberhardt, Krüger, Weber; Univ. Bonn,
  TR CG-2007-2), free for research use.
- CMU Graphics Lab Motion Capture Database, 20 subjects: "The data used in this project was obtained
  from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217." Free for research
  and commercial use."""


UNTRAINED_STREAM_WHY = (" The streaming file is the window file's weights run causally, not fine-tuned further as a streaming model: fine-tuning "
                        "read people of the labs in training a little better and a lab never seen worse, with more false switches "
                        "(the README's \"No streaming stage\", Rule R1 in docs/experiments.md).")


def _read(path: Path | None) -> dict:
    return json.loads(path.read_text()) if path is not None and path.exists() else {}


def _delay_line(delay: dict, delay_models: list[dict]) -> str:
    """The detection delays of `benches/suite.py --delay-only` (the shipped models) and with
    `--delay-model` (a fold's window or streaming model, whose held-out people the joined clips are)."""
    if not delay:
        return "- Detection delay: not measured for this build."
    d = delay["delay"]
    s = lambda k: f"{d[k]['median_ms'] / 1000:.2f} / {d[k]['p90_ms'] / 1000:.2f} s"  # noqa: E731
    line = "- Detection delay (`benches/suite.py --delay-only`, median / p90) on joined real Bandai clips: "
    for delay_model in delay_models:
        engine = next(e for e in ("window", "streaming") if f"{e}, joined real clips" in delay_model["delay"])
        m = delay_model["delay"][f"{engine}, joined real clips"]
        fold = Path(delay_model["model"]).parent.parent.name
        line += (f"with the {engine} model of the fold `{fold}` (people never seen) {m['median_ms'] / 1000:.2f} / {m['p90_ms'] / 1000:.2f} s{_from_feet(m)}, "
                 f"{m['false_switches_per_min']:.1f} false switches per minute; ")
    real, simulated = JOINED, SIMULATED
    return line + (f"the shipped streaming model, which trained on most of those recordings, {s(real)}{_from_feet(d[real])} and {d[real]['false_switches_per_min']:.2f} "
                   f"false switches per minute; on SIMULATED switches {s(simulated)}{_from_feet(d[simulated])} ({d[simulated]['detected']} of {d[simulated]['switches']} detected)."
                   + _feet_note(d[real], d[simulated]) + _onset_text(d[real], d[simulated]))


def _from_feet(r: dict) -> str:
    """The same delays timed from where the feet first show each switch (the suite's
    `from_feet`; results from before it lack it)."""
    feet = r.get("from_feet")
    if not feet or feet["median_ms"] is None:
        return ""
    return f" ({feet['median_ms'] / 1000:.2f} / {feet['p90_ms'] / 1000:.2f} s from where the feet show it)"


def _feet_note(real: dict, simulated: dict) -> str:
    """What the delays from the feet are, and the slowest kind of switch from there."""
    feet = [r.get("from_feet") for r in (real, simulated)]
    if not all(feet):
        return ""
    real_kinds, simulated_kinds = ({kind: x["median_ms"] for kind, x in f["by_kind"].items() if x["median_ms"] is not None} for f in feet)
    slowest = max(real_kinds, key=real_kinds.get)
    also = f", SIMULATED {simulated_kinds[slowest] / 1000:.2f} s" if slowest in simulated_kinds else ""
    return (" The delay runs from the truth's switch; the joined clips blend into the second clip over 0.4 s from it and the SIMULATED walker takes"
            " half a second to a second to change its gait, so each switch is also timed from where the feet first show it (the first foot off after"
            " standing, the first flight after walking, the first double support after jogging, the start of half a second with both feet down:"
            f" `switch_scores.feet_onset`); from there the slowest kind on the joined clips is {slowest} (median {real_kinds[slowest] / 1000:.2f} s{also}).")


def _onset_text(real: dict, simulated: dict) -> str:
    """How much of a walk's first 1.5 s from standing the streaming model reads as jogging
    (the suite's `first_1_5_s_read_as`; results from before it lack it): the median delay hides it."""
    kind = "stand -> walk"
    shares = [r.get("first_1_5_s_read_as", {}).get(kind) for r in (real, simulated)]
    if not all(shares):
        return ""
    jog = [sh.get("jog", 0.0) for sh in shares]
    text = " The first 1.5 s of a walk from standing are read as jogging on {:.0%} of frames (joined real clips) and {:.0%} (SIMULATED)".format(*jog)
    # the consequence only where there is one: at a few percent the robot does not jog off
    return text + (": a robot told to jog for a moment as its operator sets off." if max(jog) >= 0.05 else ".")


def _simulator_line(invariance: dict) -> str:
    """The SIMULATED walker's build sweep and scripts (`benches/bench_invariance.py`)."""
    if not invariance:
        return "- The SIMULATED walker: not measured for this build."
    span = lambda lo, hi: f"{lo:.0%}" if f"{lo:.0%}" == f"{hi:.0%}" else f"{lo:.0%} to {hi:.0%}"  # noqa: E731
    sweep = ", ".join(f"{c} {span(min(v.values()), max(v.values()))}" for c, v in invariance["build_sweep"].items())
    scripts = invariance["scripts"]
    builds = [v["agreement"] for k, v in scripts.items() if k.startswith("random build")]
    demo = scripts.get("demo walker", {}).get("agreement")
    return (f"- The SIMULATED walker (`benches/bench_invariance.py`), frames read as scripted at pelvis heights 0.75 to 1.05 m: {sweep}; "
            f"the demo script agrees on {demo:.0%} of answered frames, random builds (seeds 0 to 9) {span(min(builds), max(builds))}.")


_STAIRS_MADE = (
    "No real stairs recording was in training (none public could be obtained). The stairs and steps were made from the real level walks of "
    "the shared recordings (`gaitrt_train/stairs.py`, issue 15): each footfall after a level approach of 0.8 to 2 s lands on the next tread "
    "(risers 0.15 to 0.20 m, treads 0.25 to 0.32 m, {treads}; a third step-to-step), the swing foot lifted over the nosing or lowered onto "
    "the tread, the pelvis carried with the feet, the footfalls pressed to one tread apart, the time on the stairs 1.1 to 1.35 times slower; "
    "single steps 0.15 to 0.25 m onto or off a platform. Two staircases and one step per level walk {which}, then augmented like every take. "
    "Checked against published stair gait (`tests/test_stairs.py`: cadence 70 to 110 steps/min, stance 55 to 80% of the cycle, one riser per "
    "tread, the pelvis rising with them)."
)
STAIRS_METHODS = {  # by the stairs material a run was trained on (`[augment] stairs_material`)
    2: _STAIRS_MADE.format(treads="3 to 15 steps", which="(stairs material 2: 295 takes, Bandai's and CMU's straight walks; HDM05's are too short or curved)"),
    3: _STAIRS_MADE.format(treads="3 to 15 steps or as many as the walk has footfalls for, at least 3",
                           which="straight where the stairs are, a walk that turns back onto them cut there (stairs material 3: 543 takes, 442 from "
                                 "Bandai's walks and 101 from CMU's; HDM05's are too short)"),
}


def _stairs_method(metrics: dict) -> str:
    """How the run's stairs were made: its config's stairs material (runs from before the
    setting were trained on material 2)."""
    return STAIRS_METHODS[run_config(metrics, "augment").get("stairs_material", 2)]


def _stairs_lines(stairs: dict, metrics: dict) -> list[str]:
    """The stairs section: how the stairs of the run (`metrics`) were made, the held-out
    walkers' made stairs and the simulated ones (benches/bench_stairs.py)."""
    lines = ["## Stairs and steps (made from real walks: no real stairs recording in training)", "", _stairs_method(metrics), "",
             "Scored frame by frame through the runtime (`benches/bench_stairs.py`): stairs made with another seed from the walks each fold held out "
             "(people never seen in the leave-one-group-out folds; beside them the recording split, whose walkers may be in training), and the SIMULATED walker's scripted stairs and steps for 10 random builds. F1 over every frame of those takes "
             "(the walking before and after included); the delay runs from the first foot landing on a tread (simulated too: found on the feet, about 0.3 to 0.9 s after the script's switch) "
             "to the first frame reporting the class.", "",
             "| takes of | model | takes | " + " | ".join(f"F1 {c}" for c in STAIRS) + " | " + " | ".join(f"delay {c} (median s, missed)" for c in STAIRS) + " |",
             "|---|---|---|" + "---|" * 2 * len(STAIRS)]
    folds = sorted(stairs.get("held_out_walkers", {}).values(), key=lambda r: r["split"] == "recording")  # people never seen first
    rows = [("held-out recordings (recording split: people on both sides)" if r["split"] == "recording" else f"people never seen ({r['split']})", r) for r in folds]
    if "simulated" in stairs:
        rows.append(("SIMULATED walker, random builds", {**stairs["simulated"], "model": Path(stairs["simulated"]["model"]).name}))
    for name, r in rows:
        f1 = " | ".join(f"{r['per_class_f1'][c]:.3f}" if c in r["per_class_f1"] else "-" for c in STAIRS)
        d = r["first_step_delay_s"]
        delay = " | ".join((f"{d[c]['median']:.2f} ({d[c]['missed']})" if d[c]["median"] is not None else f"- ({d[c]['missed']})") if c in d else "-" for c in STAIRS)
        lines.append(f"| {name} | {r['model']} | {r['takes']} | {f1} | {delay} |")
    return lines + [""]


def _gait_lines(folds: dict, gait_folds: dict, kept: list[str]) -> list[str]:
    """The gait label set beside the stairs default: what it is, the comparison on the classes
    both know (leave-one-group-out, frame level, the two recipes' window files), and the
    figures it shipped with (`kept`, from its own card)."""
    by_split = {r["split"]: r for r in logo_rows(gait_folds)}
    pairs = [(s, by_split[s["split"]]) for s in logo_rows(folds) if s["split"] in by_split]
    lines = ["## The gait label set (`--label-set gait`), beside the default", "",
             "`gaitrt-gait-streaming.onnx` (+ `.offline.onnx`), `gaitrt-gait-window.onnx` and the classical baseline `gaitrt-classical.npz` know "
             "stand, walk, jog, quasi-static and jump only: the default before the stairs label set, unchanged. Choose them with `--label-set gait` "
             "(`gaitrt stream`, `classify`, `serve`) or `Classifier(label_set=\"gait\")`; `--engine classical` is theirs."]
    if pairs:
        mean = lambda rs: sum(r["macro_f1"] for r in rs) / len(rs)  # noqa: E731
        lines += ["", f"On the classes both know, people never seen (the folds above; each recipe's window files, frame level) the default scores "
                      f"**{mean([s for s, _ in pairs]):.3f}** macro-F1 on average against the gait files' recipe's **{mean([g for _, g in pairs]):.3f}** "
                      "(issue 15: the label set with the stairs becomes the default at no loss there):", "",
                  "| held out | default (stairs label set) | gait label set | real frames the default reads as stairs |", "|---|---|---|---|",
                  *[f"| {s['split']} | {s['macro_f1']:.3f} | {g['macro_f1']:.3f} | {s.get('read_as_stairs', float('nan')):.1%} |" for s, g in sorted(pairs, key=lambda p: p[0]["split"])]]
    return lines + ["", KEPT_GAIT_NOTE, "", *kept]


KEPT_GAIT_NOTE = "The figures below are the gait files' own, from the card they shipped with (their headings one level down)."
_GAIT_FILES = {"| gaitrt-streaming.onnx | streaming (default) |": "| gaitrt-gait-streaming.onnx | streaming, `--label-set gait` |",
               "| gaitrt-streaming.offline.onnx |": "| gaitrt-gait-streaming.offline.onnx |",
               "| gaitrt-window.onnx | window |": "| gaitrt-gait-window.onnx | window, `--label-set gait --engine window` |"}


def _kept_gait(previous_card: str) -> tuple[list[str], list[str]]:
    """The gait label set's rows of the file table and its figures, from the card its files
    shipped with (`--keep-gait`): a card whose default was the gait set (its default rows
    renamed, its headline sections one heading level down) or a card that already kept them."""
    if "## The gait label set" in previous_card:
        rows = [line for line in previous_card.splitlines() if line.startswith("| gaitrt-gait-")]
        kept = previous_card[previous_card.index(KEPT_GAIT_NOTE) + len(KEPT_GAIT_NOTE):previous_card.index("\n## ", previous_card.index("## The gait label set") + 1)]
        return rows, kept.strip("\n").splitlines() + [""]
    rows = [new + line[len(old):] for line in previous_card.splitlines() for old, new in _GAIT_FILES.items() if line.startswith(old)]
    start = previous_card.find("## Accuracy on people the model never saw")
    ends = [i for i in (previous_card.find(h, start) for h in ("## The stairs label set", "## Stairs and steps", "## Training data")) if i > start]
    if len(rows) != len(_GAIT_FILES) or start < 0 or not ends or "Label set: stand, walk, jog, quasi-static, jump" not in previous_card:
        raise ValueError("--keep-gait: the card given is not the card of a gait default (its file rows and headline sections)")
    return rows, ["#" + line if line.startswith("#") else line for line in previous_card[start:min(ends)].rstrip().splitlines()] + [""]


def card(runs: Path, classical: Path | None, streaming_run: str = "streaming", people: Path | None = None, stairs: Path | None = None, *,
         delay: Path | None = None, delay_model: tuple[Path, ...] = (), invariance: Path | None = None, other_seeds: tuple[Path, ...] = (),
         kept_gait: str | None = None, gait_people: Path | None = None, sources: Path | None = None, other_sources: tuple[Path, ...] = (),
         streaming_people: Path | None = None, draw: int | None = None) -> str:
    """The card of the default label set's files from `runs`; `kept_gait`: the card the gait
    label set's files shipped with, kept beside a stairs default (`gait_people`: its recipe's
    folds, for the comparison on the classes both know); `draw`: which shipping draw of its
    recipe the files are."""
    table = json.loads((runs / "table.json").read_text())
    honest = [m for m in table.values() if not m["leaky"]]
    leaky = [m for m in table.values() if m["leaky"]]
    window = json.loads((runs / "recording" / "tcn" / "metrics.json").read_text())
    stream = json.loads((runs / "recording" / streaming_run / "metrics.json").read_text())
    untrained_stream = run_config(stream, "train").get("epochs") == 0  # the window weights as they are (Rule R1)
    as_trained = "; the window file's weights, not trained further" if untrained_stream else ""
    classes = list(window["per_class_f1"]) if window.get("per_class_f1") else []
    row = lambda m: f"| {m['model']} | {m['split']}{' (LEAKY)' if m['leaky'] else ''} | {loss_text(m['train_loss'])} | {loss_text(m['val_loss'])} | {m['accuracy']:.3f} | {m['precision']:.3f} | {m['recall']:.3f} | {m['f1']:.3f} | {m['mcc']:.3f} |"  # noqa: E731
    folds = json.loads(people.read_text())["folds"] if people is not None and people.exists() else {}
    scored = [c for c in classes if any(c in r["per_class_f1"] for r in folds.values())] or classes  # no real recording climbs: no stairs columns
    climbs = set(STAIRS) <= set(classes)
    if kept_gait is not None and not climbs:
        raise ValueError("--keep-gait: the gait label set is kept beside a default that knows the stairs, not beside another gait default")
    kept_rows, kept_sections = _kept_gait(kept_gait) if kept_gait is not None else ([], [])
    stairs_result = json.loads(stairs.read_text()) if climbs and stairs is not None and stairs.exists() else {}
    if climbs:
        beside = "; the `gait` label set beside it has the first five only (below)" if kept_gait is not None else ""
        label_set = (f"Label set: {', '.join(classes)} (the four stairs classes learned from stairs made from real level walks: **no real stairs recording "
                     f"was in training**, below){beside}. ")
    else:
        label_set = f"Label set: {', '.join(classes)} (what the shared recordings support: no stairs or steps were available). "
    lines = [
        "# gaitrt bundled models", "",
        "| file | engine | architecture | parameters |", "|---|---|---|---|",
        f"| gaitrt-streaming.onnx | streaming (default) | causal TCN, channels {stream['architecture']['channels']}, kernel {stream['architecture']['kernel']}, causal SE and pooling over the last {stream['architecture']['context']} frames{head_and_inputs(stream)}{as_trained} | {stream['parameters']:,} |",
        "| gaitrt-streaming.offline.onnx | (the streaming model's offline graph: `Classifier.classify`, `gaitrt classify`) | the same weights over many frames per call, its state carried across calls; tied to the streaming file by the weights' SHA-256 | (the same) |",
        f"| gaitrt-window.onnx | window | the paper's TCN, channels {window['architecture']['channels']}, kernel {window['architecture']['kernel']}, window {window['architecture']['context']}{head_and_inputs(window)} | {window['parameters']:,} |",
    ]
    lines += kept_rows
    if classical is not None:
        five = ", the gait label set's five classes" if climbs else ""
        lines.append(f"| gaitrt-classical.npz | classical | weighted KNN (k=10, 1/d^2) on GA-selected stride parameters{five} | - |")
    lines += [
        "", label_set + timing_text(stream) + " "
        f"Feature version {gaitrt.FEATURE_VERSION}, in **body units** (`FeatureConfig(units=\"body\")`, recorded in the file and applied by the runtime): "
        "lengths over a leg length that the stream itself gives (the pelvis height over the feet, followed up fast and down only slowly while upright), "
        "speeds over sqrt(g L), rates times sqrt(L / g), accelerations over g, the feet's height below the base as a share of that leg and their "
        "fore-aft position from a running posture baseline (Hof 1996). A tall and a short person, or a waist body on a belt and at the hip joint, "
        "give (nearly) the same inputs; no calibration step.", "",
        "## Accuracy on people the model never saw (the headline)", "",
        "Leave-one-group-out: each HDM05 actor, the Bandai source as a whole, CMU's subjects in two halves; the model of each row never saw "
        "any recording of the held-out people (nor any augmented or joined take made from them). Scored frame by frame through the runtime "
        "(`benches/bench_people.py`: window engine, hop 10, the command line's hysteresis of 12 frames) against the rule-based labels; "
        f"macro-F1 over the classes each test set holds{absent_text(folds, scored)}.", "",
        *(people_table(folds, scored) if folds else ["(not measured in this build)"]), "",
        verdict(folds), *provenance_lines(folds, window, "people_stairs_logo.toml" if climbs else "people_logo.toml", draw), *seeds_lines(folds, [json.loads(o.read_text()) for o in other_seeds]),
        "Confusion matrices per fold: `docs/figures/` in the repository.", "",
        *engine_lines(folds, _read(streaming_people).get("folds", {}), untrained_stream, "people_stairs_streaming.toml" if climbs else "people_streaming.toml"),
        *sources_lines(_read(sources).get("folds", {}), scored, [_read(o) for o in other_sources], "people_stairs_loso.toml" if climbs else "people_loso.toml"),
        *(_stairs_lines(stairs_result, window) if climbs else []),
        *(_gait_lines(folds, _read(gait_people).get("folds", {}), kept_sections) if kept_gait is not None else []),
        "## Training data and licences", "", SOURCES, "",
        "Per-frame labels come from the rule-based labeller (`gaitrt label`, `gaitrt/labelling.py`) applied to the manifests' per-clip proposals "
        f"({mixed_trials_text(window)}; kicks are left out; Bandai's dash joins jog; the still start and end of walks, jogs and jumps are `stand`; "
        "in jump trials the figures below count only the jump itself as `jump`, from 0.2 s before take-off to 0.3 s after landing (the "
        "flight: both feet off the ground, found with the extractor's default contact thresholds), the crouch, walk-up and recovery left out; "
        "in quasi-static clips, where the pelvis stands still, upright and level before, after or while reaching or aiming, too: three rigid "
        "bodies cannot tell that from Bandai's standing gestures" + jumps_in_place_text(window) + runs_that_walk_text(window) + ").", "",
        "Training material (`export/configs/" + ("people_stairs.toml`, extending `people.toml`: the made stairs and steps above, and " if climbs else "people.toml`): ") + "every labelled real recording; joined takes of one performer's clips (8 per performer: "
        "stand, walk, jog, quasi-static, jump in random order, continuous in position and heading, `gaitrt/joins.py`); " + starts_text(window) + extra_windows_text(window) + "two augmented copies of "
        "every take, real, joined and made (`gaitrt_train/augment.py`: body scale 0.8 to 1.25 dynamically similar, waist body -5 to +15 cm vertical "
        "and ±5 cm fore-aft, the foot body anywhere from behind the heel to mid-foot, a random heading, " + pace_text(window) + ", "
        "a quarter of the copies played backwards (backward walks), half of them mirrored (the feet swapped: no class has a side, the sources' "
        "turns and side steps do), input rate 30 to 240 Hz, "
        "noise up to 2 mm, short occlusion gaps" + contact_text(window) + ")." + weight_average_text(window) + balance_text(window) + class_weight_text(window), "",
        f"Extractor settings: {settings_line()}", "",
        "## Window-level tables", "",
        "| model | split | train loss | val loss | accuracy | precision | recall | F1 | MCC |", "|---|---|---|---|---|---|---|---|---|",
        *[row(m) for m in honest], *[row(m) for m in leaky], "",
        "Test windows: 200-frame windows every 50 frames of the held-out real recordings, never across clips, edge-padded at a clip's start; "
        "labelled by their last frame (the mode now, what the runtime reports per frame). The recording split (70/15/15 of the recordings, stratified by class) keeps a recording on one side but not a person: "
        "it is shown beside the leave-one-group-out figures, not instead of them. The paper's random split of overlapping windows leaks and is "
        "shown only as such.", "",
        "## Known limitations", "",
        range_line(folds),
        _delay_line(_read(delay), [_read(m) for m in delay_model]),
        _simulator_line(_read(invariance)),
        "- Jumping is scarce (0.3 minutes of labelled frames, HDM05's single hops and a few CMU jumps): its F1 is the weakest and varies most between folds.",
        "- Standing is mostly Bandai's performers gesturing; HDM05 gives a few seconds per actor, CMU a few standing starts and ends.",
        "- The leg estimate starts from the first frames: a stream that starts crouched reads its crouch as upright until the person stands once, "
        "unless the person's leg is given (`--leg-length`, `Classifier.calibrate`).",
        "- Body units scale lengths and speeds, not the window: a 200-frame window is 1.67 s for everyone (a taller person's slower cadence is left to the augmentation).",
        ("- Stairs and steps were learned from stairs made from level walks (above), never from a real climb: real stairs (a handrail, a landing "
         "turn, a child's or an older person's gait, a foot body that hides the riser) may read otherwise until real recordings are trained on."
         if climbs else "- No stairs or steps in the label set (no public recordings of them were available)."), "",
        "## Why these", "",
        "The streaming TCN is the default engine: it meets the per-frame budget at 240 Hz input with one new column per layer per frame "
        "(see the README's runtime figures). Widths 32/64/128 (not the paper's 128/256/512) keep training on this 2-core machine to minutes per "
        "model and a frame's inference well under 1 ms." + departures(stream) + (UNTRAINED_STREAM_WHY if untrained_stream else ""),
    ]
    return "\n".join(lines) + "\n"
