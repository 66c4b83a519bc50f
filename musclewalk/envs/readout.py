"""The observation kernel: one compiled pass from ``mjData``'s buffer to the 296-vector.

:class:`~musclewalk.envs.physics.WalkPhysics` plans the read-out once (which buffer entries go where, see its
constructor) and calls :func:`observe` after every control step. The kernel is a loop over those plans, compiled
by numba: the same arithmetic as the vectorised reference functions (:func:`musclewalk.envs.physics.euler_xyz`,
:func:`musclewalk.model.fiber.fiber_state`), in one call instead of about 25 numpy calls (8.9 us -> ~1.5 us per
step), which is what keeps the environment within 1.3x of raw physics. The tests compare it with those reference
functions and with MuJoCo's own slow read-outs.

Units are those of the observation layout: m, rad, m/s, rad/s, N, N m. :func:`clip_excitation` is the input
side of the same step: the action's NaN check and clip in one call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@njit(cache=True, nogil=True)
def _rigid_fibres(flat: FloatArray, obs: FloatArray, mtu: IntArray, fib_at: IntArray,
                  fib_prm: FloatArray) -> None:  # pragma: no cover (compiled)
    """The rigid-tendon fibre read-out of :func:`observe` (its ``mtu``, ``fib_at``, ``fib_prm``)."""
    for j in range(mtu.shape[1]):
        x = max(flat[mtu[0, j]] - fib_prm[0, j], fib_prm[2, j])
        lf = math.hypot(x, fib_prm[1, j])
        cos_a = x / lf
        obs[fib_at[0, j]] = -flat[mtu[2, j]] / cos_a
        obs[fib_at[1, j]] = lf
        obs[fib_at[2, j]] = flat[mtu[1, j]] * cos_a


@njit(cache=True, nogil=True)
def observe(flat: FloatArray, obs: FloatArray, gather: IntArray, const_at: IntArray, const_val: FloatArray,
            rot: IntArray, rot_at: IntArray, mtu: IntArray, fib_at: IntArray, fib_prm: FloatArray,
            fib_src: FloatArray, grf: IntArray, grf_at: IntArray, rel: IntArray,
            relative: bool) -> None:  # pragma: no cover (compiled)
    """Fill ``obs`` (shape ``(n,)``) from ``flat`` (the float64 view of ``mjData``'s buffer).

    Args:
        gather: shape ``(n,)``: ``obs[i] = flat[gather[i]]`` (the direct read-outs; the rest is overwritten).
        const_at, const_val: shape ``(k,)``: constants (locked coordinates, their zero speeds).
        rot: shape ``(5, nb)``: flat indices of ``xmat`` entries R12, R01, R22, R00, R02 per body.
        rot_at: shape ``(3, nb)``: where the body-fixed XYZ Euler angles a, b, c go
            (``a = atan2(-R12, R22)``, ``b = asin(R02)``, ``c = atan2(-R01, R00)``).
        mtu: shape ``(3, nu)``: flat indices of actuator length (m), velocity (m/s), force (N, negative in tension).
        fib_at: shape ``(3, nu)``: where fibre force (N, tension positive), length (m) and velocity (m/s) go.
        fib_prm: shape ``(3, nu)``: tendon slack length, fibre width ``l_opt sin(alpha_opt)`` (m) and the
            smallest fibre projection (m). Rigid tendon, constant-thickness pennation: with
            ``x = max(l_MT - l_TS, eps)``, ``l_f = hypot(x, w)``, ``cos(alpha) = x / l_f``,
            ``v_f = v_MT cos(alpha)``, ``F_f = -F_actuator / cos(alpha)``.
        fib_src: shape ``(>= 3, nu)`` or ``(3, 0)``: where the fibre is a state of its own (elastic tendons,
            :class:`~musclewalk.model.stepping.ThelenStepper`), its rows fibre force (N), length (m) and velocity
            (m/s) are copied instead of the rigid-tendon values above.
        grf: shape ``(2, 12)`` per foot: flat indices of the contact sensor's net force on the ground (3),
            its torque (3), its force-weighted centroid (3) and the whole-body COM (3).
        grf_at: shape ``(2, 6)`` per foot: where the ground reaction force on the foot (3, N) and its moment
            about the COM (3, N m) go: ``F = -f``, ``M = -(t + (c - com) x f)``.
        rel: shape ``(2, r)``: ``obs[rel[0]] -= flat[rel[1]]`` when ``relative`` (pelvis-relative positions).
    """
    for i in range(gather.shape[0]):
        obs[i] = flat[gather[i]]
    for i in range(const_at.shape[0]):
        obs[const_at[i]] = const_val[i]
    for j in range(rot.shape[1]):
        obs[rot_at[0, j]] = math.atan2(-flat[rot[0, j]], flat[rot[2, j]])
        s = min(max(flat[rot[4, j]], -1.0), 1.0)
        obs[rot_at[1, j]] = math.asin(s)
        obs[rot_at[2, j]] = math.atan2(-flat[rot[1, j]], flat[rot[3, j]])
    if fib_src.shape[1] > 0:
        for j in range(fib_src.shape[1]):
            obs[fib_at[0, j]] = fib_src[0, j]
            obs[fib_at[1, j]] = fib_src[1, j]
            obs[fib_at[2, j]] = fib_src[2, j]
    else:
        _rigid_fibres(flat, obs, mtu, fib_at, fib_prm)
    for k in range(2):
        g = grf[k]
        f0, f1, f2 = flat[g[0]], flat[g[1]], flat[g[2]]
        r0, r1, r2 = flat[g[6]] - flat[g[9]], flat[g[7]] - flat[g[10]], flat[g[8]] - flat[g[11]]
        o = grf_at[k]
        obs[o[0]], obs[o[1]], obs[o[2]] = -f0, -f1, -f2
        obs[o[3]] = -(flat[g[3]] + r1 * f2 - r2 * f1)
        obs[o[4]] = -(flat[g[4]] + r2 * f0 - r0 * f2)
        obs[o[5]] = -(flat[g[5]] + r0 * f1 - r1 * f0)
    if relative:
        for i in range(rel.shape[1]):
            obs[rel[0, i]] -= flat[rel[1, i]]


@njit(cache=True, nogil=True)
def clip_excitation(excitation: NDArray[np.floating], ctrl: FloatArray) -> int:  # pragma: no cover (compiled)
    """``ctrl[:] = clip(excitation, 0, 1)`` (both shape ``(nu,)``) unless ``excitation`` holds a NaN: then
    ``ctrl`` is left as it was and the index of the first NaN is returned; -1 otherwise."""
    for i in range(excitation.shape[0]):
        if math.isnan(excitation[i]):
            return i
    for i in range(excitation.shape[0]):
        ctrl[i] = min(max(excitation[i], 0.0), 1.0)
    return -1
