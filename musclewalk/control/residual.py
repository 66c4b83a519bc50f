"""A residual policy on a reflex walker (``musclewalk/ResidualWalk3D-v0``, ``ResidualWalk2D-v0``).

The reflex controller of a parameter file (:class:`musclewalk.control.reflex.ReflexController`, the ``base``)
sets the 22 muscle excitations every control step, as it does when it walks alone; the policy's action adds a
bounded correction to them::

    u = clip(u_base(obs) + scale * clip(a, -1, 1), 0, 1)       (a in Box(-1, 1), one entry per muscle)

so an action of 0 is the reflex walker itself, and a policy whose mean starts at 0 starts from walking. This is
the "residual policy on top of the reflex walker" of the learning issue (Silver et al. 2018, "Residual policy
learning"; Johannink et al. 2019): PPO + imitation learns what the reflex walker lacks (in 3-D: recovering
from the starts it falls from) instead of learning to walk from nothing.

The walking task itself (model, reference, reward, termination, ``info`` terms) is the base's
:class:`~musclewalk.envs.walk.WalkEnv` (``self.walk``), configured by the base file's env and ``env_kwargs``
and any :class:`~musclewalk.envs.config.WalkConfig` field passed here. The observation is the walking env's
(296 entries, and the phase with ``phase_observation``) followed, with ``observe_base`` (default), by the
block ``base_excitation``: the excitations the base controller proposes for the coming step (the policy cannot
otherwise see the controller's stance / swing state machine or its integrated steering).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from musclewalk.configs import reject_unknown_keys
from musclewalk.control.params import ReflexParams, controller_file
from musclewalk.control.reflex import MUSCLE_GROUPS, SIDES, ReflexController
from musclewalk.envs.config import WalkConfig
from musclewalk.envs.layout import Block, ObservationLayout
from musclewalk.envs.task_view import WalkTaskView, checked_action
from musclewalk.envs.walk import WalkEnv

FloatArray = NDArray[np.float64]

#: Name of the observation block holding the base controller's excitations (``observe_base``).
BASE_BLOCK = "base_excitation"
#: Its size: one excitation per muscle the reflex controller drives (gait14dof22musc's 22).
BASE_SIZE = len(MUSCLE_GROUPS) * len(SIDES)


@dataclass(frozen=True)
class ResidualConfig:
    """Configuration of ``musclewalk/ResidualWalk3D-v0`` / ``ResidualWalk2D-v0``.

    Every field, and every :class:`~musclewalk.envs.config.WalkConfig` field (the walking task's: reference,
    ``phase_observation``, reward weights, ...), can be passed to ``gymnasium.make(id, **fields)``;
    :meth:`from_kwargs` splits them. The walking task starts from the base file's ``env_kwargs`` and its env
    id's model and physics (what the base was tuned on).
    """

    base: str = field(default="reflex_3d_1.25_v3_draft2", metadata={
        "help": "the base reflex controller: a parameter file, or a bare name of assets/controllers/"})
    scale: float = field(default=0.2, metadata={
        "help": "largest correction of an excitation (the action a in [-1, 1] adds scale * a)"})
    observe_base: bool = field(default=True, metadata={
        "help": "append the base controller's proposed excitations to the observation (block base_excitation)"})
    walk: WalkConfig = field(default_factory=WalkConfig)

    def __post_init__(self) -> None:
        if not (isinstance(self.scale, (int, float)) and math.isfinite(self.scale) and 0.0 <= self.scale <= 1.0):
            raise ValueError(f"scale must be in [0, 1] (a fraction of an excitation), got {self.scale!r}")

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> ResidualConfig:
        """Split keyword arguments into this config's and the walking task's fields, naming any unknown one; the
        walking task's start from the base file's env (model, physics) and ``env_kwargs``."""
        own = {f.name for f in dataclasses.fields(cls)} - {"walk"}
        walk_names = {f.name for f in dataclasses.fields(WalkConfig)}
        reject_unknown_keys(kwargs, own | walk_names, "ResidualWalk", error=TypeError)
        mine = {k: v for k, v in kwargs.items() if k in own}
        base = mine.get("base", cls.base)
        if not isinstance(base, str) or not base:
            raise ValueError(f"base must name a reflex parameter file, got {base!r}")
        walk_kw = {**base_env_defaults(base), **{k: v for k, v in kwargs.items() if k in walk_names}}
        return cls(**mine, walk=WalkConfig.from_kwargs(**walk_kw))

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "walk"}
        d["walk"] = self.walk.to_dict()
        return d


def base_env_defaults(base: str) -> dict[str, Any]:
    """The WalkConfig fields the base controller was tuned with: its env id's registered fields (model,
    physics, ...) and its file's ``env_kwargs``."""
    import musclewalk.envs as envs

    p = ReflexParams.load(controller_file(base))
    return {**envs.ENV_IDS.get(p.env_id, {}), **p.env_kwargs}


