"""Pure gait metrics of kinematics and ground-force time series: tracking error, bilateral muscle sums, heel
strikes, gait-cycle segmentation, stance fraction and step symmetry (numpy only).

Units: angles in rad inside (the functions that return degrees say so in their name), forces in N, time in s.
These are functions of arrays, used on recorded episodes (:class:`musclewalk.envs.rollout.Rollout`) by the
reflex controller's tuning and gait checks (:mod:`musclewalk.control`) and by the evaluation of trained policies
(:mod:`musclewalk.evaluation`; ``musclewalk.evaluation.metrics`` re-exports this module for compatibility).

Definitions (the study's tables):

The episode metrics average over the frames the policy produced, one per control step (frames ``1..n_steps``
of a :class:`~musclewalk.envs.rollout.Rollout`; the reset state, whose fibre forces are still 0, is left
out), i.e. the states the env's reward is computed on.

- **Per-DoF RMSE** (Table 4.2): for coordinate ``j``, ``sqrt(mean_t (q_j(t) - q_ref_j(t))^2)`` over those
  frames, the reference sampled on the env's phase clock
  (``phase0 + t / cycle_duration``, cumulative). Rotational coordinates in degrees; translational ones in m,
  ``pelvis_tx`` and ``pelvis_tz`` as displacements from the episode start (the model starts at the origin,
  the reference wherever its phase puts it).
- **Cumulative RMSE** (Table 4.2, deg): the *sum* of the per-DoF RMSEs over the rotational free coordinates
  (11 of gait14dof22musc's 14 DoF; the 3 pelvis translations are in m and are reported, not summed).
- **Summed bilateral activation / fibre force** (Tables 4.3, 4.4): for a muscle ``m``, the mean over the
  same frames of ``x_{m_r}(t) + x_{m_l}(t)``; averaged over episodes (each episode weighs equally).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: The muscles of the study's Tables 4.3 and 4.4 (summed right + left).
TABLE_MUSCLES: tuple[str, ...] = ("bifemsh", "vasti", "soleus", "tib_ant")

#: Translational OpenSim coordinates (m); every other coordinate is rotational (rad).
TRANSLATIONS: frozenset[str] = frozenset({"pelvis_tx", "pelvis_ty", "pelvis_tz"})

#: Translations compared as displacements from the episode start.
DISPLACEMENTS: frozenset[str] = frozenset({"pelvis_tx", "pelvis_tz"})


def nanmean(values: ArrayLike) -> float:
    """Mean of the finite entries of ``values`` (NaN and +/-inf left out); NaN if there are none.

    For per-episode figures that are undefined in some episodes (a stance fraction without two heel strikes, a
    reward term an env did not report): the mean over the episodes where they are defined.
    """
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else float("nan")


def rmse(a: ArrayLike, b: ArrayLike, axis: int = 0) -> FloatArray:
    """Root-mean-square difference along ``axis``: ``sqrt(mean((a - b)^2, axis))``; any units (those of a)."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    return np.sqrt(np.mean(d * d, axis=axis))


def per_dof_rmse(coordinate_names: Sequence[str], positions: ArrayLike, reference: ArrayLike,
                 displacements: bool = True) -> dict[str, float]:
    """Per-coordinate RMSE of a rollout against the reference.

    Args:
        coordinate_names: length ``n_coords``.
        positions: shape ``(n_frames, n_coords)``, the rollout, rad / m.
        reference: shape ``(n_frames, n_coords)``, the reference at the same times, rad / m.
        displacements: compare ``pelvis_tx`` / ``pelvis_tz`` as displacements from the first frame (False: the
            caller has made them displacements already).

    Returns:
        ``{name: rmse}``; rotational coordinates in **degrees**, translations in m (``pelvis_tx`` / ``pelvis_tz``
        as displacements from the first frame given).
    """
    q = np.asarray(positions, dtype=np.float64)
    r = np.asarray(reference, dtype=np.float64)
    names = list(coordinate_names)
    if q.ndim != 2 or q.shape != r.shape or q.shape[1] != len(names) or q.shape[0] < 1:
        raise ValueError(f"positions and reference must both be (n_frames >= 1, {len(names)}), got {q.shape}, "
                         f"{r.shape}")
    out: dict[str, float] = {}
    for j, c in enumerate(names):
        a, b = q[:, j], r[:, j]
        if displacements and c in DISPLACEMENTS:
            a, b = a - a[0], b - b[0]
        e = float(rmse(a, b))
        out[c] = e if c in TRANSLATIONS else float(np.rad2deg(e))
    return out


def cumulative_rmse_deg(per_dof: dict[str, float]) -> float:
    """Sum of the per-DoF RMSEs (deg) of the rotational coordinates in ``per_dof`` (translations left out)."""
    return float(sum(v for c, v in per_dof.items() if c not in TRANSLATIONS))


