"""Whole archives (`gaitrt classify PATH... -o FOLDER`): files, folders and globs, one output
per input and a summary, a bad file reported and skipped, resumable, on worker processes
and on a Ray cluster started on loopback."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from conftest import HDM05_JOG, data_path
from gaitrt.archive import JobSettings, expand_inputs, plan_jobs
from gaitrt.cli import main
from gaitrt.errors import ConfigError
from gaitrt.simulate import simulate, write_simulated


@pytest.fixture(scope="module")
def archive(tmp_path_factory) -> Path:
    """Three SIMULATED takes (two with one name in different folders, label files beside
    them) and a file that is not a recording."""
    root = tmp_path_factory.mktemp("archive")
    for folder, script in (("a", "stand 1s, walk 3s"), ("b", "walk 2s, jog 2s"), ("b/deeper", "stand 2s")):
        (root / folder).mkdir(parents=True, exist_ok=True)
        name = "take.csv" if folder != "b/deeper" else "quiet.csv"
        write_simulated(*simulate(script), root / folder / name)
    (root / "b" / "broken.csv").write_text("Format Version,1.23,Take Name,x\nnot,a,take\n")
    return root


def _classify(*args: str):
    return CliRunner().invoke(main, ["classify", *args, "--no-progress"])


def test_inputs_from_folders_and_globs_each_once_without_label_files(archive):
    found = expand_inputs([archive, str(archive / "a" / "*.csv"), str(archive / "b*")])
    names = sorted(p.relative_to(archive).as_posix() for p in found)
    assert names == ["a/take.csv", "b/broken.csv", "b/deeper/quiet.csv", "b/take.csv"]
    jobs = plan_jobs(found, Path("/out"), JobSettings())
    assert len({j.output for j in jobs}) == 4 and Path("/out/a/take.csv.modes.csv") in {j.output for j in jobs}
    with pytest.raises(ConfigError, match="no such file or folder"):
        expand_inputs([archive / "missing"])
    with pytest.raises(ConfigError, match="no recordings there"):
        expand_inputs([str(archive / "*.bvh")])


def test_a_folder_is_classified_with_a_bad_file_reported_and_the_rest_done(archive, tmp_path):
    out = tmp_path / "out"
    r = _classify(str(archive), "-o", str(out), "--jobs", "2")
    assert r.exit_code == 1, r.output  # one input failed: the run says so, after doing the rest
    assert "broken.csv" in r.output and "3 classified" in r.output and "1 failed" in r.output
    rows = {Path(row["input"]).relative_to(archive).as_posix(): row for row in csv.DictReader(open(out / "summary.csv"))}
    assert rows["b/broken.csv"]["status"] == "failed" and "broken.csv" in rows["b/broken.csv"]["error"]
    assert all(rows[k]["status"] == "done" for k in ("a/take.csv", "b/take.csv", "b/deeper/quiet.csv"))
    # Each output is what classifying that one file gives.
    single = tmp_path / "single.csv"
    assert _classify(str(archive / "b" / "take.csv"), "-o", str(single)).exit_code == 0
    assert (out / "b" / "take.csv.modes.csv").read_text() == single.read_text()
    modes = json.loads((out / "b" / "take.csv.summary.json").read_text())["time_per_mode_s"]
    assert modes.get("jog", 0) > 1.0 and float(rows["b/take.csv"]["s_jog"]) == modes["jog"]


def test_a_second_run_skips_what_is_done_and_redoes_what_changed(archive, tmp_path):
    out = tmp_path / "out"
    _classify(str(archive), "-o", str(out))
    first = (out / "a" / "take.csv.modes.csv").stat().st_mtime_ns
    again = _classify(str(archive), "-o", str(out))
    assert "0 classified, 3 already done, 1 failed" in again.output
    assert (out / "a" / "take.csv.modes.csv").stat().st_mtime_ns == first
    later = time.time() + 5
    os.utime(archive / "a" / "take.csv", (later, later))  # the input changed: classified again
    third = _classify(str(archive), "-o", str(out))
    assert "1 classified, 2 already done" in third.output
    assert "3 classified" in _classify(str(archive), "-o", str(out), "--no-resume").output


def test_many_inputs_need_an_output_folder(archive, tmp_path):
    r = _classify(str(archive))
    assert r.exit_code == 2 and "-o FOLDER" in r.output
    (tmp_path / "file").write_text("")
    r = _classify(str(archive), "-o", str(tmp_path / "file"))
    assert r.exit_code == 2 and "is a file" in r.output
    r = _classify(str(archive), "-o", str(tmp_path / "o"), "--plot", str(tmp_path / "p.png"))
    assert r.exit_code == 2 and "one recording" in r.output


def test_a_real_recording_among_simulated_ones(archive, tmp_path):
    out = tmp_path / "out"
    r = _classify(str(data_path(HDM05_JOG)), str(archive / "a"), "-o", str(out))
    assert r.exit_code == 0, r.output
    row = json.loads(next(out.rglob("HDM_bd_jog*.summary.json")).read_text())
    assert row["status"] == "done" and row["offline_graph"] and row["time_per_mode_s"].get("jog", 0) > 0.5


def test_a_ray_cluster_on_loopback_gives_the_local_outputs(archive, tmp_path):
    pytest.importorskip("ray")
    local, on_ray = tmp_path / "local", tmp_path / "ray"
    _classify(str(archive), "-o", str(local))
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    done = subprocess.run([sys.executable, "-m", "gaitrt.cli", "classify", str(archive), "-o", str(on_ray), "--ray", "local", "--jobs", "2", "--no-progress"], env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 1, done.stderr[-2000:]  # the broken file, as locally
    assert "3 classified" in done.stdout
    for produced in local.rglob("*.modes.csv"):
        assert (on_ray / produced.relative_to(local)).read_text() == produced.read_text()


def test_ctrl_c_lets_running_files_finish_and_the_next_run_resumes(tmp_path):
    import signal

    folder = tmp_path / "takes"
    folder.mkdir()
    rec, labels = simulate("walk 20s")  # long enough that the run is still going when the signal comes
    for i in range(30):
        write_simulated(rec, labels, folder / f"take{i:02d}.csv")
    out = tmp_path / "out"
    # Python turns SIGINT into KeyboardInterrupt only if its parent left SIGINT alone; a CI
    # runner started in the background may ignore it, so the child says so itself.
    argv = ["gaitrt", "classify", str(folder), "-o", str(out), "--jobs", "2", "--no-progress"]
    start = f"import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); sys.argv = {argv!r}; runpy.run_module('gaitrt.cli', run_name='__main__')"
    cmd = [sys.executable, "-c", start]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (out.exists() and any(out.rglob("*.summary.json"))):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)  # as Ctrl-C, to the command alone
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert "interrupted" in err and "Traceback" not in err
    done = len(list(out.rglob("*.summary.json")))
    assert 1 <= done < 30
    assert len(list(out.rglob("*.modes.csv"))) == done and not list(out.rglob(".*.tmp"))  # whole outputs only
    again = _classify(str(folder), "-o", str(out))
    assert again.exit_code == 0 and f"{30 - done} classified, {done} already done" in again.output
