"""Walking environments; importing this module registers them with gymnasium.

    import gymnasium as gym
    import musclewalk.envs  # noqa: F401  (registers the ids)
    env = gym.make("musclewalk/Walk3D-v0", init="reference")

Ids (all built from one :class:`~musclewalk.envs.config.WalkConfig`):

- ``musclewalk/Walk3D-v0``: the 3-D gait14dof22musc (14 DoF, 22 muscles).
- ``musclewalk/Walk2D-v0``: the planar gait14dof22musc (9 DoF, 22 muscles).
"""

from __future__ import annotations

import gymnasium as gym

from musclewalk.envs.config import IMITATION_COORDINATES, MAX_EPISODE_STEPS, WalkConfig
from musclewalk.envs.layout import BLOCK_NAMES, BODIES, Block, ObservationLayout, walk_layout
from musclewalk.envs.walk import WalkEnv

#: Registered ids and the model each uses.
ENV_IDS: dict[str, str] = {
    "musclewalk/Walk3D-v0": "gait14dof22musc",
    "musclewalk/Walk2D-v0": "gait14dof22musc_planar",
}

for _id, _model in ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point="musclewalk.envs.walk:WalkEnv", kwargs={"model": _model},
                     max_episode_steps=MAX_EPISODE_STEPS)

__all__ = [
    "BLOCK_NAMES", "BODIES", "ENV_IDS", "IMITATION_COORDINATES", "MAX_EPISODE_STEPS", "Block", "ObservationLayout",
    "WalkConfig", "WalkEnv", "walk_layout",
]
