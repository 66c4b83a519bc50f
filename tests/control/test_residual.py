"""The residual task on a reflex walker (musclewalk.control.residual)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import musclewalk.envs  # noqa: F401  (registers the ids)
from musclewalk.control.params import ReflexParams, controller_file
from musclewalk.control.reflex import ReflexController
from musclewalk.control.residual import BASE_BLOCK, ResidualConfig, residual_excitation
from musclewalk.envs import RESIDUAL_ENV_IDS
from musclewalk.envs.make import check_env_kwargs, make_env
from musclewalk.training.config import passthrough_size

ID2D = "musclewalk/ResidualWalk2D-v0"


def test_residual_excitation_by_hand():
    base = np.array([0.1, 0.9, 0.5, 0.0])
    a = np.array([1.0, 1.0, -3.0, -0.5])  # -3 is clipped to -1 first
    np.testing.assert_allclose(residual_excitation(base, a, 0.2), [0.3, 1.0, 0.3, 0.0])
    np.testing.assert_allclose(residual_excitation(base, a, 0.0), base)


@pytest.mark.parametrize("env_id", sorted(RESIDUAL_ENV_IDS))
def test_checkers_spaces_and_the_base_block(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    gym_check_env(u, skip_render_check=True)
    sb3_check_env(gym.make(env_id), warn=True)
    assert env.action_space.shape == (22,) and np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    lay = u.observation_layout
    assert lay.names[-1] == BASE_BLOCK and lay.size == 296 + 22 == env.observation_space.shape[0]
    obs, _ = env.reset(seed=3)
    block = obs[lay[BASE_BLOCK].slice]
    np.testing.assert_allclose(block, u.base_excitation, rtol=1e-6)  # float32 of the proposal
    assert np.all((block >= 0) & (block <= 1)) and block.max() > 0
    # an encoder leaves the block (and the phase) unencoded
    assert passthrough_size(env_id, {"phase_observation": True}) == 2 + 22
    assert passthrough_size(env_id, {"observe_base": False}) == 0
    assert make_env(env_id).action_space == env.action_space  # Box(-1, 1): make_env adds no excitation mapping


def test_zero_action_is_the_reflex_walker_exactly():
    """An action of 0 applies the base controller's excitations unchanged: the same trajectory, bit for bit, as the
    reflex controller alone in its own env."""
    env = gym.make(ID2D, phase_observation=True)
    obs, _ = env.reset(seed=0, options={"phase": 0.3})
    p = ReflexParams.load(controller_file("reflex_2d_1.25_v2"))
    ctrl = ReflexController(p, env_kwargs={**p.env_kwargs, "phase_observation": True})
    ref_env = ctrl.make_env(1000)
    o, _ = ref_env.reset(seed=0, options={"phase": 0.3})
    ctrl.reset(ref_env)
    for _ in range(150):
        obs, r, *_, info = env.step(np.zeros(22, np.float32))
        o, r2, *_ = ref_env.step(ctrl.act(o))
        assert r == r2 and info["residual"] == 0.0
    np.testing.assert_array_equal(env.unwrapped.physics.data.qpos, ref_env.unwrapped.physics.data.qpos)
    np.testing.assert_array_equal(obs[:298], o)


def test_a_correction_moves_the_excitation_by_scale():
    env = gym.make(ID2D, scale=0.25)
    u = env.unwrapped
    env.reset(seed=1)
    base = u.base_excitation
    a = np.full(22, 0.5, np.float32)
    _, _, _, _, info = env.step(a)
    applied = u.physics.data.ctrl[:22]
    np.testing.assert_allclose(applied, np.clip(base + 0.125, 0, 1))
    assert info["residual"] == pytest.approx(float(np.mean(np.clip(base + 0.125, 0, 1) - base)))


def test_the_walking_task_is_the_bases_and_bad_fields_are_named():
    cfg = ResidualConfig.from_kwargs(base="reflex_2d_1.25_v2", target_velocity=1.1)
    p = ReflexParams.load(controller_file("reflex_2d_1.25_v2"))
    assert cfg.walk.model == "gait14dof22musc_planar" and cfg.walk.target_velocity == 1.1
    assert cfg.walk.init_activation == p.env_kwargs["init_activation"]
    with pytest.raises(ValueError, match="scale"):
        ResidualConfig.from_kwargs(base="reflex_2d_1.25_v2", scale=1.5)
    with pytest.raises(TypeError, match="sclae"):
        ResidualConfig.from_kwargs(sclae=0.1)
    with pytest.raises(FileNotFoundError, match="no_such_walker"):
        ResidualConfig.from_kwargs(base="no_such_walker")
    with pytest.raises(ValueError, match="scale"):
        check_env_kwargs(ID2D, {"scale": -0.1}, "config.json")
    env = gym.make(ID2D)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(22, np.nan, np.float32))
