"""Walking environments; importing this module registers them with gymnasium.

    import gymnasium as gym
    import musclewalk.envs  # noqa: F401  (registers the ids)
    env = gym.make("musclewalk/Walk3D-v1", init="reference")

Ids (all built from one :class:`~musclewalk.envs.config.WalkConfig`):

- ``musclewalk/Walk3D-v4``, ``musclewalk/Walk2D-v4``: v3's physics (v2's in 2-D) with the path correction's
  moments in OpenSim's sign and no path movers (``physics="thelen_v4"``: OpenSim's path tables for the knee muscles
  and iliopsoas carry the moving points; nv 24 -> 14 in 3-D, 19 -> 9 in 2-D). v2 and v3 applied the knee
  muscles' moment correction with the wrong sign (:mod:`musclewalk.model.paths`); they are kept so their runs
  reproduce. There is no Walk2D-v3: the 2-D versions follow the physics (v4), not v3's torsional friction.
- ``musclewalk/Walk3D-v3``: the 3-D gait14dof22musc (14 DoF, 22 muscles), musclewalk's physics with OpenSim's
  Thelen2003 muscles: elastic tendons (fibre length a state), exact activation dynamics (``physics="thelen"``),
  and torsional friction at the foot contacts (``foot_torsional_friction=0.016`` m: a heel standing alone no
  longer pivots freely about the vertical).
- ``musclewalk/Walk3D-v2``: the same without torsional friction (v2's contacts, MuJoCo ``condim`` 3).
- ``musclewalk/Walk2D-v2``: the planar gait14dof22musc (9 DoF, 22 muscles), v2's physics (the planar model
  cannot turn about the vertical, so torsional friction would change nothing: there is no Walk2D-v3).
- ``musclewalk/ExoWalk2D-v0``, ``musclewalk/ExoWalk3D-v0``: an exoskeleton assists an impaired wearer that walks
  with its own controller; the action is the exo's torques (:mod:`musclewalk.exo.env`).
- ``musclewalk/ResidualWalk3D-v0``, ``musclewalk/ResidualWalk2D-v0``: a reflex walker (``base``, default the shipped
  3-D / 2-D one) sets the excitations and the action corrects them by up to ``scale``; the walking task is the
  base's (:mod:`musclewalk.control.residual`).
- ``musclewalk/Walk3D-v1``, ``musclewalk/Walk2D-v1``: musclewalk's stepping with MuJoCo's rigid-tendon muscle
  curves fitted to Thelen's (``physics="musclewalk"``).
- ``musclewalk/Walk3D-v0``, ``musclewalk/Walk2D-v0``: the same with ``physics="mujoco"`` (the MJCF's own
  MuJoCo muscles under implicitfast), kept so that v0 results reproduce.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from musclewalk.envs.config import IMITATION_COORDINATES, MAX_EPISODE_STEPS, WalkConfig
from musclewalk.envs.layout import BLOCK_NAMES, BODIES, Block, ObservationLayout, walk_layout
from musclewalk.envs.walk import WalkEnv

#: Registered ids and the WalkConfig fields each sets (the rest are the defaults).
ENV_IDS: dict[str, dict[str, Any]] = {
    "musclewalk/Walk3D-v4": {"model": "gait14dof22musc", "physics": "thelen_v4", "foot_torsional_friction": 0.016},
    "musclewalk/Walk2D-v4": {"model": "gait14dof22musc_planar", "physics": "thelen_v4"},
    "musclewalk/Walk3D-v3": {"model": "gait14dof22musc", "physics": "thelen", "foot_torsional_friction": 0.016},
    "musclewalk/Walk3D-v2": {"model": "gait14dof22musc", "physics": "thelen"},
    "musclewalk/Walk2D-v2": {"model": "gait14dof22musc_planar", "physics": "thelen"},
    "musclewalk/Walk3D-v1": {"model": "gait14dof22musc"},
    "musclewalk/Walk2D-v1": {"model": "gait14dof22musc_planar"},
    "musclewalk/Walk3D-v0": {"model": "gait14dof22musc", "physics": "mujoco"},
    "musclewalk/Walk2D-v0": {"model": "gait14dof22musc_planar", "physics": "mujoco"},
}
#: The exoskeleton tasks (:class:`musclewalk.exo.env.ExoWalkEnv`: the action is the exo's torques, the wearer walks
#: with its own controller) and the fields each sets.
EXO_ENV_IDS: dict[str, dict[str, str]] = {
    "musclewalk/ExoWalk2D-v0": {"model": "gait14dof22musc_planar", "physics": "thelen",
                                "wearer": "reflex:reflex_2d_1.25_v2"},
    "musclewalk/ExoWalk3D-v0": {"model": "gait14dof22musc", "physics": "thelen",
                                "wearer": "reflex:reflex_3d_1.25_draft"},
}
#: Residual learning on a reflex walker (:class:`musclewalk.control.residual.ResidualWalkEnv`: the action corrects
#: the base controller's excitations) and the fields each sets; the walking task is the base file's env.
RESIDUAL_ENV_IDS: dict[str, dict[str, str]] = {
    "musclewalk/ResidualWalk3D-v0": {"base": "reflex_3d_1.25_v3_draft2"},
    "musclewalk/ResidualWalk2D-v0": {"base": "reflex_2d_1.25_v2"},
}
#: The current version of each environment (what ``Walk3D`` / ``Walk2D`` mean on the command line).
CURRENT_ENV_IDS: dict[str, str] = {"Walk3D": "musclewalk/Walk3D-v3", "Walk2D": "musclewalk/Walk2D-v2"}
#: The environment commands use by default: the current 3-D one.
DEFAULT_ENV_ID = CURRENT_ENV_IDS["Walk3D"]

for _id, _kwargs in ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point="musclewalk.envs.walk:WalkEnv", kwargs=dict(_kwargs),
                     max_episode_steps=MAX_EPISODE_STEPS)
for _id, _kwargs in EXO_ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point="musclewalk.exo.env:ExoWalkEnv", kwargs=dict(_kwargs),
                     max_episode_steps=MAX_EPISODE_STEPS)
for _id, _kwargs in RESIDUAL_ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point="musclewalk.control.residual:ResidualWalkEnv", kwargs=dict(_kwargs),
                     max_episode_steps=MAX_EPISODE_STEPS)

__all__ = [
    "BLOCK_NAMES", "BODIES", "CURRENT_ENV_IDS", "DEFAULT_ENV_ID", "ENV_IDS", "EXO_ENV_IDS", "IMITATION_COORDINATES",
    "MAX_EPISODE_STEPS", "RESIDUAL_ENV_IDS",
    "Block", "ObservationLayout", "WalkConfig", "WalkEnv", "walk_layout",
]
