"""Shared helpers of the dataset tests (the fixtures are in conftest.py)."""

from __future__ import annotations

from musclewalk.datasets.collect import CollectConfig

#: 3 short episodes, one per shard.
TINY = CollectConfig(episodes=3, max_episode_steps=40, episodes_per_shard=1, seed=7, progress=False)
