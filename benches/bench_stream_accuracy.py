"""Accuracy of the engines as they run: every test recording of the honest recording-wise
split (the split the models were trained on) streamed through the `Classifier`, frame by
frame at the model's rate, scored against the per-frame labels. Beside the window-level
Table I of `gaitrt train`, this is what a user of `gaitrt stream` sees. Prints and writes
results/stream_accuracy.json.

    python benches/bench_stream_accuracy.py [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np

from _common import DATA, write
from gaitrt.frames import recording_frames, resample_recording
from gaitrt.labels import UNLABELLED
from gaitrt.model import BUNDLED, bundled_model_path
from gaitrt.runtime import Classifier


def main() -> None:
    from gaitrt_train.data import shared_clips
    from gaitrt_train.windows import split_by_recording

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    from gaitrt.labelling import entries_by_name, read_entry

    clips = shared_clips(DATA, 120.0)
    entries = entries_by_name(DATA)
    test = split_by_recording(clips)[2]
    if args.quick:
        test = test[::10]
    results = {}
    for engine, hop in (("streaming", 1), ("window", 10), ("window", 1), ("classical", 1)):
        name = f"{engine} (hop {hop})" if engine == "window" else engine
        path = bundled_model_path(BUNDLED[engine])
        right = answered = labelled = 0
        for k in test:
            clip = clips[k]
            rec, _ = resample_recording(read_entry(entries[clip.name]), 120.0)
            c = Classifier.for_recording(rec, str(path), hop=hop, hold=1)
            modes = np.array([c.push_frame(f).mode for f in recording_frames(rec)], dtype=object)
            offset = len(rec) - len(clip.labels)  # clips start at their first valid frame
            modes = modes[offset:]
            mask = clip.labels != UNLABELLED
            labelled += int(mask.sum())
            has = mask & (modes != "unknown")
            answered += int(has.sum())
            right += int((modes[has] == clip.labels[has]).sum())
        results[name] = {"frames_labelled": labelled, "frames_answered": answered, "accuracy_of_answered": right / max(answered, 1), "accuracy_of_labelled": right / max(labelled, 1)}
        r = results[name]
        print(f"{name:18s} accuracy {r['accuracy_of_answered']:.4f} of answered frames ({answered}/{labelled} answered), {r['accuracy_of_labelled']:.4f} counting no answer as wrong")
    print(f"wrote {write('stream_accuracy_quick' if args.quick else 'stream_accuracy', {'recordings': len(test), 'engines': results, 'split': 'recording (honest), test part'})}")


if __name__ == "__main__":
    main()
