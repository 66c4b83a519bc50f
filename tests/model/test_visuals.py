"""Bone meshes, activation colours and the following camera (musclewalk.model.visuals): visual only."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from musclewalk.envs.physics import WalkPhysics, instrument
from musclewalk.model import visuals as V
from musclewalk.model.assets import MODELS
from musclewalk.model.render import RenderingUnavailable
from musclewalk.model.simulate import standing_state

PLANAR = MODELS["gait14dof22musc_planar"][0]


def _spec(name: str = "gait14dof22musc_planar") -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(MODELS[name][0]))


def _mesh_box(m: mujoco.MjModel, g: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box (m, body frame) of mesh geom ``g``'s vertices."""
    mid = m.geom_dataid[g]
    v = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.geom_quat[g])
    v = v @ R.reshape(3, 3).T + m.geom_pos[g]
    return v.min(axis=0), v.max(axis=0)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_meshes_attach_to_the_right_bodies_and_are_visual_only(name: str) -> None:
    plain = _spec(name).compile()
    m = V.add_bone_meshes(_spec(name)).compile()
    meshes = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    assert len(meshes) == sum(len(v) for v in V.BONE_MESHES.values()) == 19
    for body, stems in V.BONE_MESHES.items():
        for stem in stems:
            g = m.geom(f"bone_{body}_{stem}")
            assert m.body(g.bodyid[0]).name == body
            assert g.contype[0] == 0 and g.conaffinity[0] == 0 and g.group[0] == V.BONE_GROUP
    # the physics-relevant model is unchanged: same bodies, joints, actuators, masses, inertias, contacts
    for attr in ("body_mass", "body_inertia", "body_ipos", "body_iquat", "body_subtreemass", "body_pos",
                 "body_quat", "jnt_pos", "jnt_axis", "qpos0", "dof_armature", "actuator_gainprm"):
        assert np.array_equal(getattr(m, attr), getattr(plain, attr)), attr
    assert (m.nq, m.nv, m.nu, m.na, m.nbody) == (plain.nq, plain.nv, plain.nu, plain.na, plain.nbody)
    colliding = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    colliding0 = (plain.geom_contype != 0) | (plain.geom_conaffinity != 0)
    assert colliding.sum() == colliding0.sum()
    # the capsule stand-ins are hidden, the contact spheres are not
    for g in range(m.ngeom):
        if m.geom(g).name.endswith(("_vis", "_vis0", "_vis1", "_vis2")):
            assert m.geom_group[g] == V.HIDDEN_GROUP
        if colliding[g]:
            assert m.geom_group[g] != V.HIDDEN_GROUP


def test_meshes_sit_where_the_opensim_bones_are() -> None:
    """OpenSim body frames: the femur hangs from the hip to the knee (0.43 m), the tibia from the knee towards
    the ankle (0.43 m below), the right bones lie at +z and the left ones mirror them, the skull tops the torso."""
    m = V.add_bone_meshes(_spec()).compile()
    lo, hi = _mesh_box(m, m.geom("bone_femur_r_r_femur").id)
    assert -0.45 < lo[1] < -0.40 and 0.0 < hi[1] < 0.05
    lo, hi = _mesh_box(m, m.geom("bone_tibia_r_r_tibia").id)
    assert -0.43 < lo[1] < -0.37 and -0.05 < hi[1] < 0.0
    lo, hi = _mesh_box(m, m.geom("bone_calcn_r_r_foot").id)
    assert hi[0] > 0.15 and lo[0] > -0.03  # the foot points forward (+x) from the heel
    lo_r, hi_r = _mesh_box(m, m.geom("bone_pelvis_r_pelvis").id)
    lo_l, hi_l = _mesh_box(m, m.geom("bone_pelvis_l_pelvis").id)
    assert hi_r[2] > 0.1 and lo_l[2] < -0.1
    np.testing.assert_allclose([lo_r[2], hi_r[2]], [-hi_l[2], -lo_l[2]], atol=2e-3)
    lo, hi = _mesh_box(m, m.geom("bone_torso_hat_skull").id)
    assert 0.6 < hi[1] < 0.7


def test_physics_bit_identical_with_and_without_bones() -> None:
    """The same random excitations for 60 control steps (Thelen physics, the -v2 envs) give bit-identical
    states on the plain model and on the visual one (bones, camera, wider muscles, other colours)."""
    plain = WalkPhysics(instrument(_spec()).compile(), physics="thelen")
    dressed = WalkPhysics(instrument(V.visual_spec(PLANAR)).compile(), physics="thelen")
    rng = np.random.default_rng(0)
    for p in (plain, dressed):
        m = p.model
        p.reset(m.qpos0.copy(), np.zeros(m.nv), activation=0.05, clearance=0.0)
    for _ in range(60):
        a = rng.uniform(0.0, 1.0, plain.model.nu)
        assert plain.step(a, 2) == dressed.step(a, 2)
        for attr in ("qpos", "qvel", "act", "qacc", "actuator_force", "sensordata"):
            assert np.array_equal(getattr(plain.data, attr), getattr(dressed.data, attr)), attr
        assert np.array_equal(plain.observation(), dressed.observation())


