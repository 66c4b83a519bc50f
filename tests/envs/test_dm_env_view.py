"""The dm_env view of the walking tasks: dm_env's own conformance mixin, and hand checks against gymnasium."""

import unittest
from collections import OrderedDict

import dm_env
import gymnasium as gym
import numpy as np
import pytest
from dm_env import specs, test_utils

import musclewalk.envs  # noqa: F401  (registers the ids)
from musclewalk.envs import BLOCK_NAMES
from musclewalk.envs.dm_env_view import DmEnvView
from musclewalk.envs.make import make_env

IDS = ("musclewalk/Walk2D-v2", "musclewalk/Walk3D-v3")


# -- dm_env's conformance suite (reset / step contract, specs of every step, LAST then FIRST) ------------------
class _Conformance(test_utils.EnvironmentTestMixin):
    env_id = ""

    def make_object_under_test(self):
        return DmEnvView(self.env_id, seed=0, max_episode_steps=8, init="reference")

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(20):  # 8-step episodes: two truncations and the resets after them
            yield rng.uniform(spec.minimum, spec.maximum).astype(spec.dtype)


class TestConformanceWalk2D(_Conformance, unittest.TestCase):
    env_id = "musclewalk/Walk2D-v2"


class TestConformanceWalk3D(_Conformance, unittest.TestCase):
    env_id = "musclewalk/Walk3D-v3"


# -- hand checks -------------------------------------------------------------------------------------------
def test_specs_follow_the_layout_and_the_action_box():
    env = DmEnvView("musclewalk/Walk2D-v2")
    u = env.gym_env.unwrapped
    obs_spec = env.observation_spec()
    assert isinstance(obs_spec, OrderedDict) and tuple(obs_spec) == BLOCK_NAMES == u.observation_layout.names
    for block in u.observation_layout:
        s = obs_spec[block.name]
        assert type(s) is specs.Array and s.name == block.name
        assert s.shape == (block.size,) and s.dtype == np.float32
    a = env.action_spec()
    assert isinstance(a, specs.BoundedArray) and a.name == "excitation"
    assert a.shape == (22,) and a.dtype == np.float32
    assert np.all(a.minimum == 0) and np.all(a.maximum == 1)
    assert env.action_names == u.muscles and env.action_names[0] == "abd_r"
    assert env.reward_spec() == specs.Array(shape=(), dtype=float, name="reward")
    assert env.discount_spec() == specs.BoundedArray(shape=(), dtype=float, minimum=0.0, maximum=1.0,
                                                     name="discount")
    assert env.physics is u.physics
    ts = env.reset()
    assert env.physics.pelvis_height() == pytest.approx(env.last_info["pelvis_height"])
    ts = env.step(np.full(22, 0.1, np.float32))
    assert ts.mid() and ts.discount == 1.0
    assert ts.reward == pytest.approx(sum(env.last_info[k] for k in ("reward_imitation", "reward_goal",
                                                                     "reward_effort")), abs=1e-12)
    with pytest.raises(TypeError, match="gymnasium.make"):
        DmEnvView(env.gym_env, init="reference")


@pytest.mark.parametrize("env_id", IDS)
def test_flat_observation_equals_gymnasium_for_the_same_seed_and_actions(env_id):
    kw = dict(init="reference", reset_noise_scale=0.02)
    view, ref = DmEnvView(env_id, seed=3, **kw), gym.make(env_id, **kw)
    rng = np.random.default_rng(3)
    ts = view.reset()
    obs, _ = ref.reset(seed=3)
    assert ts.first() and ts.reward is None and ts.discount is None
    np.testing.assert_array_equal(view.flatten(ts.observation), obs)
    for _ in range(25):
        a = rng.random(22).astype(np.float32)
        ts = view.step(a)
        obs, r, term, trunc, info = ref.step(a)
        flat = view.flatten(ts.observation)
        assert flat.dtype == obs.dtype and flat.shape == obs.shape == (296,)
        np.testing.assert_array_equal(flat, obs)
        assert ts.reward == r and view.last_info == info
        for block in view.observation_layout:
            np.testing.assert_array_equal(ts.observation[block.name], obs[block.slice])
    # later resets continue the seeded stream, as gymnasium's reset() without a seed does
    np.testing.assert_array_equal(view.flatten(view.reset().observation), ref.reset()[0])


def test_termination_has_discount_zero():
    env = DmEnvView("musclewalk/Walk2D-v2", seed=0)  # default pose, no excitation: it falls (about 1 s)
    env.reset()
    zero = np.zeros(22, np.float32)
    for _ in range(300):
        ts = env.step(zero)
        if ts.last():
            break
    assert ts.last() and ts.discount == 0.0
    assert env.last_info["pelvis_height"] < 0.6
    assert env.step(zero).first()  # the step after LAST resets


def test_time_limit_truncation_has_discount_one():
    env = DmEnvView("musclewalk/Walk3D-v3", seed=0, max_episode_steps=3)
    env.reset()
    a = np.full(22, 0.05, np.float32)
    types = [env.step(a) for _ in range(4)]
    assert [t.step_type for t in types] == [dm_env.StepType.MID, dm_env.StepType.MID, dm_env.StepType.LAST,
                                            dm_env.StepType.FIRST]
    assert types[2].discount == 1.0 and types[2].reward is not None
    assert env.last_info["pelvis_height"] > 0.6  # cut by the time limit, not fallen


def test_actions_outside_the_bounds_behave_as_in_gymnasium():
    gym_env = gym.make("musclewalk/Walk2D-v2")
    view = DmEnvView(gym_env, seed=5)  # built from an existing env
    ref = gym.make("musclewalk/Walk2D-v2")
    view.reset()
    ref.reset(seed=5)
    wild = np.linspace(-1.5, 2.5, 22).astype(np.float32)
    ts = view.step(wild)  # not checked against the spec: the env clips, as in gymnasium
    obs, *_ = ref.step(np.clip(wild, 0.0, 1.0))
    np.testing.assert_array_equal(view.flatten(ts.observation), obs)
    with pytest.raises(ValueError, match="NaN"):
        view.step(np.full(22, np.nan, np.float32))
    with pytest.raises(ValueError, match="shape"):
        view.step(np.zeros(21, np.float32))
    with pytest.raises(ValueError, match="NaN"):
        ref.step(np.full(22, np.nan, np.float32))


def test_excitation_wrapper_keeps_its_bounds():
    env = DmEnvView(make_env("musclewalk/Walk2D-v2"))
    a = env.action_spec()
    assert a.name == "excitation" and np.all(a.minimum == -1) and np.all(a.maximum == 1)
    env.reset()
    assert env.step(a.generate_value()).mid()
