"""The one behaviour-policy interface of the package: what data collection, demonstrations and evaluation
need of any controller (a reflex controller, a PD law on the reference, random excitations, a trained agent).

It lives in :mod:`musclewalk.control` (the floor between ``envs`` and ``training``); it is re-exported from
:mod:`musclewalk.datasets.policies`, where it was first defined.
"""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

Obs = NDArray[np.float32]


class Policy(Protocol):
    """A behaviour policy: ``make_env(max_episode_steps)`` builds the environment it acts in, ``reset(env, rng)``
    starts an episode, ``act(obs)`` returns the action for one control step, ``describe()`` is its JSON-ready
    provenance. Used by :func:`musclewalk.datasets.collect.collect` (``musclewalk see collect --policy ...``)."""

    name: str

    def make_env(self, max_episode_steps: int) -> gym.Env:
        """The environment the policy acts in (a gymnasium env with the 296-dim observation)."""

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        """Start an episode in ``env`` (already reset); ``rng`` is the episode's own generator."""

    def act(self, obs: Obs) -> NDArray[np.float32]:
        """Action for observation ``obs`` (shape ``(296,)``), in ``env.action_space``."""

    def describe(self) -> dict[str, Any]:
        """JSON-ready description for the dataset's provenance."""


def split_policy_spec(spec: str, kinds: tuple[str, ...], what: str, argument: str, example: str) -> tuple[str, str]:
    """``"KIND:ARGUMENT"`` -> ``(KIND, ARGUMENT)`` for one of ``kinds`` (a demonstrator ``reflex:PATH``, a wearer
    ``sb3:RUN``); anything else is a ``ValueError`` naming ``what`` (the option), the accepted forms and
    ``example``."""
    kind, sep, rest = spec.partition(":")
    if not sep or kind not in kinds or not rest:
        raise ValueError(f"{what} {spec!r}: expected {' or '.join(k + ':' + argument for k in kinds)}, e.g. {example}")
    return kind, rest
