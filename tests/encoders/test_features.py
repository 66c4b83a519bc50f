"""FrozenEncoderExtractor: same codes as the encoder, no gradient reaching it, usable inside SB3 PPO."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from torch import nn

from musclewalk.encoders import EncoderMismatchError, load_encoder, make_encoder
from musclewalk.encoders.features import FrozenEncoderExtractor, frozen_encoder_policy_kwargs
from tests.encoders._helpers import LAYOUT, OBS_DIM, synthetic_observations

BOX = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)


class BoxObsEnv(gym.Env):
    """Minimal env with 296-dim Box observations drawn from the synthetic data, 3-dim actions, 16-step episodes."""

    observation_space = BOX
    action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)

    def __init__(self) -> None:
        self._obs = synthetic_observations(64, seed=7)
        self._t = 0

    def _observation(self) -> np.ndarray:
        return self._obs[self.np_random.integers(len(self._obs))]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self._observation(), {}

    def step(self, action):
        self._t += 1
        reward = -float(np.sum(np.square(action)))
        return self._observation(), reward, False, self._t >= 16, {}


def _snapshot(module: nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


@pytest.mark.parametrize("kind", ["ae", "vae", "pca"])
def test_extractor_matches_encoder(artifacts, fitted, data, kind):
    ext = FrozenEncoderExtractor(BOX, encoder_dir=str(artifacts[kind]), expected_layout=LAYOUT)
    assert ext.features_dim == 66 and ext.kind == kind
    out = ext(torch.from_numpy(data["test"]))
    np.testing.assert_allclose(out.numpy(), fitted[kind].encode(data["test"]), rtol=1e-6, atol=1e-6)
    params = list(ext.parameters())
    assert params and not any(p.requires_grad for p in params)
    assert not any(isinstance(m, nn.Linear) for m in ext.modules())
    assert out.grad_fn is None


def test_gradient_isolation(artifacts, data):
    ext = FrozenEncoderExtractor(BOX, encoder_dir=str(artifacts["ae"]))
    head = nn.Linear(ext.features_dim, 1)
    opt = torch.optim.AdamW([*ext.parameters(), *head.parameters()], lr=0.1, weight_decay=0.5)
    before = _snapshot(ext)
    x = torch.from_numpy(data["test"])
    codes = ext(x)
    ext.train()
    assert not ext.encoder.training and not ext.encoder.net.training
    loss = head(ext(x)).pow(2).mean()
    loss.backward()
    assert all(p.grad is None for p in ext.parameters())
    assert head.weight.grad is not None
    opt.step()
    after = _snapshot(ext)
    assert before.keys() == after.keys()
    for k in before:
        torch.testing.assert_close(after[k], before[k], rtol=0, atol=0)
    torch.testing.assert_close(ext(x), codes, rtol=0, atol=0)
    # gradients w.r.t. the observations still flow (through fixed weights) if asked for
    xr = x[:2].clone().requires_grad_(True)
    ext(xr).sum().backward()
    assert xr.grad is not None and all(p.grad is None for p in ext.parameters())


def test_ppo_with_frozen_encoder(artifacts, fitted, data, tmp_path):
    enc_dir = str(artifacts["vae"])
    model = PPO(
        "MlpPolicy",
        BoxObsEnv(),
        policy_kwargs={
            "features_extractor_class": FrozenEncoderExtractor,
            "features_extractor_kwargs": {"encoder_dir": enc_dir},
        },
        n_steps=32,
        batch_size=16,
        n_epochs=2,
        seed=0,
        device="cpu",
    )
    policy = model.policy
    assert policy.share_features_extractor and policy.features_extractor is policy.pi_features_extractor
    ext = policy.features_extractor
    assert isinstance(ext, FrozenEncoderExtractor)
    x = torch.from_numpy(data["test"])
    expected = fitted["vae"].encode(data["test"])
    np.testing.assert_allclose(ext(x).numpy(), expected, rtol=1e-6, atol=1e-6)  # ortho_init did not overwrite it
    before = _snapshot(ext)
    head_before = _snapshot(policy.action_net)

    model.learn(total_timesteps=64)

    for k, v in _snapshot(ext).items():
        torch.testing.assert_close(v, before[k], rtol=0, atol=0)
    assert any(not torch.equal(v, head_before[k]) for k, v in _snapshot(policy.action_net).items())
    np.testing.assert_allclose(ext(x).numpy(), expected, rtol=1e-6, atol=1e-6)

    model.save(tmp_path / "ppo")
    loaded = PPO.load(tmp_path / "ppo", device="cpu")
    np.testing.assert_allclose(loaded.policy.features_extractor(x).numpy(), expected, rtol=1e-6, atol=1e-6)
    action, _ = loaded.predict(data["test"][0], deterministic=True)
    assert action.shape == (3,)


def test_policy_kwargs_helper(artifacts):
    kw = frozen_encoder_policy_kwargs(artifacts["pca"], net_arch=[32])
    assert kw["features_extractor_class"] is FrozenEncoderExtractor
    assert kw["features_extractor_kwargs"] == {"encoder_dir": str(artifacts["pca"])} and kw["net_arch"] == [32]


def test_extractor_checks_observation_space(artifacts):
    with pytest.raises(EncoderMismatchError, match="takes 296-dim observations, expected 100-dim"):
        FrozenEncoderExtractor(gym.spaces.Box(-1, 1, (100,), np.float32), encoder_dir=str(artifacts["ae"]))
    with pytest.raises(EncoderMismatchError, match="1-D Box"):
        FrozenEncoderExtractor(gym.spaces.Discrete(3), encoder_dir=str(artifacts["ae"]))
    other = [dict(b, units="deg") if b["name"] == "qpos" else b for b in LAYOUT]
    with pytest.raises(EncoderMismatchError, match="block 0"):
        FrozenEncoderExtractor(BOX, encoder_dir=str(artifacts["ae"]), expected_layout=other)
    assert load_encoder(artifacts["ae"]).input_dim == OBS_DIM


def test_real_walk_env(tmp_path):
    """End to end on the project's env when it is importable: its layout object, its Box space, PCA codes."""
    try:
        import musclewalk.envs  # noqa: F401

        env = gym.make("musclewalk/Walk3D-v1")
    except (ImportError, gym.error.Error) as exc:
        pytest.skip(f"musclewalk/Walk3D-v1 unavailable: {exc}")
    layout = env.unwrapped.observation_layout
    obs, _ = env.reset(seed=0)
    env.action_space.seed(0)
    X = [obs]
    for _ in range(99):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        X.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    X = np.asarray(X, np.float32)
    enc = make_encoder("pca", {"latent_dim": 8}, layout=layout, env_id="musclewalk/Walk3D-v1").fit(X)
    path = enc.save(tmp_path / "walk_pca")
    assert load_encoder(path).layout[0].get("labels")  # element labels are recorded
    ext = FrozenEncoderExtractor(env.observation_space, encoder_dir=str(path), expected_layout=layout)
    np.testing.assert_allclose(ext(torch.from_numpy(X)).numpy(), enc.encode(X), rtol=1e-5, atol=1e-5)
    assert np.isfinite(enc.encode(X)).all()
    env.close()


def test_passthrough_entries_are_joined_to_the_code(artifacts, fitted, data):
    """With the env's phase block (2 trailing entries) the encoder sees the first 296 and the phase is appended
    unchanged: features (batch, 66 + 2)."""
    box = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM + 2,), np.float32)
    ext = FrozenEncoderExtractor(box, encoder_dir=str(artifacts["pca"]), expected_layout=LAYOUT, passthrough=2)
    assert ext.features_dim == 68
    phase = np.stack([np.sin(np.linspace(0, 6, len(data["test"]))), np.cos(np.linspace(0, 6, len(data["test"])))],
                     axis=1).astype(np.float32)
    out = ext(torch.from_numpy(np.hstack([data["test"], phase]))).numpy()
    np.testing.assert_allclose(out[:, :66], fitted["pca"].encode(data["test"]), rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(out[:, 66:], phase)
    with pytest.raises(EncoderMismatchError, match="296"):  # without the passthrough the sizes disagree
        FrozenEncoderExtractor(box, encoder_dir=str(artifacts["pca"]))
    kw = frozen_encoder_policy_kwargs(str(artifacts["pca"]), passthrough=2)
    assert kw["features_extractor_kwargs"]["passthrough"] == 2
