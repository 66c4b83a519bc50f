import gymnasium as gym
import numpy as np
import pytest

import musclewalk.envs  # noqa: F401  (registers the ids)
from musclewalk.envs.config import WalkConfig
from musclewalk.envs.walk import WalkEnv
from musclewalk.exo.env import ExoConfig, ExoWalkEnv
from musclewalk.exo.wearer import healthy_effort, make_wearer

ID = "musclewalk/ExoWalk2D-v0"
FAST = {"healthy_effort": 3.0}


def test_spaces_layout_and_observation():
    env = gym.make(ID, device="hip_knee_ankle", phase_observation=True, **FAST)
    u = env.unwrapped
    assert env.action_space.shape == (6,) and env.action_space.low.min() == -1 and env.action_space.high.max() == 1
    L = u.observation_layout
    assert L.size == 298 + 18 == env.observation_space.shape[0]
    assert [b.name for b in L.blocks[-4:]] == ["phase", "exo_joint_pos", "exo_joint_vel", "exo_torque"]
    assert L["exo_torque"].labels == u.device.coordinates
    obs, _ = env.reset(seed=0)
    assert obs.shape == (316,) and np.all(obs[L["exo_torque"].slice] == 0)
    np.testing.assert_allclose(obs[L["exo_joint_pos"].slice],
                               [obs[L.index("joint_pos", c)] for c in u.device.coordinates], rtol=1e-6)
    obs, *_ = env.step(np.ones(6, np.float32))
    np.testing.assert_allclose(obs[L["exo_torque"].slice], u.torque / u.device.peak_torque, rtol=1e-6)
    # the wearer's model wears the device's cuffs
    m = u.physics.model
    assert m.body("exo_cuff_pelvis").mass[0] == pytest.approx(2.5)
    env.close()


def test_zero_torque_is_the_unassisted_wearer_exactly():
    exo = ExoWalkEnv(ExoConfig.from_kwargs(model="gait14dof22musc_planar", physics="thelen", device="hip", **FAST))
    walk = WalkEnv(exo.config.walk)
    ctrl = make_wearer(exo.config.wearer)
    exo.reset(seed=3)
    obs, _ = walk.reset(seed=3)
    ctrl.reset(walk)
    for _ in range(60):
        exo.step(np.zeros(2, np.float32))
        obs, *_ = walk.step(ctrl.act(obs))
    np.testing.assert_array_equal(exo.physics.data.qpos, walk.physics.data.qpos)
    assert exo.config.walk.impairment == "stroke_r" and exo.config.walk.init_activation == 0.05


def test_torque_reaches_the_joint_with_limits_and_rate_limit():
    def run(action, steps):
        env = ExoWalkEnv(ExoConfig.from_kwargs(model="gait14dof22musc_planar", physics="thelen", **FAST))
        env.reset(seed=1, options={"phase": 0.2})
        torques, ext = [], []
        for _ in range(steps):
            _, r, _, _, info = env.step(action)
            torques.append(env.torque.copy())
            ext.append(np.array(env.physics.external))
        return env, torques, ext, info, r

    k = ["hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l"]
    a = np.zeros(6, np.float32)
    a[k.index("knee_angle_r")] = 5.0  # beyond the limit: clipped to the peak, 60 N m
    env, torques, ext, info, r = run(a, 4)
    # 2000 N m/s over 0.01 s steps: at most 20 N m per step
    assert [t[1] for t in torques] == pytest.approx([20.0, 40.0, 60.0, 60.0])
    dof = env.physics.model.joint("knee_angle_r").dofadr[0]
    assert ext[-1][dof] == 60.0 and np.count_nonzero(ext[-1]) == 1
    # reward terms: the torque term by hand, and the weighted terms sum to the reward
    assert info["torque"] == pytest.approx(1.0 / 6.0)
    assert info["reward_torque"] == pytest.approx(-0.2 / 6.0)
    assert r == pytest.approx(info["reward_style"] + info["reward_goal"] + info["reward_participation"]
                              + info["reward_torque"] + info["reward_symmetry"] + info["reward_wearer_effort"])
    assert info["reward_wearer_effort"] == 0.0 and info["effort_ratio"] == pytest.approx(info["effort"] / 3.0)
    assert info["symmetry"] == 0.0  # no two steps yet
    assert info["exo_power_positive"] >= 0 >= info["exo_power_negative"]
    # extension torque extends the knee against the unassisted run
    env0, *_ = run(np.zeros(6, np.float32), 4)
    q = lambda e: e.physics.data.qpos[e.physics.model.joint("knee_angle_r").qposadr[0]]  # noqa: E731
    assert q(env) > q(env0) + 1e-3


