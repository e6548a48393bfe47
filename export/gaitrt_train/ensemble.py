"""Several trainings of one recipe as one model: their class probabilities averaged.

    python -m gaitrt_train.ensemble RUNS_A RUNS_B [...] -o OUT [--runs-matching 'group-*/*']

Every run folder (`SPLIT/MODEL`) that all the RUNS hold gets `OUT/SPLIT/MODEL/` with one
ONNX file whose graph runs each member on the same window and averages their outputs, and a
`metrics.json` that names it (the first member's otherwise, so `benches/bench_people.py OUT`
scores it on the same held-out recordings). Window models only. A measurement of how much of the spread between
trainings an ensemble recovers; each member's normalisation is inside its own graph, and the
metadata (classes, rate, window, features) is the first member's, which must match the rest.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import onnx
from onnx import compose, helper

from .onnx_export import props_of

OUTPUT = "probabilities"
MUST_MATCH = ("gaitrt.classes", "gaitrt.rate_hz", "gaitrt.window", "gaitrt.feature_version", "gaitrt.feature_names", "gaitrt.units", "gaitrt.feature_config")


def averaged(members: list[onnx.ModelProto]) -> onnx.ModelProto:
    """One model whose output is the mean of the members' outputs on the same input."""
    first = members[0]
    meta = [props_of(m) for m in members]
    for key in MUST_MATCH:
        if len({d.get(key) for d in meta}) > 1:
            raise ValueError(f"the members differ in {key}: they are not one recipe's trainings")
    if any(len(m.graph.input) != 1 or [o.name for o in m.graph.output] != [OUTPUT] for m in members):
        raise ValueError("only window models average this way (one input, the probabilities out); a streaming model carries its caches")
    (source,) = [i.name for i in first.graph.input]
    nodes, initializers, outputs = [], [], []
    for k, member in enumerate(members):
        prefixed = compose.add_prefix(member, f"m{k}_")
        nodes += [helper.make_node("Identity", [source], [f"m{k}_{source}"])] + list(prefixed.graph.node)
        initializers += list(prefixed.graph.initializer)
        outputs.append(f"m{k}_{OUTPUT}")
    initializers.append(helper.make_tensor("ensemble_share", onnx.TensorProto.FLOAT, [], [1.0 / len(members)]))
    nodes += [helper.make_node("Sum", outputs, ["ensemble_sum"]), helper.make_node("Mul", ["ensemble_sum", "ensemble_share"], [OUTPUT])]
    graph = helper.make_graph(nodes, "ensemble", list(first.graph.input), list(first.graph.output), initializers)
    model = helper.make_model(graph, opset_imports=list(first.opset_import), ir_version=first.ir_version)
    helper.set_model_props(model, {**meta[0], "gaitrt.ensemble": str(len(members))})
    onnx.checker.check_model(model)
    return model


def ensemble_runs(runs: list[Path], out: Path, pattern: str = "*/*") -> list[Path]:
    """For every SPLIT/MODEL run all `runs` hold, the averaged model and its metrics under `out`."""
    written = []
    for metrics_path in sorted(runs[0].glob(f"{pattern}/metrics.json")):
        rel = metrics_path.parent.relative_to(runs[0])
        folders = [r / rel for r in runs]
        if not all((f / "metrics.json").exists() for f in folders):
            continue
        metrics = [json.loads((f / "metrics.json").read_text()) for f in folders]
        if any("onnx" not in m for m in metrics):
            continue
        model = averaged([onnx.load(f / Path(m["onnx"]).name) for f, m in zip(folders, metrics)])
        target = out / rel
        target.mkdir(parents=True, exist_ok=True)
        name = f"gaitrt-{rel.name}-ensemble.onnx"
        onnx.save(model, target / name)
        (target / "metrics.json").write_text(json.dumps({**metrics[0], "onnx": name, "model": f"{metrics[0]['model']} x{len(runs)}", "ensemble_of": [str(f) for f in folders]}, indent=1))
        written.append(target / name)
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, nargs="+", help="training output folders of one recipe (other seeds)")
    ap.add_argument("-o", "--out", type=Path, required=True)
    ap.add_argument("--runs-matching", default="*/*", help="which SPLIT/MODEL runs (a glob)")
    args = ap.parse_args()
    if len(args.runs) < 2:
        ap.error("give at least two training folders")
    for path in ensemble_runs(args.runs, args.out, args.runs_matching):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