def residual_excitation(base: NDArray[np.floating], action: NDArray[np.floating], scale: float) -> FloatArray:
    """Excitations ``clip(base + scale * clip(action, -1, 1), 0, 1)`` (shapes ``(nu,)``, dimensionless)."""
    return np.clip(np.asarray(base, np.float64) + scale * np.clip(np.asarray(action, np.float64), -1.0, 1.0),
                   0.0, 1.0)


def residual_layout(walk: ObservationLayout, muscles: tuple[str, ...]) -> ObservationLayout:
    """The walking env's layout followed by :data:`BASE_BLOCK` (one excitation per muscle, actuator order)."""
    n = walk.size
    block = Block(BASE_BLOCK, n, n + len(muscles), "1", muscles, "the base controller's excitations for this step")
    return ObservationLayout((*walk.blocks, block))


class ResidualWalkEnv(WalkTaskView, gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Walk with a reflex controller and a learned correction of its excitations (module docstring).

    ## Action
    ``Box(-1, 1, (22,))``, actuator order (``self.muscles``): the correction of each muscle's excitation in
    units of ``scale`` (0: the base controller's excitation unchanged).

    ## Observation
    The walking env's (``self.walk.observation_layout``: 296 entries, plus ``phase`` with ``phase_observation``)
    and, with ``observe_base``, ``base_excitation`` (22 entries, in [0, 1]): the base's excitations for the coming
    step. ``observation_layout`` names every block.

    ## Reward, termination, info
    The walking env's (:class:`~musclewalk.envs.walk.WalkEnv`: imitation, goal and effort terms, a fall ends the
    episode), on the excitations actually applied; ``info`` adds ``residual`` (mean |u - u_base| of the step).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}
    #: The info terms training logs (TensorBoard ``reward_terms/<name>``, Monitor ``ep_<name>``).
    LOGGED_TERMS: tuple[str, ...] = (*WalkEnv.LOGGED_TERMS, "residual")

    def __init__(self, config: ResidualConfig | None = None, render_mode: str | None = None,
                 **kwargs: Any) -> None:
        if config is not None and kwargs:
            raise TypeError("pass either a ResidualConfig or keyword fields, not both")
        self.config = cfg = config if config is not None else ResidualConfig.from_kwargs(**kwargs)
        self.walk = WalkEnv(cfg.walk, render_mode=render_mode)
        self.render_mode = render_mode
        params = ReflexParams.load(controller_file(cfg.base))
        #: the base controller, bound to :attr:`walk`
        self.base = ReflexController(params)
        walk_layout = self.walk.observation_layout
        self.observation_layout = (residual_layout(walk_layout, self.walk.muscles) if cfg.observe_base
                                   else walk_layout)
        self.observation_structure = self.observation_layout.structure()
        nu = len(self.walk.muscles)
        self.action_space = spaces.Box(-1.0, 1.0, (nu,), np.float32)
        self._action_shape = (nu,)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.observation_layout.size,), np.float32)
        self._nw = walk_layout.size
        self._u_base = np.zeros(nu)

    @property
    def base_excitation(self) -> FloatArray:
        """The base controller's excitations for the coming step (shape ``(nu,)``, a copy)."""
        return self._u_base.copy()

    # -- gymnasium API ---------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self.walk.reset(seed=seed, options=options)
        self.base.reset(self.walk, self.np_random)
        return self._observe(obs), info

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = checked_action(action, self._action_shape, "one correction per muscle")
        u = residual_excitation(self._u_base, a, self.config.scale)
        residual = float(np.mean(np.abs(u - self._u_base)))
        obs, reward, terminated, truncated, info = self.walk.step(u)
        info["residual"] = residual
        return self._observe(obs), reward, terminated, truncated, info

    def _observe(self, walk_obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Ask the base for the coming step's excitations (once per step: it advances its state machine) and
        build the observation."""
        self._u_base = np.asarray(self.base.act(walk_obs), dtype=np.float64)
        if not self.config.observe_base:
            return walk_obs.copy()
        out = np.empty(self.observation_layout.size, dtype=np.float32)
        out[:self._nw] = walk_obs
        out[self._nw:] = self._u_base
        return out
