"""AMP: discriminator loss and penalty against hand-computed values, style reward, reference features, the
VecEnv reward wrapper, save / load, and a tiny PPO run with wrapper + callback."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from musclewalk.envs.make import make_env
from musclewalk.training.amp import (
    AMP,
    AMPCallback,
    AMPConfig,
    AMPFeatureMap,
    AMPFeatures,
    AMPRewardWrapper,
    Discriminator,
    ReplayBuffer,
    amp_checkpoint_for,
    amp_features_from_physics,
    discriminator_loss,
    reference_features,
    reference_transitions,
    style_reward,
)

ENV_2D = "musclewalk/Walk2D-v1"
ENV_3D = "musclewalk/Walk3D-v1"
SMALL = AMPConfig(hidden_sizes=(16, 16), updates_per_rollout=3, batch_size=32, replay_size=1000)


@pytest.fixture(scope="module")
def env2d():
    env = make_env(ENV_2D, {"init": "reference"})
    yield env
    env.close()


def _linear_disc(w: list[float], b: float, normalize: bool = False) -> Discriminator:
    disc = Discriminator(len(w) // 2, hidden_sizes=(), normalize_input=normalize)
    with torch.no_grad():
        disc.head.weight.copy_(torch.tensor([w]))
        disc.head.bias.fill_(b)
    return disc


# -- loss ------------------------------------------------------------------------------------------------------
def test_lsgan_loss_and_penalties_of_a_linear_discriminator():
    # D(x) = w . x + b on 2 features (input 4): d_ref = [1.5, -1.5], d_pol = [1.0, 3.5]
    w, b = [1.0, -2.0, 0.5, 3.0], 0.5
    disc = _linear_disc(w, b)
    ref = torch.tensor([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    pol = torch.tensor([[0, 0, 1.0, 0], [0, 0, 0, 1.0]])
    cfg = AMPConfig()  # w_gp 10, w_logit 0.05, weight decay 1e-4
    out = discriminator_loss(disc, ref, pol, cfg)
    np.testing.assert_allclose(out["d_ref"].numpy(), [1.5, -1.5])
    np.testing.assert_allclose(out["d_pol"].numpy(), [1.0, 3.5])
    # 1/2 (mean((d_ref - 1)^2) + mean((d_pol + 1)^2)) = 1/2 ((0.25 + 6.25) / 2 + (4 + 20.25) / 2) = 7.6875
    out = {k: v.detach() for k, v in out.items()}
    assert float(out["task_loss"]) == pytest.approx(7.6875)
    w2 = 1 + 4 + 0.25 + 9  # ||w||^2 = 14.25: dD/dx = w for every sample
    assert float(out["grad_norm_sq"]) == pytest.approx(w2)
    assert float(out["grad_penalty"]) == pytest.approx(0.5 * 10 * w2)  # 71.25
    assert float(out["logit_reg"]) == pytest.approx(0.05 * w2)  # the head is the last layer
    assert float(out["weight_decay"]) == pytest.approx(1e-4 * w2)
    assert float(out["loss"]) == pytest.approx(7.6875 + 71.25 + 0.7125 + 0.001425)
    # BCE variant: 1/2 (mean softplus(-d_ref) + mean softplus(d_pol))
    bce = discriminator_loss(disc, ref, pol, AMPConfig(loss="bce"))
    sp = lambda x: math.log1p(math.exp(x))  # noqa: E731
    expected = 0.5 * ((sp(-1.5) + sp(1.5)) / 2 + (sp(1.0) + sp(3.5)) / 2)
    assert float(bce["task_loss"].detach()) == pytest.approx(expected)


def test_gradient_penalty_is_taken_on_the_normalised_input():
    w = [1.0, -2.0, 0.5, 3.0]
    disc = _linear_disc(w, 0.0, normalize=True)
    disc.update_normalizer(torch.tensor([[0.0, 10.0], [4.0, 30.0]]))  # mean (2, 20), var (4, 100)
    x = torch.tensor([[2.0, 30.0, 4.0, 10.0]])
    d = disc(x).detach()
    np.testing.assert_allclose(disc.obs_mean.numpy(), [2.0, 20.0], rtol=1e-3)  # (+ the prior's 1e-4 count)
    np.testing.assert_allclose(disc.obs_var.numpy(), [4.0, 100.0], rtol=1e-3)
    xn = torch.tensor([0.0, 1.0, 1.0, -1.0])  # (x - mean) / sqrt(var + 1e-6)
    assert float(d) == pytest.approx(float(xn @ torch.tensor(w)), rel=1e-3)
    out = discriminator_loss(disc, x, x, AMPConfig(grad_penalty_weight=2.0))
    assert float(out["grad_penalty"].detach()) == pytest.approx(sum(v * v for v in w))  # w_gp / 2 = 1


def test_running_normaliser_matches_numpy():
    rng = np.random.default_rng(0)
    a, b = rng.normal(3.0, 2.0, (50, 3)), rng.normal(-1.0, 0.5, (70, 3))
    disc = Discriminator(3, hidden_sizes=(4,))
    disc.update_normalizer(torch.from_numpy(a))
    disc.update_normalizer(torch.from_numpy(b))
    both = np.vstack([a, b])
    np.testing.assert_allclose(disc.obs_mean.numpy(), both.mean(0), rtol=1e-5)
    np.testing.assert_allclose(disc.obs_var.numpy(), both.var(0), rtol=1e-4)


# -- style reward -------------------------------------------------------------------------------------------------
def test_style_reward_values():
    d = np.array([1.0, -1.0, 3.0, 0.0, 5.0, -4.0])
    np.testing.assert_allclose(style_reward(d), [1.0, 0.0, 0.0, 0.75, 0.0, 0.0])
    np.testing.assert_allclose(style_reward(torch.tensor(d)).numpy(), style_reward(d))
    np.testing.assert_allclose(style_reward(np.array([0.0, 2.0]), "bce"),
                               [math.log(2.0), -math.log(1.0 - 1.0 / (1.0 + math.exp(-2.0)))])
    with pytest.raises(ValueError):
        style_reward(d, "wgan")


# -- features ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id, n_feat", [(ENV_2D, 21), (ENV_3D, 32)])
def test_reference_transitions_shape_and_periodicity(env_id, n_feat):
    env = make_env(env_id, {"init": "reference"})
    u = env.unwrapped
    model, ref = u.physics.model, u.reference
    fm = AMPFeatureMap(model)
    assert fm.n_features == n_feat and len(fm.names) == n_feat
    R = reference_transitions(ref, u.dt, model)
    n = 4 * math.ceil(ref.cycle_duration / u.dt)
    assert R.shape == (n, 2 * n_feat) and R.dtype == np.float32 and np.isfinite(R).all()
    f = reference_features(ref, [0.0, 1.0, 0.5, 1.5], model, fm)
    np.testing.assert_allclose(f[0], f[1], atol=1e-9)  # periodic: phase 0 == phase 1
    np.testing.assert_allclose(f[2], f[3], atol=1e-9)
    np.testing.assert_allclose(R[0, :n_feat], f[0], atol=1e-5)
    succ = reference_features(ref, [u.dt / ref.cycle_duration], model, fm)[0]
    np.testing.assert_allclose(R[0, n_feat:], succ, atol=1e-5)  # s' is dt later
    # the policy side uses the same map: an env reset onto the reference at phase 0.3 has the same features,
    # up to the reset's pelvis height (lowest sphere on the ground) and its zero vertical pelvis speed
    env.reset(seed=0, options={"phase": 0.3})
    pol = amp_features_from_physics(u.physics, fm)
    refp = reference_features(ref, [0.3], model, fm)[0]
    same = [i for i, name in enumerate(fm.names) if name not in ("pelvis_height", "pelvis_v_up")]
    np.testing.assert_allclose(pol[same], refp[same], atol=1e-6)
    assert abs(pol[0] - refp[0]) < 0.01
    env.close()


# -- training ------------------------------------------------------------------------------------------------------
def test_trained_discriminator_separates_toy_data():
    rng = np.random.default_rng(0)
    ref = rng.normal(1.0, 0.3, (512, 6)).astype(np.float32)
    pol = rng.normal(-1.0, 0.3, (512, 6)).astype(np.float32)
    amp = AMP(AMPConfig(hidden_sizes=(32, 32), learning_rate=5e-3, batch_size=64, updates_per_rollout=150), ref,
              seed=0)
    amp.add_policy_transitions(pol)
    stats = amp.update()
    assert stats["n_updates"] == 150
    d_ref, s_ref = amp.score(ref)
    d_pol, s_pol = amp.score(pol)
    assert abs(d_ref.mean() - 1.0) < 0.1 and abs(d_pol.mean() + 1.0) < 0.1
    assert s_ref.mean() > 0.95 and s_pol.mean() < 0.1


def test_replay_buffer_is_fifo():
    buf = ReplayBuffer(5, 2)
    buf.add(np.arange(6).reshape(3, 2))
    buf.add(np.arange(6, 14).reshape(4, 2))
    assert len(buf) == 5 and buf.added == 7
    np.testing.assert_array_equal(buf.state()["rows"].numpy()[:, 0], [4, 6, 8, 10, 12])  # oldest first
    assert set(buf.sample(50, np.random.default_rng(0))[:, 0]) <= {4, 6, 8, 10, 12}


def test_save_load_roundtrip(tmp_path):
    rng = np.random.default_rng(1)
    amp = AMP(SMALL, rng.normal(size=(40, 8)), feature_names=tuple("abcd"), seed=0)
    amp.add_policy_transitions(rng.normal(size=(30, 8)))
    amp.update()
    x = rng.normal(size=(10, 8))
    path = amp.save(tmp_path / "amp.pt", include_replay=True)
    back = AMP.load(path)
    np.testing.assert_allclose(back.score(x)[0], amp.score(x)[0], rtol=1e-6)
    assert back.n_updates == amp.n_updates == 3 and back.config == amp.config
    np.testing.assert_array_equal(back.replay.state()["rows"].numpy(), amp.replay.state()["rows"].numpy())
    torch.testing.assert_close(back.disc.obs_var, amp.disc.obs_var)
    assert back.optimizer.state_dict()["state"][0]["step"] == amp.optimizer.state_dict()["state"][0]["step"]
    back.update()  # training resumes
    other = AMP(SMALL, rng.normal(size=(40, 8)), feature_names=tuple("abce"))
    with pytest.raises(ValueError, match="other features"):
        other.load_state_dict(torch.load(path, weights_only=True))
    assert amp_checkpoint_for(tmp_path / "checkpoints" / "ppo_64_steps.zip").name == "amp_64_steps.pt"
    assert amp_checkpoint_for(tmp_path / "model.zip").name == "amp.pt"


# -- VecEnv wrapper ----------------------------------------------------------------------------------------------
def _venv(n_envs: int = 2, steps: int = 3) -> DummyVecEnv:
    return DummyVecEnv([lambda: Monitor(AMPFeatures(make_env(ENV_2D, {"init": "reference"},
                                                             max_episode_steps=steps)))] * n_envs)


def test_reward_wrapper_replaces_reward_and_handles_episode_ends(env2d):
    amp = AMP.from_env(env2d, SMALL, seed=0)
    venv = AMPRewardWrapper(_venv(), amp)
    venv.seed(0)
    venv.reset()
    knee = env2d.unwrapped.observation_layout.index("joint_pos", "knee_angle_r")
    j = amp.feature_names.index("knee_angle_r")
    n = amp.n_features
    rng = np.random.default_rng(0)
    for t in range(4):  # episodes of 3 steps: step 3 ends them (auto-reset)
        prev = venv._phi.copy()
        _, rew, dones, infos = venv.step(rng.uniform(-1, 1, (2, 22)).astype(np.float32))
        assert dones.tolist() == [t == 2] * 2
        rows = amp.replay.state()["rows"].numpy()[-2:]
        np.testing.assert_allclose(rows[:, :n], prev, rtol=1e-6)  # phi(s) kept from the previous step
        d, style = amp.score(rows)
        for i, info in enumerate(infos):
            assert info["amp_goal"] == info["goal"]
            assert info["amp_style"] == pytest.approx(style[i]) and info["amp_d"] == pytest.approx(d[i])
            assert rew[i] == pytest.approx(0.3 * info["goal"] + 0.7 * style[i], rel=1e-6)
            assert info["amp_reward"] == pytest.approx(rew[i]) and "env_reward" in info
            np.testing.assert_allclose(rows[i, n:], info["amp_features"], rtol=1e-6)
            if dones[i]:  # s' is the terminal state, and the next s is the reset state
                assert rows[i, n + j] == pytest.approx(info["terminal_observation"][knee], abs=1e-5)
                np.testing.assert_array_equal(venv._phi[i], venv.venv.reset_infos[i]["amp_features"])
    assert len(amp.replay) == 8
    stats = amp.pop_stats()
    assert set(stats) == {"style_mean", "goal_mean", "d_policy_mean", "reward_mean"}
    # goal_key None: the env's own reward is the goal term
    amp2 = AMP.from_env(env2d, AMPConfig(hidden_sizes=(8,), goal_key=None, goal_weight=0.5, style_weight=0.0))
    venv2 = AMPRewardWrapper(_venv(), amp2)
    venv2.reset()
    _, rew, _, infos = venv2.step(np.zeros((2, 22), np.float32))
    np.testing.assert_allclose(rew, [0.5 * info["env_reward"] for info in infos], rtol=1e-6)


def test_wrapper_needs_amp_features(env2d):
    amp = AMP.from_env(env2d, SMALL)
    venv = AMPRewardWrapper(DummyVecEnv([lambda: make_env(ENV_2D)]), amp)
    with pytest.raises(RuntimeError, match="AMPFeatures"):
        venv.reset()


# -- PPO end to end ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("encoder", [False, True], ids=["raw", "pca-encoder"])
def test_ppo_with_amp_updates_logs_and_checkpoints(env2d, tmp_path, encoder):
    policy_kwargs: dict = {"net_arch": [16]}
    if encoder:  # a frozen encoder in front of the policy: the wrapper only touches rewards and infos
        from musclewalk.encoders import make_encoder
        from musclewalk.encoders.features import frozen_encoder_policy_kwargs

        obs = [env2d.reset(seed=0)[0]]
        for _ in range(40):
            obs.append(env2d.step(env2d.action_space.sample())[0])
        enc = make_encoder("pca", {"latent_dim": 4}, layout=env2d.unwrapped.observation_layout, env_id=ENV_2D)
        path = enc.fit(np.asarray(obs, np.float32)).save(tmp_path / "pca")
        policy_kwargs = frozen_encoder_policy_kwargs(path, net_arch=[16])
    amp = AMP.from_env(env2d, SMALL, seed=0)
    venv = VecNormalize(AMPRewardWrapper(_venv(steps=40), amp), norm_reward=False)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, policy_kwargs=policy_kwargs, seed=0,
                device="cpu")
    model.set_logger(configure(str(tmp_path / "log"), ["csv"]))
    cb = AMPCallback(amp, save_path=tmp_path / "amp.pt", checkpoint_dir=tmp_path / "ckpt", checkpoint_freq=32)
    model.learn(128, callback=cb)
    assert amp.n_updates == 2 * SMALL.updates_per_rollout and len(amp.replay) == 128
    with open(tmp_path / "log" / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2
    for key in ("amp/d_ref", "amp/d_pol", "amp/style_mean", "amp/loss", "amp/grad_penalty", "amp/task_loss"):
        assert all(math.isfinite(float(r[key])) for r in rows), key
    assert (tmp_path / "amp.pt").is_file() and (tmp_path / "ckpt" / "amp_128_steps.pt").is_file()
    assert AMP.load(tmp_path / "amp.pt").n_updates == amp.n_updates


def test_combined_reward_reaches_ppo_rollout_buffer(env2d):
    """PPO computes its advantages from the AMP reward: the rollout buffer holds w_G * goal + w_S * style for every
    step (recorded from the infos the wrapper writes), not the env's imitation reward."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Record(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.amp, self.env = [], []

        def _on_step(self) -> bool:
            self.amp.append([i["amp_reward"] for i in self.locals["infos"]])
            self.env.append([i["env_reward"] for i in self.locals["infos"]])
            return True

    amp = AMP.from_env(env2d, SMALL, seed=0)
    model = PPO("MlpPolicy", AMPRewardWrapper(_venv(steps=40), amp), n_steps=16, batch_size=16, n_epochs=1,
                policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    rec = Record()
    model.learn(16, callback=rec)  # one rollout: the buffer is still that rollout's
    buf = model.rollout_buffer.rewards  # (n_steps, n_envs)
    np.testing.assert_allclose(buf, np.asarray(rec.amp, dtype=np.float32), rtol=1e-6)
    assert not np.allclose(buf, np.asarray(rec.env, dtype=np.float32))
