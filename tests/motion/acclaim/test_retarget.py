"""Retargeting stage: a hand-built VICON-style leg skeleton (+Y up, facing +Z, left at +X, all local frames
the identity) with one dof moved at a time, so every coordinate is hand-derived.

In OpenSim axes (``X_os = z``, ``Y_os = y``, ``Z_os = -x``) a rotation by ``t`` about the file's +x is one
by ``-t`` about +Z_os, about +z one by ``t`` about +X_os, about +y one by ``t`` about +Y_os. Hence
``hip_flexion = -femur rx``, ``hip_adduction_r = femur rz``, ``hip_rotation_r = femur ry`` (negated on the
left), ``knee_angle = -tibia rx``, ``ankle_angle = -foot rx``, ``lumbar_extension = -thorax rx`` and
``pelvis_tilt = -root rx``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion.acclaim import (
    HIP_TO_PELVIS_ORIGIN,
    AmcMotion,
    AsfSkeleton,
    BoneMap,
    amc_to_table,
    convert_amc,
    read_asf,
    retarget_gait14dof22musc,
)
from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES
from musclewalk.motion.mot import read_mot


def _bone(name: str, direction: str, length: float, dof: str) -> str:
    return (f"  begin\n    name {name}\n    direction {direction}\n    length {length}\n    axis 0 0 0 XYZ\n"
            f"{'    dof ' + dof + chr(10) if dof else ''}  end\n")


LEGS_ASF = (
    ":units\n  length 1.0\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n:bonedata\n"
    + _bone("lhipjoint", "1 0 0", 0.1, "")
    + _bone("rhipjoint", "-1 0 0", 0.1, "")
    + _bone("lfemur", "0 -1 0", 0.4, "rx ry rz")
    + _bone("rfemur", "0 -1 0", 0.4, "rx ry rz")
    + _bone("ltibia", "0 -1 0", 0.4, "rx")
    + _bone("rtibia", "0 -1 0", 0.4, "rx")
    + _bone("lfoot", "0 0 1", 0.1, "rx")
    + _bone("rfoot", "0 0 1", 0.1, "rx")
    + _bone("thorax", "0 1 0", 0.3, "rx")
    + ":hierarchy\n  begin\n    root lhipjoint rhipjoint thorax\n    lhipjoint lfemur\n    rhipjoint rfemur\n"
    "    lfemur ltibia\n    rfemur rtibia\n    ltibia lfoot\n    rtibia rfoot\n  end\n"
)

DEG = np.pi / 180


@pytest.fixture
def legs(tmp_path: Path) -> AsfSkeleton:
    p = tmp_path / "legs.asf"
    p.write_text(LEGS_ASF)
    return read_asf(p, metres_per_unit=1.0)


def _motion(values: dict[str, list[list[float]]], n: int) -> AmcMotion:
    return AmcMotion("walk.amc", np.arange(1, n + 1), {k: np.asarray(v, dtype=float) for k, v in values.items()},
                     10.0, True)


def test_one_dof_at_a_time(legs: AsfSkeleton) -> None:
    z = [0.0, 0.0, 0.0]
    values = {
        # the root walks 1 m along +z (forward) at 0.9 m height; frame 2 tilts it by 5 deg about +x
        "root": [[0, 0.9, 0, 0, 0, 0], [0, 0.9, 0.5, 0, 0, 0], [0, 0.9, 1.0, 5 * DEG, 0, 0]],
        "rfemur": [z, [-20 * DEG, 0, 0], [0, 0, 10 * DEG]],
        "lfemur": [z, [-20 * DEG, 0, 0], [0, 15 * DEG, 0]],
        "rtibia": [[0], [30 * DEG], [0]],
        "ltibia": [[0], [0], [0]],
        "rfoot": [[0], [10 * DEG], [0]],
        "lfoot": [[0], [0], [-12 * DEG]],
        "thorax": [[0], [8 * DEG], [0]],
    }
    t = retarget_gait14dof22musc(legs, _motion(values, 3))
    assert t.name == "walk" and t.in_degrees and t.columns == ("time", *GAIT14DOF22MUSC_COORDINATES)
    np.testing.assert_allclose(t.time, [0.0, 0.1, 0.2])
    expected = {  # degrees / metres, frames 0, 1, 2
        "pelvis_tilt": [0, 0, -5],
        "pelvis_list": [0, 0, 0],
        "pelvis_rotation": [0, 0, 0],
        "hip_flexion_r": [0, 20, 0],
        "hip_adduction_r": [0, 0, 10],
        "hip_rotation_r": [0, 0, 0],
        "knee_angle_r": [0, -30, 0],
        "ankle_angle_r": [0, -10, 0],
        "hip_flexion_l": [0, 20, 0],
        "hip_adduction_l": [0, 0, 0],
        "hip_rotation_l": [0, 0, -15],
        "knee_angle_l": [0, 0, 0],
        "ankle_angle_l": [0, 0, 12],
        "lumbar_extension": [0, -8, 0],
        "pelvis_tx": [0, 0.5, 1.0 + HIP_TO_PELVIS_ORIGIN[0] * (np.cos(5 * DEG) - 1)
                      + HIP_TO_PELVIS_ORIGIN[1] * np.sin(5 * DEG)],
        "pelvis_ty": [0.9661, 0.9661, 0.9 - HIP_TO_PELVIS_ORIGIN[0] * np.sin(5 * DEG)
                      + HIP_TO_PELVIS_ORIGIN[1] * np.cos(5 * DEG)],
        "pelvis_tz": [0, 0, 0],
    }
    for c, v in expected.items():
        np.testing.assert_allclose(t.column(c), v, atol=1e-9, err_msg=c)


def test_torso_none_and_walk_direction(legs: AsfSkeleton) -> None:
    values = {"root": [[0, 0.9, 0, 0, 0, 0], [0, 0.9, 1.0, 0, 0, 0]], "thorax": [[0], [8 * DEG]]}
    t = retarget_gait14dof22musc(legs, _motion(values, 2), bones=BoneMap(torso=None), name="x")
    assert t.name == "x"
    np.testing.assert_array_equal(t.column("lumbar_extension"), [0, 0])
    # walking declared along the file's -x (the subject's right, +Z_os) is turned onto +X_os, so the 1 m step
    # forward (+z, +X_os) appears to the walker's left: -Z_os
    side = retarget_gait14dof22musc(legs, _motion(values, 2), walk_direction=[-1, 0, 0])
    np.testing.assert_allclose(side.column("pelvis_tx"), [0, 0], atol=1e-12)
    np.testing.assert_allclose(side.column("pelvis_tz"), [0, -1.0], atol=1e-12)
    with pytest.raises(ValueError, match="walk_direction has no horizontal component"):
        retarget_gait14dof22musc(legs, _motion(values, 2), walk_direction=[0, 1, 0])


def test_bone_map_and_rest_pose_checks(legs: AsfSkeleton, tmp_path: Path) -> None:
    m = _motion({}, 1)
    with pytest.raises(KeyError, match="bone 'chest' \\(torso\\) is not in skeleton"):
        retarget_gait14dof22musc(legs, m, bones=BoneMap(torso="chest"))
    p = tmp_path / "back.asf"
    p.write_text(LEGS_ASF.replace("direction 0 0 1", "direction 0 0 -1"))  # feet point backwards
    with pytest.raises(ValueError, match="the rest pose does not face \\+Z"):
        retarget_gait14dof22musc(read_asf(p, metres_per_unit=1.0), m)


def test_pipeline_files(legs: AsfSkeleton, tmp_path: Path) -> None:
    asf = Path(legs.path)
    amc = tmp_path / "walk.amc"
    rest = "ltibia 0\nlfemur 0 0 0\nrfemur 0 0 0\nlfoot 0\nrfoot 0\nthorax 0\n"
    amc.write_text(f":DEGREES\n1\nroot 0 0.9 0 0 0 0\nrtibia 0\n{rest}2\nroot 0 0.9 1 0 0 0\nrtibia 30\n{rest}")
    t = amc_to_table(amc, asf, fps=10.0, metres_per_unit=1.0)
    np.testing.assert_allclose(t.column("knee_angle_r"), [0, -30], atol=1e-9)
    out = tmp_path / "walk_out.mot"
    written = convert_amc(amc, asf, out, fps=10.0, metres_per_unit=1.0)
    back = read_mot(out)
    assert back.name == "walk_out" and written.name == "walk_out"
    np.testing.assert_allclose(back.data, t.data, atol=1e-8)
