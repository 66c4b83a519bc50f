"""Where the reference data live, and the target model's coordinate list (no heavy imports)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "DEFAULT_OVERGROUND_FILE",
    "DEFAULT_TREADMILL_FILE",
    "GAIT14DOF22MUSC_COORDINATES",
    "imitation_data_dir",
]

GAIT14DOF22MUSC_COORDINATES: tuple[str, ...] = (
    "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
    "hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
    "hip_flexion_l", "hip_adduction_l", "hip_rotation_l", "knee_angle_l", "ankle_angle_l",
    "lumbar_extension",
)
"""The 17 coordinates of gait14dof22musc, in model order (knee flexion negative)."""

DEFAULT_OVERGROUND_FILE = "subject_walk_armless_gait14dof22musc.mot"
"""Converted Rajagopal 2016 overground walk (1.26 m/s), in ``imitation_data/``."""
DEFAULT_TREADMILL_FILE = "subject01_walk1_gait14dof22musc.mot"
"""Converted OpenSim subject01 treadmill walk (1.13 m/s belt speed added to pelvis_tx), in imitation_data/."""


def imitation_data_dir() -> Path:
    """The ``imitation_data/`` folder: ``$MUSCLEWALK_IMITATION_DATA`` if set, else ``<repo>/imitation_data``.

    The data are not installed as package data; a non-editable install must set the variable.
    """
    env = os.environ.get("MUSCLEWALK_IMITATION_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "imitation_data"
