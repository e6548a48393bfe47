"""Shipping trained models (gaitrt-train): the model card says which label sets ship, whether
stairs were learned and from what, and compares a set shipped beside the default with it."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch")  # gaitrt_train is installed with the training extra

from gaitrt_train.card import card  # noqa: E402

GAIT = ["stand", "walk"]
STAIRS = ["stairs-up", "stairs-down", "step-up", "step-down"]


def _runs(folder, classes, **more):
    """A training folder as `card` reads it: the recording split's window and streaming runs."""
    run = {**more, "model": "TCN", "split": "recording", "leaky": False, **dict.fromkeys(("train_loss", "val_loss", "accuracy", "precision", "recall", "f1", "mcc"), 0.5),
           "per_class_f1": dict.fromkeys(classes, 0.5), "architecture": {"channels": [8, 16], "kernel": 7, "context": 200}, "parameters": 10}
    for name in ("tcn", "streaming"):
        (folder / "recording" / name).mkdir(parents=True)
        (folder / "recording" / name / "metrics.json").write_text(json.dumps(run))
    (folder / "table.json").write_text(json.dumps({"recording/tcn": run}))
    return folder


@pytest.mark.parametrize("classes", [GAIT, GAIT + STAIRS])
def test_the_model_card_says_whether_stairs_were_learned_and_from_what(tmp_path, classes):
    runs = _runs(tmp_path, classes)
    delay = {"takes": 3, "median": 0.4, "p90": 0.6, "missed": 1}
    stairs = {"simulated": {"model": "/x/gaitrt-streaming.onnx", "takes": 40, "per_class_f1": {c: 0.95 for c in classes}, "first_step_delay_s": {c: delay for c in classes if "-" in c}}}
    (tmp_path / "stairs.json").write_text(json.dumps(stairs))
    text = card(runs, None, "streaming", None, tmp_path / "stairs.json")
    if "stairs-up" in classes:
        assert "no real stairs recording was in training" in text and "| SIMULATED walker, random builds | gaitrt-streaming.onnx | 40 | 0.950 |" in text
        assert "0.40 (1)" in text and "No stairs or steps in the label set" not in text
    else:
        assert "No stairs or steps in the label set" in text and "Stairs and steps (made" not in text


GAIT_CARD = "\n".join(["# gaitrt bundled models", "", "| file | engine | architecture | parameters |", "|---|---|---|---|",
                       "| gaitrt-streaming.onnx | streaming (default) | causal TCN | 1 |", "| gaitrt-streaming.offline.onnx | (its offline graph) | the same | (the same) |",
                       "| gaitrt-window.onnx | window | the paper's TCN | 2 |", "| gaitrt-classical.npz | classical | KNN | - |", "",
                       "Label set: stand, walk, jog, quasi-static, jump (what the shared recordings support).", "",
                       "## Accuracy on people the model never saw (the headline)", "", "| group:bd | **0.765** |", "",
                       "### The default engine on the same people", "", "| group:bd | 0.727 |", "",
                       "## The stairs label set (`--label-set stairs`), beside the default", "", "old stairs", "", "## Training data and licences", "", "old sources"])


