"""OpenSim import (``osim``), MJCF build (``mjcf_build``), muscle mapping (``muscle``), read-outs."""

from musclewalk.model.assets import MODELS, load_model, model_path
from musclewalk.model.osim import OsimError, OsimModel, read_osim

__all__ = ["MODELS", "OsimError", "OsimModel", "load_model", "model_path", "read_osim"]
