"""musclewalk: OpenSim-style musculoskeletal control on MuJoCo."""

__version__ = "0.1.0"
