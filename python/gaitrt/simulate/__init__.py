"""SIMULATED walker takes: a scripted sequence of modes as a Recording with per-frame truth.

`simulate(script)` returns `(recording, labels)`; `write_simulated(...)` writes them as a
Motive CSV plus a label file, so the runtime reads them through its native path. Simulated
data is for the demo, tests and exact-truth timing only; never for headline accuracy.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..recording import Recording, default_forward
from .realism import Realism, apply_realism, rotate_about_up
from .walker import MODES, Body, Mode, Segment, parse_script, walk

__all__ = ["DEMO_SCRIPT", "demo_path", "MODES", "Body", "Mode", "Realism", "Segment", "parse_script", "simulate", "write_simulated"]

# Stairs and steps since the default knows them (session 38, issue 15), the segments as
# benches/bench_stairs.py scripts them.
DEMO_SCRIPT = ("stand 3s, walk 8s, jog 6s, walk 4s, stand 3s, squat 5s, stand 3s, walk 5s, stand 3s, "
               "walk 2s, stairs-up 6s, walk 3s, stairs-down 6s, walk 3s, step-up 2s, walk 3s, step-down 2s, walk 2s, stand 3s")


def simulate(
    script: str | list[Segment],
    *,
    rate_hz: float = 120.0,
    realism: Realism = Realism(),
    heading_deg: float | None = 0.0,
    body: Body = Body(),
    up: str = "y",
) -> tuple[Recording, np.ndarray]:
    """A simulated take of `script` ("stand 2s, walk 5s, ...") and its per-frame labels.
    `heading_deg=None` picks a random heading from `realism.seed`. `up="y"` gives Motive's
    Y-up world (base forward = local +Z), `"z"` the walker's own Z-up one (forward = +x)."""
    segments = parse_script(script) if isinstance(script, str) else script
    take = walk(segments, rate_hz=rate_hz, body=body)
    if heading_deg is None:
        heading = float(np.random.default_rng(realism.seed + 1).uniform(-math.pi, math.pi))
    else:
        heading = math.radians(heading_deg)
    take = apply_realism(rotate_about_up(take, heading), rate_hz, realism)
    base, left, right, quat, forward = take["base"], take["left"], take["right"], take["base_quat"], default_forward(up)
    if up == "y":  # Z-up (x, y, z) -> Y-up (y, z, x): a proper rotation, applied to the quaternion alike
        base, left, right = (a[:, [1, 2, 0]] for a in (base, left, right))
        quat = quat[:, [1, 2, 0, 3]]
    name = script if isinstance(script, str) else ", ".join(f"{s.mode} {s.duration_s:g}s" for s in segments)
    recording = Recording(
        t=take["t"], base=base, left=left, right=right, base_quat=quat, valid=take["valid"], rate_hz=rate_hz,
        up=up, forward_axis=forward, source="simulated", format="simulated",
        metadata={"simulated": True, "script": name, "heading_deg": math.degrees(heading), "realism": realism.__dict__},
    )
    return recording, take["labels"]


DEMO_BODY = Body()  # the reference walker: the demo is not built to suit the model (it was once, see the model card)


def demo_path() -> Path:
    """The bundled demo take (SIMULATED, `DEMO_SCRIPT` at 120 Hz with 1 mm noise, a
    `DEMO_BODY` walker), written as a Motive CSV to the user's cache on first use and read
    back through the native path."""
    from ..paths import cache_dir

    folder = cache_dir()
    path = folder / "demo-v6.csv"  # v6: stairs and steps (v5: the walker stops on both feet side by side; v4: without its jumps at mode switches)
    if not path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        rec, labels = simulate(DEMO_SCRIPT, rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=1), heading_deg=30.0, body=DEMO_BODY)
        write_simulated(rec, labels, path)
    return path


def write_simulated(recording: Recording, labels: np.ndarray, path: str | Path) -> tuple[Path, Path]:
    """Write a simulated take as `path` (Motive CSV) and `path` with `.labels.csv`."""
    from ..sources.motive_csv_writer import write_motive_csv
    from ..labels import write_labels

    path = Path(path)
    csv_path = write_motive_csv(recording, path, take_name="simulated")
    label_path = write_labels(path.with_suffix(".labels.csv"), recording.t, labels, comment=f"SIMULATED walker: {recording.metadata.get('script', '')}")
    return csv_path, label_path
