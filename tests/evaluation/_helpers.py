"""Shared helpers of the evaluation tests: tiny run folders written by the trainer itself (the fixtures that
make them are in conftest.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

ENV_ID = "musclewalk/Walk3D-v1"
ENV_KWARGS: dict[str, Any] = {"init": "reference"}
MAX_EPISODE_STEPS = 40
#: 2 rollouts of 32 steps on one env, small MLPs, no checkpoint: a couple of seconds.
TINY: dict[str, Any] = {"env_id": ENV_ID, "env_kwargs": ENV_KWARGS, "max_episode_steps": MAX_EPISODE_STEPS,
                        "n_envs": 1, "n_steps": 32, "batch_size": 32, "n_epochs": 1, "total_timesteps": 64,
                        "pi_layers": [16], "vf_layers": [16], "checkpoint_freq": 10**6, "progress_bar": False}


def make_tiny_run(run_dir: Path, encoder: str | None = None, seed: int = 0) -> Path:
    """``act train`` of :data:`TINY` into ``run_dir`` (``encoder``: a frozen encoder artifact); returns the run."""
    from musclewalk.training.config import TrainConfig
    from musclewalk.training.train import train

    return train(TrainConfig.from_dict({**TINY, "encoder": encoder, "seed": seed}), run_dir).run_dir


def tiny_ae(path: Path) -> Path:
    """A tiny autoencoder artifact (8-dim code, one epoch) on random observations of the env's size."""
    from musclewalk.encoders import make_encoder

    rng = np.random.default_rng(0)
    x = (rng.normal(size=(200, 296)) * rng.uniform(0.1, 10.0, 296)).astype(np.float32)
    enc = make_encoder("ae", {"latent_dim": 8, "n_layers": 2, "epochs": 1, "batch_size": 100})
    return enc.fit(x, x[:50]).save(path)
