"""Shared helpers of the encoder tests: tiny synthetic observation data (the fixtures are in conftest.py)."""

from __future__ import annotations

import numpy as np

from musclewalk.encoders import AEConfig, PCAConfig, VAEConfig

OBS_DIM = 296
ENV_ID = "musclewalk/Walk3D-v1"

#: A made-up 296-dim layout in the env's format.
LAYOUT = [
    {"name": "qpos", "start": 0, "stop": 37, "units": "rad"},
    {"name": "qvel", "start": 37, "stop": 74, "units": "rad/s"},
    {"name": "com", "start": 74, "stop": 80, "units": "m"},
    {"name": "activation", "start": 80, "stop": 168, "units": "1"},
    {"name": "fiber_length", "start": 168, "stop": 212, "units": "m"},
    {"name": "muscle_force", "start": 212, "stop": 296, "units": "N"},
]

#: Few epochs, default architecture (296 -> ... -> 66).
TINY = {
    "ae": AEConfig(epochs=3, batch_size=64),
    "vae": VAEConfig(epochs=3, batch_size=64),
    "pca": PCAConfig(),
}


def synthetic_observations(n: int, seed: int = 0) -> np.ndarray:
    """(n, 296) float32: 10-D latent structure, mixed scales and offsets, small noise, one constant column."""
    rng = np.random.default_rng(seed)
    mix = np.random.default_rng(123).normal(size=(10, OBS_DIM))
    scale = np.random.default_rng(124).uniform(0.01, 100.0, OBS_DIM)
    offset = np.random.default_rng(125).normal(0.0, 50.0, OBS_DIM)
    x = np.tanh(rng.normal(size=(n, 10)) @ mix / 3.0) + 0.05 * rng.normal(size=(n, OBS_DIM))
    x = x * scale + offset
    x[:, 5] = 1.25  # a constant column
    return x.astype(np.float32)
