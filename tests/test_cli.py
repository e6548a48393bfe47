"""The command line: output on a real recording, one-line errors and exit codes on bad input."""

from __future__ import annotations

import numpy as np
from click.testing import CliRunner

from conftest import BANDAI_WALK, data_path
from gaitrt.cli import main


def test_features_summarises_and_writes_csv(tmp_path):
    out = tmp_path / "features.csv"
    result = CliRunner().invoke(main, ["features", str(data_path(BANDAI_WALK)), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "195 frames" in result.output and "base_vel_x" in result.output
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape == (195, 36)


def test_an_unreadable_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    result = CliRunner().invoke(main, ["features", str(bad)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "broken.bvh:4" in result.output and "expected an OFFSET value" in result.output
    missing = CliRunner().invoke(main, ["features", str(tmp_path / "nope.csv")])
    assert missing.exit_code == 2 and "cannot open" in missing.output


def test_a_non_numeric_bvh_cell_names_its_line_and_column(tmp_path):
    import pytest

    import gaitrt

    bvh = tmp_path / "cell.bvh"
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 90 0\n0 9x 0\n")
    with pytest.raises(gaitrt.ReadError, match=r"cell.bvh:15:3: expected a number in frame 1, found '9x'"):
        gaitrt.read_recording(bvh, scale=0.01, left="Hips", right="Hips")


def test_hints_are_in_the_syntax_of_the_interface_that_shows_them(tmp_path):
    from gaitrt.errors import ReadError

    e = ReadError(tmp_path / "x.amc", "cannot tell which skeleton", options=("asf",))
    assert str(e).endswith("(give read_recording(path, asf=...))") and e.render("cli").endswith("(give --asf FILE)")
    e = ReadError("f.csv", "no body", 7, options=("base", "left", "right", "|", "markers"))
    assert e.render("cli") == 'f.csv:7: no body (give --base NAME --left NAME --right NAME, or --markers "base=A,B,... left=C,... right=E,...")'
    bvh = tmp_path / "tiny.bvh"  # a pelvis 5 units high: no unit guess applies
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n JOINT LeftFoot\n {\n  OFFSET 1 -5 0\n  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 0 1\n  }\n }\n JOINT RightFoot\n {\n  OFFSET -1 -5 0\n  CHANNELS 0\n  End Site\n  {\n   OFFSET 0 0 1\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n0 5 0\n0 5 0\n")
    r = CliRunner().invoke(main, ["features", str(bvh)])
    assert r.exit_code == 2 and "(give --scale METRES_PER_UNIT)" in r.output and "read_recording" not in r.output


def test_an_output_into_a_missing_folder_is_a_usage_error_before_any_work(tmp_path):
    wav = data_path(BANDAI_WALK)
    for args in (["classify", str(wav), "-o", str(tmp_path / "no" / "out.csv")], ["features", str(wav), "-o", str(tmp_path / "no" / "f.csv")],
                 ["simulate", "stand 1s", "-o", str(tmp_path / "no" / "take.csv")]):
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 2 and "does not exist" in r.output and "Traceback" not in r.output, args
