"""Tiny run folders per the contract of musclewalk.training.run (built here until the trainer lands)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

ENV_ID = "musclewalk/Walk3D-v1"
ENV_KWARGS: dict[str, Any] = {"init": "reference"}
MAX_EPISODE_STEPS = 40


def make_tiny_run(run_dir: Path, encoder: Any = None, seed: int = 0, total_timesteps: int = 64) -> Path:
    """Train a tiny SB3 PPO on make_env(...) and save model.zip, config.json and a Monitor CSV."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from musclewalk.envs.make import make_env
    from musclewalk.training.run import MONITOR_DIR

    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / MONITOR_DIR).mkdir(exist_ok=True)

    def env_fn() -> Any:
        env = make_env(ENV_ID, ENV_KWARGS, max_episode_steps=MAX_EPISODE_STEPS, action_transform="clip")
        return Monitor(env, str(run_dir / MONITOR_DIR / "0"))

    venv = DummyVecEnv([env_fn])
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=seed, device="cpu",
                policy_kwargs={"net_arch": [16]})
    model.learn(total_timesteps)
    model.save(run_dir / "model.zip")
    venv.close()
    config = {"env_id": ENV_ID, "env_kwargs": ENV_KWARGS, "action_transform": "clip", "encoder": encoder,
              "max_episode_steps": MAX_EPISODE_STEPS, "seed": seed, "total_timesteps": total_timesteps}
    (run_dir / "config.json").write_text(json.dumps(config, indent=2))
    return run_dir


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_tiny_run(tmp_path_factory.mktemp("runs") / "ppo")


@pytest.fixture(scope="session")
def tiny_run_ae(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # labelled AE through the config (the policy itself reads raw observations: only the label is tested)
    return make_tiny_run(tmp_path_factory.mktemp("runs") / "ae", encoder={"kind": "ae"}, seed=1)