def bilateral_sum(names: Sequence[str], values: ArrayLike, muscle: str) -> FloatArray:
    """``values[:, muscle_r] + values[:, muscle_l]``.

    Args:
        names: muscle names, length ``n_muscles`` (``"soleus_r"``, ``"soleus_l"``, ...).
        values: shape ``(n_frames, n_muscles)`` (activation, 1, or fibre force, N).
        muscle: the name without side suffix (``"soleus"``).

    Returns:
        Shape ``(n_frames,)``, same units as ``values``.
    """
    v = np.asarray(values, dtype=np.float64)
    idx = list(names)
    try:
        r, lft = idx.index(f"{muscle}_r"), idx.index(f"{muscle}_l")
    except ValueError:
        raise KeyError(f"muscle {muscle!r} needs both {muscle}_r and {muscle}_l among {idx}") from None
    return v[:, r] + v[:, lft]


def mean_bilateral(names: Sequence[str], values: ArrayLike,
                   muscles: Sequence[str] = TABLE_MUSCLES) -> dict[str, float]:
    """``{muscle: mean over frames of (right + left)}`` for each of ``muscles`` (units of ``values``)."""
    return {m: float(np.mean(bilateral_sum(names, values, m))) for m in muscles}


def heel_strikes_from_grf(time: ArrayLike, vertical_force: ArrayLike, threshold: float = 50.0,
                          min_interval: float = 0.3, min_stance: float = 0.1, min_swing: float = 0.05) -> FloatArray:
    """Heel-strike (initial-contact) times: the vertical ground reaction force crossing ``threshold`` upwards.

    A crossing counts if it comes at least ``min_interval`` s after the previous accepted strike (so a bouncing
    contact is one strike), the foot was unloaded (at or below the threshold) for the ``min_swing`` s before it
    (so a loaded foot's one-sample dropout, a rebound, is no new strike), and the foot then stays loaded for at
    least 70 % of the next ``min_stance`` s (so a toe scuffing the ground in swing is no strike); the time is
    linearly interpolated between the two samples around the crossing. A foot already loaded at the first
    sample is not a strike, nor is a crossing within ``min_swing`` s of the first sample: no swing was seen
    before it (an episode reset from a reference state with that foot on the ground builds its contact force up
    over the first steps; counting that as a landing made the first "strike" land flat and its partial cycle
    short).

    Args:
        time: shape ``(n,)``, s, increasing.
        vertical_force: shape ``(n,)``, N, the upward ground reaction on one foot.
        threshold: N (default 50 N, about 7 % of gait14dof22musc's body weight).
        min_interval: s, minimum time between two strikes of the same foot.
        min_stance: s, the window after a crossing that must be mostly loaded (0: no check).
        min_swing: s, how long the foot must have been unloaded before a crossing (0: no check).

    Returns:
        Strike times, shape ``(n_strikes,)``, s, increasing.
    """
    t = np.asarray(time, dtype=np.float64)
    f = np.asarray(vertical_force, dtype=np.float64)
    if t.ndim != 1 or f.shape != t.shape:
        raise ValueError(f"time and vertical_force must be 1-D of equal length, got {t.shape} and {f.shape}")
    up = np.flatnonzero((f[:-1] <= threshold) & (f[1:] > threshold))
    out: list[float] = []
    for k in up:
        f0, f1 = f[k], f[k + 1]
        ts = float(t[k] + (threshold - f0) / (f1 - f0) * (t[k + 1] - t[k]))
        if out and ts - out[-1] < min_interval:
            continue
        if min_swing > 0:
            before = f[int(np.searchsorted(t, t[k] - min_swing + 1e-12)): k + 1]
            if t[k] - t[0] < min_swing or np.any(before > threshold):
                continue
        if min_stance > 0:
            window = f[k + 1: int(np.searchsorted(t, t[k + 1] + min_stance))]
            if window.size and np.mean(window > threshold) < 0.7:
                continue
        out.append(ts)
    return np.asarray(out, dtype=np.float64)


