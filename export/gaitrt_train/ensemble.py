"""Several trainings of one recipe as one model: their class probabilities averaged.

    python -m gaitrt_train.ensemble RUNS_A RUNS_B [...] -o OUT [--runs-matching 'group-*/*']

Every run folder (`SPLIT/MODEL`) that all the RUNS hold gets `OUT/SPLIT/MODEL/` with one
ONNX file whose graph runs each member on the same input and averages their outputs, and a
`metrics.json` that names it (the first member's otherwise, so `benches/bench_people.py OUT`
scores it on the same held-out recordings). Each member's normalisation is inside its own
graph, and the metadata (classes, rate, window, features) is the first member's, which must
match the rest. A streaming model's members are stepped side by side: the frame and the
frame count go to every member, each member's caches are its own (`m0_block0_conv1`, ...:
the ensemble's `gaitrt.state`, in and out of the one graph), and its offline graph is made
the same way, tied to the step graph by a digest of the members' digests. Why: one training
is one draw, and the draws of one recipe differ more than recipes do (README, "One training
is one draw"); their average does not depend on one draw.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import onnx
from onnx import compose, helper

from gaitrt.model import offline_path

from .onnx_export import props_of

OUTPUT = "probabilities"
MUST_MATCH = ("gaitrt.kind", "gaitrt.classes", "gaitrt.rate_hz", "gaitrt.window", "gaitrt.feature_version", "gaitrt.feature_names", "gaitrt.units", "gaitrt.feature_config")
SHARED = ("window", "features", "count")  # inputs every member reads; any other input is a member's own cache


def averaged(members: list[onnx.ModelProto]) -> onnx.ModelProto:
    """One model whose probabilities are the mean of the members' on the same input: a window
    model (the window in, the probabilities out), or a streaming step or offline graph (the
    frames and their count in and out beside each member's caches)."""
    first = members[0]
    meta = [props_of(m) for m in members]
    for key in MUST_MATCH:
        if len({d.get(key) for d in meta}) > 1:
            raise ValueError(f"the members differ in {key}: they are not one recipe's trainings")
    outputs_of = [[o.name for o in m.graph.output] for m in members]
    if any(names[0] != OUTPUT or names != outputs_of[0] or [i.name for i in m.graph.input] != [i.name for i in first.graph.input] for m, names in zip(members, outputs_of)):
        raise ValueError(f"the members' inputs and outputs differ, or their first output is not {OUTPUT!r}")
    stepped = "count" in [i.name for i in first.graph.input]  # a streaming step or offline graph
    shared = [i for i in first.graph.input if i.name in SHARED]
    nodes, initializers, averaged_outputs, own_inputs, own_outputs, state = [], [], [], [], [], {}
    for k, (member, props) in enumerate(zip(members, meta)):
        prefixed = compose.add_prefix(member, f"m{k}_")
        nodes += [helper.make_node("Identity", [i.name], [f"m{k}_{i.name}"]) for i in shared] + list(prefixed.graph.node)
        initializers += list(prefixed.graph.initializer)
        averaged_outputs.append(f"m{k}_{OUTPUT}")
        own_inputs += [i for i in prefixed.graph.input if i.name.removeprefix(f"m{k}_") not in SHARED]
        if stepped:  # outputs: probabilities, the count, then the caches in gaitrt.state's order
            own_outputs += list(prefixed.graph.output)[2:]
            state |= {f"m{k}_{name}": shape for name, shape in json.loads(props["gaitrt.state"]).items()}
    initializers.append(helper.make_tensor("ensemble_share", onnx.TensorProto.FLOAT, [], [1.0 / len(members)]))
    nodes += [helper.make_node("Sum", averaged_outputs, ["ensemble_sum"]), helper.make_node("Mul", ["ensemble_sum", "ensemble_share"], [OUTPUT])]
    outputs = [first.graph.output[0]]
    extra = {}
    if stepped:  # every member counts the same frames: the first one's count goes out
        nodes.append(helper.make_node("Identity", [f"m0_{first.graph.output[1].name}"], [first.graph.output[1].name]))
        outputs += [first.graph.output[1], *own_outputs]
        digests = [d.get("gaitrt.weights_sha256", "") for d in meta]
        extra = {"gaitrt.state": json.dumps(state), "gaitrt.weights_sha256": hashlib.sha256(",".join(digests).encode()).hexdigest()}
    graph = helper.make_graph(nodes, "ensemble", [*shared, *own_inputs], outputs, initializers)
    model = helper.make_model(graph, opset_imports=list(first.opset_import), ir_version=first.ir_version)
    props = {k: v for k, v in meta[0].items() if k != "gaitrt.metrics"}  # the first member's scores are not the ensemble's
    if "gaitrt.model" in props:
        props["gaitrt.model"] = f"{props['gaitrt.model']} x{len(members)}"
    helper.set_model_props(model, {**props, **extra, "gaitrt.ensemble": str(len(members))})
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
        offline = [offline_path(f / Path(m["onnx"]).name) for f, m in zip(folders, metrics)]
        if all(o.is_file() for o in offline):  # a streaming run's offline graph, averaged the same way
            onnx.save(averaged([onnx.load(o) for o in offline]), offline_path(target / name))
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
