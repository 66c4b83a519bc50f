"""The error every Acclaim ASF/AMC reader stage raises for a malformed file."""

from __future__ import annotations

import os
from typing import Any

from musclewalk.motion.mot import MotionFileError

__all__ = ["AcclaimFileError"]


class AcclaimFileError(MotionFileError):
    """A malformed ASF or AMC file.

    The message names the file, the 1-based line and the section, e.g.
    ``02_01.amc:31: section frame 1, bone 'rtibia': expected 1 value (dof rx), got 2``.

    Attributes:
        path: the file.
        line: 1-based line number (for a missing section: the last line of the file).
        section: where in the file, e.g. ``:root``, ``:bonedata, bone 'lfemur'``, ``frame 12, bone 'root'``.
        reason: what is wrong.
        column: always ``None`` (kept from :class:`MotionFileError`).
    """

    def __init__(self, path: str | os.PathLike[str], line: int, section: str, reason: str) -> None:
        super().__init__(path, line, None, reason)
        self.section = section
        self.args = (f"{self.path}:{line}: section {section}: {reason}",)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.path, self.line, self.section, self.reason))
