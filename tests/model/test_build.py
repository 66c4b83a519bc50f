import math

import mujoco
import numpy as np
import pytest

from musclewalk.model.assets import MODELS
from musclewalk.model.build import build_xml, euler_xyz_body_fixed_quat, fit_coupling
from musclewalk.model.build.compare import FITTED_FORCE_TOL, mjcf_differences
from musclewalk.model.functions import SimmSpline

MUSCLES = ["abd", "add", "hamstrings", "bifemsh", "glut_max", "iliopsoas", "rect_fem", "vasti", "gastroc",
           "soleus", "tib_ant"]
FREE_3D = ["pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
           "hip_flexion_r", "hip_adduction_r", "knee_angle_r", "ankle_angle_r",
           "hip_flexion_l", "hip_adduction_l", "knee_angle_l", "ankle_angle_l"]


@pytest.mark.parametrize("name", sorted(MODELS))
def test_committed_mjcf_is_the_builder_output(name):
    """Every line identical but the fitted muscle curves, whose forces agree within 1 % of F0 (the fit is machine
    dependent)."""
    xml_path, osim_path = MODELS[name]
    assert FITTED_FORCE_TOL == 0.01
    assert mjcf_differences(xml_path.read_text(), build_xml(osim_path)) == []


def test_counts(model3d, model2d):
    names = [model3d.actuator(i).name for i in range(model3d.nu)]
    assert names == [f"{m}_{s}" for s in "rl" for m in MUSCLES]
    coordinate_joints = [model3d.joint(i).name for i in range(model3d.njnt)
                         if model3d.joint(i).name in FREE_3D]
    assert sorted(coordinate_joints) == sorted(FREE_3D)
    for locked, value in [("hip_rotation_r", 0.0), ("hip_rotation_l", 0.0), ("lumbar_extension", -0.0872665)]:
        assert model3d.numeric(f"locked_{locked}").data[0] == pytest.approx(value)
        with pytest.raises(KeyError):
            model3d.joint(locked)
    planar_free = [n for n in FREE_3D if n not in ("pelvis_list", "pelvis_rotation", "pelvis_tz",
                                                   "hip_adduction_r", "hip_adduction_l")]
    for n in planar_free:
        model2d.joint(n)
    assert model2d.numeric("locked_hip_adduction_r").data[0] == 0.0


def test_masses_and_inertias_equal_the_file(model3d, osim3d):
    for b in osim3d.bodies:
        mb = model3d.body(b.name)
        assert mb.mass[0] == pytest.approx(b.mass, abs=1e-12)
        if b.mass > 0:
            xx, yy, zz = b.inertia[:3]
            assert sorted(mb.inertia) == pytest.approx(sorted([xx, yy, zz]))
    assert model3d.body_subtreemass[0] == pytest.approx(75.1646, abs=2e-4)


def test_torso_carries_locked_lumbar_extension(model3d):
    q = euler_xyz_body_fixed_quat((0.0, 0.0, -0.0872665))
    np.testing.assert_allclose(model3d.body("torso").quat, q, atol=1e-6)


def test_knee_coupling_fit_is_submillimetre(osim3d):
    knee = next(j for j in osim3d.joints if j.name == "knee_r")
    for ax in knee.spatial_transform:
        if isinstance(ax.function, SimmSpline):
            _, err = fit_coupling(ax.function, 0.0, -2.0943951, 0.17453293, 4)
            assert err < 6e-4, (ax.name, err)


def test_coordinate_limit_force_is_a_deadband_spring(model3d):
    """Beyond the limit the torque is -K (q - limit) with the file's 20 N m/deg; inside it is zero."""
    d = mujoco.MjData(model3d)
    k = 20.0 * 180.0 / math.pi
    dof = model3d.joint("knee_angle_r").dofadr[0]
    tendon = model3d.tendon("KneeLimit_r").id
    for q, expect in [(-0.5, 0.0), (0.3, -k * 0.3), (math.radians(-150), k * math.radians(10))]:
        mujoco.mj_resetData(model3d, d)
        d.qpos[model3d.joint("knee_angle_r").qposadr[0]] = q
        mujoco.mj_fwdPosition(model3d, d)
        mujoco.mj_fwdVelocity(model3d, d)
        # the tendon's spring is the only passive force on the knee coordinate itself
        assert model3d.tendon_stiffness[tendon] == pytest.approx(k, rel=1e-5)
        assert d.qfrc_passive[dof] == pytest.approx(expect, rel=1e-5, abs=1e-9)


def test_knee_pivot_follows_the_opensim_tibia_over_the_walking_range(osim3d, model3d):
    """The knee translations folded into a fixed hinge pivot: tibia origin within 1.5 mm over -90..0 deg."""
    from musclewalk.model.build import fit_pivot

    knee = next(j for j in osim3d.joints if j.name == "knee_r")
    trans = [(np.asarray(ax.axis), ax.function) for ax in knee.spatial_transform
             if isinstance(ax.function, SimmSpline)]
    pivot, err = fit_pivot(trans, np.array([0.0, 0.0, 1.0]), math.radians(-90), 0.0)
    assert err < 1.5e-3
    np.testing.assert_allclose(model3d.joint("knee_angle_r").pos, pivot, rtol=0, atol=1e-6)
    with pytest.raises(KeyError):
        model3d.joint("knee_angle_r_translation1")
