"""Compatibility re-export: recording one episode of a policy in a walking env (:class:`Rollout`,
:func:`record_episode`, :func:`make_run_env`) lives in :mod:`musclewalk.envs.rollout`; import it from there."""

from musclewalk.envs.rollout import (  # noqa: F401  (re-exported for compatibility)
    _EPISODE_FLAGS,
    REWARD_TERMS,
    VERTICAL,
    FloatArray,
    Policy,
    Rollout,
    make_run_env,
    record_episode,
)
