"""Which skeleton joints (or rigid bodies) stand for the base and the feet, by name."""

from __future__ import annotations

import re

BASE_NAMES = ("hips", "pelvis", "hip", "waist", "base", "root")
LEFT_FOOT_NAMES = ("footl", "leftfoot", "lfoot", "lankle", "leftankle", "anklel")
RIGHT_FOOT_NAMES = ("footr", "rightfoot", "rfoot", "rankle", "rightankle", "ankler")
LEFT_TOE_NAMES = ("toesl", "toel", "lefttoebase", "lefttoe", "lefttoes", "ltoes", "ltoe")
RIGHT_TOE_NAMES = ("toesr", "toer", "righttoebase", "righttoe", "righttoes", "rtoes", "rtoe")


def normalise(name: str) -> str:
    """Lower case without separators or a namespace prefix ("Skel:Left_Foot" -> "leftfoot")."""
    return re.sub(r"[\s_\-.]", "", name.split(":")[-1].lower())


def pick(names: list[str], wanted: str | None, candidates: tuple[str, ...]) -> str | None:
    """The name asked for (exactly, or by its normalised form), else the first candidate present."""
    by_norm: dict[str, str] = {}
    for n in names:
        by_norm.setdefault(normalise(n), n)
    if wanted is not None:
        return wanted if wanted in names else by_norm.get(normalise(wanted))
    for c in candidates:
        if c in by_norm:
            return by_norm[c]
    return None


def shared_body(chosen: dict[str, str | None]) -> str | None:
    """A message when two roles (base, left, right) were given one body, else None: its
    features would be nonsense (the feet at the waist), read as a confident wrong mode."""
    seen: dict[str, str] = {}
    for role, name in chosen.items():
        if name is None:
            continue
        if name in seen:
            return f"the {seen[name]} and the {role} are the same body, {name!r}: each needs its own"
        seen[name] = role
    return None
