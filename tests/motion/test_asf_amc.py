"""Tests for the ASF/AMC reader, forward kinematics and retargeting of the CMU walk to gait14dof22musc."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from musclewalk.cli import main
from musclewalk.motion.acclaim import (
    CMU_FPS,
    AcclaimFileError,
    AmcMotion,
    amc_to_reference,
    amc_to_table,
    forward_kinematics,
    read_amc,
    read_asf,
    retarget_gait14dof22musc,
)
from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES, imitation_data_dir
from musclewalk.motion.mot import MotionFileError, read_mot
from musclewalk.motion.reference import ReferenceMotion, detect_heel_strikes

DATA = imitation_data_dir()
ASF = DATA / "cmu" / "02.asf"
AMC = DATA / "cmu" / "02_01.amc"
MOT = DATA / "cmu_02_01_walk.mot"


@pytest.fixture(scope="module")
def skeleton():  # type: ignore[no-untyped-def]
    return read_asf(ASF)


@pytest.fixture(scope="module")
def motion(skeleton):  # type: ignore[no-untyped-def]
    return read_amc(AMC, skeleton)


@pytest.fixture(scope="module")
def table(skeleton, motion):  # type: ignore[no-untyped-def]
    return retarget_gait14dof22musc(skeleton, motion)


@pytest.fixture(scope="module")
def reference(table) -> ReferenceMotion:  # type: ignore[no-untyped-def]
    return ReferenceMotion.from_table(table)


# ------------------------------------------------------------------------------------------------------
# Reading the CMU files


def test_cmu_units_and_sizes(skeleton, motion) -> None:  # type: ignore[no-untyped-def]
    assert skeleton.length_unit == 0.45 and skeleton.angle_unit == "deg"
    assert skeleton.metres_per_unit == pytest.approx(0.056444, abs=1e-6)  # CMU FAQ: (1/0.45)*2.54/100
    assert len(skeleton.bones) == 30 and skeleton.bone_names[:3] == ("lhipjoint", "rhipjoint", "lowerback")
    femur = skeleton.bones["lfemur"]
    assert femur.length == pytest.approx(7.59371 * 0.0254 / 0.45)  # 0.43 m
    assert femur.dof == ("rx", "ry", "rz") and femur.parent == "lhipjoint"
    np.testing.assert_allclose(np.rad2deg(femur.axis), [0, 0, 20])
    np.testing.assert_allclose(np.rad2deg(femur.limits), [[-160, 20], [-70, 70], [-60, 70]])
    assert motion.n_frames == 343 and motion.fps == CMU_FPS and motion.angles_in_degrees
    assert motion.time[-1] == pytest.approx(342 / 120)
    # first frame: root 10.4194 16.7048 -30.1003 -2.48972 -9.82194 -3.00914; rtibia 11.5302 (deg)
    np.testing.assert_allclose(motion.values["root"][0, :3], np.array([10.4194, 16.7048, -30.1003]) * 0.0254 / 0.45)
    np.testing.assert_allclose(motion.values["root"][0, 3:], np.deg2rad([-2.48972, -9.82194, -3.00914]))
    assert motion.values["rtibia"][0, 0] == pytest.approx(np.deg2rad(11.5302))


def test_cmu_forward_kinematics_is_plausible(skeleton, motion) -> None:  # type: ignore[no-untyped-def]
    k = forward_kinematics(skeleton, motion)
    assert 0.9 < k.position("root")[:, 1].mean() < 1.0  # pelvis about 0.95 m high
    toes = np.minimum(k.position("ltoes")[:, 1], k.position("rtoes")[:, 1])
    assert -0.01 < toes.min() < 0.03  # the floor is y = 0
    # bone lengths are preserved
    for b in ("lfemur", "rtibia", "lfoot"):
        j = k.index(b)
        np.testing.assert_allclose(np.linalg.norm(k.end[:, j] - k.start[:, j], axis=1), skeleton.bones[b].length)


# ------------------------------------------------------------------------------------------------------
# Retargeted CMU 02_01 walk


def test_retargeted_columns(table) -> None:  # type: ignore[no-untyped-def]
    assert table.columns == ("time", *GAIT14DOF22MUSC_COORDINATES)
    assert table.in_degrees and table.n_rows == 343
    assert np.all(np.isfinite(table.data))
    np.testing.assert_allclose(np.diff(table.time), 1 / 120)


def test_knee_is_the_cmu_tibia_hinge_negated(table, motion) -> None:  # type: ignore[no-untyped-def]
    for s in "rl":
        np.testing.assert_allclose(table.column(f"knee_angle_{s}"), -np.rad2deg(motion.values[f"{s}tibia"][:, 0]),
                                   atol=1e-9)


def test_knee_flexion_peak_in_swing(table, reference) -> None:  # type: ignore[no-untyped-def]
    for s in "rl":
        flex = -table.column(f"knee_angle_{s}")
        assert 50.0 <= flex.max() <= 75.0  # measured: 73.4 deg (r), 73.5 deg (l)
        assert flex.min() > 0.0  # flexion is negative in the model, so the knee never hyper-extends here
    mean_knee = -np.rad2deg(reference.cycle_positions[:, reference.index("knee_angle_r")])
    peak = int(np.argmax(mean_knee))
    assert 50.0 <= mean_knee[peak] <= 75.0
    assert 60 <= peak <= 85  # in swing (about 77 % of the cycle)


def test_stride_time_and_speed(table, reference) -> None:  # type: ignore[no-untyped-def]
    t = table.time
    for s in "rl":
        hs = detect_heel_strikes(t, -np.deg2rad(table.column(f"knee_angle_{s}")))
        assert len(hs) >= 2
        assert np.all((np.diff(hs) >= 1.0) & (np.diff(hs) <= 1.3))  # measured: 1.09-1.12 s
    assert {c.side for c in reference.cycles} == {"r", "l"}
    assert 1.0 <= reference.cycle_duration <= 1.3  # measured: 1.10 s
    assert 1.0 <= reference.forward_speed <= 1.4  # measured: 1.19 m/s
    slope = np.polyfit(t, table.column("pelvis_tx"), 1)[0]
    assert 1.0 <= slope <= 1.4
    assert np.abs(table.column("pelvis_tz")).max() < 0.1  # walking along +X


def test_other_coordinates_are_in_normal_walking_ranges(table) -> None:  # type: ignore[no-untyped-def]
    def span(c: str) -> tuple[float, float]:
        v = table.column(c)
        return float(v.min()), float(v.max())

    for s in "rl":
        lo, hi = span(f"hip_flexion_{s}")
        assert -30 < lo < -15 and 20 < hi < 35  # flexes in swing, extends in late stance
        lo, hi = span(f"ankle_angle_{s}")
        assert -25 < lo < -10 and 10 < hi < 30  # push-off plantarflexion, stance dorsiflexion
        lo, hi = span(f"hip_adduction_{s}")
        assert -10 < lo and hi < 15
    for c in ("pelvis_tilt", "pelvis_list", "pelvis_rotation"):
        lo, hi = span(c)
        assert -15 < lo and hi < 15
    lo, hi = span("pelvis_ty")
    assert 0.85 < lo and hi < 1.0


def test_mean_cycle_matches_the_overground_reference_shape(reference) -> None:  # type: ignore[no-untyped-def]
    csv = np.genfromtxt(Path(__file__).parent / "data" / "subject_walk_armless_mean_cycle.csv", delimiter=",",
                        names=True)
    pos, _ = reference.sample(csv["gait_cycle_pct"] / 100)
    for c, r_min in (("hip_flexion_r", 0.95), ("knee_angle_r", 0.9), ("ankle_angle_r", 0.7)):
        r = np.corrcoef(np.rad2deg(pos[:, reference.index(c)]), csv[c])[0, 1]
        assert r > r_min, (c, r)


def test_shipped_mot_is_up_to_date(table) -> None:  # type: ignore[no-untyped-def]
    shipped = read_mot(MOT)
    assert shipped.columns == table.columns and shipped.in_degrees
    np.testing.assert_allclose(shipped.data, table.data, atol=1e-7, rtol=0)


def test_amc_to_reference() -> None:
    r = amc_to_reference(AMC, ASF)
    assert r.coordinate_names == GAIT14DOF22MUSC_COORDINATES
    assert r.sample_rate == pytest.approx(120.0)


def test_fps_scales_time_and_speed() -> None:
    t60 = amc_to_table(AMC, ASF, fps=60.0)
    assert t60.time[-1] == pytest.approx(342 / 60)
    r = ReferenceMotion.from_table(t60, window=0.7)
    assert r.cycle_duration == pytest.approx(2 * ReferenceMotion.from_table(amc_to_table(AMC, ASF)).cycle_duration,
                                             rel=0.02)


def test_walk_direction_is_rotated_onto_x(skeleton, motion) -> None:  # type: ignore[no-untyped-def]
    # Turn the whole capture by 90 deg about the vertical: the joint angles must not change and the walk
    # must still go along +X (the heading comes from the root's displacement).
    root = np.array(motion.values["root"])
    turn = Rotation.from_euler("y", 90, degrees=True)
    values = dict(motion.values)
    values["root"] = np.column_stack([turn.apply(root[:, :3]),
                                      (turn * Rotation.from_euler("xyz", root[:, 3:])).as_euler("xyz")])
    turned = AmcMotion(motion.path, motion.frame_numbers, values, motion.fps, motion.angles_in_degrees)
    a = retarget_gait14dof22musc(skeleton, motion)
    b = retarget_gait14dof22musc(skeleton, turned)
    np.testing.assert_allclose(b.data, a.data, atol=1e-6)
    # an explicit walking direction at 90 deg to the walk: pelvis_tx no longer advances
    c = retarget_gait14dof22musc(skeleton, motion, walk_direction=[1.0, 0.0, 0.0])
    assert abs(c.column("pelvis_tx")[-1]) < 0.2 and abs(c.column("pelvis_tz")[-1]) > 3.0


# ------------------------------------------------------------------------------------------------------
# Forward kinematics on a hand-built skeleton

TINY_ASF = """\
# a two-bone chain
:version 1.10
:name tiny
:units
  mass 1.0
  length 1.0
  angle {unit}
