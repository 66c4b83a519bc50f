"""``musclewalk.motion.asf_amc`` is kept for compatibility: the same objects as ``musclewalk.motion.acclaim``."""

from __future__ import annotations

import pickle

import musclewalk.motion as motion
import musclewalk.motion.acclaim as acclaim
import musclewalk.motion.asf_amc as asf_amc


def test_shim_reexports_the_package_objects() -> None:
    assert set(asf_amc.__all__) <= set(acclaim.__all__)
    for name in (*asf_amc.__all__, "INCH"):
        assert getattr(asf_amc, name) is getattr(acclaim, name), name
    for name in ("AcclaimFileError", "read_asf", "read_amc", "forward_kinematics", "retarget_gait14dof22musc",
                 "amc_to_table", "amc_to_reference"):
        assert getattr(motion, name) is getattr(acclaim, name), name


def test_error_pickles_through_either_name() -> None:
    e = asf_amc.AcclaimFileError("x.asf", 3, ":root", "bad")
    assert isinstance(e, acclaim.AcclaimFileError)
    again = pickle.loads(pickle.dumps(e))
    assert str(again) == "x.asf:3: section :root: bad" and again.section == ":root"
