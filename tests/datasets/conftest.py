"""A tiny collected dataset shared by the dataset tests (3 short episodes, one per shard)."""

from __future__ import annotations

import pytest

from musclewalk.datasets.collect import CollectConfig, collect

TINY = CollectConfig(episodes=3, max_episode_steps=40, episodes_per_shard=1, seed=7, progress=False)


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """Path of a collected tiny dataset (do not modify; copy it first)."""
    out = tmp_path_factory.mktemp("datasets") / "tiny"
    collect(TINY, out)
    return out
