"""The model card's sentences on how the shipped run was trained: each read from the run's
own metrics.json (its architecture, normalisation and the config it recorded), so the card
describes the files it ships and not a recipe of the past. Runs from before a setting was
recorded get the defaults they were trained with."""

from __future__ import annotations


def run_config(metrics: dict, table: str) -> dict:
    """One table of the config a run's metrics.json recorded ({} for runs from before a table or key)."""
    return (metrics.get("config") or {}).get(table) or {}


def timing_text(m: dict) -> str:
    """The model's rate, window and the context it answers from, as its run was trained (runs from
    before the config was recorded: the defaults they were trained with)."""
    config = m.get("config", {})
    data = config.get("data", {})
    rate, window = float(data.get("rate_hz", 120.0)), int(data.get("window", 200))
    first = int(config.get("export", {}).get("answer_from") or data.get("min_context", 30))
    return f"Model rate {rate:g} Hz (any input rate is resampled), window {window} frames ({window / rate:.2f} s), answers from {first} frame{'s' if first != 1 else ''} ({first / rate:.2f} s) of valid input."


def head_and_inputs(m: dict) -> str:
    """What a run's head sees beyond the reference's pooled encodings, and its input normalisation."""
    now = "; the head also sees the last frame's encoding (not in the reference)" if m["architecture"].get("now") else ""
    norm = m.get("normalisation") or {"kind": "minmax"}
    inputs = f"; inputs: median and robust spread, clipped at ±{norm['clip']:g}" if norm["kind"] == "robust" else "; inputs: min-max"
    return now + inputs


def departures(m: dict) -> str:
    """Why a run departs from the reference design, where it does."""
    said = []
    if m["architecture"].get("now"):
        said.append("the head also sees the last frame's encoding (pooled over the whole window, the reference head cannot tell where in the window a motion was)")
    if (m.get("normalisation") or {}).get("kind") == "robust":
        said.append("the inputs are normalised by median and robust spread, clipped (min-max let one outlier set a feature's span)")
    return f" Departures from the reference, each measured on two leave-one-group-out folds before it was adopted (README): {'; '.join(said)}." if said else ""


def settings_line() -> str:
    from .data import TRAINING_FEATURE_SETTINGS

    said = ", ".join(f"`{k}={v}`" for k, v in TRAINING_FEATURE_SETTINGS.items())
    return (f"{said} (recorded in the file; the runtime computes them unless told otherwise). The defaults (0.5 m/s, 4 cm) "
            "suit a foot body that stays still in stance; an ankle joint moves faster and rises higher while the foot still bears weight, "
            "so Bandai's and CMU's walks read as 11 and 16% flight and 3 and 0% double support with them, and 0 and 1% flight and 26 and 17% "
            "double support with these (jogs: 26 to 80% flight).")


def starts_text(metrics: dict) -> str:
    """The walks started from standing and stopped in it, when the run's config made them."""
    per_walk = run_config(metrics, "augment").get("starts", 0)
    if not per_walk:
        return ""
    return (f"{per_walk} walk{'s' if per_walk > 1 else ''} per real walk started from standing and stopped in it (`gaitrt_train/starts.py`: "
            "the speed ramped up from rest and down to it over 0.8 to 1.6 s, the feet side by side while standing 1 to 3 s; almost no shared "
            "walk starts or stops: they are cut from longer captures)"
            + _climbs_to_stop(run_config(metrics, "augment").get("stair_starts", 0)) + "; ")


def _climbs_to_stop(per_walk: int) -> str:
    return (f", and from each of those {per_walk} staircase{'s' if per_walk > 1 else ''} and {per_walk} single step{'s' if per_walk > 1 else ''} "
            "where it stops (climbs that end in standing)") if per_walk else ""


def extra_windows_text(metrics: dict) -> str:
    """The training's extra windows at a stream's start and after each switch, when the run's config asked for them."""
    data, answer_from = run_config(metrics, "data"), run_config(metrics, "export").get("answer_from")
    said = []
    if data.get("start_stride"):
        said.append(f"a window ending every {data['start_stride']} frames over the first {data.get('start_span_s', 1.0):g} s of every joined and "
                    f"augmented take, from its first answer{f' (frame {answer_from})' if answer_from else ''}: a stream's start, where most errors of short clips were")
    if data.get("switch_stride"):
        said.append(f"a window ending every {data['switch_stride']} frames over the {data.get('switch_span_s', 0.5):g} s after each switch of a joined take")
    return f"training only, beside the windows every {data.get('stride', 50)} frames: {'; '.join(said)}; " if said else ""


def _range(values, default) -> str:
    low, high = values if values else default
    return f"{low:g} to {high:g}"


