"""Two confounds that the models of feature version 1 had, measured on SIMULATED takes (exact
truth, one factor changed at a time). Prints the mean class probabilities over the last 2.5 s
and writes results/confounds.json. `bench_invariance.py` measures build, placement and rate
on real recordings; this one stays as the narrow check.

1. Body build: standing and squatting walkers whose pelvis stands 0.84 to 1.00 m high (the
   version-1 models told standing from quasi-static work by the pelvis height).
2. History: standing after walking or jogging (no version-1 training clip stood after moving).

    python benches/bench_confounds.py
"""

from __future__ import annotations

import numpy as np

from _common import write
from gaitrt.frames import recording_frames
from gaitrt.runtime import Classifier
from gaitrt.simulate import Body, Realism, simulate


def probabilities(script: str, pelvis: float) -> dict:
    rec, _ = simulate(script, rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=1), heading_deg=30.0, body=Body(pelvis_height=pelvis))
    c = Classifier.for_recording(rec)
    p = np.array([x.probabilities for x in map(c.push_frame, recording_frames(rec)) if x.probabilities is not None])
    return dict(zip(c.classes, np.round(p[-300:].mean(0), 3).tolist()))


def main() -> None:
    rows = []
    for pelvis in (0.84, 0.88, 0.92, 0.96, 1.00):
        for script in ("stand 6s", "squat 6s", "walk 4s, stand 6s", "jog 4s, stand 6s"):
            r = {"script": script, "pelvis_height_m": pelvis, "probabilities": probabilities(script, pelvis)}
            rows.append(r)
            top = max(r["probabilities"], key=r["probabilities"].get)
            print(f"pelvis {pelvis:.2f} m  {script:18s} -> {top:12s} {r['probabilities']}")
    print(f"wrote {write('confounds', {'runs': rows, 'data': 'SIMULATED walker takes'})}")


if __name__ == "__main__":
    main()
