"""Reward terms of the exoskeleton task, as pure functions (weights come from :class:`musclewalk.exo.env.ExoConfig`).

::

    style         = imitation of the healthy human gait (musclewalk.envs.rewards.imitation_reward), in [0, 1]
    goal          = exp(-goal_scale (dvx^2 + dvz^2))                     (musclewalk.envs.rewards.goal_reward)
    participation = min(1, effort / healthy_effort)                       in [0, 1]
    torque        = mean_j (tau_j / tau_peak_j)^2                         in [0, 1]
    symmetry      = 2 |T_r - T_l| / (T_r + T_l) of the last right and left steps       (StepTimer), held
    reward        = w_style style + w_goal goal + w_participation participation - w_torque torque
                    - w_symmetry min(symmetry, 1) - w_effort effort / healthy_effort

``effort`` is the wearer's sum of squared muscle activations this step and ``healthy_effort`` the same
controller's mean on the unimpaired model (:func:`musclewalk.exo.wearer.healthy_effort`): the participation
term pays the wearer's own contribution up to its healthy level, so the assistance that wins is the one that
keeps the gait natural *with* the wearer working ("assist as needed"), not the one that takes over. The torque
term charges the exoskeleton for every N m it applies; ``w_torque`` against ``w_participation`` sets the trade-off.
The effort term (weight 0 by default) is for assisting a *healthy* wearer: with ``w_participation`` 0 it pays
the exoskeleton for every bit of effort it saves the wearer. The symmetry term is the step-time symmetry index
(Robinson et al. 1987, as :func:`musclewalk.motion.gait_metrics.step_symmetry_index`) of the latest right and left
steps, measured online at heel strikes and held until the next one: a limp costs on every step it lasts.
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
    return float(r @ r) / r.size


def joint_power(torque: ArrayLike, speed: ArrayLike) -> tuple[float, float]:
    """``(positive, negative)`` mechanical power (W) of joint torques (N m) at joint speeds (rad/s), summed over
    the joints: the exoskeleton's positive work rate and its absorbed (braking) rate, the latter <= 0."""
    pos = neg = 0.0
    for t, w in zip(np.asarray(torque, dtype=np.float64).tolist(), np.asarray(speed, dtype=np.float64).tolist()):
        p = t * w
        if p > 0:
            pos += p
        else:
            neg += p
    return pos, neg


class StepTimer:
    """Online heel strikes and step times from the feet's vertical ground reaction forces.

    A heel strike of a foot is its vertical force rising above ``threshold`` (N) after the foot was unloaded for
    at least ``min_swing`` s and at least ``min_interval`` s after its previous strike (the rules of
    :func:`musclewalk.motion.gait_metrics.heel_strikes_from_grf`, without its look-ahead stance check). The right
    step ``T_r`` is the time from a left strike to the next right one, the left step ``T_l`` the reverse.
    :attr:`symmetry` is ``2 |T_r - T_l| / (T_r + T_l)`` of the latest of each (0 until both were seen).
    """

    def __init__(self, threshold: float = 50.0, min_interval: float = 0.3, min_swing: float = 0.05) -> None:
        self.threshold, self.min_interval, self.min_swing = threshold, min_interval, min_swing
        self.reset()

    def reset(self) -> None:
        self.loaded = {"r": True, "l": True}  # a foot loaded at the start is no strike
        self.unloaded_since: dict[str, float | None] = {"r": None, "l": None}
        self.last_strike: dict[str, float | None] = {"r": None, "l": None}
        self.step: dict[str, float | None] = {"r": None, "l": None}
        self.symmetry = 0.0

    def update(self, time: float, force_r: float, force_l: float) -> str | None:
        """Feed one sample (s, N, N); returns the side that struck (``"r"`` / ``"l"``) or None."""
        struck = None
        for side, f in (("r", force_r), ("l", force_l)):
            up = f > self.threshold
            if not up:
                if self.loaded[side] or self.unloaded_since[side] is None:
                    self.unloaded_since[side] = time
            else:
                since, last = self.unloaded_since[side], self.last_strike[side]
                if (not self.loaded[side] and since is not None and time - since >= self.min_swing
                        and (last is None or time - last >= self.min_interval)):
                    other = self.last_strike["l" if side == "r" else "r"]
                    if other is not None and other < time:
                        self.step[side] = time - other
                    self.last_strike[side] = time
                    struck = side
            self.loaded[side] = up
        tr, tl = self.step["r"], self.step["l"]
        if struck is not None and tr is not None and tl is not None:
            self.symmetry = 2.0 * abs(tr - tl) / (tr + tl)
        return struck


def total_exo_reward(style: float, goal: float, participation: float, torque: float, style_weight: float,
                     goal_weight: float, participation_weight: float, torque_weight: float,
                     symmetry: float = 0.0, symmetry_weight: float = 0.0, effort_ratio: float = 0.0,
                     effort_weight: float = 0.0) -> float:
    """The weighted sum of the module docstring."""
    out = (style_weight * style + goal_weight * goal + participation_weight * participation - torque_weight * torque
           - symmetry_weight * min(symmetry, 1.0) - effort_weight * effort_ratio)
    if not math.isfinite(out):
        raise ValueError("exo reward is not finite")
    return out
