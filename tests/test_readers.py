"""Readers on every shared recording (plausible values), forward kinematics against small
hand-built files with known answers, and mutated Motive files (a Recording or the
documented error, nothing else)."""

from __future__ import annotations

import csv
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gaitrt
from conftest import DATA
from gaitrt import ReadError
from test_motive_csv import motive_text


def manifest_rows():
    """Rows of the main manifest and of CMU's (kept apart in the data folder)."""
    rows = []
    for name in ("MANIFEST.csv", "cmu_subsets/MANIFEST.csv"):
        path = DATA / name
        if path.exists():
            with open(path, encoding="utf-8") as f:
                rows += [pytest.param(row, id=row["file"].rsplit("/", 1)[-1]) for row in csv.DictReader(f)]
    return rows or [pytest.param(None, marks=pytest.mark.skip(reason="no shared data"))]


@pytest.mark.parametrize("row", manifest_rows())
def test_every_shared_recording_reads_with_plausible_values(row):
    from gaitrt.labelling import SUSPECT_RATE_HZ

    path = DATA / row["file"]
    if row["label"] == "parser_test_only":
        with pytest.raises(ReadError):  # markers or one body only: no waist and feet
            gaitrt.read_recording(path)
        return
    suspect = "rate suspect" in row["notes"]
    rec = gaitrt.read_recording(path, **({"rate_hz": SUSPECT_RATE_HZ} if suspect else {}))
    rate = SUSPECT_RATE_HZ if suspect else float(row["rate_hz"])
    assert rec.rate_hz == pytest.approx(rate)
    assert rec.duration_s == pytest.approx(float(row["duration_s"]) * float(row["rate_hz"]) / rate, abs=2 / rec.rate_hz)
    # Placeholder frames that open some CMU conversions (pelvis at the origin) are occluded.
    assert rec.valid[5:].all() and np.isfinite(rec.base[5:]).all() and np.isfinite(rec.base_quat).all()
    rec = gaitrt.Recording(**{**rec.__dict__, "t": rec.t[5:], "base": rec.base[5:], "left": rec.left[5:], "right": rec.right[5:], "base_quat": rec.base_quat[5:], "valid": rec.valid[5:]})
    up = 1  # Y up
    feet = np.minimum(rec.left[:, up], rec.right[:, up])
    pelvis = np.median(rec.base[:, up])
    if row["label"] != "mixed":  # CMU's mixed trials include walks on raised uneven terrain
        assert 0.0 < feet.min() < 0.2  # the ankles just above the floor at their lowest
    if row["label"] == "stand":
        assert 0.7 < pelvis < 1.2  # a standing adult's pelvis
    else:
        assert 0.6 < pelvis < 1.3  # squats dip, hops rise
    assert np.allclose(np.linalg.norm(rec.base_quat, axis=1), 1.0, atol=1e-6)


