"""Tiny synthetic observation data and fitted encoders shared by the encoder tests."""

from __future__ import annotations

import numpy as np
import pytest

from musclewalk.encoders import make_encoder
from tests.encoders._helpers import ENV_ID, LAYOUT, TINY, synthetic_observations


@pytest.fixture(scope="session")
def data() -> dict[str, np.ndarray]:
    return {
        "train": synthetic_observations(320, 0),
        "val": synthetic_observations(80, 1),
        "test": synthetic_observations(80, 2),
    }


@pytest.fixture(scope="session")
def fitted(data):
    """One fitted encoder of each kind (do not mutate)."""
    return {
        kind: make_encoder(kind, cfg, layout=LAYOUT, env_id=ENV_ID).fit(data["train"], data["val"])
        for kind, cfg in TINY.items()
    }


@pytest.fixture(scope="session")
def artifacts(fitted, tmp_path_factory):
    """Saved artifact directory of each fitted encoder."""
    root = tmp_path_factory.mktemp("artifacts")
    return {kind: enc.save(root / kind) for kind, enc in fitted.items()}