def pace_text(metrics: dict) -> str:
    """The playback speeds the run's augmentation drew (`speed`, and the still and walking
    takes' own ranges when its config set them; runs from before a setting had none)."""
    aug = run_config(metrics, "augment").get("augmentation") or {}
    text = f"playback speed {_range(aug.get('speed'), (0.85, 1.2))} (cadence and speed, so speed alone does not make a jog"
    if aug.get("still_speed"):
        text += f"; standing and quasi-static takes {_range(aug['still_speed'], None)}: people squat and bend slower than HDM05's actors"
    if aug.get("walk_speed"):
        text += f"; takes that only walk and stand {_range(aug['walk_speed'], None)}: a walk is a walk at any pace"
    return text + ")"


def contact_text(metrics: dict) -> str:
    """The contact thresholds the run's augmented copies drew, when its config set them."""
    aug = run_config(metrics, "augment").get("augmentation") or {}
    if not aug.get("contact_speed") and not aug.get("contact_height"):
        return ""
    from .data import TRAINING_FEATURE_SETTINGS

    speed = _range(aug.get("contact_speed"), (TRAINING_FEATURE_SETTINGS["contact_speed"],) * 2)
    height = [h * 100 for h in aug.get("contact_height") or (TRAINING_FEATURE_SETTINGS["contact_height"],) * 2]
    return (f", each copy's features computed with the contact detector's thresholds drawn from {speed} m/s and {height[0]:g} to "
            f"{height[1]:g} cm (how much of a walk is seen as double support depends on a lab's skeleton and foot bodies, not on the gait; "
            "the runtime keeps the recorded ones)")


def weight_average_text(metrics: dict) -> str:
    """The exported weights: an average over the training's last batches, when the run's config asked for it."""
    train = run_config(metrics, "train")
    decay = train.get("weight_average")
    if not decay:
        return ""
    kept = "those of the last epoch" if train.get("schedule") == "cosine" else "those of the epoch with the best validation figure"
    return (f" The exported weights are an exponential moving average of the trained ones (decay {decay:g} per batch, about "
            f"{1.0 / (1.0 - decay):.0f} batches; batch-norm statistics averaged alike), {kept}.")


def class_weight_text(metrics: dict) -> str:
    """The loss's class weights (`losses.class_weights`): inverse frequency, or tempered to a power."""
    power = float(run_config(metrics, "train").get("class_weight_power", 1.0))
    if power == 1.0:
        return " The loss weighs each window by its class's inverse frequency in the training windows (the reference design's class weights)."
    return (f" The loss weighs each window by its class's inverse frequency in the training windows to the power {power:g} (tempered: "
            "the rare classes' windows weigh less against walking's than the reference design's full inverse).")


def balance_text(metrics: dict) -> str:
    """How the training drew its windows, when the run's config balanced them by source."""
    if run_config(metrics, "train").get("balance") != "source":
        return ""
    power = float(run_config(metrics, "train").get("balance_power", 1.0))
    if power != 1.0:
        return (f" Each epoch's windows were drawn so that within a class each source's windows together were drawn in proportion to their "
                f"count to the power {1 - power:g} (each class as often as its share; with replacement): a tempered draw, between the "
                "sources' own shares and equal ones.")
    return (" Each epoch's windows were drawn so that within a class every source's windows together were drawn as often as another's "
            "(each class as often as its share; with replacement): the source with the most recordings does not set what a class looks like.")


def jumps_in_place_text(metrics: dict) -> str:
    """The labeller's jumps in standing and quasi-static clips, if the run's labels had them
    (`label_rules` 2 on: HDM05's jump shots and jump squats, a Bandai wave with jumps)."""
    if metrics.get("label_rules", 1) >= 2:
        return ("; a real jump in a standing or quasi-static clip (a jump shot, a jump squat, a wave with jumps: the pelvis lifted faster "
                "than 1 m/s at take-off) is `jump`, its crouch and recovery left out")
    return ""


def runs_that_walk_text(metrics: dict) -> str:
    """The labeller's runs whose feet walk, if the run's labels had them (`label_rules` 3 on:
    Bandai's `run_elderly` clips labelled walking)."""
    if metrics.get("label_rules", 1) >= 3:
        return ("; a jog clip whose feet walk (both on the floor at times, never both off it: Bandai's seven `run_elderly` "
                "clips) is `walk`")
    return ""


def mixed_trials_text(metrics: dict) -> str:
    """How the shipped run's data took CMU's mixed trials (its own config says)."""
    from .experiment import trained_with_mixed_trials

    if trained_with_mixed_trials(metrics):
        return ("CMU's `mixed` trials by their rule: navigation as walking, those in one place as standing and quasi-static work with only "
                "their real jumps (the pelvis lifted faster than 1 m/s at take-off) as `jump`, walks on uneven terrain left out")
    return "CMU's `mixed` trials are left out"
