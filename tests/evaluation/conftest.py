"""Tiny run folders written by the trainer itself (``musclewalk.training.train.train``), so that evaluation reads
exactly what ``act train`` writes (musclewalk.envs.run_folder): a raw-observation run and one on a frozen AE."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.evaluation._helpers import make_tiny_run, tiny_ae


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_tiny_run(tmp_path_factory.mktemp("runs") / "ppo")


@pytest.fixture(scope="session")
def tiny_run_ae(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    return make_tiny_run(root / "ae", encoder=str(tiny_ae(root / "ae8")), seed=1)
