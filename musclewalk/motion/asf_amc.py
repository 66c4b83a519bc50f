"""Acclaim ASF/AMC motion capture (former single-module home), kept for compatibility.

The reader, forward kinematics and retargeting to gait14dof22musc now live in the package
:mod:`musclewalk.motion.acclaim`, one stage per module (``asf``, ``amc``, ``kinematics``, ``retarget``,
``pipeline``); their docstrings document the format and the method. This module re-exports the same
objects (``musclewalk.motion.asf_amc.read_asf is musclewalk.motion.acclaim.read_asf``), so existing imports
and pickled :class:`AcclaimFileError` instances keep working. New code should import from
:mod:`musclewalk.motion.acclaim`.
"""

from musclewalk.motion.acclaim import (
    CMU_BONES,
    CMU_FPS,
    HIP_TO_PELVIS_ORIGIN,
    INCH,  # noqa: F401  (a public module constant, not in __all__: importable as before)
    AcclaimFileError,
    AmcMotion,
    AsfBone,
    AsfRoot,
    AsfSkeleton,
    BoneMap,
    Kinematics,
    amc_to_reference,
    amc_to_table,
    convert_amc,
    forward_kinematics,
    read_amc,
    read_asf,
    retarget_gait14dof22musc,
)

__all__ = [
    "CMU_BONES",
    "CMU_FPS",
    "HIP_TO_PELVIS_ORIGIN",
    "AcclaimFileError",
    "AmcMotion",
    "AsfBone",
    "AsfRoot",
    "AsfSkeleton",
    "BoneMap",
    "Kinematics",
    "amc_to_reference",
    "amc_to_table",
    "convert_amc",
    "forward_kinematics",
    "read_amc",
    "read_asf",
    "retarget_gait14dof22musc",
]