def test_bad_actions_and_fields():
    env = ExoWalkEnv(ExoConfig.from_kwargs(model="gait14dof22musc_planar", physics="thelen", device="ankle", **FAST))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([0.0, np.nan]))
    with pytest.raises(TypeError, match="unknown ExoWalk field"):
        ExoConfig.from_kwargs(devise="hip")
    with pytest.raises(ValueError, match="unknown device"):
        ExoConfig.from_kwargs(device="knee")
    with pytest.raises(ValueError, match="wearer"):
        ExoConfig.from_kwargs(wearer="dqn:run")


def test_healthy_effort_is_the_unimpaired_walkers():
    walk = WalkConfig(model="gait14dof22musc_planar", physics="thelen", init="reference", init_activation=0.05,
                      impairment="stroke_r", device="hip")
    e = healthy_effort("reflex:reflex_2d_1.25_v2", walk, seconds=1.0)
    # the same without impairment and device, by hand
    env = WalkEnv(WalkConfig(model="gait14dof22musc_planar", physics="thelen", init="reference",
                             init_activation=0.05))
    ctrl = make_wearer("reflex:reflex_2d_1.25_v2")
    obs, _ = env.reset(seed=0, options={"phase": 0.0})
    ctrl.reset(env)
    eff = []
    for _ in range(100):
        obs, _, _, _, info = env.step(ctrl.act(obs))
        eff.append(info["effort"])
    assert e == pytest.approx(np.mean(eff), rel=1e-12)
    assert 1.0 < e < 10.0


@pytest.mark.parametrize("env_id", ["musclewalk/ExoWalk2D-v0", "musclewalk/ExoWalk3D-v0"])
def test_every_exo_id_steps_within_its_spaces(env_id):
    env = gym.make(env_id, **FAST)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for _ in range(3):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(r)
    assert env.unwrapped.walk.physics.model.body("exo_cuff_femur_r").mass[0] == pytest.approx(1.0)
    env.close()


@pytest.mark.slow
def test_a_trained_walking_policy_as_the_wearer(tmp_path):
    from musclewalk.exo.wearer import PolicyWearer
    from musclewalk.training.config import TrainConfig
    from musclewalk.training.train import train

    run = train(TrainConfig.from_dict({"env_id": "musclewalk/Walk2D-v2", "n_envs": 1, "n_steps": 32,
                                       "batch_size": 32, "n_epochs": 1, "total_timesteps": 32,
                                       "progress_bar": False}), tmp_path / "walker").run_dir
    env = gym.make(ID, wearer=f"sb3:{run}", **FAST)
    u = env.unwrapped
    assert isinstance(u.wearer, PolicyWearer)
    assert u.config.walk.phase_observation is True  # from the run's env_kwargs
    env.reset(seed=0)
    # the wearer's excitations are the run's deterministic actions mapped to [0, 1]
    a = u.wearer.run.predict(u._wearer_obs[None, :], deterministic=True)[0]
    expected = 0.5 * (np.clip(a, -1, 1) + 1)
    np.testing.assert_allclose(u.wearer.act(u._wearer_obs), expected, rtol=1e-6)
    env.step(np.zeros(6, np.float32))
    with pytest.raises(ValueError, match="physics='thelen'"):
        gym.make(ID, wearer=f"sb3:{run}", physics="musclewalk", **FAST)
    with pytest.raises(FileNotFoundError, match="no-such-run"):
        ExoConfig.from_kwargs(wearer=f"sb3:{tmp_path / 'no-such-run'}")