# --- BVH forward kinematics on a hand-built file --------------------------------------

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT LeftUpLeg
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT LeftLeg
    {
      OFFSET 0 -45 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftFoot
      {
        OFFSET 0 -45 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 0 0 10
        }
      }
    }
  }
  JOINT RightUpLeg
  {
    OFFSET -10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightLeg
    {
      OFFSET 0 -45 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT RightFoot
      {
        OFFSET 0 -45 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {
          OFFSET 0 0 10
        }
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.01
"""


def bvh_frame(hips=(0, 100, 0), hips_rot=(0, 0, 0), left_hip=(0, 0, 0)):
    zero = [0, 0, 0]
    values = [*hips, *hips_rot, *left_hip, *zero, *zero, *zero, *zero, *zero]
    return " ".join(str(v) for v in values)


def test_bvh_forward_kinematics_has_the_known_answers(tmp_path):
    text = BVH + "\n".join([bvh_frame(), bvh_frame(hips_rot=(0, 0, 90)), bvh_frame(left_hip=(0, 90, 0))]) + "\n"
    path = tmp_path / "legs.bvh"
    path.write_text(text)
    rec = gaitrt.read_recording(path)  # 100 units of pelvis height: centimetres
    assert rec.rate_hz == 100.0 and rec.metadata["scale"] == 0.01
    assert np.allclose(rec.base[0], [0, 1.0, 0]) and np.allclose(rec.left[0], [0.1, 0.1, 0]) and np.allclose(rec.right[0], [-0.1, 0.1, 0])
    # Frame 2: the hips turn 90 degrees about Y (channel order Z X Y, only Y non-zero): x -> -z.
    assert np.allclose(rec.left[1], [0, 0.1, -0.1], atol=1e-9) and np.allclose(rec.right[1], [0, 0.1, 0.1], atol=1e-9)
    s = math.sqrt(0.5)
    assert np.allclose(np.abs(rec.base_quat[1]), [0, s, 0, s])
    # Frame 3: the left hip flexes 90 degrees about X: the leg (0, -90, 0) cm swings to (0, 0, -90).
    assert np.allclose(rec.left[2], [0.1, 1.0, -0.9], atol=1e-9) and np.allclose(rec.right[2], rec.right[0])


def test_a_bvh_with_a_broken_hierarchy_names_the_line(tmp_path):
    path = tmp_path / "broken.bvh"
    path.write_text(BVH.replace("    OFFSET 10 0 0\n", "    OFFSET 10 zero 0\n"))
    with pytest.raises(ReadError) as e:
        gaitrt.read_recording(path)
    assert (e.value.line, e.value.column) == (8, 15) and "expected an OFFSET value" in str(e.value)


# --- ASF/AMC forward kinematics on a hand-built skeleton --------------------------------

ASF = """:version 1.10
:name test
:units
  mass 1.0
  length 0.0254
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     name lhipjoint
     direction 1 0 0
     length 0.1
     axis 0 0 0 XYZ
  end
  begin
     name lfemur
     direction 0 -1 0
     length 0.45
     axis 0 90 0 XYZ
     dof rx
  end
  begin
     name ltibia
     direction 0 -1 0
     length 0.45
     axis 0 0 0 XYZ
     dof rx
  end
  begin
     name lfoot
     direction 0 0 1
     length 0.1
     axis 0 0 0 XYZ
  end
  begin
     name rhipjoint
     direction -1 0 0
     length 0.1
     axis 0 0 0 XYZ
  end
  begin
     name rfemur
     direction 0 -1 0
     length 0.45
     axis 0 0 0 XYZ
     dof rx
  end
  begin
     name rtibia
     direction 0 -1 0
     length 0.45
     axis 0 0 0 XYZ
     dof rx
  end
  begin
     name rfoot
     direction 0 0 1
     length 0.1
     axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root lhipjoint rhipjoint
    lhipjoint lfemur
    lfemur ltibia
    ltibia lfoot
    rhipjoint rfemur
    rfemur rtibia
    rtibia rfoot
  end
"""


def amc_frame(k, root=(0, 1, 0, 0, 0, 0), lfemur=0.0, rfemur=0.0):
    return f"{k}\nroot {' '.join(map(str, root))}\nlfemur {lfemur}\nltibia 0\nrfemur {rfemur}\nrtibia 0\n"


def test_amc_forward_kinematics_has_the_known_answers(tmp_path):
    (tmp_path / "skeleton.asf").write_text(ASF)
    path = tmp_path / "test_motion_120.amc"
    path.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + amc_frame(1) + amc_frame(2, lfemur=90, rfemur=90) + amc_frame(3, root=(0, 1, 0, 0, 90, 0)))
    rec = gaitrt.read_recording(path)  # length 0.0254: one unit is a metre
    assert rec.rate_hz == 120.0 and rec.metadata["metres_per_unit"] == pytest.approx(1.0)
    assert np.allclose(rec.left[0], [0.1, 0.1, 0]) and np.allclose(rec.right[0], [-0.1, 0.1, 0])
    # Frame 2, right: rx 90 about the bone's own x (axis 0 0 0): the leg swings to -z.
    assert np.allclose(rec.right[1], [-0.1, 1.0, -0.9], atol=1e-9)
    # Frame 2, left: the femur's axis is turned 90 degrees about Y, so its local x is world
    # -z, and rx 90 turns the leg about -z: from -y to -x.
    assert np.allclose(rec.left[1], [0.1 - 0.9, 1.0, 0], atol=1e-9)
    # Frame 3: the root turns 90 degrees about Y: the left hip (+x) goes to -z.
    assert np.allclose(rec.left[2], [0, 0.1, -0.1], atol=1e-9)
    s = math.sqrt(0.5)
    assert np.allclose(np.abs(rec.base_quat[2]), [0, s, 0, s])


def test_an_amc_with_a_short_bone_line_names_the_line(tmp_path):
    (tmp_path / "skeleton.asf").write_text(ASF)
    path = tmp_path / "bad_120.amc"
    path.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + amc_frame(1).replace("root 0 1 0 0 0 0", "root 0 1 0 0 0"))
    with pytest.raises(ReadError, match="expected 6 values for root") as e:
        gaitrt.read_recording(path)
    assert e.value.line == 4


def test_an_amc_value_that_is_not_a_number_names_its_line(tmp_path):
    # The values are converted all at once; the line is found again when one is bad.
    (tmp_path / "skeleton.asf").write_text(ASF)
    path = tmp_path / "bad_120.amc"
    path.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + amc_frame(1) + amc_frame(2).replace("lfemur 0.0", "lfemur x0.5"))
    with pytest.raises(ReadError, match="expected a number for lfemur, found 'x0.5'") as e:
        gaitrt.read_recording(path)
    assert e.value.line == 11  # frame 2's lfemur line


def test_an_amc_frame_without_a_bone_that_others_have_is_named(tmp_path):
    (tmp_path / "skeleton.asf").write_text(ASF)
    path = tmp_path / "bad_120.amc"
    path.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + amc_frame(1) + amc_frame(2).replace("ltibia 0\n", "") + amc_frame(3))
    with pytest.raises(ReadError, match="frame 2 has no values for ltibia"):
        gaitrt.read_recording(path)


def test_an_amc_bone_given_twice_in_a_frame_keeps_the_last(tmp_path):
    (tmp_path / "skeleton.asf").write_text(ASF)
    path = tmp_path / "twice_120.amc"
    path.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + amc_frame(1).replace("lfemur 0.0\n", "lfemur 45\nlfemur 90\n") + amc_frame(2, lfemur=90))
    rec = gaitrt.read_recording(path)
    assert np.allclose(rec.left[0], rec.left[1])


@pytest.mark.parametrize(
    ("old", "new", "message", "at"),
    [
        # found by the fuzzer (benches/fuzz_inputs.py asf): a bone's length line without its number
        ("     length 0.45\n     axis 0 90 0 XYZ", "     length\n     axis 0 90 0 XYZ", "expected 1 number for a length, found 0", ""),
        ("     direction 0 0 1\n     length 0.1\n     axis 0 0 0 XYZ\n  end\n  begin\n     name rhipjoint", "     direction 0 0\n     length 0.1\n     axis 0 0 0 XYZ\n  end\n  begin\n     name rhipjoint", "expected 3 numbers for a direction, found 2", ""),
        ("     axis 0 90 0 XYZ", "     axis 0 90 XYZ", "expected a number for axis angles, found 'XYZ'", "XYZ"),
        ("     axis 0 90 0 XYZ", "     axis 0 90 0 XYQ", "expected an axis order of X, Y and Z once each", "XYQ"),
        ("     axis 0 90 0 XYZ", "     axis 0 nan 0 XYZ", "expected a finite number for axis angles, found 'nan'", "nan"),
        ("  length 0.0254", "  length 0", "expected a positive number for the length unit, found '0'", "0"),
        ("  angle deg", "  angle", "expected deg or rad after 'angle'", ""),
        ("   axis XYZ\n   position", "   axis\n   position", "expected an axis order", ""),
        ("     name lfemur", "     name", "expected the bone's name after 'name'", ""),
        ("     dof rx\n  end\n  begin\n     name ltibia", "     dof rx rw\n  end\n  begin\n     name ltibia", "degree of freedom 'rw' is not one of", "rw"),
        ("   order TX TY TZ RX RY RZ", "   order TX TY TZ RX RY RX", "degree of freedom 'RX' is given twice", "RX\n"),
        ("    rtibia rfoot", "    rtibia rfoot\n    rfoot rtibia", "the hierarchy is a loop", ""),
        ("    rtibia rfoot", "    rtibia rtibia", "'rtibia' cannot be a child of 'rtibia'", "rtibia\n"),
        ("    rtibia rfoot", "    rtibia root", "'root' cannot be a child of 'rtibia'", "root"),
        ("    rtibia rfoot", "    rshin rfoot", "the parent 'rshin' of 'rfoot' is neither the root nor a bone", "rshin"),
    ],
)
def test_a_malformed_asf_skeleton_names_its_line_and_column(tmp_path, old, new, message, at):
    """Every malformed skeleton line is a ReadError at its line and column (at the word `at`,
    or just past the line's end when something is missing), never a Python error (the first
    of these was found by fuzzing: an unpacking ValueError escaped)."""
    assert old in ASF
    text = ASF.replace(old, new, 1)
    (tmp_path / "skeleton.asf").write_text(text)
    path = tmp_path / "motion_120.amc"
    path.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + amc_frame(1))
    with pytest.raises(ReadError, match=re.escape(message)) as e:
        gaitrt.read_recording(path)
    assert e.value.path.endswith("skeleton.asf") and e.value.line is not None and e.value.column is not None
    line = text.splitlines()[e.value.line - 1] + "\n"
    assert line.strip() in new  # the changed line
    assert line[e.value.column - 1 :].startswith(at) if at else e.value.column == len(line.rstrip()) + 1


# --- mutated Motive files ------------------------------------------------------------------

BASE_TEXT = motive_text(rows=None)


@st.composite
def mutated(draw):
    text = BASE_TEXT
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["delete", "insert", "truncate", "duplicate_line", "drop_line"]))
        pos = draw(st.integers(0, max(0, len(text) - 1)))
        if kind == "delete":
            text = text[:pos] + text[pos + 1 :]
        elif kind == "insert":
            text = text[:pos] + draw(st.sampled_from([",", ".", "x", "-", "\n", " ", "nan", "1e999", '"'])) + text[pos:]
        elif kind == "truncate":
            text = text[:pos]
        else:
            lines = text.split("\n")
            k = draw(st.integers(0, len(lines) - 1))
            lines = lines[: k + 1] + lines[k:] if kind == "duplicate_line" else lines[:k] + lines[k + 1 :]
            text = "\n".join(lines)
    return text


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=mutated())
def test_mutated_motive_files_give_a_recording_or_the_documented_error(tmp_path, text):
    path = tmp_path / "mutated.csv"
    path.write_text(text)
    try:
        rec = gaitrt.read_recording(path)
    except ReadError as e:
        assert str(path) in str(e) and e.message
        return
    assert len(rec) >= 1 and rec.t.shape == (len(rec),)
    for body, k in (("base", 0), ("left", 1), ("right", 2)):
        a = getattr(rec, body)
        assert np.all(np.isfinite(a[rec.valid[:, k]]))  # what is called valid is a number


def test_mixamo_joint_names_are_recognised(tmp_path):
    # Mixamo exports name joints "mixamorig:Hips", "mixamorig:LeftFoot": the namespace is ignored.
    text = BVH.replace("ROOT Hips", "ROOT mixamorig:Hips")
    for joint in ("LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"):
        text = text.replace(f"JOINT {joint}\n", f"JOINT mixamorig:{joint}\n")
    path = tmp_path / "mixamo.bvh"
    path.write_text(text + "\n".join([bvh_frame()] * 3) + "\n")
    rec = gaitrt.read_recording(path)
    assert rec.metadata["joints"] == {"base": "mixamorig:Hips", "left": "mixamorig:LeftFoot", "right": "mixamorig:RightFoot"}
