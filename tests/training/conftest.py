"""Tiny training runs shared by the training tests (module-scoped: each trains once, < 3 s)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from musclewalk.training.train import TrainResult, train
from tests.training._helpers import tiny_config


@pytest.fixture(scope="module")
def raw_run(tmp_path_factory: pytest.TempPathFactory) -> TrainResult:
    """A finished raw-observation run (VecNormalize); do not modify it (copy it first)."""
    return train(tiny_config(), tmp_path_factory.mktemp("raw") / "run")


@pytest.fixture(scope="module")
def pca_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny PCA encoder (8 components) fitted on random 296-dim data."""
    from musclewalk.encoders import make_encoder

    rng = np.random.default_rng(0)
    x = (rng.normal(size=(200, 296)) * rng.uniform(0.1, 10.0, 296)).astype(np.float32)
    enc = make_encoder("pca", {"latent_dim": 8}).fit(x, x[:50])
    return enc.save(tmp_path_factory.mktemp("enc") / "pca8")