def segment_cycles(time: ArrayLike, values: ArrayLike, strikes: ArrayLike, n_points: int = 101) -> FloatArray:
    """Time-normalised gait cycles between consecutive strikes.

    Args:
        time: shape ``(n,)``, s, increasing.
        values: shape ``(n,)`` or ``(n, k)``, any units.
        strikes: shape ``(n_strikes,)``, s; cycle ``i`` runs from ``strikes[i]`` to ``strikes[i + 1]``.
        n_points: samples per cycle at phases ``linspace(0, 1, n_points)`` (101: 0..100 % of the cycle).

    Returns:
        Shape ``(n_cycles, n_points)`` or ``(n_cycles, n_points, k)``, linearly interpolated; ``n_cycles`` is
        ``max(len(strikes) - 1, 0)`` (zero cycles for fewer than 2 strikes).
    """
    t = np.asarray(time, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    s = np.asarray(strikes, dtype=np.float64)
    squeeze = v.ndim == 1
    v2 = v[:, None] if squeeze else v
    phase = np.linspace(0.0, 1.0, n_points)
    cycles = []
    for a, b in zip(s[:-1], s[1:]):
        tt = a + phase * (b - a)
        cycles.append(np.stack([np.interp(tt, t, v2[:, j]) for j in range(v2.shape[1])], axis=-1))
    out = np.asarray(cycles, dtype=np.float64).reshape(len(cycles), n_points, v2.shape[1])
    return out[..., 0] if squeeze else out


def segment_span(time: ArrayLike, values: ArrayLike, start: float, end: float, n_points: int) -> FloatArray:
    """``values`` resampled at ``n_points`` equally spaced times in ``[start, end]``; shape ``(n_points,) +
    values.shape[1:]``. Used for multi-cycle plots (two gait cycles: ``end = strikes[i + 2]``)."""
    t = np.asarray(time, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    tt = np.linspace(start, end, n_points)
    if v.ndim == 1:
        return np.interp(tt, t, v)
    return np.stack([np.interp(tt, t, v[:, j]) for j in range(v.shape[1])], axis=-1)


#: Typical stance share of a human walking gait cycle (Perry & Burnfield 2010: about 60 % stance, 40 % swing);
#: the reference recordings carry no ground reaction forces, so this is the figure gait quality is read against.
REFERENCE_STANCE_FRACTION = 0.60


def stance_fraction(time: ArrayLike, vertical_force: ArrayLike, strikes: ArrayLike,
                    threshold: float = 50.0) -> float:
    """Share of time a foot is loaded (vertical GRF > ``threshold``) over its complete gait cycles.

    Args:
        time: shape ``(n,)``, s.
        vertical_force: shape ``(n,)``, N, that foot's upward ground reaction.
        strikes: that foot's heel-strike times (s), from :func:`heel_strikes_from_grf`.
        threshold: N.

    Returns:
        The fraction in [0, 1] over ``[first strike, last strike)``, or NaN with fewer than 2 strikes.
    """
    t = np.asarray(time, dtype=np.float64)
    f = np.asarray(vertical_force, dtype=np.float64)
    s = np.asarray(strikes, dtype=np.float64)
    if s.size < 2:
        return float("nan")
    inside = (t >= s[0]) & (t < s[-1])
    return float(np.mean(f[inside] > threshold)) if inside.any() else float("nan")


def mean_stride_time(strikes: ArrayLike) -> float:
    """Mean stride time (s): the mean interval between successive heel strikes ``(K,)`` (s) of one foot; NaN
    with fewer than 2 strikes."""
    st = np.asarray(strikes, dtype=np.float64)
    return float(np.mean(np.diff(st))) if st.size >= 2 else float("nan")


def knee_swing_peak(time: ArrayLike, knee_angle_deg: ArrayLike, strikes: ArrayLike, n_points: int = 101) -> float:
    """Mean over the gait cycles between ``strikes`` (s) of the peak knee flexion (deg; OpenSim's knee angle is
    negative in flexion, so the peak of ``-knee_angle_deg``, shape ``(n,)``, sampled at ``time``, shape ``(n,)``,
    s; reached in swing). NaN with fewer than 2 strikes."""
    cycles = segment_cycles(time, knee_angle_deg, strikes, n_points)
    return float(np.mean(np.max(-cycles, axis=1))) if len(cycles) else float("nan")


def step_symmetry_index(strikes_r: ArrayLike, strikes_l: ArrayLike) -> float:
    """Step-time symmetry index ``2 |T_r - T_l| / (T_r + T_l)`` (0 = symmetric; Robinson et al. 1987).

    ``T_r`` is the mean time from a left heel strike to the next right one (the right step), ``T_l`` the mean
    from a right strike to the next left one. NaN when either step never occurs.
    """
    r = np.asarray(strikes_r, dtype=np.float64)
    l = np.asarray(strikes_l, dtype=np.float64)

    def steps(a: FloatArray, b: FloatArray) -> list[float]:  # from each strike in a to the next one in b
        out = []
        for t in a:
            later = b[b > t]
            if later.size:
                out.append(float(later[0] - t))
        return out

    right, left = steps(l, r), steps(r, l)
    if not right or not left:
        return float("nan")
    tr, tl = float(np.mean(right)), float(np.mean(left))
    return 2.0 * abs(tr - tl) / (tr + tl)
