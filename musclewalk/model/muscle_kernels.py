"""MuJoCo's muscle curves with their derivatives, and the per-step kernel of musclewalk's stepping
(:class:`~musclewalk.model.stepping.HillStepper`).

The curves are those of MuJoCo's built-in muscle (``mju_muscleGain``, ``mju_muscleBias``; MuJoCo's computation
chapter), which the builder fits to the Thelen2003 curves of each muscle. With the actuator's parameters
``prm = (range0, range1, F0, scale, lmin, lmax, vmax, fpmax, fvmax)`` (``gainprm`` for the active curves,
``biasprm`` for the passive one) and its length range ``(lr0, lr1)`` (m):

    L0 = (lr1 - lr0) / (range1 - range0)          optimal length (m)
    L  = range0 + (l - lr0) / L0                   normalised length
    V  = v / (L0 vmax)                             normalised velocity (vmax in L0/s)
    active force  = -F0 FL(L) FV(V) act            N, negative: the muscle pulls
    passive force = -F0 FP(L)

FL is a four-piece quadratic bump on [lmin, lmax] peaking at L = 1; FV is 0 below V = -1, ``(V + 1)^2`` up to
0, rises to ``fvmax`` at ``V = fvmax - 1`` and stays there; FP is a half quadratic from L = 1 to
``b = (1 + lmax) / 2`` and linear beyond. FV's slope is at most 2 (at V = 0), which bounds the muscle's damping.

Everything here is compiled by numba; units are SI (m, m/s, N, N s/m).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: MuJoCo's mjMINVAL, the guard of its divisions.
MINVAL = 1e-15
#: The largest slope of FV(V) (at V = 0): the damping bound's factor.
MAX_FV_SLOPE = 2.0


@njit(cache=True, nogil=True)
def force_length(L: float, lmin: float, lmax: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """MuJoCo's active force-length curve ``FL(L)`` and ``dFL/dL`` (normalised length, dimensionless)."""
    if L < lmin or L > lmax:
        return 0.0, 0.0
    a = 0.5 * (lmin + 1.0)
    b = 0.5 * (1.0 + lmax)
    if L <= a:
        w = max(MINVAL, a - lmin)
        x = (L - lmin) / w
        return 0.5 * (x * x), x / w
    if L <= 1.0:
        w = max(MINVAL, 1.0 - a)
        x = (1.0 - L) / w
        return 1.0 - 0.5 * (x * x), x / w
    if L <= b:
        w = max(MINVAL, b - 1.0)
        x = (L - 1.0) / w
        return 1.0 - 0.5 * (x * x), -x / w
    w = max(MINVAL, lmax - b)
    x = (lmax - L) / w
    return 0.5 * (x * x), -x / w


