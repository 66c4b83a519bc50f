"""Shared helpers of the training tests (the fixtures are in conftest.py)."""

from __future__ import annotations

from musclewalk.training.config import TrainConfig

#: A few seconds of PPO on the planar walker: 2 envs x 32 steps per rollout, 4 rollouts, a checkpoint each.
TINY = {"env_id": "musclewalk/Walk2D-v1", "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 2,
        "total_timesteps": 256, "max_episode_steps": 50, "checkpoint_freq": 64, "keep_checkpoints": 3,
        "progress_bar": False}


def tiny_config(**kw: object) -> TrainConfig:
    return TrainConfig.from_dict({**TINY, **kw})