def test_the_model_card_of_a_stairs_default_compares_it_with_the_gait_set_kept_beside(tmp_path):
    runs = _runs(tmp_path, GAIT + STAIRS)
    fold = lambda f1, **more: {"split": "group:bd", "model": "TCN", "recordings": 3, "frames": 100, "macro_f1": f1, "per_class_f1": {"stand": f1}, "window_macro_f1": f1, **more}  # noqa: E731
    (tmp_path / "people.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold(0.80, read_as_stairs=0.001)}}))
    (tmp_path / "people-gait.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold(0.70)}}))
    text = card(runs, None, "streaming", tmp_path / "people.json", None, kept_gait=GAIT_CARD, gait_people=tmp_path / "people-gait.json")
    assert "--label-set gait" in text and "no real stairs recording was in training" in text and "the `gait` label set beside it has the first five only" in text
    assert "| group:bd | 0.800 | 0.700 | 0.1% |" in text and "**0.800** macro-F1 on average against the gait files' recipe's **0.700**" in text
    assert "| frame macro-F1 | F1 stand | window macro-F1 |" in text  # no real recording climbs: the headline table has no stairs columns
    assert "(`people_stairs_logo.toml`) trained once per fold" in text
    with pytest.raises(ValueError, match="beside a default that knows the stairs"):
        card(_runs(tmp_path / "gait", GAIT), None, "streaming", None, None, kept_gait=GAIT_CARD)


def test_the_model_card_says_what_the_head_sees_and_how_the_inputs_are_normalised(tmp_path):
    text = card(_runs(tmp_path / "a", GAIT), None, "streaming", None, None)
    assert "inputs: min-max" in text and "last frame's encoding" not in text and "Departures from the reference" not in text
    runs = _runs(tmp_path / "b", GAIT, normalisation={"kind": "robust", "clip": 8.0})
    for name in ("tcn", "streaming"):  # the runs of a model with the last frame's encoding in its head
        path = runs / "recording" / name / "metrics.json"
        m = json.loads(path.read_text())
        m["architecture"]["now"] = True
        path.write_text(json.dumps(m))
    text = card(runs, None, "streaming", None, None)
    assert text.count("the head also sees the last frame's encoding (not in the reference); inputs: median and robust spread, clipped at ±8") == 2
    assert "Departures from the reference" in text and "normalised by median and robust spread" in text


def test_the_model_cards_delays_and_simulator_figures_come_from_the_benchmarks_results(tmp_path):
    runs = _runs(tmp_path / "runs", GAIT)
    text = card(runs, None, "streaming", None, None)
    assert "- Detection delay: not measured for this build." in text and "- The SIMULATED walker: not measured for this build." in text
    switch = lambda median, p90: {"switches": 40, "detected": 38, "median_ms": median, "p90_ms": p90, "false_switches_per_min": 0.5}  # noqa: E731
    (tmp_path / "delay.json").write_text(json.dumps({"delay": {"streaming, joined real clips": switch(400, 900), "streaming, SIMULATED switches": switch(1200, 2500)}}))
    (tmp_path / "delay-model.json").write_text(json.dumps({"model": "/r/source-x/tcn/gaitrt-tcn.onnx", "delay": {"window, joined real clips": switch(800, 1700)}}))
    scripts = {"demo walker": {"agreement": 0.7}, **{f"random build, seed {k}": {"agreement": 0.6 + k / 100} for k in range(10)}}
    (tmp_path / "invariance.json").write_text(json.dumps({"build_sweep": {"stand": {"0.75": 1.0, "1.05": 1.0}, "squat": {"0.75": 0.1, "1.05": 0.3}}, "scripts": scripts}))
    (tmp_path / "delay-stream.json").write_text(json.dumps({"model": "/r/source-x/streaming/gaitrt-streaming.onnx", "delay": {"streaming, joined real clips": switch(600, 1100)}}))
    text = card(runs, None, "streaming", None, None, delay=tmp_path / "delay.json", delay_model=(tmp_path / "delay-model.json", tmp_path / "delay-stream.json"), invariance=tmp_path / "invariance.json")
    assert "with the window model of the fold `source-x` (people never seen) 0.80 / 1.70 s" in text and "with the streaming model of the fold `source-x` (people never seen) 0.60 / 1.10 s" in text and "0.40 / 0.90 s and 0.50 false switches" in text and "1.20 / 2.50 s (38 of 40 detected)" in text
    assert "stand 100%, squat 10% to 30%" in text and "agrees on 70% of answered frames, random builds (seeds 0 to 9) 60% to 69%" in text
    assert "read as jogging" not in text  # results from before the suite measured it
    reads = {"stand -> walk": {"walk": 0.6, "jog": 0.3, "stand": 0.1}}
    (tmp_path / "delay.json").write_text(json.dumps({"delay": {"streaming, joined real clips": {**switch(400, 900), "first_1_5_s_read_as": reads},
                                                                "streaming, SIMULATED switches": {**switch(1200, 2500), "first_1_5_s_read_as": {"stand -> walk": {"walk": 1.0}}}}}))
    text = card(runs, None, "streaming", None, None, delay=tmp_path / "delay.json")
    assert "The first 1.5 s of a walk from standing are read as jogging on 30% of frames (joined real clips) and 0% (SIMULATED): a robot told to jog" in text
    reads["stand -> walk"] = {"walk": 0.99, "jog": 0.01}  # an onset read as walking: no robot jogs off
    (tmp_path / "delay.json").write_text(json.dumps({"delay": {"streaming, joined real clips": {**switch(400, 900), "first_1_5_s_read_as": reads},
                                                                "streaming, SIMULATED switches": {**switch(1200, 2500), "first_1_5_s_read_as": {"stand -> walk": {"walk": 1.0}}}}}))
    text = card(runs, None, "streaming", None, None, delay=tmp_path / "delay.json")
    assert "read as jogging on 1% of frames (joined real clips) and 0% (SIMULATED)." in text and "robot told to jog" not in text


def test_the_model_card_times_the_switches_from_the_feet_too_when_the_suite_did(tmp_path):
    runs = _runs(tmp_path / "runs", GAIT)
    kind = lambda median: {"n": 5, "median_ms": median, "p90_ms": median * 2}  # noqa: E731
    feet = lambda median, kinds: {"n": 10, "median_ms": median, "p90_ms": 800, "by_kind": kinds}  # noqa: E731
    switch = lambda median, f: {"switches": 10, "detected": 10, "median_ms": median, "p90_ms": 1000, "false_switches_per_min": 1.0, "from_feet": f}  # noqa: E731
    real = switch(500, feet(350, {"jog -> walk": kind(720), "stand -> walk": kind(370)}))
    simulated = switch(830, feet(300, {"jog -> walk": kind(890), "walk -> stand": kind(430)}))
    (tmp_path / "delay.json").write_text(json.dumps({"delay": {"streaming, joined real clips": real, "streaming, SIMULATED switches": simulated}}))
    (tmp_path / "fold.json").write_text(json.dumps({"model": "/r/source-x/streaming/gaitrt-streaming.onnx", "delay": {"streaming, joined real clips": switch(370, feet(200, {}))}}))
    text = card(runs, None, "streaming", None, None, delay=tmp_path / "delay.json", delay_model=(tmp_path / "fold.json",))
    assert "(people never seen) 0.37 / 1.00 s (0.20 / 0.80 s from where the feet show it)" in text
    assert "0.50 / 1.00 s (0.35 / 0.80 s from where the feet show it) and 1.00 false switches" in text and "0.83 / 1.00 s (0.30 / 0.80 s from where the feet show it) (10 of 10" in text
    assert "the slowest kind on the joined clips is jog -> walk (median 0.72 s, SIMULATED 0.89 s)" in text
    del real["from_feet"], simulated["from_feet"]  # results from before the suite timed them so
    (tmp_path / "delay.json").write_text(json.dumps({"delay": {"streaming, joined real clips": real, "streaming, SIMULATED switches": simulated}}))
    assert "where the feet" not in card(runs, None, "streaming", None, None, delay=tmp_path / "delay.json")


def test_the_model_card_gives_the_folds_of_other_seeds_beside_its_own(tmp_path):
    runs = _runs(tmp_path / "runs", GAIT)
    fold = lambda split, f1: {"split": split, "model": "TCN", "recordings": 3, "frames": 300, "macro_f1": f1, "window_macro_f1": f1, "per_class_f1": dict.fromkeys(GAIT, f1)}  # noqa: E731
    results = lambda a, b: {"folds": {"group:a/TCN": fold("group:a", a), "group:b/TCN": fold("group:b", b)}}  # noqa: E731
    (tmp_path / "people.json").write_text(json.dumps(results(0.70, 0.80)))
    (tmp_path / "seed1.json").write_text(json.dumps(results(0.76, 0.78)))
    (tmp_path / "seed2.json").write_text(json.dumps(results(0.72, 0.82)))
    text = card(runs, None, "streaming", tmp_path / "people.json", None, other_seeds=(tmp_path / "seed1.json", tmp_path / "seed2.json"))
    assert "trained again with 2 other seeds (training and augmentation; every fold retrained) scores a mean of 0.770 and 0.770 against this table's 0.750" in text
    assert "one fold moves by up to 0.060 between trainings" in text
    assert "trained again" not in card(runs, None, "streaming", tmp_path / "people.json", None)
    (tmp_path / "partial.json").write_text(json.dumps({"folds": {"group:a/TCN": fold("group:a", 0.7)}}))
    with pytest.raises(ValueError, match="lacks the folds group:b"):
        card(runs, None, "streaming", tmp_path / "people.json", None, other_seeds=(tmp_path / "partial.json",))


def test_the_card_says_how_the_shipped_run_took_cmus_mixed_trials():
    from gaitrt_train.card_training import mixed_trials_text

    assert "by their rule" in mixed_trials_text({"config": {"data": {"mixed_trials": True}}})
    assert mixed_trials_text({"config": {"data": {}}}) == "CMU's `mixed` trials are left out"  # runs from before they had a rule


def test_the_card_says_whether_the_copies_drew_their_contact_thresholds():
    from gaitrt_train.card_training import contact_text

    drawn = {"config": {"augment": {"augmentation": {"contact_speed": [1.0, 2.0], "contact_height": [0.05, 0.11]}}}}
    assert "thresholds drawn from 1 to 2 m/s and 5 to 11 cm" in contact_text(drawn)
    assert contact_text({"config": {"augment": {"augmentation": {"contact_speed": None}}}}) == contact_text({}) == ""  # runs from before the option


def test_the_card_says_whether_the_runs_labels_had_the_jumps_of_standing_and_quasi_static_clips():
    from gaitrt.labelling import RULES_VERSION
    from gaitrt_train.card_training import jumps_in_place_text

    assert "is `jump`" in jumps_in_place_text({"label_rules": RULES_VERSION})
    assert jumps_in_place_text({}) == ""  # runs from before the rule: their labels called those jumps standing or quasi-static work


def test_the_card_says_whether_the_runs_labels_had_the_runs_whose_feet_walk():
    from gaitrt_train.card_training import runs_that_walk_text

    assert "`run_elderly`" in runs_that_walk_text({"label_rules": 3})
    assert runs_that_walk_text({"label_rules": 2}) == runs_that_walk_text({}) == ""  # runs from before the rule: those clips were jogging


def test_the_card_says_whether_walks_were_made_to_start_and_stop_from_the_runs_config(tmp_path):
    from gaitrt_train.card_training import starts_text

    assert "started from standing and stopped in it" in starts_text({"config": {"augment": {"starts": 1}}})
    assert starts_text({"config": {"augment": {"starts": 0}}}) == starts_text({"config": {}}) == ""  # runs from before the option
    assert "and from each of those 1 staircase and 1 single step where it stops (climbs that end in standing); " in starts_text({"config": {"augment": {"starts": 1, "stair_starts": 1}}})
    assert "where it stops" not in starts_text({"config": {"augment": {"starts": 1}}})
    with_starts = card(_runs(tmp_path / "a", GAIT, config={"augment": {"starts": 1}}), None, "streaming", None, None)
    assert "1 walk per real walk started from standing" in with_starts
    assert "started from standing" not in card(_runs(tmp_path / "b", GAIT), None, "streaming", None, None)


def test_the_card_says_which_extra_training_windows_weight_average_and_balance_the_runs_config_asked_for(tmp_path):
    from gaitrt_train.card_training import balance_text, extra_windows_text, weight_average_text

    config = {"data": {"stride": 50, "start_stride": 10, "start_span_s": 1.0, "switch_stride": 0}, "export": {"answer_from": 12}, "train": {"weight_average": 0.995}}
    assert "a window ending every 10 frames over the first 1 s of every joined and augmented take, from its first answer (frame 12)" in extra_windows_text({"config": config})
    assert "after each switch" not in extra_windows_text({"config": config})
    both = {"data": {**config["data"], "switch_stride": 10, "switch_span_s": 0.5}}
    assert "every 10 frames over the 0.5 s after each switch of a joined take" in extra_windows_text({"config": both})
    assert extra_windows_text({"config": {"data": {"start_stride": 0}}}) == extra_windows_text({"config": {}}) == ""  # runs from before the options
    assert "decay 0.995 per batch, about 200 batches" in weight_average_text({"config": config}) and "best validation" in weight_average_text({"config": config})
    assert "those of the last epoch" in weight_average_text({"config": {"train": {"weight_average": 0.99, "schedule": "cosine"}}})
    assert weight_average_text({"config": {"train": {"weight_average": None}}}) == weight_average_text({}) == ""
    assert "every source's windows together were drawn as often as another's" in balance_text({"config": {"train": {"balance": "source"}}})
    assert balance_text({"config": {"train": {"balance": None}}}) == balance_text({}) == ""
    assert "to the power 0.5" in balance_text({"config": {"train": {"balance": "source", "balance_power": 0.5}}})
    text = card(_runs(tmp_path / "a", GAIT, config=config), None, "streaming", None, None)
    assert "from its first answer (frame 12)" in text and "exponential moving average" in text
    assert "from its first answer" not in card(_runs(tmp_path / "b", GAIT), None, "streaming", None, None)


def test_the_card_says_how_the_loss_weighs_the_classes(tmp_path):
    from gaitrt_train.card_training import class_weight_text

    assert "to the power 0.5" in class_weight_text({"config": {"train": {"class_weight_power": 0.5}}})
    assert "the reference design's class weights" in class_weight_text({"config": {"train": {"class_weight_power": 1.0}}})
    assert class_weight_text({}) == class_weight_text({"config": {"train": {"class_weight_power": 1.0}}})  # runs from before the option
    assert "to the power 0.5" in card(_runs(tmp_path, GAIT, config={"train": {"class_weight_power": 0.5}}), None, "streaming", None, None)


def test_a_stairs_default_carries_the_gait_files_rows_and_figures_over_from_their_card(tmp_path):
    runs = _runs(tmp_path, GAIT + STAIRS)
    text = card(runs, None, "streaming", None, None, kept_gait=GAIT_CARD)
    assert "| gaitrt-gait-streaming.onnx | streaming, `--label-set gait` | causal TCN | 1 |" in text and "| gaitrt-gait-streaming.offline.onnx | (its offline graph) |" in text
    assert "| gaitrt-gait-window.onnx | window, `--label-set gait --engine window` | the paper's TCN | 2 |" in text
    assert "### Accuracy on people the model never saw (the headline)" in text and "#### The default engine on the same people" in text and "| group:bd | **0.765** |" in text
    assert "old stairs" not in text and "old sources" not in text and text.count("## Training data and licences") == 1
    again = card(runs, None, "streaming", None, None, kept_gait=text)  # a second ship keeps them once more: the same rows and figures
    assert again == text
    with pytest.raises(ValueError, match="not the card of a gait default"):
        card(runs, None, "streaming", None, None, kept_gait="# a card without a gait default\n")


def test_the_model_card_gives_whole_sources_held_out_beside_the_folds(tmp_path):
    runs = _runs(tmp_path / "runs", GAIT)
    fold = lambda split, f1, classes=GAIT: {"split": split, "model": "TCN", "recordings": 3, "frames": 300, "macro_f1": f1, "window_macro_f1": f1, "per_class_f1": dict.fromkeys(classes, f1)}  # noqa: E731
    cmu = GAIT[:-1]  # a source without the last class
    (tmp_path / "loso.json").write_text(json.dumps({"folds": {"source:cmu_subsets/TCN": fold("source:cmu_subsets", 0.69, cmu), "source:hdm05_subset/TCN": fold("source:hdm05_subset", 0.45)}}))
    text = card(runs, None, "streaming", None, None, sources=tmp_path / "loso.json")
    assert "### Whole sources held out" in text and "| source:cmu_subsets | TCN | 3 | 300 | **0.690** |" in text and "| source:hdm05_subset | TCN | 3 | 300 | **0.450** |" in text
    assert f"source:cmu_subsets no {GAIT[-1]}" in text and "only quasi-static work is Bandai's bows" in text
    assert "Whole sources held out" not in card(runs, None, "streaming", None, None)  # not measured: no table
    assert "other seeds" not in text
    (tmp_path / "seed4.json").write_text(json.dumps({"folds": {"source:cmu_subsets/TCN": fold("source:cmu_subsets", 0.60, cmu), "group:bd/TCN": fold("group:bd", 0.1)}}))
    (tmp_path / "seed5.json").write_text(json.dumps({"folds": {"source:cmu_subsets/TCN": fold("source:cmu_subsets", 0.72, cmu), "source:hdm05_subset/TCN": fold("source:hdm05_subset", 0.42)}}))
    text = card(runs, None, "streaming", None, None, sources=tmp_path / "loso.json", other_sources=(tmp_path / "seed4.json", tmp_path / "seed5.json"))
    assert "other seeds: source:cmu_subsets 0.600 and 0.720 (mean of all 3: 0.670); source:hdm05_subset 0.420 (mean of all 2: 0.435)." in text

def test_a_stairs_cards_whole_sources_name_their_config_and_the_frames_read_as_stairs(tmp_path):
    runs = _runs(tmp_path / "runs", GAIT + STAIRS)
    row = {"split": "source:hdm05_subset", "model": "TCN", "recordings": 3, "frames": 300, "macro_f1": 0.45, "window_macro_f1": 0.45,
           "per_class_f1": dict.fromkeys(GAIT, 0.45), "read_as_stairs": 0.0593}
    (tmp_path / "loso.json").write_text(json.dumps({"folds": {"source:hdm05_subset/TCN": row}}))
    text = card(runs, None, "streaming", None, None, sources=tmp_path / "loso.json")
    assert "(`people_stairs_loso.toml`: the shipped files' recipe" in text
    assert "read as stairs (none of them is on stairs): source:hdm05_subset 5.9%." in text
    gait = card(_runs(tmp_path / "gait", GAIT), None, "streaming", None, None, sources=tmp_path / "loso.json")
    assert "(`people_loso.toml`: the shipped files' recipe" in gait


def test_the_card_says_which_held_out_sets_lack_which_classes_from_the_figures():
    from gaitrt_train.card_people import absent_text

    folds = {"a": {"split": "group:bd", "per_class_f1": {"stand": 0.9, "jump": 0.8}}, "b": {"split": "source:x", "per_class_f1": {"stand": 0.9}},
             "r": {"split": "recording", "per_class_f1": {}}}  # the recording split is not a held-out group
    assert absent_text(folds, ["stand", "jump"]) == " (a '-' is a class it does not hold: source:x no jump)"
    assert absent_text({"a": folds["a"]}, ["stand", "jump"]) == ""


def test_the_card_says_from_how_much_context_the_model_answers_from_the_runs_config(tmp_path):
    from gaitrt_train.card_training import timing_text

    assert timing_text({"config": {"data": {"rate_hz": 120.0, "window": 200, "min_context": 12}}}) == (
        "Model rate 120 Hz (any input rate is resampled), window 200 frames (1.67 s), answers from 12 frames (0.10 s) of valid input.")
    assert "answers from 30 frames (0.25 s)" in timing_text({})  # runs from before the config was recorded
    assert "answers from 12 frames" in timing_text({"config": {"data": {"min_context": 30}, "export": {"answer_from": 12}}})  # the export's policy
    text = card(_runs(tmp_path, GAIT, config={"data": {"rate_hz": 120.0, "window": 200, "min_context": 12}}), None, "streaming", None, None)
    assert "answers from 12 frames (0.10 s) of valid input" in text and "30 frames" not in text


def test_the_card_says_which_stairs_material_the_runs_stairs_were_made_with(tmp_path):
    delay = {"takes": 3, "median": 0.4, "p90": 0.6, "missed": 1}
    (tmp_path / "stairs.json").write_text(json.dumps({"simulated": {"model": "/x/m.onnx", "takes": 4, "per_class_f1": dict.fromkeys(STAIRS, 0.5), "first_step_delay_s": dict.fromkeys(STAIRS, delay)}}))
    third = card(_runs(tmp_path / "a", GAIT + STAIRS, config={"augment": {"stairs": 2, "stairs_material": 3}}), None, "streaming", None, tmp_path / "stairs.json")
    assert "stairs material 3: 543 takes" in third and "as many as the walk has footfalls for" in third
    before = card(_runs(tmp_path / "b", GAIT + STAIRS, config={"augment": {"stairs": 2}}), None, "streaming", None, tmp_path / "stairs.json")
    assert "stairs material 2: 295 takes" in before and "material 3" not in before  # runs from before the setting


def test_the_model_cards_playback_speeds_are_the_runs_own(tmp_path):
    """The card names the paces the shipped run drew (its config), not a recipe of the past."""
    aug = {"speed": [0.85, 1.2], "still_speed": [0.25, 1.2], "walk_speed": [0.5, 1.3]}
    text = card(_runs(tmp_path / "a", GAIT, config={"augment": {"augmentation": aug}}), None, "streaming", None, None)
    assert "playback speed 0.85 to 1.2 (cadence" in text and "standing and quasi-static takes 0.25 to 1.2" in text and "only walk and stand 0.5 to 1.3" in text
    text = card(_runs(tmp_path / "b", GAIT, config={"augment": {"augmentation": {"speed": [0.9, 1.1]}}}), None, "streaming", None, None)
    assert "playback speed 0.9 to 1.1 (cadence" in text and "quasi-static takes" not in text and "only walk and stand" not in text


def test_the_model_card_says_its_fold_rows_are_the_recipe_not_the_shipped_files(tmp_path):
    fold = {"split": "group:bd", "model": "TCN", "recordings": 3, "frames": 100, "macro_f1": 0.8, "per_class_f1": {"stand": 0.8}, "window_macro_f1": 0.8}
    (tmp_path / "people.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold}}))
    text = card(_runs(tmp_path / "r", GAIT, config={"train": {"seed": 6}}), None, "streaming", tmp_path / "people.json", None)
    assert "trained once per fold without its group" in text and "training part (seed 6), so they have seen every group" in text


def test_the_model_card_says_which_shipping_draw_its_files_are(tmp_path):
    fold = {"split": "group:bd", "model": "TCN", "recordings": 3, "frames": 100, "macro_f1": 0.8, "per_class_f1": {"stand": 0.8}, "window_macro_f1": 0.8}
    (tmp_path / "people.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold}}))
    runs = _runs(tmp_path / "r", GAIT, config={"train": {"seed": 20}})
    text = card(runs, None, "streaming", tmp_path / "people.json", None, draw=7)
    assert "(seed 20; shipping draw 7 of this recipe: the 6 before it each missed a bar of its rule" in text
    assert "shipping draw" not in card(runs, None, "streaming", tmp_path / "people.json", None, draw=1)


def test_the_model_card_gives_the_default_engine_beside_the_window_files_folds(tmp_path):
    runs = _runs(tmp_path / "runs", GAIT)
    fold = lambda split, f1, model="TCN": {"split": split, "model": model, "recordings": 3, "frames": 300, "macro_f1": f1, "window_macro_f1": f1, "per_class_f1": dict.fromkeys(GAIT, f1)}  # noqa: E731
    (tmp_path / "people.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold("group:bd", 0.70), "source:x/TCN": fold("source:x", 0.60)}}))
    assert "### The default engine" not in card(runs, None, "streaming", tmp_path / "people.json", None)  # not measured
    streaming = lambda **f1: {"folds": {f"{k}/Streaming TCN": fold(k, v, "Streaming TCN") for k, v in f1.items()}}  # noqa: E731
    (tmp_path / "streaming.json").write_text(json.dumps(streaming(**{"group:bd": 0.75, "source:x": 0.50})))
    text = card(runs, None, "streaming", tmp_path / "people.json", None, streaming_people=tmp_path / "streaming.json")
    assert "| group:bd | 0.700 | **0.750** |" in text and "| source:x | 0.600 | **0.500** |" in text and "| **mean** | 0.650 | **0.625** |" in text
    assert "worse than its window file where source:x is held out" in text
    (tmp_path / "streaming.json").write_text(json.dumps(streaming(**{"group:bd": 0.75})))  # one fold only: no mean
    text = card(runs, None, "streaming", tmp_path / "people.json", None, streaming_people=tmp_path / "streaming.json")
    assert "| group:bd | 0.700 | **0.750** |" in text and "| **mean** |" not in text.split("### The default engine")[1].split("###")[0]
    assert "The streaming stage fine-tuned from each fold's window file" in text and "not trained further" not in text and "Rule R1" not in text


def test_the_model_card_says_when_the_streaming_file_is_the_window_weights_untrained(tmp_path):
    """`people_streaming.toml`'s `epochs = 0` (Rule R1): the card says the streaming file and the
    default engine's fold rows are the window files' weights run causally, not a trained stage."""
    runs = _runs(tmp_path / "runs", GAIT, config={"train": {"epochs": 0}})
    fold = lambda split, f1, model="TCN": {"split": split, "model": model, "recordings": 3, "frames": 300, "macro_f1": f1, "window_macro_f1": f1, "per_class_f1": dict.fromkeys(GAIT, f1)}  # noqa: E731
    (tmp_path / "people.json").write_text(json.dumps({"folds": {"group:bd/TCN": fold("group:bd", 0.70)}}))
    (tmp_path / "streaming.json").write_text(json.dumps({"folds": {"group:bd/Streaming TCN": fold("group:bd", 0.72, "Streaming TCN")}}))
    text = card(runs, None, "streaming", tmp_path / "people.json", None, streaming_people=tmp_path / "streaming.json")
    assert "Each fold's window file run as a causal model, its weights not trained further (`people_streaming.toml`: `epochs = 0`" in text
    assert "fine-tuned from each" not in text and "| gaitrt-streaming.onnx | streaming (default) |" in text
    assert "not fine-tuned further as a streaming model" in text.split("## Why these")[1]
    assert "; the window file's weights, not trained further |" in text.split("| gaitrt-streaming.onnx |")[1].split("\n")[0] + " |"