@njit(cache=True, nogil=True)
def force_velocity(V: float, fvmax: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """MuJoCo's force-velocity curve ``FV(V)`` and ``dFV/dV`` (normalised velocity, lengthening positive)."""
    y = fvmax - 1.0
    if V <= -1.0:
        return 0.0, 0.0
    if V <= 0.0:
        return (V + 1.0) * (V + 1.0), 2.0 * (V + 1.0)
    if V <= y:
        yy = max(MINVAL, y)
        return fvmax - (y - V) * (y - V) / yy, 2.0 * (y - V) / yy
    return fvmax, 0.0


@njit(cache=True, nogil=True)
def force_passive(L: float, lmax: float, fpmax: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """MuJoCo's passive force-length curve ``FP(L)`` and ``dFP/dL``."""
    if L <= 1.0:
        return 0.0, 0.0
    b = 0.5 * (1.0 + lmax)
    w = max(MINVAL, b - 1.0)
    if L <= b:
        x = (L - 1.0) / w
        return fpmax * 0.5 * (x * x), fpmax * x / w
    x = (L - b) / w
    return fpmax * (0.5 + x), fpmax / w


@njit(cache=True, nogil=True)
def curve(kind: int, x: FloatArray, p0: float, p1: float) -> FloatArray:  # pragma: no cover (compiled)
    """One of the curves over an array (shape ``(n,)``): ``kind`` 0: ``FL(x; lmin=p0, lmax=p1)``, 1:
    ``FP(x; lmax=p0, fpmax=p1)``, 2: ``FV(x; fvmax=p0)``."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        if kind == 0:
            out[i] = force_length(x[i], p0, p1)[0]
        elif kind == 1:
            out[i] = force_passive(x[i], p0, p1)[0]
        else:
            out[i] = force_velocity(x[i], p0)[0]
    return out


#: Layout of a muscle's row of :func:`prepare`'s ``params``: lengthrange (2), gainprm[:9], biasprm[:9].
PARAMS_LR, PARAMS_GAIN, PARAMS_BIAS, PARAMS_SIZE = 0, 2, 11, 20


@njit(cache=True, nogil=True)
def muscle_forces(length: float, velocity: float,
                  p: FloatArray) -> tuple[float, float, float, float, float]:  # pragma: no cover (compiled)
    """Forces and bounds of one muscle at musculotendon ``length`` (m) and ``velocity`` (m/s).

    Returns ``(gain, bias, damping, active_stiffness, passive_stiffness)``: the active force per unit activation
    and the passive force (N; negative: the muscle pulls), the damping bound per unit activation
    ``F0 FL(L) MAX_FV_SLOPE / (L0 vmax)`` (N s/m, at least the active force's ``-d/dv`` at every velocity), and
    the stiffnesses ``-d/dl`` of the active force per unit activation (at ``FV = fvmax``, its largest, and
    clipped at 0: the descending limb's negative stiffness is left explicit) and of the passive force (N/m).
    ``p``: the muscle's row of parameters (``PARAMS_*``: lengthrange, MuJoCo's ``gainprm[:9]`` and
    ``biasprm[:9]``, with F0 > 0).
    """
    lr0, lr1 = p[PARAMS_LR], p[PARAMS_LR + 1]
    g, b = PARAMS_GAIN, PARAMS_BIAS
    L0 = (lr1 - lr0) / max(MINVAL, p[g + 1] - p[g])
    L = p[g] + (length - lr0) / max(MINVAL, L0)
    V = velocity / max(MINVAL, L0 * p[g + 6])
    fl, dfl = force_length(L, p[g + 4], p[g + 5])
    fv, _ = force_velocity(V, p[g + 8])
    L0p = (lr1 - lr0) / max(MINVAL, p[b + 1] - p[b])
    fp, dfp = force_passive(p[b] + (length - lr0) / max(MINVAL, L0p), p[b + 5], p[b + 7])
    F0 = p[g + 2]
    return (-F0 * fl * fv, -p[b + 2] * fp, F0 * fl * MAX_FV_SLOPE / max(MINVAL, L0 * p[g + 6]),
            F0 * max(dfl, 0.0) * p[g + 8] / max(MINVAL, L0), p[b + 2] * dfp / max(MINVAL, L0p))


#: :func:`prepare`'s ``compensate`` modes: with the damping ``mj_step1`` used (the step's), with the new one
#: (after a reset, before ``mj_forward``), or none (only refresh the next step's damping bound).
COMPENSATE_CURRENT, COMPENSATE_NEW, COMPENSATE_NONE = 0, 1, 2
#: Entries of :func:`prepare`'s ``plan``: offsets into the flat views (data: length, velocity, act, ctrl, qvel,
#: moment, qfrc_applied, qpos; data ints: rownnz, rowadr, colind; model: gainprm, biasprm, dof_damping,
#: jnt_stiffness, qpos_spring), then nv, the gainprm/biasprm row length and the number of muscles n; then n
#: muscle actuator ids, their act addresses, and per dof its joint and qpos address (-1: no spring there).
(P_LENGTH, P_VELOCITY, P_ACT, P_CTRL, P_QVEL, P_MOMENT, P_QFRC, P_QPOS, P_ROWNNZ, P_ROWADR, P_COLIND, P_GAIN,
 P_BIAS, P_DAMPING, P_STIFFNESS, P_SPRING, P_NV, P_PRM, P_N, P_SIZE) = range(20)
#: Rows of :func:`prepare`'s ``state``.
(S_DAMPING, S_EXTERNAL, S_BASE_DAMPING, S_STIFFNESS, S_REFERENCE, S_BASE_STIFFNESS, S_BASE_SPRING,
 S_SIZE) = range(8)


@njit(cache=True, nogil=True)
def prepare(d: FloatArray, di: NDArray[np.int32], mm: FloatArray, plan: IntArray, params: FloatArray,
            state: FloatArray, compensate: int) -> None:  # pragma: no cover (compiled)
    """One physics step's muscle work, after ``mj_step1`` (current lengths, velocities, moment arms).

    1. Each muscle actuator ``i`` becomes affine for this step: ``gainprm[i, 0]`` = its active force per unit
       activation, ``biasprm[i, 0]`` = its passive force (the other affine terms stay 0), so MuJoCo applies the
       exact Hill force of the current state, ``act * gain + bias``, explicitly.
    2. Compensation (``COMPENSATE_CURRENT``): ``qfrc_applied = external + D * qvel + K * (qpos - q_ref)`` cancels
       the muscle part of the joint damping and spring forces that ``mj_step1`` computed from the current
       ``dof_damping`` (``D`` extra), ``jnt_stiffness`` (``K`` extra) and spring reference ``q_ref`` (the
       position at the last call), so that they only enter the discrete integrator's implicit update:
       ``(M + h D + h^2 K)(v' - v) = h f``.
    3. The next step's bounds, the diagonal of the muscles' damping and stiffness in joint space:
       ``D_j = sum_i c_i m_ij^2`` with ``c_i = max(act, ctrl) F0 FL 2 / (L0 vmax)`` (at least the muscle's
       ``-dF/dv`` in this and the next step: activation moves towards ``ctrl``; FV's slope is <= 2) and
       ``K_j = sum_i k_i m_ij^2`` with ``k_i`` = the passive stiffness + ``max(act, ctrl)`` x the active one
       (:func:`muscle_forces`); written to ``dof_damping`` and ``jnt_stiffness`` on top of the model's own, with
       the spring reference moved to the current position (``qpos_spring``; the model's own spring keeps its
       force through the blended reference).

    ``COMPENSATE_NEW`` compensates with the new bounds (after a reset, before ``mj_forward``: only the damping
    has a force then); ``COMPENSATE_NONE`` only redoes step 3 (``ctrl`` changed since the last call, same state).

    Args:
        d, di, mm: flat float64 / int32 views of mjData and a float64 view of mjModel
            (:class:`~musclewalk.model.buffers.FlatView`), addressed by ``plan`` (``P_*``).
        params: shape ``(nu, PARAMS_SIZE)``, the muscles' MuJoCo parameters as built (m, N, ...).
        state: shape ``(S_SIZE, nv)`` (``S_*``): the bounds carried from step to step (N m s/rad or N s/m;
            N m/rad or N/m) and the spring reference (rad, m), written; external generalised forces to apply
            besides (N m, N); the model's own joint damping, stiffness and spring reference.
    """
    stride = plan[P_PRM]
    n = plan[P_N]
    begin_bounds(d, plan, state, compensate)
    for k in range(n):
        i = plan[P_SIZE + k]
        gain, bias, c, k_active, k_passive = muscle_forces(d[plan[P_LENGTH] + i], d[plan[P_VELOCITY] + i],
                                                           params[i])
        if compensate != COMPENSATE_NONE:
            mm[plan[P_GAIN] + stride * i] = gain
            mm[plan[P_BIAS] + stride * i] = bias
        a = max(d[plan[P_ACT] + plan[P_SIZE + n + k]], d[plan[P_CTRL] + i])
        accumulate_bounds(d, di, plan, state, i, c * a, k_passive + a * k_active)
    finish_bounds(d, mm, plan, state, compensate)


@njit(cache=True, nogil=True)
def begin_bounds(d: FloatArray, plan: IntArray, state: FloatArray, compensate: int) -> None:  # pragma: no cover
    """Step 2 of :func:`prepare` (the compensation with the bounds ``mj_step1`` used), then zero the bounds."""
    nv = plan[P_NV]
    D, K, ref = state[S_DAMPING], state[S_STIFFNESS], state[S_REFERENCE]
    external = state[S_EXTERNAL]
    qvel, qfrc, qpos = plan[P_QVEL], plan[P_QFRC], plan[P_QPOS]
    dof = P_SIZE + 2 * plan[P_N]  # per dof: joint id, then qpos address
    if compensate == COMPENSATE_CURRENT:
        for j in range(nv):
            f = external[j] + D[j] * d[qvel + j]
            qa = plan[dof + nv + j]
            if qa >= 0:
                f += K[j] * (d[qpos + qa] - ref[j])
            d[qfrc + j] = f
    D[:] = 0.0
    K[:] = 0.0


@njit(cache=True, nogil=True)
def accumulate_bounds(d: FloatArray, di: NDArray[np.int32], plan: IntArray, state: FloatArray, i: int, c: float,
                      kk: float) -> None:  # pragma: no cover (compiled)
    """Add actuator ``i``'s damping ``c`` (N s/m) and stiffness ``kk`` (N/m) along its path to the joint-space
    diagonals: ``D_j += c m_ij^2``, ``K_j += kk m_ij^2`` (``m``: its sparse moment arms)."""
    D, K = state[S_DAMPING], state[S_STIFFNESS]
    a0 = plan[P_MOMENT] + di[plan[P_ROWADR] + i]
    c0 = plan[P_COLIND] + di[plan[P_ROWADR] + i]
    for p in range(di[plan[P_ROWNNZ] + i]):
        mk2 = d[a0 + p] * d[a0 + p]
        col = di[c0 + p]
        D[col] += c * mk2
        K[col] += kk * mk2


@njit(cache=True, nogil=True)
def finish_bounds(d: FloatArray, mm: FloatArray, plan: IntArray, state: FloatArray,
                  compensate: int) -> None:  # pragma: no cover (compiled)
    """Step 3 of :func:`prepare` once the bounds are summed: write them to the model (damping, stiffness, spring
    reference) and, after a reset (``COMPENSATE_NEW``), compensate with the new damping."""
    nv = plan[P_NV]
    D, K, ref = state[S_DAMPING], state[S_STIFFNESS], state[S_REFERENCE]
    external = state[S_EXTERNAL]
    qvel, qfrc, qpos = plan[P_QVEL], plan[P_QFRC], plan[P_QPOS]
    dof = P_SIZE + 2 * plan[P_N]
    for j in range(nv):
        mm[plan[P_DAMPING] + j] = state[S_BASE_DAMPING, j] + D[j]
        jnt, qa = plan[dof + j], plan[dof + nv + j]
        if qa < 0:
            K[j] = 0.0
            continue
        if compensate != COMPENSATE_NONE:
            ref[j] = d[qpos + qa]
        kb = state[S_BASE_STIFFNESS, j]
        mm[plan[P_STIFFNESS] + jnt] = kb + K[j]
        if kb + K[j] > 0.0:
            mm[plan[P_SPRING] + qa] = (kb * state[S_BASE_SPRING, j] + K[j] * ref[j]) / (kb + K[j])
        else:
            mm[plan[P_SPRING] + qa] = state[S_BASE_SPRING, j]
    if compensate == COMPENSATE_NEW:
        for j in range(nv):
            d[qfrc + j] = external[j] + D[j] * d[qvel + j]
