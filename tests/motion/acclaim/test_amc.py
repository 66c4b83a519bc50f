"""AMC stage: frames parsed from a hand-written AMC snippet, unit handling, and malformed frames (the error
names the file, the line and the section)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion.acclaim import CMU_FPS, AcclaimFileError, AsfSkeleton, read_amc, read_asf

SKELETON_ASF = """\
:units
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
:bonedata
  begin
    name a
    direction 1 0 0
    length 1
    axis 0 0 0 XYZ
    dof rz rx
  end
  begin
    name b
    direction 1 0 0
    length 1
    axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root a
    a b
  end
"""

HAND_AMC = """\
# hand-written motion
:FULLY-SPECIFIED
:DEGREES
3
root 2 4 6 90 0 -45
a 30, 60
b
4
a 0 0
root 0 0 0 0 0 0
6
root 1 1 1 180 0 0
a -90 10
"""


@pytest.fixture
def skeleton(tmp_path: Path) -> AsfSkeleton:
    p = tmp_path / "hand.asf"
    p.write_text(SKELETON_ASF)
    return read_asf(p, metres_per_unit=0.5)


def _write(tmp_path: Path, text: str, name: str = "hand.amc") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_frames_from_a_hand_written_snippet(tmp_path: Path, skeleton: AsfSkeleton) -> None:
    m = read_amc(_write(tmp_path, HAND_AMC), skeleton, fps=10.0)
    assert m.path == str(tmp_path / "hand.amc") and m.fps == 10.0 and m.angles_in_degrees
    np.testing.assert_array_equal(m.frame_numbers, [3, 4, 6])
    assert m.n_frames == 3
    np.testing.assert_allclose(m.time, [0.0, 0.1, 0.3])  # (frame - 3) / 10 Hz
    assert set(m.values) == {"root", "a"}  # b has no dofs: no values
    # root: TX TY TZ in file units times 0.5 m, RX RY RZ in degrees -> rad
    np.testing.assert_allclose(m.values["root"], [
        [1.0, 2.0, 3.0, math.pi / 2, 0.0, -math.pi / 4],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.5, 0.5, 0.5, math.pi, 0.0, 0.0],
    ])
    # a: columns in dof order (rz, rx); a comma counts as a space; the line order within a frame is free
    np.testing.assert_allclose(m.values["a"], [[math.pi / 6, math.pi / 3], [0, 0], [-math.pi / 2, math.pi / 18]])
    assert not m.values["a"].flags.writeable and not m.frame_numbers.flags.writeable


def test_angle_unit_keyword_and_default(tmp_path: Path, skeleton: AsfSkeleton) -> None:
    rad = read_amc(_write(tmp_path, HAND_AMC.replace(":DEGREES", ":RADIANS")), skeleton)
    assert not rad.angles_in_degrees and rad.fps == CMU_FPS
    np.testing.assert_allclose(rad.values["a"][0], [30.0, 60.0])  # as written
    np.testing.assert_allclose(rad.values["root"][0], [1.0, 2.0, 3.0, 90.0, 0.0, -45.0])  # lengths still scaled
    default = read_amc(_write(tmp_path, HAND_AMC.replace(":DEGREES\n", "")), skeleton)  # the ASF's 'angle deg'
    assert default.angles_in_degrees
    np.testing.assert_allclose(default.values["a"][0], [math.pi / 6, math.pi / 3])
    np.testing.assert_allclose(default.time, [0.0, 1 / 120, 3 / 120])


@pytest.mark.parametrize(
    ("line", "new", "section", "reason"),
    [
        (7, "a 1 2", "frame 3, bone 'a'", "bone appears twice in the frame"),
        (7, "b 1", "frame 3, bone 'b'", "expected 0 values (dof none), got 1"),
        (6, "a 30", "frame 3, bone 'a'", "expected 2 values (dof rz rx), got 1"),
        (5, "root 1 2", "frame 3, bone 'root'", "expected 6 values (dof TX TY TZ RX RY RZ), got 2"),
        (9, "c 1", "frame 4, bone 'c'", "unknown bone (not in the skeleton)"),
        (9, "a 0 x", "frame 4, bone 'a'", "value #2: non-numeric 'x'"),
        (9, "a inf 0", "frame 4, bone 'a'", "value #1: non-finite 'inf'"),
        (11, "4", "frame 4", "frame number 4 does not follow frame 4"),
        (3, "DEGREES", "header", "expected a ':keyword' or a frame number, got 'DEGREES'"),
        (9, ":RADIANS", "frame 4, bone ':RADIANS'", "unknown bone (not in the skeleton)"),  # keywords: header only
    ],
)
def test_malformed_line_names_file_and_line(
    tmp_path: Path, skeleton: AsfSkeleton, line: int, new: str, section: str, reason: str
) -> None:
    lines = HAND_AMC.splitlines()
    lines[line - 1] = new
    p = _write(tmp_path, "\n".join(lines) + "\n", "bad.amc")
    with pytest.raises(AcclaimFileError) as info:
        read_amc(p, skeleton)
    e = info.value
    assert str(e) == f"{p}:{line}: section {section}: {reason}"
    assert (e.path, e.line, e.section, e.reason) == (str(p), line, section, reason)


def test_missing_bone_is_reported_at_the_frame_number(tmp_path: Path, skeleton: AsfSkeleton) -> None:
    lines = HAND_AMC.splitlines()
    del lines[9]  # line 10: frame 4's root
    p = _write(tmp_path, "\n".join(lines) + "\n", "bad.amc")
    with pytest.raises(AcclaimFileError, match=rf"^{p}:8: section frame 4: missing bones \['root'\]$"):
        read_amc(p, skeleton)


def test_no_frames_and_bad_fps(tmp_path: Path, skeleton: AsfSkeleton) -> None:
    p = _write(tmp_path, ":FULLY-SPECIFIED\n:DEGREES\n", "empty.amc")
    with pytest.raises(AcclaimFileError, match=rf"^{p}:2: section frames: no frames \(no frame-number line\)$"):
        read_amc(p, skeleton)
    for fps in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="fps must be > 0 Hz"):
            read_amc(_write(tmp_path, HAND_AMC), skeleton, fps=fps)