:documentation
  free text: order axis 1 2 3 is not parsed here
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name a
     direction 0 -2 0
     length 2
     axis 0 0 0 XYZ
    dof rx
    limits ({lim})
  end
  begin
     id 2
     name b
     direction 1 0 0
     length 3
     axis 0 0 {quarter} XYZ
    dof rx ry rz
    limits ({lim})
           ({lim})
           ({lim})
  end
:hierarchy
  begin
    root a
    a b
  end
"""

TINY_AMC = """\
:FULLY-SPECIFIED
{keyword}
1
root 0 0 0 0 0 0
a 0
b 0 0 0
2
root 1 2 3 0 0 0
a {quarter}
b {quarter} 0 0
3
root 0 0 0 0 {quarter} 0
a 0
b 0 0 0
"""


def _tiny(tmp_path: Path, unit: str = "deg", amc_keyword: str = "", amc_unit: str | None = None) -> tuple[Path, Path]:
    q = {"deg": "90", "rad": "1.5707963267948966"}
    lim = {"deg": "-180 180", "rad": "-3.14159 3.14159"}
    asf = tmp_path / "tiny.asf"
    amc = tmp_path / "tiny.amc"
    asf.write_text(TINY_ASF.format(unit=unit, lim=lim[unit], quarter=q[unit]))
    amc.write_text(TINY_AMC.format(keyword=amc_keyword, quarter=q[amc_unit or unit]))
    return asf, amc


def test_tiny_fk_rest_pose_is_the_sum_of_direction_times_length(tmp_path: Path) -> None:
    asf, _ = _tiny(tmp_path)
    sk = read_asf(asf, metres_per_unit=1.0)
    np.testing.assert_allclose(sk.bones["a"].direction, [0, -1, 0])  # normalised
    rest = forward_kinematics(sk, {}, n_frames=1)
    np.testing.assert_allclose(rest.position("a")[0], [0, -2, 0])
    np.testing.assert_allclose(rest.position("b")[0], [0, -2, 0] + np.array([3, 0, 0]))
    np.testing.assert_allclose(rest.start[0, rest.index("b")], rest.position("a")[0])
    np.testing.assert_allclose(rest.rotation[0], np.broadcast_to(np.eye(3), (3, 3, 3)), atol=1e-12)
    # the local frame of b is its axis rotation (90 deg about Z)
    np.testing.assert_allclose(rest.local_frame[0, rest.index("b")], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)


def _check_tiny_motion(sk, m) -> None:  # type: ignore[no-untyped-def]
    k = forward_kinematics(sk, m)
    # frame 1: rest pose
    np.testing.assert_allclose(k.position("b")[0], [3, -2, 0], atol=1e-12)
    # frame 2: root at (1, 2, 3); a: 90 deg about X turns (0,-1,0) into (0,0,-1): a ends at (1, 2, 1).
    # b: rx = 90 about its local x, which is world +Y (C = Rz(90)): (1,0,0) -> (0,0,-1), then a's Rx(90)
    # turns that into (0,1,0): b ends 3 m above a's end.
    np.testing.assert_allclose(k.position("root")[1], [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(k.position("a")[1], [1, 2, 1], atol=1e-12)
    np.testing.assert_allclose(k.position("b")[1], [1, 5, 1], atol=1e-12)
    # frame 3: root ry = 90 turns the whole chain about +Y: b's (1,0,0) becomes (0,0,-1)
    np.testing.assert_allclose(k.position("a")[2], [0, -2, 0], atol=1e-12)
    np.testing.assert_allclose(k.position("b")[2], [0, -2, -3], atol=1e-12)


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_tiny_fk_degrees_and_radians(tmp_path: Path, unit: str) -> None:
    asf, amc = _tiny(tmp_path, unit)
    sk = read_asf(asf, metres_per_unit=1.0)
    assert sk.angle_unit == unit
    np.testing.assert_allclose(sk.bones["b"].axis, [0, 0, np.pi / 2])
    np.testing.assert_allclose(sk.bones["a"].limits, [[-np.pi, np.pi]], atol=1e-5)
    m = read_amc(amc, sk)
    assert m.angles_in_degrees == (unit == "deg")
    _check_tiny_motion(sk, m)


@pytest.mark.parametrize(("asf_unit", "keyword", "amc_unit"), [("deg", ":RADIANS", "rad"), ("rad", ":DEGREES", "deg")])
def test_amc_angle_keyword_overrides_the_asf_unit(tmp_path: Path, asf_unit: str, keyword: str, amc_unit: str) -> None:
    asf, amc = _tiny(tmp_path, asf_unit, keyword, amc_unit)
    sk = read_asf(asf, metres_per_unit=1.0)
    m = read_amc(amc, sk)
    assert m.angles_in_degrees == (amc_unit == "deg")
    _check_tiny_motion(sk, m)


def test_length_unit(tmp_path: Path) -> None:
    asf, amc = _tiny(tmp_path)
    asf.write_text(asf.read_text().replace("length 1.0", "length 0.45"))
    sk = read_asf(asf)  # default: 0.0254 / 0.45 m per unit
    assert sk.bones["b"].length == pytest.approx(3 * 0.0254 / 0.45)
    m = read_amc(amc, sk)
    np.testing.assert_allclose(m.values["root"][1, :3], np.array([1, 2, 3]) * 0.0254 / 0.45)
    assert read_asf(asf, metres_per_unit=0.01).bones["b"].length == pytest.approx(0.03)


# ------------------------------------------------------------------------------------------------------
# Malformed files


def _err(fn, *args, **kwargs) -> AcclaimFileError:  # type: ignore[no-untyped-def]
    with pytest.raises(AcclaimFileError) as info:
        fn(*args, **kwargs)
    return info.value


def _names(e: AcclaimFileError, path: Path, line: int, section: str, reason: str) -> None:
    msg = str(e)
    assert isinstance(e, MotionFileError) and isinstance(e, ValueError)
    assert msg.startswith(f"{path}:{line}: section {section}"), msg
    assert e.path == str(path) and e.line == line and section in e.section
    assert reason in msg, msg
    again = pickle.loads(pickle.dumps(e))
    assert str(again) == msg and again.section == e.section


def _edit(src: Path, dst: Path, line: int, new: str | None) -> Path:
    lines = src.read_text().splitlines()
    if new is None:
        del lines[line - 1]
    else:
        lines[line - 1] = new
    dst.write_text("\n".join(lines) + "\n")
    return dst


def test_missing_root(tmp_path: Path) -> None:
    text = ASF.read_text().splitlines()
    start = text.index(":root")
    bad = tmp_path / "noroot.asf"
    bad.write_text("\n".join(text[:start] + text[start + 5:]) + "\n")  # drop :root and its 4 lines
    e = _err(read_asf, bad)
    _names(e, bad, len(text) - 5, ":root", "missing :root section")


def test_missing_root_order(tmp_path: Path) -> None:
    bad = _edit(ASF, tmp_path / "noorder.asf", 13, None)  # line 13: "order TX TY TZ RX RY RZ"
    _names(_err(read_asf, bad), bad, 12, ":root", "missing 'order'")


def test_asf_non_numeric(tmp_path: Path) -> None:
    bad = _edit(ASF, tmp_path / "bad.asf", 29, "     length 7.5x")
    _names(_err(read_asf, bad), bad, 29, ":bonedata, bone 'lfemur'", "non-numeric value '7.5x'")


def test_asf_unknown_bone_in_hierarchy(tmp_path: Path) -> None:
    text = ASF.read_text().splitlines()
    line = text.index("    lfemur ltibia") + 1
    bad = _edit(ASF, tmp_path / "bad.asf", line, "    lfemur lshin")
    _names(_err(read_asf, bad), bad, line, ":hierarchy", "unknown bone 'lshin'")


def test_asf_limits_do_not_match_dof(tmp_path: Path) -> None:
    bad = _edit(ASF, tmp_path / "bad.asf", 42, "    dof rx ry")  # ltibia: 2 dof, 1 limits pair
    _names(_err(read_asf, bad), bad, 43, ":bonedata, bone 'ltibia'", "limits: 2 values for 2 dof")


def test_asf_bad_angle_unit(tmp_path: Path) -> None:
    bad = _edit(ASF, tmp_path / "bad.asf", 8, "  angle grad")
    _names(_err(read_asf, bad), bad, 8, ":units", "angle unit must be 'deg' or 'rad'")


def test_amc_bad_dof_count(tmp_path: Path, skeleton) -> None:  # type: ignore[no-untyped-def]
    bad = _edit(AMC, tmp_path / "bad.amc", 27, "rtibia 11.5302 1.0")
    _names(_err(read_amc, bad, skeleton), bad, 27, "frame 1, bone 'rtibia'", "expected 1 value (dof rx), got 2")


def test_amc_unknown_bone(tmp_path: Path, skeleton) -> None:  # type: ignore[no-untyped-def]
    bad = _edit(AMC, tmp_path / "bad.amc", 57, "rshin 11.2385")
    _names(_err(read_amc, bad, skeleton), bad, 57, "frame 2, bone 'rshin'", "unknown bone")


def test_amc_non_numeric(tmp_path: Path, skeleton) -> None:  # type: ignore[no-untyped-def]
    bad = _edit(AMC, tmp_path / "bad.amc", 27, "rtibia eleven")
    _names(_err(read_amc, bad, skeleton), bad, 27, "frame 1, bone 'rtibia'", "non-numeric 'eleven'")
    bad = _edit(AMC, tmp_path / "nan.amc", 27, "rtibia nan")
    _names(_err(read_amc, bad, skeleton), bad, 27, "frame 1, bone 'rtibia'", "non-finite 'nan'")


def test_amc_missing_bone_and_bad_frame_number(tmp_path: Path, skeleton) -> None:  # type: ignore[no-untyped-def]
    bad = _edit(AMC, tmp_path / "bad.amc", 27, None)
    _names(_err(read_amc, bad, skeleton), bad, 4, "frame 1", "missing bones ['rtibia']")
    bad = _edit(AMC, tmp_path / "frames.amc", 34, "1")
    _names(_err(read_amc, bad, skeleton), bad, 34, "frame 1", "does not follow frame 1")


def test_amc_text_before_first_frame(tmp_path: Path, skeleton) -> None:  # type: ignore[no-untyped-def]
    bad = _edit(AMC, tmp_path / "bad.amc", 3, "DEGREES")
    _names(_err(read_amc, bad, skeleton), bad, 3, "header", "expected a ':keyword' or a frame number")


# ------------------------------------------------------------------------------------------------------
# Command line


def test_cli_convert_and_info(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "walk.mot"
    assert main(["motion", "convert", str(AMC), "--asf", str(ASF), "--out", str(out), "--fps", "120"]) == 0
    assert "wrote" in capsys.readouterr().out
    t = read_mot(out)
    assert t.name == "walk" and t.columns == ("time", *GAIT14DOF22MUSC_COORDINATES) and t.n_rows == 343
    np.testing.assert_allclose(t.data, read_mot(MOT).data, atol=1e-7)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.mot"]  # no temporary file left

    assert main(["motion", "info", str(AMC), "--asf", str(ASF)]) == 0
    text = capsys.readouterr().out
    assert "343 rows x 18 columns" in text and "knee_angle_r" in text

    assert main(["motion", "info", str(AMC)]) == 2
    assert "--asf" in capsys.readouterr().err

    bad = _edit(AMC, tmp_path / "bad.amc", 27, "rtibia x")
    assert main(["motion", "convert", str(bad), "--asf", str(ASF), "--out", str(tmp_path / "x.mot")]) == 2
    assert f"{bad}:27: section frame 1, bone 'rtibia'" in capsys.readouterr().err
    assert not (tmp_path / "x.mot").exists()
