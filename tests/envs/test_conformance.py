"""One conformance suite over every registered environment id."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from musclewalk.envs import BLOCK_NAMES, ENV_IDS


def test_every_version_is_registered():
    assert set(ENV_IDS) == {f"musclewalk/Walk{d}-v{v}" for d in ("3D", "2D") for v in (0, 1, 2, 4)} | {
        "musclewalk/Walk3D-v3"}
    for i in ENV_IDS:
        assert gym.spec(i).max_episode_steps == 1000


def test_gymnasium_and_sb3_checkers_pass(env_id):
    env = gym.make(env_id)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(gym.make(env_id), warn=True)


def test_spaces_and_layout(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    assert env.action_space.shape == (22,) and env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == 0) and np.all(env.action_space.high == 1)
    assert env.observation_space.shape == (296,) and env.observation_space.dtype == np.float32
    assert u.observation_layout.names == BLOCK_NAMES
    assert u.observation_layout.size == 296 == sum(u.observation_structure.values())
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (296,) and np.all(np.isfinite(obs))


def _rollout(env_id, seed, n=30, **kw):
    env = gym.make(env_id, init="reference", reset_noise_scale=0.02, **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [(obs, info)]
    for _ in range(n):
        out.append(env.step(rng.random(22).astype(np.float32)))
    return out


def test_same_seed_same_actions_same_everything(env_id):
    a, b = _rollout(env_id, 7), _rollout(env_id, 7)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            if isinstance(u, np.ndarray):
                np.testing.assert_array_equal(u, v)
            else:
                assert u == v
    c = _rollout(env_id, 8, n=1)
    assert not np.array_equal(a[0][0], c[0][0])  # the seed matters (random phase and noise)


def test_reward_terms_in_info_sum_to_the_reward(env_id):
    env = gym.make(env_id, effort_weight=0.05)
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(40):
        obs, r, term, trunc, info = env.step(rng.random(22))
        assert r == pytest.approx(info["reward_imitation"] + info["reward_goal"] + info["reward_effort"], abs=1e-12)
        assert info["reward_effort"] == pytest.approx(-0.05 * info["effort"])
        assert info["reward_imitation"] == pytest.approx(0.6 * info["imitation"])
        assert 0 < info["goal"] <= 1 and 0 < info["imitation"] <= 1
        if term or trunc:
            break


def test_perfect_tracking_gives_the_maximal_imitation_reward(env_id):
    """In the reference state at the episode start, every tracked coordinate and speed equals the reference:
    mse = 0, imitation = 0.75 + 0.25 = 1, and goal = exp(-8 ((vx_ref - v*)^2 + vz_ref^2)) by hand."""
    env = gym.make(env_id, init="reference")
    env.reset(seed=0, options={"phase": 0.3})
    u = env.unwrapped
    reward, info = u.reward_terms(u.physics.observation())
    assert info["mse_pos"] == 0.0 and info["mse_vel"] == 0.0
    assert info["imitation"] == 1.0
    _, vel = u.reference.sample(0.3)
    vx, vz = vel[u.reference.index("pelvis_tx")], vel[u.reference.index("pelvis_tz")]
    if "pelvis_tz" not in u.physics.free_coordinates:
        vz = 0.0
    goal = math.exp(-8 * ((vx - u.reference.forward_speed) ** 2 + vz**2))
    assert info["goal"] == pytest.approx(goal, rel=1e-12)
    assert reward == pytest.approx(0.6 + 0.4 * goal, rel=1e-12)
    # a 0.1 rad error on one of n tracked coordinates: mse = 0.01 / n, imitation = 0.75 exp(-0.02 / n) + 0.25
    n = len(u.tracked_coordinates)
    d = u.physics.data
    d.qpos[u.physics.model.joint("knee_angle_r").qposadr[0]] += 0.1
    _, info = u.reward_terms(u.physics.observation())
    assert info["imitation"] == pytest.approx(0.75 * math.exp(-2 * 0.01 / n) + 0.25, rel=1e-9)


def test_reference_initialisation_puts_the_feet_on_the_ground(env_id):
    env = gym.make(env_id, init="reference")
    env.reset(seed=3)
    u = env.unwrapped
    m, d = u.physics.model, u.physics.data
    spheres = u.physics._spheres
    assert np.min(d.geom_xpos[spheres, 1] - m.geom_size[spheres, 0]) == pytest.approx(0.0, abs=1e-9)
    assert u.physics.pelvis_height() > 0.8


def test_tracked_coordinates_skip_what_the_model_locks():
    u3 = gym.make("musclewalk/Walk3D-v1").unwrapped
    u2 = gym.make("musclewalk/Walk2D-v1").unwrapped
    assert len(u3.tracked_coordinates) == 11
    assert set(u2.tracked_coordinates) == {"knee_angle_r", "knee_angle_l", "hip_flexion_r", "hip_flexion_l",
                                           "ankle_angle_r", "ankle_angle_l", "pelvis_tilt"}


def test_bad_actions_raise_and_out_of_range_is_clipped(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(22,\)"):
        env.step(np.zeros(21))
    a = np.zeros(22)
    a[4] = np.nan
    with pytest.raises(ValueError, match="NaN at muscle index 4"):
        env.step(a)
    env.step(np.full(22, 7.0))
    np.testing.assert_array_equal(env.unwrapped.physics.data.ctrl, 1.0)
    env.step(np.full(22, -3.0))
    np.testing.assert_array_equal(env.unwrapped.physics.data.ctrl, 0.0)


def test_falling_terminates_below_the_pelvis_height(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    for _ in range(400):
        _, _, term, trunc, info = env.step(np.zeros(22))
        if term:
            break
    assert term and not trunc and info["pelvis_height"] < 0.6
    assert env.unwrapped.physics.pelvis_height() < 0.6


def test_time_limit_truncates(env_id):
    env = gym.make(env_id, max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(np.full(22, 0.1))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_a_physics_blow_up_truncates_with_sim_unstable(env_id):
    env = gym.make(env_id)
    obs0, _ = env.reset(seed=0)
    obs1, *_ = env.step(np.full(22, 0.1))
    env.unwrapped.physics.data.qvel[:] = 1e12
    obs, r, term, trunc, info = env.step(np.full(22, 0.1))
    assert trunc and not term and info["sim_unstable"] and r == 0.0
    assert np.all(np.isfinite(obs))


def test_unknown_config_field_is_named():
    with pytest.raises(TypeError, match="unknown WalkConfig field"):
        gym.make("musclewalk/Walk3D-v1", target_speed=1.0)
    with pytest.raises(ValueError, match="init must be"):
        gym.make("musclewalk/Walk3D-v1", init="random")
    with pytest.raises(ValueError,
                       match="physics must be 'musclewalk' or 'mujoco' or 'thelen' or 'thelen_v4', got 'semi'"):
        gym.make("musclewalk/Walk3D-v1", physics="semi")


def test_v1_steps_with_musclewalks_physics_and_v0_with_the_mjcf_as_built():
    v1 = gym.make("musclewalk/Walk3D-v1").unwrapped.physics
    v0 = gym.make("musclewalk/Walk3D-v0").unwrapped.physics
    assert v1.model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE and v1.stepper is not None
    assert np.all(v1.model.actuator_gaintype == mujoco.mjtGain.mjGAIN_AFFINE)
    assert v0.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST and v0.stepper is None
    assert np.all(v0.model.actuator_gaintype == mujoco.mjtGain.mjGAIN_MUSCLE)
    # same state, same muscle forces: the stepper's affine actuators hold MuJoCo's muscle force
    for p in (v0, v1):
        p.reset(activation=0.4)
    np.testing.assert_allclose(v1.data.actuator_force, v0.data.actuator_force, rtol=1e-9, atol=1e-9)
    assert np.all(v1.data.actuator_force < 0)
