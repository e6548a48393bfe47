"""Motive CSV: the genuine exports in ../shared/data and small files built here."""

from __future__ import annotations

import numpy as np
import pytest

import gaitrt
from conftest import data_path
from gaitrt import ReadError

SAMPLE = "motive_csv/cmuphyscomp_hmv-s16/sample_optitrack_take.csv"


def test_the_genuine_1_21_take_reads_with_its_one_body_named(monkeypatch):
    from gaitrt.sources import joints

    path = data_path(SAMPLE)
    with pytest.raises(ReadError, match="bodies here: Rigid Body 1"):
        gaitrt.read_recording(path)
    with pytest.raises(ReadError, match="the base and the left are the same body, 'Rigid Body 1'"):
        gaitrt.read_recording(path, base="Rigid Body 1", left="Rigid Body 1", right="Rigid Body 1")
    monkeypatch.setattr(joints, "shared_body", lambda chosen: None)  # this take has one body: read its numbers anyway
    rec = gaitrt.read_recording(path, base="Rigid Body 1", left="Rigid Body 1", right="Rigid Body 1")
    assert len(rec) == 250 and rec.rate_hz == 120.0 and rec.format == "motive_csv"
    assert np.allclose(rec.base[0], [0.060002, 0.019150, 0.076611])
    assert np.allclose(rec.base_quat[0], [0.000035, 0.000016, -0.000030, -1.0])
    assert np.allclose(np.diff(rec.t), 1 / 120, atol=1e-5)


def test_a_file_with_no_data_columns_says_so():
    with pytest.raises(ReadError, match="no rigid body or bone columns"):
        gaitrt.read_recording(data_path("motive_csv/ha5dzs_optitrack-motive-file-converter/test_default.csv"))


def test_markers_only_says_so():
    with pytest.raises(ReadError, match="no rigid body or bone columns"):
        gaitrt.read_recording(data_path("motive_csv/ha5dzs_optitrack-motive-file-converter/test_markers_enabled.csv"))


def motive_text(units="Millimeters", version="1.25", rows=None, bom=False, trailing=""):
    """A small three-rigid-body export in the 1.23/1.25 layout."""
    bodies = ["Waist", "LeftFoot", "RightFoot"]
    cols = [(b, kind, axis) for b in bodies for kind, axes in (("Rotation", "XYZW"), ("Position", "XYZ")) for axis in axes]
    lines = [
        f"Format Version,{version},Take Name,t,Capture Frame Rate,120,Export Frame Rate,120,Rotation Type,Quaternion,Length Units,{units},Coordinate Space,Global",
        "," * 5,
        ",Type," + ",".join("Rigid Body" for _ in cols),
        ",Name," + ",".join(b for b, _, _ in cols),
        ",ID," + ",".join(str(bodies.index(b) + 1) for b, _, _ in cols),
    ]
    if version == "1.25":
        lines.append(",Parent," + ",".join("" for _ in cols))
    lines += [",," + ",".join(k for _, k, _ in cols), "Frame,Time (Seconds)," + ",".join(a for _, _, a in cols)]
    if rows is None:
        rows = []
        for i in range(5):
            vals = []
            for b in bodies:
                x = {"Waist": (0, 950, 0), "LeftFoot": (100, 80, 0), "RightFoot": (-100, 80, 0)}[b]
                vals += ["0", "0", "0", "1", str(x[0]), str(x[1]), str(x[2] + 10 * i)]
            rows.append(f"{i},{i / 120:.6f}," + ",".join(vals) + trailing)
    text = "\n".join(lines + rows) + "\n"
    return ("\ufeff" if bom else "") + text


@pytest.mark.parametrize("version", ["1.23", "1.25"])
def test_millimetres_bom_and_trailing_commas(tmp_path, version):
    p = tmp_path / "take.csv"
    p.write_text(motive_text(version=version, bom=True, trailing=",,"), encoding="utf-8")
    rec = gaitrt.read_recording(p)
    assert rec.metadata["bodies"] == {"base": "Waist", "left": "LeftFoot", "right": "RightFoot"}
    assert np.allclose(rec.base[0], [0, 0.95, 0]) and np.allclose(rec.left[4], [0.1, 0.08, 0.04])
    assert rec.valid.all()


