"""Read-outs of WalkPhysics against MuJoCo's own slow functions and conservation laws."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from musclewalk.envs.physics import WalkPhysics, euler_xyz, instrument
from musclewalk.model.assets import model_path
from musclewalk.model.fiber import fiber_state
from musclewalk.model.kinematics import coordinate_values

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def physics():
    model = instrument(mujoco.MjSpec.from_file(str(model_path("gait14dof22musc")))).compile()
    return WalkPhysics(model)


def _walk_a_little(p, n=25, seed=0):
    rng = np.random.default_rng(seed)
    p.reset()
    for _ in range(n):
        p.step(rng.random(p.model.nu) * 0.4, 2)


def test_euler_xyz_matches_scipy_body_fixed_xyz():
    rots = Rotation.random(50, random_state=1)
    R = rots.as_matrix()
    np.testing.assert_allclose(euler_xyz(R), rots.as_euler("XYZ"), atol=1e-12)
    np.testing.assert_allclose(euler_xyz(R.reshape(50, 9)), rots.as_euler("XYZ"), atol=1e-12)


def test_split_stepping_is_bit_identical_to_mj_step():
    model = instrument(mujoco.MjSpec.from_file(str(model_path("gait14dof22musc")))).compile()
    p = WalkPhysics(model, physics="mujoco")
    p.reset()
    m = p.model
    d2 = mujoco.MjData(m)
    d2.qpos[:], d2.qvel[:] = p.data.qpos, p.data.qvel
    mujoco.mj_forward(m, d2)
    rng = np.random.default_rng(3)
    for _ in range(40):
        u = rng.random(m.nu)
        p.step(u, 2)
        d2.ctrl[:] = u
        mujoco.mj_step(m, d2)
        mujoco.mj_step(m, d2)
    assert np.array_equal(p.data.qpos, d2.qpos) and np.array_equal(p.data.qvel, d2.qvel)


def test_split_stepping_is_bit_identical_to_the_hill_stepper(physics):
    """WalkPhysics' forward-complete stepping (trailing mj_step1) runs HillStepper's scheme exactly."""
    from musclewalk.model.stepping import HillStepper

    p = physics
    p.reset()
    m2 = instrument(mujoco.MjSpec.from_file(str(model_path("gait14dof22musc")))).compile()
    d2 = mujoco.MjData(m2)
    st = HillStepper(m2, d2)
    d2.qpos[:], d2.qvel[:] = p.data.qpos, p.data.qvel
    st.forward()
    rng = np.random.default_rng(3)
    for _ in range(40):
        u = rng.random(p.model.nu)
        p.step(u, 2)
        d2.ctrl[:] = u
        st.step(2)
    assert np.array_equal(p.data.qpos, d2.qpos) and np.array_equal(p.data.qvel, d2.qvel)


def test_observation_blocks_equal_mujoco_readouts(physics):
    p = physics
    _walk_a_little(p)
    m, d = p.model, p.data
    L = p.layout
    obs = p.observation(absolute_positions=True)
    ids = [m.body(b).id for b in ("pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r", "femur_l",
                                  "tibia_l", "talus_l", "calcn_l", "toes_l", "torso", "head")]
    np.testing.assert_allclose(obs[L["body_pos"].slice], d.xpos[ids].ravel(), atol=1e-12)
    vel = np.zeros((len(ids), 6))
    for k, b in enumerate(ids):
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, vel[k], 0)
    np.testing.assert_allclose(obs[L["body_vel"].slice], vel[:, 3:].ravel(), atol=1e-9)
    np.testing.assert_allclose(obs[L["body_vel_rot"].slice], vel[:, :3].ravel(), atol=1e-9)
    eul = Rotation.from_matrix(d.xmat[ids].reshape(-1, 3, 3)).as_euler("XYZ")
    np.testing.assert_allclose(obs[L["body_pos_rot"].slice], eul.ravel(), atol=1e-9)
    length, velocity, force = fiber_state(p.muscle_parameters, d.actuator_length, d.actuator_velocity,
                                          -d.actuator_force)
    np.testing.assert_allclose(obs[L["muscle_fiber_length"].slice], length, rtol=1e-12)
    np.testing.assert_allclose(obs[L["muscle_fiber_velocity"].slice], velocity, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(obs[L["muscle_fiber_force"].slice], force, rtol=1e-12)
    assert np.all(obs[L["muscle_fiber_force"].slice] > 0)
    np.testing.assert_array_equal(obs[L["muscle_activation"].slice], d.act)
    np.testing.assert_allclose(obs[L["joint_pos"].slice], coordinate_values(m, d.qpos), atol=0)
    lumbar = L.index("joint_pos", "lumbar_extension")
    assert obs[lumbar] == pytest.approx(np.deg2rad(-5.0), abs=1e-6)  # locked at its default
    assert obs[L.index("joint_vel", "lumbar_extension")] == 0.0
    com = (m.body_mass[:, None] * d.xipos).sum(0) / m.body_mass.sum()
    np.testing.assert_allclose(obs[L["mass_center_pos"].slice], com, atol=1e-12)
    mujoco.mj_subtreeVel(m, d)
    np.testing.assert_allclose(obs[L["mass_center_vel"].slice], d.subtree_linvel[0], atol=1e-12)


def test_fiber_state_hand_values(physics):
    mp = physics.muscle_parameters
    k = physics.muscles.index("soleus_r")  # pennation 25 deg in gait14dof22musc
    lopt, alpha = mp.optimal_fiber_length[k], mp.pennation_angle_at_optimal[k]
    assert alpha == pytest.approx(np.deg2rad(25), abs=1e-4)
    L = np.zeros(physics.model.nu)
    L[:] = mp.tendon_slack_length + mp.optimal_fiber_length * np.cos(mp.pennation_angle_at_optimal)
    length, vel, force = fiber_state(mp, L, np.full_like(L, 0.1), np.full_like(L, 100.0))
    # at L = l_TS + l_opt cos(alpha_opt) the fibre is at its optimal length and angle
    np.testing.assert_allclose(length, mp.optimal_fiber_length, rtol=1e-12)
    assert vel[k] == pytest.approx(0.1 * np.cos(alpha)) and force[k] == pytest.approx(100 / np.cos(alpha))
    assert lopt > 0


def test_ground_reaction_equals_contact_forces(physics):
    """After a reset (mj_forward), GRF read-outs equal the sum over foot contacts of mj_contactForce in the
    world frame, and the moment about the whole-body COM equals sum (p - com) x f + contact torques."""
    p = physics
    m = p.model
    qpos = m.qpos0.copy()
    p.reset(qpos, clearance=-0.004)  # press the feet 4 mm into the ground
    d = p.data
    assert d.ncon >= 4
    feet = {"r": {m.body("calcn_r").id, m.body("toes_r").id}, "l": {m.body("calcn_l").id, m.body("toes_l").id}}
    com = d.subtree_com[m.body("pelvis").id]
    expect = {"r": np.zeros(6), "l": np.zeros(6)}
    for i in range(d.ncon):
        c = d.contact[i]
        f6 = np.zeros(6)
        mujoco.mj_contactForce(m, d, i, f6)
        frame = c.frame.reshape(3, 3)
        f_world, t_world = frame.T @ f6[:3], frame.T @ f6[3:]
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        for side, ids in feet.items():
            sign = 1.0 if b2 in ids else (-1.0 if b1 in ids else 0.0)  # force is on geom2, from geom1
            if sign:
                expect[side][:3] += sign * f_world
                expect[side][3:] += sign * (np.cross(c.pos - com, f_world) + t_world)
    obs = p.observation()
    L = p.layout
    np.testing.assert_allclose(obs[L["foot_r_force"].slice], expect["r"][:3], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(obs[L["foot_l_torque"].slice], expect["l"][3:], rtol=1e-9, atol=1e-9)
    assert obs[L.index("foot_r_force", "y")] > 50  # pushing up


def test_linear_momentum_balance():
    """Impulse-momentum over 1 s of a loaded stance: M (v_com(T) - v_com(0)) = sum dt (GRF + M g), since every
    other force is internal. Semi-implicit integration leaves an O(dt) residual (measured 0.3 % of M g T); a GRF
    with a wrong sign, frame or a missing body is off by tens of percent."""
    model = instrument(mujoco.MjSpec.from_file(str(model_path("gait14dof22musc")))).compile()
    p = WalkPhysics(model)
    L = p.layout
    M, dt, g = model.body_mass.sum(), model.opt.timestep, model.opt.gravity
    p.reset()
    P0 = M * p.observation()[L["mass_center_vel"].slice]  # (a new array)
    impulse, load = np.zeros(3), 0.0
    for _ in range(200):
        p.step(np.full(model.nu, 0.2), 1)
        obs = p.observation()
        grf = obs[L["foot_r_force"].slice] + obs[L["foot_l_force"].slice]
        impulse += dt * (grf + M * g)
        load += dt * grf[1]
    P = M * obs[L["mass_center_vel"].slice]
    assert load > 0.3 * M * 9.8 * 200 * dt  # the feet did carry the body
    np.testing.assert_allclose(P - P0, impulse, atol=0.01 * M * 9.8 * 200 * dt)


def test_relative_positions_subtract_the_pelvis(physics):
    p = physics
    _walk_a_little(p)
    L = p.layout
    a, r = p.observation(absolute_positions=True).copy(), p.observation().copy()
    px, pz = p.data.xpos[p.model.body("pelvis").id][[0, 2]]
    assert r[L.index("body_pos", "pelvis.x")] == 0.0 and r[L.index("joint_pos", "pelvis_tx")] == pytest.approx(0)
    np.testing.assert_allclose(r[L.index("body_pos", "head.x")], a[L.index("body_pos", "head.x")] - px)
    np.testing.assert_allclose(r[L.index("mass_center_pos", "z")], a[L.index("mass_center_pos", "z")] - pz)
    assert r[L.index("body_pos", "head.y")] == a[L.index("body_pos", "head.y")]
    same = np.ones(L.size, bool)
    same[p._rel[0]] = False
    np.testing.assert_array_equal(r[same], a[same])


def test_v2_fibre_readouts_are_the_fibre_state():
    """Walk3D-v2's fibre blocks are the elastic-tendon state (ThelenStepper.fiber), not the rigid-tendon values:
    the tendon stretches, so the fibre is shorter than the rigid read-out where the muscle pulls hard."""
    import gymnasium as gym

    from musclewalk.model import thelen as T
    from musclewalk.model.fiber import fiber_state

    env = gym.make("musclewalk/Walk3D-v2", init="reference", init_activation=0.5)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    L, st = u.observation_layout, u.physics.stepper
    for _ in range(5):
        obs, *_ = env.step(np.full(22, 0.8, np.float32))
    f = st.fiber
    np.testing.assert_allclose(obs[L["muscle_fiber_length"].slice], f[T.FB_LENGTH], rtol=1e-6)
    np.testing.assert_allclose(obs[L["muscle_fiber_velocity"].slice], f[T.FB_VELOCITY], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(obs[L["muscle_fiber_force"].slice], f[T.FB_FORCE], rtol=1e-5)
    np.testing.assert_allclose(obs[L["muscle_activation"].slice], u.physics.data.act, rtol=1e-6)
    d = u.physics.data
    rigid_length = fiber_state(u.physics.muscle_parameters, d.actuator_length, d.actuator_velocity,
                               -d.actuator_force)[0]
    soleus = u.muscles.index("soleus_r")
    assert f[T.FB_LENGTH, soleus] < rigid_length[soleus] - 1e-3  # its long tendon stretches by > 1 mm


def test_sphere_loads_sum_to_each_foots_ground_reaction(physics):
    _walk_a_little(physics, n=40)
    loads = physics.sphere_loads()
    names = physics.contact_spheres
    assert names == ("r_heel", "r_toe1", "r_toe2", "l_heel", "l_toe1", "l_toe2")
    assert (loads >= 0).all() and loads.sum() > 100.0  # standing on the ground
    obs, L = physics.observation(), physics.layout
    for s in "rl":
        foot = sum(v for n, v in zip(names, loads) if n.startswith(f"{s}_"))
        assert foot == pytest.approx(obs[L.index(f"foot_{s}_force", "y")], rel=1e-6, abs=1e-6)
    physics.reset()
    physics.data.qpos[physics.model.jnt_qposadr[physics.model.joint("pelvis_ty").id]] += 0.5  # lifted: no contact
    mujoco.mj_forward(physics.model, physics.data)
    assert not physics.sphere_loads().any()


def test_sphere_loads_match_the_feet_at_every_step_of_a_walk():
    """Through heel strikes and toe-offs (contacts appearing and vanishing between sub-steps) each foot's
    sphere loads still sum to its ground reaction: both are the last sub-step's solved forces. Reading
    mj_contactForce after the step instead mixes the next sub-step's contact list with the last one's forces
    (it gave 40 kN on a toe)."""
    from musclewalk.control.params import ReflexParams
    from musclewalk.control.reflex import ReflexController

    c = ReflexController(ReflexParams.load(REPO / "assets" / "controllers" / "reflex_2d_1.25_v2.json"))
    env = c.make_env(200)
    obs, _ = env.reset(seed=0, options={"phase": 0.3})
    c.reset(env)
    ph = env.unwrapped.physics
    names, L = ph.contact_spheres, ph.layout
    counts = []
    for _ in range(200):
        obs, _, term, trunc, _ = env.step(c.act(obs))
        loads = ph.sphere_loads()
        counts.append(int((loads > 0).sum()))
        for side in "rl":
            foot = sum(v for n, v in zip(names, loads) if n.startswith(f"{side}_"))
            assert foot == pytest.approx(float(obs[L.index(f"foot_{side}_force", "y")]), rel=1e-6, abs=1e-6)
        assert loads.max() < 5000.0
        if term or trunc:
            break
    assert len(set(counts)) >= 3  # the loaded spheres did change during the walk
    env.close()


def test_torsional_friction_resists_a_twist_on_one_sphere():
    """A foot on its heel alone: without torsional friction a yaw torque spins it freely; with 0.02 m it holds
    until the torque exceeds what friction can give (about mu_t * N)."""
    import gymnasium as gym

    import musclewalk.envs  # noqa: F401
    from musclewalk.envs.walk import set_torsional_friction

    spec = mujoco.MjSpec()
    with pytest.raises(ValueError, match="no colliding sphere"):
        set_torsional_friction(spec, 0.02)
    spins = {}
    for tor, torque in ((0.0, 1.0), (0.02, 1.0), (0.02, 3.0)):
        env = gym.make("musclewalk/Walk3D-v2", foot_torsional_friction=tor, disable_env_checker=True)
        m = env.unwrapped.physics.model
        heel = m.geom("r_heel").id
        assert m.geom_condim[heel] == (4 if tor else 3) and m.geom_friction[heel][1] == pytest.approx(tor or 0.005)
        env.close()
        # a 10 kg ball on a plane, twisted by 1 N m about the vertical: it spins unless mu_t * N (2 N m) holds it
        ball = mujoco.MjSpec()
        ball.option.gravity = [0, -9.81, 0]
        ball.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], contype=0, conaffinity=1,
                                quat=[0.7071068, -0.7071068, 0, 0], friction=[0.8, 0.005, 0.0001])
        b = ball.worldbody.add_body(pos=[0, 0.05, 0])
        b.add_freejoint()
        b.add_geom(name="r_heel", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], mass=10.0, contype=1,
                   conaffinity=0, friction=[0.8, 0.005, 0.0001])
        if tor:
            set_torsional_friction(ball, tor)
        bm = ball.compile()
        bd = mujoco.MjData(bm)
        for _ in range(400):
            bd.xfrc_applied[1, 3:] = [0.0, torque, 0.0]
            mujoco.mj_step(bm, bd)
        spins[tor, torque] = abs(bd.qvel[4])
    # free: 1 N m / (0.4 m r^2 = 0.01 kg m^2) for 2 s = 200 rad/s, less the plane's own 5 mm never applied
    assert spins[0.0, 1.0] > 50.0
    # held below the limit (mu_t N = 1.96 N m; soft-contact creep only), sliding above it (MuJoCo's pyramid
    # resists a pure twist somewhat beyond mu_t N: 3 N m leaves ~0.4 N m, ~86 rad/s after 2 s)
    assert spins[0.02, 1.0] < 1.0 and spins[0.02, 3.0] > 50.0


def _deepest_walk_mm(env_kwargs: dict[str, object], seconds: float = 10.0) -> tuple[float, int]:
    """Deepest foot-sphere penetration (mm) of the v4 2-D walker over ``seconds`` from phase 0, and the physics
    steps per control step."""
    from musclewalk.control.params import ReflexParams
    from musclewalk.control.reflex import ReflexController

    p = ReflexParams.load(REPO / "assets" / "controllers" / "reflex_2d_1.25_v4.json")
    c = ReflexController(p, None, {**p.env_kwargs, **env_kwargs})
    env = c.make_env(int(round(seconds / 0.01)))
    obs, _ = env.reset(seed=0, options={"phase": 0.0})
    c.reset(env)
    d = env.unwrapped.physics.data
    deepest = 0.0
    for _ in range(int(round(seconds / 0.01))):
        obs, _, term, trunc, _ = env.step(c.act(obs))
        deepest = max([deepest] + [-d.contact[i].dist for i in range(d.ncon)])
        assert not term, "the walker fell"
    n = env.unwrapped.n_substeps
    env.close()
    return 1e3 * deepest, n


def test_a_smaller_physics_timestep_keeps_the_walking_feet_within_10_mm():
    """At 0.005 s a toe that the contact pushes back to the surface leaves the ground for one physics step, and
    the foot, loaded by its muscles and free, is driven ~14 mm into the ground before the next step's contact
    stops it; at 0.0025 s (4 physics steps per 10-ms control step) the same walk stays within ~6 mm."""
    coarse, n_coarse = _deepest_walk_mm({})
    fine, n_fine = _deepest_walk_mm({"physics_timestep": 0.0025})
    assert (n_coarse, n_fine) == (2, 4)
    assert coarse > 10.0 and fine < 7.0


def test_physics_timestep_is_checked():
    from musclewalk.envs.config import WalkConfig

    with pytest.raises(ValueError, match="physics_timestep must be in"):
        WalkConfig(physics_timestep=0.02)
    with pytest.raises(ValueError, match="physics_timestep must be in"):
        WalkConfig(physics_timestep=float("nan"))
