"""MJCF build (former single-module home), kept for compatibility.

The builder now lives in the package :mod:`musclewalk.model.build`, one stage per module (``options``,
``geometry``, ``fitting``, ``joints``, ``points``, ``conditional``, ``emit``, ``pipeline``); its docstring
documents how each OpenSim feature is represented. This module re-exports the same objects
(``musclewalk.model.mjcf_build.build_xml is musclewalk.model.build.build_xml``), so existing imports keep
working. New code should import from :mod:`musclewalk.model.build`.
"""

from musclewalk.model.build import (
    MUSCLE_PARAMETERS,
    MUSCLE_PARAMETERS_PREFIX,
    THELEN_PARAMETERS,
    THELEN_PARAMETERS_PREFIX,
    BuildError,
    BuildOptions,
    build_spec,
    build_xml,
    conditional_point_choices,
    euler_xyz_body_fixed_quat,
    fit_circle,
    fit_coupling,
    fit_pivot,
    integrator_enum,
    write_xml,
)
from musclewalk.model.build.geometry import FloatArray  # noqa: F401  (a public module name, not in __all__)

__all__ = [
    "MUSCLE_PARAMETERS",
    "MUSCLE_PARAMETERS_PREFIX",
    "THELEN_PARAMETERS",
    "THELEN_PARAMETERS_PREFIX",
    "BuildError",
    "BuildOptions",
    "build_spec",
    "build_xml",
    "conditional_point_choices",
    "euler_xyz_body_fixed_quat",
    "fit_circle",
    "fit_coupling",
    "fit_pivot",
    "integrator_enum",
    "write_xml",
]
