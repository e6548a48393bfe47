"""Marker-only recordings: C3D (written here with ezc3d), OpenSim TRC and Motive marker CSV
files that the tests build from a simulated take's bodies, read back into the same bodies;
the marker-set presets; explicit mappings; the up axis; errors that list the markers."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import gaitrt
from gaitrt.cli import main
from gaitrt.errors import ReadError
from gaitrt.sources import write_motive_csv
from gaitrt.sources.markers import landmark, preset_map
from gaitrt.joins import forward_vector
from gaitrt.sources.timestamps import increasing
from gaitrt.simulate import simulate
from gaitrt.simulate.markers import plug_in_gait_markers, write_c3d, write_trc

@pytest.fixture(scope="module")
def take():
    rec, _ = simulate("stand 1s, walk 3s, turn-left 2s", rate_hz=100.0, up="z")
    return rec


def _forward(rec):
    return np.array([forward_vector(rec, i) for i in range(len(rec))])


def _y_up(markers):
    """Z-up markers in Y-up axes (a proper rotation: x, z, -y)."""
    return {k: np.column_stack([v[:, 0], v[:, 2], -v[:, 1]]) for k, v in markers.items()}


def test_the_presets_know_the_common_marker_sets():
    for name, want in [("LASI", ("l", "front")), ("r.ASIS", ("r", "front")), ("L_PSIS", ("l", "back")), ("SACR", ("", "back")),
                       ("R.Heel", ("r", "heel")), ("r_calc", ("r", "heel")), ("LHEEL", ("l", "heel")), ("LP1MT", ("l", "toe")),
                       ("r_toe", ("r", "toe")), ("LLMAL", ("l", "ankle")), ("Subject1:RANK", ("r", "ankle")), ("LeftHeel", ("l", "heel"))]:
        assert landmark(name) == want, name
    assert landmark("LKNE") is None and landmark("C7") is None
    m = preset_map(["Sub:LASI", "Sub:RASI", "Sub:SACR", "Sub:LHEE", "Sub:LTOE", "Sub:LANK", "Sub:RHEE", "Sub:RTOE"])
    assert m.base == ("Sub:LASI", "Sub:RASI", "Sub:SACR") and m.left == ("Sub:LHEE", "Sub:LTOE") and m.back == ("Sub:SACR",)
    m = preset_map(["r.ASIS", "L.ASIS", "r.PSIS", "L.PSIS", "SACR", "r_calc", "L_calc", "r_toe", "L_toe"])
    assert set(m.back) == {"r.PSIS", "L.PSIS"}  # both PSIS: the sacrum is left out
    assert preset_map(["LASI", "RASI", "LHEE", "RHEE"]) is None  # no back marker: no heading


def test_a_c3d_reads_into_the_bodies_its_markers_surround(tmp_path, take):
    path = write_c3d(tmp_path / "walk.c3d", plug_in_gait_markers(take), take.rate_hz, unseen={"LHEE": slice(50, 55)})
    rec = gaitrt.read_recording(path)
    assert rec.format == "c3d" and rec.up == "z" and rec.rate_hz == 100.0 and len(rec) == len(take)
    ok = rec.valid.all(axis=1)
    for name in ("base", "left", "right"):
        assert np.max(np.abs(getattr(rec, name)[ok] - getattr(take, name)[ok])) < 1e-3
    assert not rec.valid[50:55, 1].any() and rec.valid[50:55, 2].all()  # LHEE unseen: the left foot
    assert np.min(np.sum(_forward(rec) * _forward(take), axis=1)) > 0.999  # heading from the back markers to the front
    f_markers, v1 = gaitrt.recording_features(rec, gaitrt.config_for(rec, units="body"))
    f_bodies, v2 = gaitrt.recording_features(take, gaitrt.config_for(take, units="body"))
    both = v1 & v2
    speed = gaitrt.FEATURE_NAMES.index("base_vel_x")
    assert np.corrcoef(f_markers[both, speed], f_bodies[both, speed])[0, 1] > 0.99


def test_a_trc_reads_y_up_with_blank_cells_as_gaps_and_drops_repeated_times(tmp_path, take):
    markers = plug_in_gait_markers(take)
    t = take.t.copy()
    t[30] = t[29]  # a repeated frame after a drop
    path = write_trc(tmp_path / "walk.trc", _y_up(markers), t, take.rate_hz, unseen={("RTOE", 80)})
    with pytest.warns(UserWarning, match="dropped 1 frames"):
        rec = gaitrt.read_recording(path)
    assert rec.format == "trc" and rec.up == "y" and len(rec) == len(take) - 1
    assert not rec.valid[79, 2] and rec.valid[79, :2].all()  # frame 80 is row 79 after the drop
    height = np.median(rec.base[:, 1] - rec.left[:, 1])
    assert height > 0.5  # Y up


def test_up_along_minus_y_is_turned_to_z(tmp_path, take):
    flipped = {k: np.column_stack([v[:, 0], -v[:, 2], v[:, 1]]) for k, v in plug_in_gait_markers(take).items()}  # up is -Y
    rec = gaitrt.read_recording(write_c3d(tmp_path / "flip.c3d", flipped, take.rate_hz))
    assert rec.up == "z" and np.median(rec.base[:, 2] - rec.left[:, 2]) > 0.5


def test_an_explicit_mapping_wins_and_unknown_sets_list_their_markers(tmp_path, take):
    markers = plug_in_gait_markers(take)
    renamed = {f"M{k}": v for k, v in enumerate(markers.values())}
    path = write_c3d(tmp_path / "odd.c3d", renamed, take.rate_hz)
    with pytest.raises(ReadError) as e:
        gaitrt.read_recording(path)
    assert "no marker set recognised" in str(e.value) and "M0, M1" in str(e.value)
    assert 'read_recording(path, markers="base=' in str(e.value) and '(give --markers "base=' in e.value.render("cli")
    rec = gaitrt.read_recording(path, markers="base=M0,M1,M2,M3 left=M4,M5 right=M6,M7")
    assert rec.base_quat is None  # names that say nothing of front and back: no heading
    assert np.max(np.abs(rec.base - take.base)) < 1e-3
    with pytest.raises(ReadError, match="no marker 'M99' for the left"):
        gaitrt.read_recording(path, markers="base=M0 left=M99 right=M6")
    with pytest.raises(ReadError, match="unknown body 'torso'"):
        gaitrt.read_recording(path, markers="torso=M0 left=M4 right=M6")


def test_the_cli_reads_a_trc_with_markers_and_says_where_it_fails(tmp_path, take):
    path = write_trc(tmp_path / "walk.trc", _y_up(plug_in_gait_markers(take)), take.t, take.rate_hz)
    r = CliRunner().invoke(main, ["features", str(path)])
    assert r.exit_code == 0 and "trc" in r.output
    r = CliRunner().invoke(main, ["features", str(path), "--markers", "base=LASI left=LHEE"])
    assert r.exit_code == 2 and "no markers given for right" in r.output
    r = CliRunner().invoke(main, ["features", str(path), "--scale", "0.01"])
    assert r.exit_code == 2 and "--scale does not apply to a TRC file" in r.output
    bad = tmp_path / "bad.trc"
    lines = path.read_text().splitlines()
    lines[2] = lines[2].replace("mm", "furlongs")
    lines[7] = lines[7].replace(lines[7].split("\t")[3], "1.2.3", 1)
    bad.write_text("\n".join(lines[:3] + lines[3:]) + "\n")
    r = CliRunner().invoke(main, ["features", str(bad)])
    assert r.exit_code == 2 and f"{bad}:3:5: expected Units mm, cm or m" in r.output


def test_a_motive_marker_export_reads_through_the_presets(tmp_path, take):
    markers = plug_in_gait_markers(take)
    names = list(markers)
    y_up = _y_up(markers)
    header = ["Format Version,1.23,Take Name,m,Capture Frame Rate,100.000000,Export Frame Rate,100.000000,Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global", ""]
    header += [",Type," + ",".join(["Marker"] * 3 * len(names)), ",Name," + ",".join(f"Skel:{n}" for n in names for _ in range(3)),
               ",ID," + ",".join(str(k) for k in range(len(names)) for _ in range(3)), ",," + ",".join(["Position"] * 3 * len(names)),
               "Frame,Time (Seconds)," + ",".join("X,Y,Z" for _ in names)]
    rows = [f"{k},{t:.6f}," + ",".join(f"{v:.3f}" for n in names for v in y_up[n][k] * 1000) for k, t in enumerate(take.t)]
    path = tmp_path / "markers.csv"
    path.write_text("\n".join(header + rows) + "\n")
    rec = gaitrt.read_recording(path)
    assert rec.up == "y" and rec.metadata["markers"]["base"] == ["Skel:LASI", "Skel:RASI", "Skel:LPSI", "Skel:RPSI"]
    assert np.max(np.abs(rec.base[:, 1] - take.base[:, 2])) < 1e-3
    r = CliRunner().invoke(main, ["classify", str(path), "-o", str(tmp_path / "out.csv")])
    assert r.exit_code == 0, r.output


def test_a_skeleton_root_named_after_its_skeleton_is_the_base(tmp_path, bandai_walk):
    path = write_motive_csv(bandai_walk, tmp_path / "bones.csv")
    text = path.read_text().replace("Waist", "763:763").replace("LeftFoot", "763:LFoot").replace("RightFoot", "763:RFoot").replace(",Rigid Body,", ",Bone,")
    path.write_text(text.replace("Rigid Body", "Bone"))
    rec = gaitrt.read_recording(path)
    assert rec.metadata["bodies"] == {"base": "763:763", "left": "763:LFoot", "right": "763:RFoot"}


def test_increasing_drops_repeats_and_one_absurd_time_only():
    t = np.array([0.0, 0.1, 0.1, 0.2, 1e12, 0.3, 0.25, 0.4])
    assert increasing(t).tolist() == [True, True, False, True, False, True, False, True]


def test_a_truncated_or_crashing_c3d_is_a_read_error_not_a_crash(tmp_path, take, monkeypatch):
    import gaitrt.sources.c3d as c3d

    path = write_c3d(tmp_path / "walk.c3d", plug_in_gait_markers(take), take.rate_hz)
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(path.read_bytes()[:-3000])  # ezc3d 1.7 segfaults on this
    with pytest.raises(ReadError, match="truncated"):
        gaitrt.read_recording(cut)
    # Whatever ezc3d does in its child process (here: a segfault), the caller gets a ReadError.
    monkeypatch.setattr(c3d, "CHILD", [c3d.sys.executable, "-c", "import ctypes; ctypes.string_at(0)"])
    with pytest.raises(ReadError, match=r"not a readable C3D file \(ezc3d: signal 11\)"):
        gaitrt.read_recording(path)
