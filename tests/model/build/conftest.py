"""Fixtures for the per-stage tests of :mod:`musclewalk.model.build`."""

from __future__ import annotations

import pytest

from musclewalk.model.osim import OsimModel
from tests.model.build.two_body import two_body_model


@pytest.fixture
def tiny() -> OsimModel:
    """The hand-made two-body model of :mod:`tests.model.build.two_body`."""
    return two_body_model()
