"""Acclaim ASF/AMC motion capture: reader, forward kinematics and retargeting to gait14dof22musc.

The Acclaim format (used by VICON BodyBuilder and the CMU Graphics Lab Motion Capture Database) has two
files: the skeleton (``.asf``) and the motion (``.amc``, one block of joint values per frame). The package
is a pipeline of stages, each in its own module:

* :mod:`~musclewalk.motion.acclaim.asf`: ASF skeleton parsing (:func:`read_asf`, :class:`AsfSkeleton`); one
  handler per section (``:units``, ``:root``, ``:bonedata``, ``:hierarchy``). Lengths to m, angles to rad.
* :mod:`~musclewalk.motion.acclaim.amc`: AMC motion parsing (:func:`read_amc`, :class:`AmcMotion`).
* :mod:`~musclewalk.motion.acclaim.kinematics`: forward kinematics of the skeleton
  (:func:`forward_kinematics`, :class:`Kinematics`), in the file's world axes.
* :mod:`~musclewalk.motion.acclaim.retarget`: retargeting to the gait14dof22musc coordinates
  (:func:`retarget_gait14dof22musc`, :class:`BoneMap`); its docstring gives the method.
* :mod:`~musclewalk.motion.acclaim.pipeline`: files in, table / .mot / reference motion out
  (:func:`amc_to_table`, :func:`convert_amc`, :func:`amc_to_reference`).
* :mod:`~musclewalk.motion.acclaim.errors`: :class:`AcclaimFileError`.

Inside, everything is SI (m, rad, s); degrees appear only in the files (as their ``:units`` / ``:DEGREES``
say) and in the retargeted table (``inDegrees=yes``, the .mot convention). The frame rate is not in the
files: it is an argument (120 Hz for the CMU database, :data:`CMU_FPS`).

Every problem found while reading raises :class:`AcclaimFileError` (a
:class:`~musclewalk.motion.mot.MotionFileError`) whose message names the file, the 1-based line and the
section, e.g. ``02_01.amc:31: section frame 1, bone 'rtibia': expected 1 value (dof rx), got 2``.

:mod:`musclewalk.motion.asf_amc` is the former single-module home of these names, kept for compatibility.
"""

from musclewalk.motion.acclaim.amc import CMU_FPS, AmcMotion, read_amc
from musclewalk.motion.acclaim.asf import INCH, AsfBone, AsfRoot, AsfSkeleton, read_asf
from musclewalk.motion.acclaim.errors import AcclaimFileError
from musclewalk.motion.acclaim.kinematics import Kinematics, forward_kinematics
from musclewalk.motion.acclaim.pipeline import amc_to_reference, amc_to_table, convert_amc
from musclewalk.motion.acclaim.retarget import CMU_BONES, HIP_TO_PELVIS_ORIGIN, BoneMap, retarget_gait14dof22musc

__all__ = [
    "CMU_BONES",
    "CMU_FPS",
    "HIP_TO_PELVIS_ORIGIN",
    "INCH",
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
