"""File-to-table conveniences: read the ASF and the AMC, retarget, and optionally write a .mot file or build
a :class:`~musclewalk.motion.reference.ReferenceMotion`."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from musclewalk.motion.acclaim.amc import CMU_FPS, read_amc
from musclewalk.motion.acclaim.asf import read_asf
from musclewalk.motion.acclaim.retarget import retarget_gait14dof22musc
from musclewalk.motion.mot import MotionTable, write_mot
from musclewalk.motion.reference import ReferenceMotion

__all__ = ["amc_to_reference", "amc_to_table", "convert_amc"]


def amc_to_table(
    amc: str | os.PathLike[str],
    asf: str | os.PathLike[str],
    *,
    fps: float = CMU_FPS,
    metres_per_unit: float | None = None,
    **kwargs: Any,
) -> MotionTable:
    """:func:`read_asf`, :func:`read_amc`, then :func:`retarget_gait14dof22musc` (``kwargs`` as there).

    Args:
        amc, asf: the files.
        fps: frame rate (Hz).
        metres_per_unit: metres per ASF length unit (default: the VICON/CMU ``0.0254 / length``).
        kwargs: passed to :func:`retarget_gait14dof22musc`.

    Returns:
        The gait14dof22musc table, in degrees and metres.
    """
    skeleton = read_asf(asf, metres_per_unit=metres_per_unit)
    return retarget_gait14dof22musc(skeleton, read_amc(amc, skeleton, fps=fps), **kwargs)


def amc_to_reference(
    amc: str | os.PathLike[str],
    asf: str | os.PathLike[str],
    *,
    fps: float = CMU_FPS,
    reference_kwargs: Mapping[str, Any] | None = None,
    **kwargs: Any,
) -> ReferenceMotion:
    """:class:`ReferenceMotion` of an ASF/AMC walk: :func:`amc_to_table` then ``ReferenceMotion.from_table``.

    Args:
        amc, asf: the files.
        fps: frame rate (Hz).
        reference_kwargs: passed to :meth:`ReferenceMotion.from_table`.
        kwargs: passed to :func:`amc_to_table`.
    """
    table = amc_to_table(amc, asf, fps=fps, **kwargs)
    return ReferenceMotion.from_table(table, **dict(reference_kwargs or {}))


def convert_amc(
    amc: str | os.PathLike[str],
    asf: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    fps: float = CMU_FPS,
    precision: int | None = 8,
    **kwargs: Any,
) -> MotionTable:
    """Retarget ``amc`` (with skeleton ``asf``) at ``fps`` (Hz) and write it to ``out`` as a .mot file
    (atomically, angles in degrees); returns the table (``kwargs``: as :func:`amc_to_table`)."""
    table = amc_to_table(amc, asf, fps=fps, name=Path(out).stem, **kwargs)
    write_mot(out, table, precision=precision)
    return table
