"""The MjSpec emitter on the hand-made two-body model (:mod:`tests.model.build.two_body`): every value below
follows from that model description by hand."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from musclewalk.model.build.emit import Emitter
from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.build.pipeline import build_spec
from musclewalk.model.kinematics import opensim_coordinates
from musclewalk.model.osim import ConditionalPathPoint

H = math.sqrt(0.5)


@pytest.fixture
def built(tiny) -> mujoco.MjModel:
    return build_spec(tiny).compile()


def test_bodies_and_frames(built):
    assert [built.body(i).name for i in range(built.nbody)] == ["world", "thigh", "shank"]
    # thigh: at (0, 1, 0), turned by the locked hip_adduction (0.1 rad about x) folded into its frame
    np.testing.assert_allclose(built.body("thigh").pos, [0, 1, 0])
    np.testing.assert_allclose(built.body("thigh").quat, [math.cos(0.05), math.sin(0.05), 0, 0], atol=1e-9)
    # shank: joint frame at (0, -0.4, 0) turned pi/2 about z; its 0.05 m along the frame's y is -x in the thigh
    np.testing.assert_allclose(built.body("shank").pos, [-0.05, -0.4, 0], atol=1e-12)
    np.testing.assert_allclose(built.body("shank").quat, [H, 0, 0, H], atol=1e-9)
    assert built.body("thigh").mass[0] == 5.0 and built.body("shank").mass[0] == 3.0
    np.testing.assert_allclose(built.body("thigh").ipos, [0, -0.2, 0])


def test_joints_and_locked_coordinates(built):
    assert [built.joint(i).name for i in range(built.njnt)] == ["hip", "knee"]
    hip, knee = built.joint("hip"), built.joint("knee")
    assert hip.type[0] == mujoco.mjtJoint.mjJNT_HINGE and list(hip.axis) == [0, 0, 1]
    assert hip.limited[0] == 1 and list(hip.range) == [-1.0, 1.0]  # clamped
    assert knee.limited[0] == 0  # unclamped coordinates are unlimited, as in OpenSim
    assert built.numeric("locked_hip_adduction").data[0] == 0.1
    assert built.neq == 0  # no coupled translations, moving or retracting points


def test_contact(built):
    plane, heel = built.geom("platform"), built.geom("heel")
    assert plane.type[0] == mujoco.mjtGeom.mjGEOM_PLANE and plane.bodyid[0] == 0
    np.testing.assert_allclose(plane.quat, [H, -H, 0, 0], atol=1e-9)  # normal +y
    assert heel.bodyid[0] == built.body("shank").id and heel.size[0] == 0.03
    np.testing.assert_allclose(heel.pos, [0, -0.4, 0])
    assert plane.friction[0] == heel.friction[0] == 0.6  # the Hunt-Crossley force's dynamic friction
    np.testing.assert_allclose(heel.solref, [0.01, 1.0])


def test_muscle_tendon_and_parameters(built):
    act = built.actuator("m")
    assert act.trntype[0] == mujoco.mjtTrn.mjTRN_TENDON and act.dyntype[0] == mujoco.mjtDyn.mjDYN_MUSCLE
    np.testing.assert_allclose(act.dynprm[:2], [0.015, 0.05])  # activation, deactivation time constants (s)
    np.testing.assert_allclose(act.ctrlrange, [0, 1])
    np.testing.assert_allclose(act.actrange, [0.01, 1])
    assert built.tendon_num[built.tendon("m").id] == 2  # two path sites
    np.testing.assert_allclose(built.site("m-P1").pos, [0.02, -0.1, 0])
    assert built.site("m-P2").bodyid[0] == built.body("shank").id
    np.testing.assert_allclose(built.numeric("opensim_muscle_m").data, [1000.0, 0.1, 0.2, 0.0, 10.0])


def test_limit_spring_and_metadata(built):
    # HipLimit: equal stiffnesses, one dead-band tendon on the free hip; AddLimit's coordinate is locked
    spring = built.tendon("HipLimit")
    assert built.tendon_stiffness[spring.id] == 100.0
    np.testing.assert_allclose(built.tendon_lengthspring[spring.id], [-0.5, 0.5])
    with pytest.raises(KeyError):
        built.tendon("AddLimit")
    assert opensim_coordinates(built) == ["hip_adduction", "hip", "knee"]


def test_options_and_visuals(built, tiny):
    assert built.opt.timestep == 0.005 and built.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_allclose(built.opt.gravity, [0, -9.80665, 0])
    assert built.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_WARMSTART
    # a capsule from the thigh to the shank's origin; the shank has no child and no special shape
    vis = built.geom("thigh_vis0")
    assert vis.type[0] == mujoco.mjtGeom.mjGEOM_CAPSULE and vis.contype[0] == 0
    np.testing.assert_allclose(vis.size[1], 0.5 * math.hypot(0.05, 0.4), rtol=1e-9)  # half length
    assert build_spec(tiny, BuildOptions(visuals=False)).compile().ngeom == 2


def test_emit_refuses_what_it_cannot_represent(tiny):
    massless = dataclasses.replace(tiny, bodies=(tiny.bodies[0], dataclasses.replace(tiny.bodies[1], mass=0.0)))
    with pytest.raises(BuildError, match="'shank' moves but has no mass"):
        Emitter(massless, BuildOptions()).emit()
    orphan = dataclasses.replace(tiny, joints=(tiny.joints[1],))
    with pytest.raises(BuildError, match="parent 'thigh' not built yet"):
        Emitter(orphan, BuildOptions()).emit()
    m = tiny.muscles[0]
    end = dataclasses.replace(m, path=(ConditionalPathPoint("c", "thigh", (0.0, 0.0, 0.0), "knee", (-1.0, 0.0)),
                                       *m.path))
    with pytest.raises(BuildError, match="conditional end point 'c'"):
        Emitter(dataclasses.replace(tiny, muscles=(end,)), BuildOptions()).emit()
    with pytest.raises(BuildError, match="unsupported type"):
        Emitter(dataclasses.replace(tiny, muscles=(dataclasses.replace(m, type="RigidTendonMuscle"),)),
                BuildOptions()).emit()


def test_a_conditional_point_as_a_fixed_site_or_none(tiny):
    m = tiny.muscles[0]
    mid = ConditionalPathPoint("m-C", "thigh", (0.03, -0.3, 0.0), "knee", (-1.0, 0.0))
    model = dataclasses.replace(tiny, muscles=(dataclasses.replace(m, path=(m.path[0], mid, m.path[1])),))
    always = build_spec(model, BuildOptions(conditional_points="always")).compile()
    assert always.tendon_num[always.tendon("m").id] == 3
    np.testing.assert_allclose(always.site("m-C").pos, [0.03, -0.3, 0])
    never = build_spec(model, BuildOptions(conditional_points="never")).compile()
    assert never.tendon_num[never.tendon("m").id] == 2 and never.nsite == 2
