"""What evaluation reads of a walking env, for a task built around one.

The exoskeleton task (:class:`musclewalk.exo.env.ExoWalkEnv`) and the residual task
(:class:`musclewalk.control.residual.ResidualWalkEnv`) each hold a :class:`~musclewalk.envs.walk.WalkEnv` as
``self.walk`` and change only the action; :class:`WalkTaskView` gives them the walking env's read-outs
(``physics``, ``reference``, ``dt``, ``tracked_coordinates``, ``muscles``), rendering and closing, so rollouts,
evaluation and rendering treat them as walking envs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def checked_action(action: Any, shape: tuple[int, ...], meaning: str) -> NDArray[np.float64]:
    """``action`` as a float64 array of ``shape``, else a ValueError naming what each entry is (``meaning``, e.g.
    "one correction per muscle") or where it holds NaN or inf."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape} ({meaning}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action contains NaN or inf at {np.flatnonzero(~np.isfinite(a)).tolist()}")
    return a


class WalkTaskView:
    """Mixin: the read-outs of ``self.walk`` (a :class:`~musclewalk.envs.walk.WalkEnv`), its ``render`` and
    ``close``."""

    walk: Any

    @property
    def physics(self) -> Any:
        return self.walk.physics

    @property
    def reference(self) -> Any:
        return self.walk.reference

    @property
    def dt(self) -> float:
        return float(self.walk.dt)

    @property
    def tracked_coordinates(self) -> tuple[str, ...]:
        return tuple(self.walk.tracked_coordinates)

    @property
    def muscles(self) -> tuple[str, ...]:
        return tuple(self.walk.muscles)

    def render(self) -> NDArray[np.uint8] | None:
        out: NDArray[np.uint8] | None = self.walk.render()
        return out

    def close(self) -> None:
        self.walk.close()
