"""Reward terms of the exoskeleton task, as pure functions (weights come from :class:`musclewalk.exo.env.ExoConfig`).

::

    style         = imitation of the healthy human gait (musclewalk.envs.rewards.imitation_reward), in [0, 1]
    goal          = exp(-goal_scale (dvx^2 + dvz^2))                     (musclewalk.envs.rewards.goal_reward)
    participation = min(1, effort / healthy_effort)                       in [0, 1]
    torque        = mean_j (tau_j / tau_peak_j)^2                         in [0, 1]
    reward        = w_style style + w_goal goal + w_participation participation - w_torque torque

``effort`` is the wearer's sum of squared muscle activations this step and ``healthy_effort`` the same
controller's mean on the unimpaired model (:func:`musclewalk.exo.wearer.healthy_effort`): the participation
term pays the wearer's own contribution up to its healthy level, so the assistance that wins is the one that
keeps the gait natural *with* the wearer working ("assist as needed"), not the one that takes over. The torque
term charges the exoskeleton for every N m it applies; ``w_torque`` against ``w_participation`` sets the trade-off.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def participation_reward(effort: float, healthy_effort: float) -> float:
    """``min(1, effort / healthy_effort)``: the wearer's own effort (sum of squared activations, >= 0) as a share
    of its healthy level (> 0), capped at 1."""
    if not healthy_effort > 0:
        raise ValueError(f"healthy_effort must be > 0, got {healthy_effort!r}")
    return min(1.0, max(0.0, effort) / healthy_effort)


def torque_cost(torque: ArrayLike, peak_torque: ArrayLike) -> float:
    """``mean((torque / peak_torque)^2)``: the exoskeleton's normalised torque effort (N m over N m), in [0, 1]
    for torques within their limits."""
    r = np.asarray(torque, dtype=np.float64) / np.asarray(peak_torque, dtype=np.float64)
    return float(np.dot(r, r) / r.size)


def joint_power(torque: ArrayLike, speed: ArrayLike) -> tuple[float, float]:
    """``(positive, negative)`` mechanical power (W) of joint torques (N m) at joint speeds (rad/s), summed over
    the joints: the exoskeleton's positive work rate and its absorbed (braking) rate, the latter <= 0."""
    p = np.asarray(torque, dtype=np.float64) * np.asarray(speed, dtype=np.float64)
    return float(np.sum(p[p > 0])), float(np.sum(p[p < 0]))


def total_exo_reward(style: float, goal: float, participation: float, torque: float, style_weight: float,
                     goal_weight: float, participation_weight: float, torque_weight: float) -> float:
    """The weighted sum of the module docstring."""
    out = style_weight * style + goal_weight * goal + participation_weight * participation - torque_weight * torque
    if not math.isfinite(out):
        raise ValueError("exo reward is not finite")
    return out
