"""OpenSim import (``osim``), MJCF build (``build``; ``mjcf_build`` is its shim), muscle mapping, read-outs."""

from musclewalk.model.assets import MODELS, load_model, model_path
from musclewalk.model.osim import OsimError, OsimModel, read_osim

__all__ = ["MODELS", "OsimError", "OsimModel", "load_model", "model_path", "read_osim"]
