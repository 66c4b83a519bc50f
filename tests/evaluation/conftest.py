"""Tiny run folders written by the trainer itself (``musclewalk.training.train.train``), so that evaluation reads
exactly what ``act train`` writes (musclewalk.envs.run_folder): a raw-observation run and one on a frozen AE."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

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


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_tiny_run(tmp_path_factory.mktemp("runs") / "ppo")


@pytest.fixture(scope="session")
def tiny_run_ae(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    return make_tiny_run(root / "ae", encoder=str(tiny_ae(root / "ae8")), seed=1)
