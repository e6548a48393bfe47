"""The model card's sections on people the model never saw: the leave-one-group-out folds,
the default engine on them, other seeds, whole sources held out (bench_people's results in,
card lines out)."""

from __future__ import annotations

from .card_training import run_config


def people_table(people: dict, classes: list[str]) -> list[str]:
    lines = ["| held out (never trained on) | model | recordings | frames | frame macro-F1 | " + " | ".join(f"F1 {c}" for c in classes) + " | window macro-F1 |",
             "|---|---|---|---|---|" + "---|" * len(classes) + "---|"]
    for r in sorted(people.values(), key=lambda r: (r["split"] == "recording", r["split"])):
        f1 = " | ".join(f"{r['per_class_f1'][c]:.3f}" if c in r["per_class_f1"] else "-" for c in classes)
        held = "(beside it) the recording split: people on both sides" if r["split"] == "recording" else r["split"]
        lines.append(f"| {held} | {r['model']} | {r['recordings']} | {r['frames']:,} | **{r['macro_f1']:.3f}** | {f1} | {r['window_macro_f1']:.3f} |")
    return lines


def absent_text(folds: dict, classes: list[str]) -> str:
    """Which held-out sets lack which classes (the table's '-'), from the figures themselves."""
    absent = [f"{r['split']} no {', '.join(c for c in classes if c not in r['per_class_f1'])}" for r in logo_rows(folds)
              if any(c not in r["per_class_f1"] for c in classes)]
    return f" (a '-' is a class it does not hold: {'; '.join(absent)})" if absent else ""


def logo_rows(folds: dict) -> list[dict]:
    return [r for r in folds.values() if r["split"] != "recording"]


def verdict(folds: dict) -> str:
    logo = logo_rows(folds)
    if not logo:
        return ""
    met = [r for r in logo if r["macro_f1"] >= 0.90]
    worst = min(logo, key=lambda r: r["macro_f1"])
    return (f"**{len(met)} of {len(logo)} folds reach the wanted 0.90** (the weakest: {worst['split']}, {worst['macro_f1']:.3f}). Most HDM05 "
            "clips are shorter than one window, so their frames are a stream's cold start (an edge-padded window); held out whole, Bandai takes "
            "the bows (its only quasi-static frames, few once their still ends are standing) with it.")


def provenance_lines(folds: dict, window: dict, logo_config: str = "people_logo.toml", draw: int | None = None) -> list[str]:
    """Whose models the leave-one-group-out rows are: the shipped files' recipe trained once
    per fold without its group, not the shipped files (which trained on every group). `draw`:
    which shipping draw of the recipe the files are (the ones before it missed their rule)."""
    if not logo_rows(folds):
        return []
    seed = run_config(window, "train").get("seed")
    said = [f"seed {seed}"] if seed is not None else []
    if draw is not None and draw > 1:
        said.append(f"shipping draw {draw} of this recipe: the {draw - 1} before it each missed a bar of its rule, docs/shipping.md")
    drawn = f" ({'; '.join(said)})" if said else ""
    return [f"The rows are the shipped files' recipe (`{logo_config}`) trained once per fold without its group; the shipped files are "
            f"that recipe trained on the recording split's training part{drawn}, so they have seen every group."]


def seeds_lines(folds: dict, others: list[dict]) -> list[str]:
    """The same folds trained again with other seeds (bench_people results of each), beside
    the table's: how much of a fold's figure is the draw of one training."""
    mine = {r["split"]: r["macro_f1"] for r in logo_rows(folds)}
    if not mine or not others:
        return []
    runs = [{r["split"]: r["macro_f1"] for r in logo_rows(o["folds"]) if r["split"] in mine} for o in others]
    for r in runs:  # every fold, or the mean says nothing
        if set(r) != set(mine):
            raise ValueError(f"--other-seeds: a result lacks the folds {', '.join(sorted(set(mine) - set(r)))}")
    means = [sum(r.values()) / len(r) for r in runs]
    moves = max(abs(r[k] - mine[k]) for r in runs for k in mine)
    return [f"The same recipe trained again with {'another seed' if len(runs) == 1 else f'{len(runs)} other seeds'} (training and augmentation; "
            f"every fold retrained) scores a mean of {' and '.join(f'{m:.3f}' for m in means)} against this table's "
            f"{sum(mine.values()) / len(mine):.3f}; one fold moves by up to {moves:.3f} between trainings, so a change of a few hundredths "
            "in one training's figures is not a finding."]


