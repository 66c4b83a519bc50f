"""A tiny collected dataset shared by the dataset tests (3 short episodes, one per shard)."""

from __future__ import annotations

import pytest

from musclewalk.datasets.collect import collect
from tests.datasets._helpers import TINY


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """Path of a collected tiny dataset (do not modify; copy it first)."""
    out = tmp_path_factory.mktemp("datasets") / "tiny"
    collect(TINY, out)
    return out
