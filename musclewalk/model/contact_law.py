"""OpenSim's Hunt-Crossley foot-ground law, to compare musclewalk's contact against (issue 11).

gait14dof22musc's ``HuntCrossleyForce`` gives the same parameters to each foot sphere and to the ground
half-space. For a sphere of radius ``R`` whose lowest point is ``depth`` below the ground, moving into it at
``rate`` (m/s), OpenSim 4.6 (Simbody's Hertz contact) exerts the normal force

    F = 4/3 k_eff sqrt(R) depth^(3/2) (1 + 3/2 c rate),   k_eff = (k^(2/3) / 2)^(3/2) = k / 2^(3/2)

(``k`` the ``stiffness``, ``c`` the ``dissipation`` in s/m; ``F`` is clipped at 0), checked against OpenSim
itself in ``tests/data/opensim_hunt_crossley.csv`` (``tests/data/make_opensim_contact.py``). With the model's
k = 5e5 and c = 1 the law is soft: at 10 mm a heel sphere (R = 5 cm) carries 52.7 N and a toe sphere
(2.5 cm) 37.3 N, so a foot (a heel and two toes) holds one body weight (~0.75 kN) only about 32 mm deep.
musclewalk's feet use MuJoCo's soft contact instead (``assets/musculoskeletal/README.md``, "Contact"),
stiffer by design; ``benchmarks/check_contact_law.py`` measures how far the two differ during walking.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def effective_stiffness(stiffness: float) -> float:
    """``k_eff`` of two bodies of the same Hunt-Crossley ``stiffness`` (Simbody's Hertz combination)."""
    if not stiffness > 0:
        raise ValueError(f"Hunt-Crossley stiffness must be > 0, got {stiffness!r}")
    return float((stiffness ** (2.0 / 3.0) / 2.0) ** 1.5)


def hunt_crossley_normal_force(radius: float, depth: ArrayLike, rate: ArrayLike = 0.0,
                               stiffness: float = 5e5, dissipation: float = 1.0) -> NDArray[np.float64]:
    """Normal force (N) of a sphere of ``radius`` (m) on a half-space of the same material, ``depth`` (m, > 0 in
    contact) and penetration ``rate`` (m/s, > 0 moving in), broadcast; 0 out of contact or when the damping
    term would pull."""
    if not radius > 0:
        raise ValueError(f"sphere radius must be > 0 m, got {radius!r}")
    d = np.clip(np.asarray(depth, dtype=np.float64), 0.0, None)
    f = 4.0 / 3.0 * effective_stiffness(stiffness) * np.sqrt(radius) * d ** 1.5
    f = f * (1.0 + 1.5 * dissipation * np.asarray(rate, dtype=np.float64))
    return np.clip(f, 0.0, None)


def depth_for_force(radius: float, force: ArrayLike, stiffness: float = 5e5) -> NDArray[np.float64]:
    """The static depth (m) at which one sphere of ``radius`` carries ``force`` (N): the inverse of
    :func:`hunt_crossley_normal_force` at rate 0."""
    fn = np.clip(np.asarray(force, dtype=np.float64), 0.0, None)
    return (fn / (4.0 / 3.0 * effective_stiffness(stiffness) * np.sqrt(radius))) ** (2.0 / 3.0)
