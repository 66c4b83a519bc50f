"""Shared helpers of the model tests (the fixtures are in conftest.py)."""

from pathlib import Path

#: The OpenSim reference tables (tests/data, made by tests/data/make_opensim_reference.py).
DATA = Path(__file__).resolve().parents[1] / "data"
