"""Reference-motion layer: OpenSim motion files, conversion to gait14dof22musc, periodic reference cycles.

* :mod:`musclewalk.motion.mot`: read / write ``.mot`` / ``.sto`` files (:class:`MotionTable`).
* :mod:`musclewalk.motion.convert`: convert recordings to the gait14dof22musc coordinates and knee sign
  (``python -m musclewalk.motion.convert`` regenerates ``imitation_data/``).
* :mod:`musclewalk.motion.reference`: :class:`ReferenceMotion`, gait-cycle segmentation and a periodic mean
  cycle sampled by phase.
* :mod:`musclewalk.motion.acclaim`: Acclaim ASF/AMC motion capture (CMU database): reader, forward kinematics
  and retargeting to the gait14dof22musc coordinates (:mod:`musclewalk.motion.asf_amc`: the same names, kept
  for compatibility).
"""

from typing import Any

from musclewalk.motion.acclaim import (
    AcclaimFileError,
    amc_to_reference,
    amc_to_table,
    forward_kinematics,
    read_amc,
    read_asf,
    retarget_gait14dof22musc,
)
from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES, imitation_data_dir
from musclewalk.motion.mot import (
    MotionFileError,
    MotionTable,
    is_rotational,
    read_mot,
    table_from_rollout,
    to_degrees,
    to_radians,
    write_mot,
)
from musclewalk.motion.reference import (
    GaitCycle,
    ReferenceMotion,
    detect_heel_strikes,
    load_default,
    load_treadmill,
    mirror_coordinates,
)

__all__ = [
    "GAIT14DOF22MUSC_COORDINATES",
    "AcclaimFileError",
    "GaitCycle",
    "MotionFileError",
    "MotionTable",
    "ReferenceMotion",
    "amc_to_reference",
    "amc_to_table",
    "detect_heel_strikes",
    "forward_kinematics",
    "imitation_data_dir",
    "is_rotational",
    "load_default",
    "load_treadmill",
    "mirror_coordinates",
    "read_amc",
    "read_asf",
    "read_mot",
    "retarget_gait14dof22musc",
    "table_from_rollout",
    "to_degrees",
    "to_gait14dof22musc",
    "to_radians",
    "write_mot",
]


def __getattr__(name: str) -> Any:
    # Imported lazily so that ``python -m musclewalk.motion.convert`` does not find it pre-imported.
    if name == "to_gait14dof22musc":
        from musclewalk.motion.convert import to_gait14dof22musc

        return to_gait14dof22musc
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