def test_blank_cells_are_occlusions(tmp_path):
    text = motive_text(units="Meters")
    lines = text.splitlines()
    cells = lines[-2].split(",")
    cells[2 + 7 + 4] = ""  # LeftFoot position X of frame 3
    lines[-2] = ",".join(cells)
    p = tmp_path / "gap.csv"
    p.write_text("\n".join(lines) + "\n")
    rec = gaitrt.read_recording(p)
    assert not rec.valid[3, 1] and rec.valid[3, 0] and np.isnan(rec.left[3, 0])
    f, ok = gaitrt.recording_features(rec)
    assert np.all(np.isfinite(f))


@pytest.mark.parametrize(
    "mutate, message, line",
    [
        (lambda ls: ls[:-1] + [ls[-1][: len(ls[-1]) // 2]], "truncated row", 13),
        (lambda ls: ls[:-1] + [ls[-1].replace("0.033333", "zz", 1)], "expected a number, found 'zz'", 13),
        (lambda ls: [ls[0]] + [l for l in ls[1:] if not l.startswith("Frame,")], "header row starting with 'Frame,'", None),
        (lambda ls: [ls[0].replace("Quaternion", "XYZ")] + ls[1:], "Rotation Type", 1),
        (lambda ls: [ls[0].replace("Millimeters", "Furlongs")] + ls[1:], "unknown Length Units", 1),
        (lambda ls: [l.replace("LeftFoot", "Hand") for l in ls], "no body for the left", None),
    ],
)
def test_bad_files_name_the_line_and_what_was_expected(tmp_path, mutate, message, line):
    lines = motive_text(version="1.25").splitlines()
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(mutate(lines)) + "\n")
    with pytest.raises(ReadError, match=message) as err:
        gaitrt.read_recording(p)
    if line is not None:
        assert err.value.line == line, str(err.value)
    assert str(p) in str(err.value)


def test_an_empty_file_is_an_error(tmp_path):
    p = tmp_path / "empty.csv"
    p.write_text("")
    with pytest.raises(ReadError, match="empty"):
        gaitrt.read_recording(p)


# --- the writer and the streaming reader -------------------------------------------------

from gaitrt.sources.motive_csv import iter_motive_csv  # noqa: E402
from gaitrt.sources.motive_csv_writer import write_motive_csv  # noqa: E402


def _same(a, b, atol):
    assert len(a) == len(b)
    assert np.array_equal(a.valid, b.valid)
    for name in ("t", "base", "left", "right"):
        x, y = getattr(a, name), getattr(b, name)
        ok = np.isfinite(x)
        assert np.array_equal(ok, np.isfinite(y)), name
        assert np.max(np.abs(x[ok] - y[ok]), initial=0) <= atol, name
    if a.base_quat is None:
        assert b.base_quat is None
    else:
        ok = a.valid[:, 0]
        assert np.max(np.abs(a.base_quat[ok] - b.base_quat[ok])) <= 1e-6


@pytest.mark.parametrize("units", ["Meters", "Millimeters"])
def test_a_real_bvh_round_trips_through_the_writer_to_1e_6_m(tmp_path, bandai_walk, units):
    path = write_motive_csv(bandai_walk, tmp_path / "walk.csv", units=units)
    back = gaitrt.read_recording(path)
    assert back.format == "motive_csv" and back.rate_hz == pytest.approx(bandai_walk.rate_hz)
    _same(bandai_walk, back, atol=1e-6)


def test_occlusions_and_a_missing_orientation_round_trip(tmp_path, hdm05_jog):
    valid = hdm05_jog.valid.copy()
    valid[10:20, 1] = False
    valid[30:33, 0] = False
    nan_where = lambda a, k: np.where(valid[:, [k]], a, np.nan)  # noqa: E731
    rec = gaitrt.Recording(
        t=hdm05_jog.t, base=nan_where(hdm05_jog.base, 0), left=nan_where(hdm05_jog.left, 1), right=hdm05_jog.right,
        base_quat=None, valid=valid, rate_hz=hdm05_jog.rate_hz,
    )
    back = gaitrt.read_recording(write_motive_csv(rec, tmp_path / "jog.csv"))
    _same(rec, back, atol=1e-6)


def test_a_z_up_recording_is_written_y_up(tmp_path):
    n = 4
    rec = gaitrt.Recording(
        t=np.arange(n) / 100.0, base=np.tile([1.0, 2.0, 0.9], (n, 1)), left=np.tile([1.0, 2.1, 0.05], (n, 1)),
        right=np.tile([1.0, 1.9, 0.05], (n, 1)), base_quat=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        valid=np.ones((n, 3), bool), rate_hz=100.0, up="z",
    )
    back = gaitrt.read_recording(write_motive_csv(rec, tmp_path / "z.csv"))
    assert back.up == "y" and np.allclose(back.base[0], [2.0, 0.9, 1.0])


def test_the_streaming_reader_yields_the_same_frames(tmp_path, hdm05_jog):
    path = write_motive_csv(hdm05_jog, tmp_path / "jog.csv")
    whole = gaitrt.read_recording(path)
    for chunk in (1, 7):
        parts = list(iter_motive_csv(path, chunk=chunk))
        assert all(len(p) <= chunk for p in parts)
        assert np.array_equal(np.concatenate([p.base for p in parts]), whole.base)
        assert np.array_equal(np.concatenate([p.t for p in parts]), whole.t)


def test_the_streaming_reader_names_the_bad_line(tmp_path):
    text = motive_text().splitlines()
    text[-2] = text[-2].replace(",950,", ",9x0,", 1)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(text) + "\n")
    with pytest.raises(ReadError) as whole:
        gaitrt.read_recording(bad)
    with pytest.raises(ReadError) as streamed:
        list(iter_motive_csv(bad))
    assert str(streamed.value) == str(whole.value)
    assert whole.value.line == len(text) - 1 and "'9x0'" in str(whole.value)


def test_the_fast_parser_and_the_careful_one_agree(tmp_path, monkeypatch, hdm05_jog):
    """Empty cells (runs of them, at a row's end) and trailing commas: the loadtxt path and
    the row-by-row path give the same numbers."""
    import gaitrt.sources.motive_csv as motive

    valid = hdm05_jog.valid.copy()
    valid[5:9, 0] = valid[7:12, 2] = False
    rec = gaitrt.Recording(t=hdm05_jog.t, base=np.where(valid[:, [0]], hdm05_jog.base, np.nan), left=hdm05_jog.left, right=np.where(valid[:, [2]], hdm05_jog.right, np.nan), base_quat=np.where(valid[:, [0]], hdm05_jog.base_quat, np.nan), valid=valid, rate_hz=120.0)
    path = write_motive_csv(rec, tmp_path / "gaps.csv", units="Millimeters")
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:7] + [line + ",," for line in lines[7:]]) + "\n")
    fast = gaitrt.read_recording(path)
    monkeypatch.setattr(motive, "_fast_columns", lambda *a: None)
    careful = gaitrt.read_recording(path)
    for name in ("t", "base", "left", "right", "base_quat", "valid"):
        assert np.array_equal(getattr(fast, name), getattr(careful, name), equal_nan=name != "valid")
    assert not fast.valid[6, 0] and not fast.valid[10, 2]


def test_a_frame_rate_that_is_not_a_number_names_its_cell(tmp_path):
    """Found by the mutated-file property test: this used to be a bare ValueError."""
    path = tmp_path / "rate.csv"
    path.write_text(motive_text().replace("Export Frame Rate,120,", "Export Frame Rate,120Rotation Type,", 1))
    with pytest.raises(ReadError, match="expected a number for Export Frame Rate, found '120Rotation Type'") as e:
        gaitrt.read_recording(path)
    assert (e.value.line, e.value.column) == (1, 8)


def test_repeated_times_are_dropped_with_a_warning_that_counts_them(tmp_path, bandai_walk):
    # Real exports repeat a frame after a dropped one; that used to fail the whole file.
    path = gaitrt.sources.write_motive_csv(bandai_walk, tmp_path / "repeat.csv")
    lines = path.read_text().splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("Frame,")) + 1
    lines.insert(first + 10, lines[first + 10])
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(UserWarning, match="dropped 1 frames whose time does not increase"):
        rec = gaitrt.read_recording(path)
    assert len(rec) == len(bandai_walk)
    gaitrt.recording_features(rec)  # times increase: the features accept it