def engine_lines(folds: dict, streaming: dict, untrained: bool = False, config: str = "people_streaming.toml") -> list[str]:
    """The default engine on the same people never seen: each fold's window file made a streaming
    model as the shipped one was (`untrained`: its weights exported as they are; else the streaming
    stage fine-tuned from it) and scored by the streaming engine (bench_people's results), beside
    the table's window files, since the default is what a user gets."""
    mine = {r["split"]: r for r in logo_rows(folds)}
    rows = {r["split"]: r for r in logo_rows(streaming) if r["split"] in mine}
    if not rows:
        return []
    made = (f"Each fold's window file run as a causal model, its weights not trained further (`{config}`: `epochs = 0`, as the "
            "shipped streaming file)" if untrained else f"The streaming stage fine-tuned from each fold's window file (`{config}`, the same seed)")
    lines = ["### The default engine on the same people", "",
             f"The table scores the window files; the default engine is the streaming one. {made} and scored with the streaming engine, frame macro-F1:", "",
             "| held out (never trained on) | window file | streaming file (the default engine) |", "|---|---|---|",
             *[f"| {k} | {mine[k]['macro_f1']:.3f} | **{r['macro_f1']:.3f}** |" for k, r in sorted(rows.items())]]
    if set(rows) == set(mine):  # a mean says something only over the same folds
        lines.append(f"| **mean** | {sum(r['macro_f1'] for r in mine.values()) / len(mine):.3f} | **{sum(r['macro_f1'] for r in rows.values()) / len(rows):.3f}** |")
    worse = [k for k, r in sorted(rows.items()) if r["macro_f1"] < mine[k]["macro_f1"] - 0.01]
    if worse:
        lines += ["", f"The streaming file reads people never seen worse than its window file where {', '.join(worse)} is held out."]
    return lines + [""]


def _other_seed_figures(held: dict, others: list[dict]) -> list[tuple[str, float, list[float]]]:
    """Per held-out source: its macro-F1 in the table and in each other seed's results that hold it."""
    rows = []
    for r in sorted(held.values(), key=lambda r: r["split"]):
        values = [o["macro_f1"] for other in others for o in other.get("folds", {}).values() if o.get("split") == r["split"] and o.get("model") == r["model"]]
        if values:
            rows.append((r["split"], r["macro_f1"], values))
    return rows


def sources_lines(sources: dict, classes: list[str], others: list[dict] = (), loso_config: str = "people_loso.toml") -> list[str]:
    """Whole sources held out (`loso_config`, bench_people's results): the nearest the shared
    recordings come to another lab's people, beside the fold table (the recipe's, not the shipped files'),
    with the same sources held out by trainings of other seeds where given (one draw moves by a tenth),
    and how much of each source's real frames a model that knows stairs reads as stairs."""
    held = {k: r for k, r in sources.items() if str(r.get("split", "")).startswith("source:")}
    if not held:
        return []
    lines = ["### Whole sources held out", "",
             f"Each source held out as a whole (`{loso_config}`: the shipped files' recipe trained once per source without it), the nearest "
             f"the shared recordings come to another lab's people{absent_text(held, classes)}:", "",
             *people_table(held, classes), ""]
    stairs = [(r["split"], r["read_as_stairs"]) for r in held.values() if r.get("read_as_stairs") is not None]
    if stairs:
        lines += ["Real frames of the held-out source read as stairs (none of them is on stairs): "
                  + ", ".join(f"{split} {share:.1%}" for split, share in stairs) + ".", ""]
    seeds = _other_seed_figures(held, others)
    if seeds:
        lines += ["The same sources held out by trainings with other seeds: " + "; ".join(
            f"{split} {' and '.join(f'{v:.3f}' for v in values)} (mean of all {len(values) + 1}: {(mine + sum(values)) / (len(values) + 1):.3f})"
            for split, mine, values in seeds) + ".", ""]
    if any(r["split"] == "source:hdm05_subset" for r in held.values()):
        lines += ["With HDM05 held out the training's only quasi-static work is Bandai's bows, so that row's quasi-static F1 says how far one "
                  "source's bows carry, not what a model of quasi-static work would do.", ""]
    return lines


def range_line(folds: dict) -> str:
    logo = logo_rows(folds)
    if not logo:
        return "- People never seen: not measured in this build."
    values = sorted(r["macro_f1"] for r in logo)
    return f"- People never seen: frame macro-F1 {values[0]:.2f} to {values[-1]:.2f} per leave-one-group-out fold (above)."