def test_colours_follow_activation() -> None:
    m = V.visual_spec(PLANAR).compile()
    d = mujoco.MjData(m)
    acts, tendons = V.muscle_tendons(m)
    assert len(acts) == m.nu == 22 and len(set(tendons.tolist())) == 22
    k = m.actuator("vasti_r").id
    assert m.tendon(tendons[list(acts).index(k)]).name == "vasti_r"
    d.act[:] = 0.0
    d.act[m.actuator_actadr[k]] = 1.0
    V.color_muscles(m, d)
    for a, t in zip(acts, tendons):
        r, g, b, alpha = m.tendon_rgba[t]
        if a == k:
            assert r > 0.9 and b < 0.1 and g < 0.2  # red: fully active
        else:
            assert b > 0.9 and r < 0.2  # blue: at rest
        assert alpha == 1.0
    np.testing.assert_allclose(V.activation_rgba(np.array([0.5]))[0],
                               0.5 * (np.array(V.REST_RGBA) + np.array(V.ACTIVE_RGBA)))
    np.testing.assert_array_equal(V.activation_rgba(np.array([-1.0, 2.0])),
                                  [V.REST_RGBA, V.ACTIVE_RGBA])  # clipped
    with pytest.raises(ValueError, match=r"shape \(22,\)"):
        V.color_muscles(m, d, np.zeros(3))


def test_clear_errors(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="r_femur.stl"):
        V.add_bone_meshes(_spec(), mesh_dir=tmp_path)
    spec = mujoco.MjSpec.from_string("<mujoco><compiler inertiafromgeom='false'/><worldbody><body name='pelvis'>"
                                     "<inertial pos='0 0 0' mass='1' diaginertia='1 1 1'/></body></worldbody></mujoco>")
    with pytest.raises(KeyError, match="femur_r"):
        V.add_bone_meshes(spec)
    with pytest.raises(FileNotFoundError, match="nope.xml"):
        V.visual_spec(tmp_path / "nope.xml")
    with pytest.raises(ValueError, match="distance"):
        V.add_follow_camera(_spec(), distance=0.0)


def _renderer(**kw) -> V.BodyRenderer:
    try:
        return V.BodyRenderer(PLANAR, width=160, height=120, **kw)
    except RenderingUnavailable as exc:
        pytest.skip(f"no OpenGL backend: {exc}")


def test_render_bones_colours_and_following_camera() -> None:
    m = mujoco.MjModel.from_xml_path(str(PLANAR))
    d = mujoco.MjData(m)
    standing_state(m, d)
    before = (d.qpos.copy(), m.tendon_rgba.copy())
    r = _renderer()
    try:
        d.act[:] = 0.0
        rest = r.render(m, d).astype(np.float64)
        d.act[:] = 1.0
        active = r.render(m, d).astype(np.float64)
        d.qpos[m.joint("pelvis_tx").qposadr[0]] += 5.0  # 5 m further on: the camera follows
        mujoco.mj_forward(m, d)
        moved = r.render(m, d).astype(np.float64)
    finally:
        r.close()
    assert rest.shape == (120, 160, 3)
    assert np.array_equal(m.tendon_rgba, before[1])  # the source model is only read
    # the muscles turn from blue to red
    red = lambda f: float(np.sum(np.clip(f[..., 0] - f[..., 2], 0, None)))  # noqa: E731
    assert red(active) > red(rest) + 1000
    # a bright (bone) figure in the middle third of the frame, still there after walking 5 m
    for f in (rest, moved):
        bright = f.min(axis=2) > 100  # whitish: bone (the floor and the sky are darker or bluer)
        cols = np.nonzero(bright.any(axis=0))[0]
        rows = np.nonzero(bright.any(axis=1))[0]
        assert 50 < cols.mean() < 110 and rows.max() - rows.min() > 0.6 * f.shape[0]


@pytest.mark.parametrize("env_id", ["musclewalk/Walk2D-v2", "musclewalk/Walk2D-v4"])
def test_env_render_leaves_the_trajectory_bit_identical(env_id) -> None:
    """WalkEnv with render_mode='rgb_array', rendered every step, steps exactly as one without rendering (v4: its
    visual copy has no path movers either)."""
    import gymnasium as gym

    import musclewalk.envs  # noqa: F401  (registers the ids)

    plain = gym.make(env_id)
    shown = gym.make(env_id, render_mode="rgb_array")
    try:
        o1, _ = plain.reset(seed=3)
        o2, _ = shown.reset(seed=3)
        try:
            frame = shown.render()
        except Exception as exc:  # the GL backends raise a variety of errors
            pytest.skip(f"no OpenGL backend: {exc}")
        assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
        assert np.array_equal(o1, o2)
        rng = np.random.default_rng(1)
        for _ in range(8):
            a = rng.uniform(0, 1, 22).astype(np.float32)
            s1, s2 = plain.step(a), shown.step(a)
            shown.render()
            assert np.array_equal(s1[0], s2[0]) and s1[1] == s2[1] and s1[2:4] == s2[2:4]
        assert np.array_equal(plain.unwrapped.physics.data.qpos, shown.unwrapped.physics.data.qpos)
    finally:
        plain.close()
        shown.close()


def test_visual_copy_of_v4_fits_its_state() -> None:
    """The visual copy repeats the physics' model edits (v4: no path movers), so the env's qpos fits it; without
    them it does not (no GL needed)."""
    from musclewalk.envs.walk import WalkEnv

    env = WalkEnv(model="gait14dof22musc_planar", physics="thelen_v4")
    m = env.physics.model
    dressed = V.visual_spec(PLANAR, bones=False, physics="thelen_v4").compile()
    assert (dressed.nq, dressed.nv, dressed.nu) == (m.nq, m.nv, m.nu) == (m.nq, 9, 22)
    assert V.visual_spec(PLANAR, bones=False).compile().nv == 19
    with pytest.raises(ValueError, match="physics must be one of"):
        V.visual_spec(PLANAR, bones=False, physics="thelen_v9")
