"""Thelen (2003) muscles with elastic tendons and exact activation dynamics, as OpenSim's ``Thelen2003Muscle``.

The per-step kernel of :class:`~musclewalk.model.stepping.ThelenStepper` (physics ``"thelen"``, the ``-v2`` and
``-v3`` environments, and ``"thelen_v4"``, the ``-v4`` ones: they differ in the path correction's sign,
:func:`prepare`'s ``corr_sign``). Everything here is compiled by numba, pure (outputs in the arrays passed) and
in SI units (m, m/s, N, s, rad).

**Curves** (OpenSim 4.6 ``Thelen2003Muscle``; normalised fibre length ``lN = l_M / l_opt``, tendon strain
``e = l_T / l_TS - 1``, normalised fibre velocity ``w = v_M / ((0.25 + 0.75 a) v_max l_opt)``):

- active force-length ``fal(lN) = exp(-(lN - 1)^2 / KshapeActive)``;
- passive ``fpe(lN) = (exp(KshapePassive (lN - 1) / FmaxMuscleStrain) - 1) / (exp(KshapePassive) - 1)``, lN > 1;
- tendon ``fse(e)``: 0 for e <= 0, ``Ftoe / (exp(kToe) - 1) (exp(kToe e / eToe) - 1)`` up to ``eToe``, then
  ``klin (e - eToe) + Ftoe``, with ``kToe = 3``, ``Ftoe = 0.33`` and OpenSim's exact ``eToe = 99 e0 exp(3) /
  (166 exp(3) - 67)``, ``klin = 0.67 / (e0 - eToe)`` (``e0 = FmaxTendonStrain``);
- force-velocity ``fv(w)``: Thelen's eq. (6)-(7) solved for the force, concentric ``(1 + w) / (1 - w / Af)``,
  eccentric ``(c Flen + Flen - 1) / (Flen - 1 + c)`` with ``c = w (2 + 2 / Af)``, continued linearly below
  ``fv = 0`` and above ``fv = fv_linear_extrap_threshold * Flen`` (as OpenSim extrapolates its inverse);
- pennation at constant thickness ``l_M sin(alpha) = l_opt sin(alpha_opt)``, the fibre no shorter than where
  ``alpha`` reaches ``maximum_pennation_angle`` (nor 1 % of ``l_opt``).

The tendon force is ``F_T = F0 fse(e)`` and the fibre's ``F_M = F0 (a fal fv + fpe)``; equilibrium is
``F_T = F_M cos(alpha)`` along the musculotendon length ``l_MT = l_T + l_M cos(alpha)``.

**Fibre state** (:func:`solve_fiber`): each step the fibre length at the current musculotendon length solves
that equilibrium with the fibre velocity of a backward-Euler step from the previous step's fibre length,
``v_M = (l_M - l_M,prev) / h`` (L-stable at any step: a stiff, short tendon then acts as a rigid one), by a
safeguarded Newton iteration; at a reset it solves the static equilibrium (``v_M = 0``, OpenSim's
``equilibrateMuscles``).

**Activation** (:func:`activation_step`): OpenSim's first-order law ``da/dt = (u - a) / tau`` with
``tau = tau_a (0.5 + 1.5 a)`` when ``u > a`` and ``tau_d / (0.5 + 1.5 a)`` otherwise, integrated exactly over
the step for the held excitation (closed form when deactivating; Newton on the closed-form time when
activating); the activation is kept in ``[minimum_activation, 1]`` (OpenSim reports it clamped there).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numpy.typing import NDArray

from musclewalk.model.muscle_kernels import (
    COMPENSATE_CURRENT,
    COMPENSATE_NEW,
    COMPENSATE_NONE,
    P_ACT,
    P_BIAS,
    P_COLIND,
    P_CTRL,
    P_GAIN,
    P_LENGTH,
    P_MOMENT,
    P_N,
    P_NV,
    P_PRM,
    P_QFRC,
    P_QPOS,
    P_ROWADR,
    P_ROWNNZ,
    P_SIZE,
    S_DAMPING,
    S_STIFFNESS,
    accumulate_bounds,
    begin_bounds,
    finish_bounds,
)

if TYPE_CHECKING:
    import mujoco

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Columns of a muscle's row of Thelen parameters (:func:`thelen_parameters`): max isometric force (N), optimal
#: fibre length (m), tendon slack length (m), fibre height ``l_opt sin(alpha_opt)`` (m), max contraction velocity
#: (m/s), FmaxTendonStrain, FmaxMuscleStrain, KshapeActive, KshapePassive, Af, Flen, fv_linear_extrap_threshold,
#: minimum_activation, activation and deactivation time constants (s), the shortest fibre (m).
#: Then constants derived from them once (:func:`thelen_parameters`) for the per-step kernel: the toe strain,
#: the tendon's linear slope, ``1 / (exp(KshapePassive) - 1)``, ``KshapePassive / FmaxMuscleStrain``,
#: ``1 / KshapeActive``, the eccentric threshold force ``fv_th``, velocity ``w_th`` and slope beyond it,
#: ``1 / l_TS``, ``1 / l_opt``.
(TP_F0, TP_LOPT, TP_LTS, TP_HEIGHT, TP_VMAX, TP_E0T, TP_E0M, TP_KACT, TP_KPE, TP_AF, TP_FLEN, TP_THRESH, TP_AMIN,
 TP_TAU_A, TP_TAU_D, TP_LMIN, TP_ETOE, TP_KLIN, TP_IPDEN, TP_KPE_E0, TP_IKACT, TP_FTH, TP_WTH, TP_STH, TP_ILTS,
 TP_ILOPT, TP_SIZE) = range(27)
#: Rows of the fibre state (shape ``(FB_SIZE, nu)``): fibre tension (N), fibre length (m), fibre velocity (m/s)
#: -- the observation's order --, the previous step's fibre length (m), tendon force (N), pennation cosine,
#: the activation the next step will have.
#: Then the musculotendon stiffness parts at the solution (N/m; :func:`_residual`): tendon ``k_T``, fibre active
#: ``k_fa``, passive ``k_fp`` and velocity ``c_f``.
FB_FORCE, FB_LENGTH, FB_VELOCITY, FB_PREV, FB_TENDON, FB_COS, FB_ACT_NEXT, FB_KT, FB_KFA, FB_KFP, FB_CF, FB_SIZE = \
    range(12)

K_TOE, F_TOE = 3.0, 0.33
#: OpenSim's exact toe strain over FmaxTendonStrain: ``99 exp(3) / (166 exp(3) - 67)`` (the paper's 0.609).
E_TOE_FACTOR = 99.0 * math.exp(3.0) / (166.0 * math.exp(3.0) - 67.0)
_TOE_SCALE = F_TOE / (math.exp(K_TOE) - 1.0)


@njit(cache=True, nogil=True)
def _tendon(strain: float, e_toe: float, klin: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """:func:`tendon_force` with its toe strain and linear slope given (per muscle: ``TP_ETOE``, ``TP_KLIN``)."""
    if strain > e_toe:
        return klin * (strain - e_toe) + F_TOE, klin
    if strain > 0.0:
        ex = math.exp(K_TOE * strain / e_toe)
        return _TOE_SCALE * (ex - 1.0), _TOE_SCALE * K_TOE / e_toe * ex
    return 0.0, 0.0


@njit(cache=True, nogil=True)
def tendon_force(strain: float, e0: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """Thelen's normalised tendon force ``fse`` and ``dfse/de`` at tendon strain ``e`` (``e0``: strain at F0)."""
    e_toe = E_TOE_FACTOR * e0
    return _tendon(strain, e_toe, 0.67 / (e0 - e_toe))


@njit(cache=True, nogil=True)
def _active_fl(lN: float, ikshape: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """:func:`active_force_length` with ``1 / kshape`` given."""
    x = lN - 1.0
    f = math.exp(-x * x * ikshape)
    return f, -2.0 * x * ikshape * f


@njit(cache=True, nogil=True)
def active_force_length(lN: float, kshape: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """``fal(lN) = exp(-(lN - 1)^2 / kshape)`` and its derivative."""
    return _active_fl(lN, 1.0 / kshape)


@njit(cache=True, nogil=True)
def _passive_fl(lN: float, kpe_e0: float, ipden: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """:func:`passive_force_length` with ``kpe / e0`` and ``1 / (exp(kpe) - 1)`` given."""
    if lN <= 1.0:
        return 0.0, 0.0
    ex = math.exp(kpe_e0 * (lN - 1.0))
    return (ex - 1.0) * ipden, kpe_e0 * ex * ipden


@njit(cache=True, nogil=True)
def passive_force_length(lN: float, e0: float, kpe: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """``fpe(lN)`` (0 for lN <= 1) and its derivative."""
    return _passive_fl(lN, kpe / e0, 1.0 / (math.exp(kpe) - 1.0))


@njit(cache=True, nogil=True)
def fv_constants(af: float, flen: float, thresh: float) -> tuple[float, float, float]:  # pragma: no cover
    """Where the eccentric force-velocity curve turns linear: ``(fv_th, w_th, slope there)``, ``fv_th = thresh
    * flen``."""
    k = 2.0 + 2.0 / af
    fth = thresh * flen
    c_th = (flen - 1.0) * (fth - 1.0) / (flen - fth)
    d = flen - 1.0 + c_th
    return fth, c_th / k, k * (flen - 1.0) * (flen - 1.0) / (d * d)


@njit(cache=True, nogil=True)
def _fv(w: float, af: float, flen: float, fth: float, w_th: float,
        s_th: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """:func:`force_velocity` with :func:`fv_constants` given (per muscle: ``TP_FTH``, ``TP_WTH``, ``TP_STH``)."""
    if w <= -1.0:
        s = af / (1.0 + af)
        return s * (w + 1.0), s
    if w <= 0.0:
        d = 1.0 - w / af
        return (1.0 + w) / d, (1.0 + 1.0 / af) / (d * d)
    if w < w_th:
        k = 2.0 + 2.0 / af
        c = w * k
        d = 1.0 / (flen - 1.0 + c)
        return (c * flen + flen - 1.0) * d, k * (flen - 1.0) * (flen - 1.0) * d * d
    return fth + s_th * (w - w_th), s_th


@njit(cache=True, nogil=True)
def force_velocity(w: float, af: float, flen: float, thresh: float) -> tuple[float, float]:  # pragma: no cover
    """Thelen's force-velocity multiplier ``fv(w)`` and ``dfv/dw``; ``w``: fibre velocity over
    ``(0.25 + 0.75 a) v_max l_opt`` (lengthening > 0). Linear below ``fv = 0`` (``w < -1``) and above
    ``fv = thresh * flen``."""
    fth, w_th, s_th = fv_constants(af, flen, thresh)
    return _fv(w, af, flen, fth, w_th, s_th)


@njit(cache=True, nogil=True)
def activation_step(a: float, u: float, h: float, tau_a: float, tau_d: float,
                    amin: float) -> float:  # pragma: no cover (compiled)
    """Activation after ``h`` s of held excitation ``u`` from activation ``a``: the exact solution of
    ``da/dt = (u - a) / tau(a, u)`` (module docstring), clamped to ``[amin, 1]``; ``u`` is clipped to [0, 1]."""
    a = min(max(a, amin), 1.0)
    u = min(max(u, 0.0), 1.0)
    if u > a:
        # t(a') = tau_a [(0.5 + 1.5 u) s - 1.5 x0 (1 - exp(-s))], s = ln(x0 / (u - a')): increasing, convex in s
        x0 = u - a
        p = 0.5 + 1.5 * u
        s = h / (tau_a * (0.5 + 1.5 * a))
        for _ in range(30):  # Halley's iteration (cubic; G'' = 1.5 tau_a x0 exp(-s) comes with the same exp)
            e = math.exp(-s)
            g = tau_a * (p * s - 1.5 * x0 * (1.0 - e)) - h
            dg = tau_a * (p - 1.5 * x0 * e)
            d2g = 1.5 * tau_a * x0 * e
            ds = 2.0 * g * dg / (2.0 * dg * dg - g * d2g)
            s -= ds
            if abs(ds) < 1e-6 * max(1.0, s):  # cubic convergence: the next update would be ~1e-18
                break
        a_new = u - x0 * math.exp(-s)
    elif u < a:
        # b = a + 1/3 is logistic: db/dt = (1.5 / tau_d) b (c - b), c = u + 1/3
        b0 = a + 1.0 / 3.0
        c = u + 1.0 / 3.0
        b = c * b0 / (b0 + (c - b0) * math.exp(-1.5 / tau_d * c * h))
        a_new = b - 1.0 / 3.0
    else:
        a_new = a
    return min(max(a_new, amin), 1.0)


@njit(cache=True, nogil=True)
def _residual(l: float, lmt: float, a: float, lprev: float, inv_hv: float,
              p: FloatArray) -> tuple[float, float, float, float, float, float, float, float]:  # pragma: no cover
    """Equilibrium residual at fibre length ``l`` (m). ``inv_hv``: ``1 / (h (0.25 + 0.75 a) v_max)`` (s/m;
    0 for the static equilibrium). Returns ``(g, dg/dl, F_T, k_T, cos, k_fa, k_fp, c_f)``: ``g = F_T - F_M
    cos`` (N), the tendon force (N) and stiffness ``dF_T/dl_T`` (N/m), the pennation cosine, and the fibre's
    along-tendon stiffness (N/m) split into its active elastic part ``k_fa`` (clipped at 0), its passive and
    geometric part ``k_fp`` and its velocity part ``c_f`` (``h`` times its damping)."""
    F0, hgt, ilopt = p[TP_F0], p[TP_HEIGHT], p[TP_ILOPT]
    x = math.sqrt(max(l * l - hgt * hgt, 0.0))
    il = 1.0 / l
    cos = x * il
    fse, dfse = _tendon((lmt - x) * p[TP_ILTS] - 1.0, p[TP_ETOE], p[TP_KLIN])
    FT = F0 * fse
    kT = F0 * dfse * p[TP_ILTS]
    lN = l * ilopt
    fal, dfal = _active_fl(lN, p[TP_IKACT])
    fpe, dfpe = _passive_fl(lN, p[TP_KPE_E0], p[TP_IPDEN])
    if inv_hv > 0.0:
        fv, dfv = _fv((l - lprev) * inv_hv, p[TP_AF], p[TP_FLEN], p[TP_FTH], p[TP_WTH], p[TP_STH])
    else:
        fv, dfv = 1.0, 0.0
    FM = F0 * (a * fal * fv + fpe)
    ix = 1.0 / max(x, 1e-12)
    dcos = hgt * hgt * ix * il * il               # d cos / d l
    k_el = F0 * (a * dfal * fv + dfpe) * ilopt    # dF_M/dl without the velocity term
    k_vel = F0 * a * fal * dfv * inv_hv          # the velocity term's dF_M/dl
    dFMc = (k_el + k_vel) * cos + FM * dcos
    dx = l * ix                                   # d x / d l = 1 / cos
    g = FT - FM * cos
    dg = -kT * dx - dFMc
    # along the tendon (per unit x): multiply the per-l derivatives by dl/dx = cos
    k_fa = max(F0 * a * dfal * fv, 0.0) * ilopt * cos * cos
    k_fp = F0 * dfpe * ilopt * cos * cos + FM * dcos * cos
    c_f = k_vel * cos * cos
    return g, dg, FT, kT, cos, k_fa, k_fp, c_f


@njit(cache=True, nogil=True)
def solve_fiber(lmt: float, a: float, lprev: float, h: float, p: FloatArray,
                guess: float) -> tuple[float, float, float, float, float, float, float]:  # pragma: no cover
    """Fibre length at musculotendon length ``lmt`` (m) and activation ``a``: the backward-Euler step from
    ``lprev`` over ``h`` s, or the static equilibrium when ``h <= 0``. ``guess``: a starting fibre length (m).

    Newton's method from ``guess`` (two or three evaluations from the last step's fibre velocity), falling back
    to a bracketed Newton-bisection when it does not converge in five. Converged when the next Newton step is
    below ``1e-6 l_opt`` (``1e-12 l_opt`` for the static equilibrium) or the residual below ``1e-9 F0``; that
    last step is taken, with the tendon force to first order (the residual is then second order in it).

    Returns ``(l_M, F_T, k_T, cos, k_fa, k_fp, c_f)`` (see :func:`_residual`; at the solution). A slack path (shorter
    than the tendon's slack length plus the shortest fibre) gives the shortest fibre and no force.
    """
    lmin, hgt, lts = p[TP_LMIN], p[TP_HEIGHT], p[TP_LTS]
    inv_hv = 1.0 / (h * (0.25 + 0.75 * a) * p[TP_VMAX]) if h > 0.0 else 0.0
    xmin = math.sqrt(max(lmin * lmin - hgt * hgt, 0.0))
    tol = 1e-9 * p[TP_F0]
    if lmt - lts <= xmin:
        g, dg, FT, kT, cos, k_fa, k_fp, c_f = _residual(lmin, lmt, a, lprev, inv_hv, p)
        return lmin, 0.0, 0.0, cos, k_fa, k_fp, c_f
    l = max(guess, lmin)
    tol_l = (1e-6 if h > 0.0 else 1e-12) * p[TP_LOPT]  # a reset's static solve: to round-off
    for _ in range(5):
        g, dg, FT, kT, cos, k_fa, k_fp, c_f = _residual(l, lmt, a, lprev, inv_hv, p)
        if dg >= 0.0:
            break
        step = -g / dg
        if abs(step) <= tol_l or abs(g) <= tol:
            # the last Newton step taken to first order: the tendon force at l + step (dx/dl = 1 / cos)
            return l + step, FT - kT * step / cos, kT, cos, k_fa, k_fp, c_f
        l += step
        if l <= lmin:
            break
    return _solve_bracketed(lmt, a, lprev, inv_hv, p, guess, tol)


@njit(cache=True, nogil=True)
def _solve_bracketed(lmt: float, a: float, lprev: float, inv_hv: float, p: FloatArray, guess: float,
                     tol: float) -> tuple[float, float, float, float, float, float, float]:  # pragma: no cover
    """:func:`solve_fiber`'s safeguarded fallback: Newton steps inside a bracket ``g(lo) > 0 > g(hi)``, bisection
    where a step would leave it."""
    lmin, hgt, lts, lopt = p[TP_LMIN], p[TP_HEIGHT], p[TP_LTS], p[TP_LOPT]
    lo = lmin
    g, dg, FT, kT, cos, k_fa, k_fp, c_f = _residual(lo, lmt, a, lprev, inv_hv, p)
    if g <= 0.0:  # even the shortest fibre outpulls the tendon: the fibre rests at its shortest
        return lo, FT, kT, cos, k_fa, k_fp, c_f
    xs = lmt - lts
    hi = math.sqrt(xs * xs + hgt * hgt)  # tendon at its slack length
    for _ in range(60):
        g, dg, FT, kT, cos, k_fa, k_fp, c_f = _residual(hi, lmt, a, lprev, inv_hv, p)
        if g < 0.0:
            break
        lo = hi
        hi += lopt  # a fibre shortening faster than v_max pushes (fv < 0): the root lies beyond
    l = min(max(guess, lo), hi)
    for _ in range(100):
        g, dg, FT, kT, cos, k_fa, k_fp, c_f = _residual(l, lmt, a, lprev, inv_hv, p)
        if abs(g) <= tol:
            break
        if g > 0.0:
            lo = l
        else:
            hi = l
        nxt = l - g / dg if dg < 0.0 else lo - 1.0
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        if hi - lo < 1e-13 * lopt:
            break
        l = nxt
    return l, FT, kT, cos, k_fa, k_fp, c_f


@njit(cache=True, nogil=True)
def _on_grid(values: FloatArray, q: float, q0: float, step: float, n: int) -> float:  # pragma: no cover
    """Linear interpolation of ``values[:n]`` on the grid ``q0 + step * arange(n)`` at ``q`` (clamped)."""
    t = (q - q0) / step
    if t <= 0.0:
        return values[0]
    if t >= n - 1:
        return values[n - 1]
    j = int(t)
    f = t - j
    return values[j] + f * (values[j + 1] - values[j])


#: Entries of :func:`prepare`'s ``tplan``: the flat offset of ``actuator_actrange`` in the model view.
TPL_ACTRANGE, TPL_SIZE = 0, 1


@njit(cache=True, nogil=True)
def prepare(d: FloatArray, di: NDArray[np.int32], mm: FloatArray, plan: IntArray, params: FloatArray,
            state: FloatArray, compensate: int, tprm: FloatArray, fib: FloatArray, tplan: IntArray, h: float,
            corr_idx: IntArray, corr_adr: IntArray, corr_grid: FloatArray, corr_dl: FloatArray, corr_dr: FloatArray,
            extra: FloatArray, corr_sign: float) -> None:  # pragma: no cover (compiled)
    """One physics step's muscle work for the elastic-tendon muscles, after ``mj_step1``.

    As :func:`musclewalk.model.muscle_kernels.prepare` (same ``plan``, ``state`` and compensation modes), with
    the muscle force from this module's state instead of MuJoCo's rigid-tendon curves:

    1. The activation of this step ``a`` is ``act`` (clamped to ``[amin, 1]``); the next step's, from the held
       ``ctrl`` (:func:`activation_step`), is written as the actuator's ``actrange`` (both ends), so that
       MuJoCo's own activation update in ``mj_step2`` lands on it exactly.
    2. The fibre length (``COMPENSATE_CURRENT``: a new time, backward Euler from the last one; ``COMPENSATE_NEW``:
       a reset, static equilibrium; ``COMPENSATE_NONE``: the same time again, same result) and the tendon force
       ``F_T``, applied explicitly as the affine actuator's ``bias0 = -F_T`` (``gain`` 0).
    3. The joint-space bounds: the musculotendon's stiffness over the coming step is the tendon's ``k_T`` in
       series with the fibre's ``k_f + c_f`` (elastic and velocity parts, at ``max(a, a_next)``), so with
       ``r = k_T / (k_T + k_f + c_f)`` its damping is ``r c_f h`` (N s/m) and its stiffness ``r k_f``, added to the
       joints as in the rigid case (``r = 1`` there).

    Args:
        tprm: shape ``(nu, TP_SIZE)``, the Thelen parameters (``TP_*``) per actuator.
        fib: shape ``(FB_SIZE, nu)``, the fibre state (``FB_*``), read and written.
        tplan: ``TPL_*`` offsets into ``mm``.
        h: the physics timestep (s).
        corr_idx, corr_adr, corr_grid, corr_dl, corr_dr: the knee path correction
            (:class:`~musclewalk.model.paths.KneePaths`): per actuator its row ``k`` or -1 (shape ``(nu,)``); per
            row the knee's qpos and dof address (shape ``(2, k)``), grid start, step and size (shape ``(3, k)``)
            and the length and moment-arm differences (m, shape ``(k, n)``). A corrected muscle's fibre sees
            ``l_MT + dl``; the coordinate gets ``s F_T dr`` through ``qfrc_applied`` and ``(m - s dr)^2`` in its
            bounds, ``m`` being MuJoCo's moment (``dl_MT/dq``, the negative of OpenSim's moment arm).
        extra: shape ``(nv,)``, work space (those generalised forces, N m).
        corr_sign: ``s``. ``dr`` is in OpenSim's sign (``-dl/dq``), so the muscle's generalised force is
            ``F_T (r_model + dr)`` with ``s = +1`` (physics ``"thelen_v4"``). ``s = -1`` is v2's correction as
            shipped (``"thelen"``): it applies ``F_T (r_model - dr)``, a knee moment off OpenSim's by ``2 F_T dr``,
            kept so that v2 and v3 runs reproduce.
    """
    stride = plan[P_PRM]
    n = plan[P_N]
    begin_bounds(d, plan, state, compensate)
    ar = tplan[TPL_ACTRANGE]
    extra[:] = 0.0
    for k in range(n):
        i = plan[P_SIZE + k]
        p = tprm[i]
        amin = p[TP_AMIN]
        aa = plan[P_ACT] + plan[P_SIZE + n + k]
        a = min(max(d[aa], amin), 1.0)
        if compensate == COMPENSATE_NEW:
            d[aa] = a
        a_next = activation_step(a, d[plan[P_CTRL] + i], h, p[TP_TAU_A], p[TP_TAU_D], amin)
        mm[ar + 2 * i] = a_next
        mm[ar + 2 * i + 1] = a_next
        kc = corr_idx[i]
        dr = 0.0
        lmt = d[plan[P_LENGTH] + i]
        if kc >= 0:
            qk = d[plan[P_QPOS] + corr_adr[0, kc]]
            g0, gs, gn = corr_grid[0, kc], corr_grid[1, kc], int(corr_grid[2, kc])
            lmt += _on_grid(corr_dl[kc], qk, g0, gs, gn)
            dr = _on_grid(corr_dr[kc], qk, g0, gs, gn)
        if compensate == COMPENSATE_NEW:  # a reset: static equilibrium, then its stiffness over a step
            guess = fib[FB_LENGTH, i] if fib[FB_LENGTH, i] > 0 else p[TP_LOPT]
            l = solve_fiber(lmt, a, 0.0, 0.0, p, guess)[0]
            _, _, FT, kT, cos, k_fa, k_fp, c_f = _residual(l, lmt, a, l, 1.0 / (h * (0.25 + 0.75 * a) * p[TP_VMAX]), p)
            fib[FB_PREV, i] = l
            vel = 0.0
        elif compensate == COMPENSATE_CURRENT:  # a new time: backward Euler from the last fibre length
            lprev = fib[FB_LENGTH, i]
            guess = 2.0 * lprev - fib[FB_PREV, i]  # the last step's fibre velocity, held
            fib[FB_PREV, i] = lprev
            l, FT, kT, cos, k_fa, k_fp, c_f = solve_fiber(lmt, a, lprev, h, p, guess)
            vel = (l - lprev) / h
        else:  # the same time again (ctrl changed): the fibre state stands, only the bounds change
            l, FT, cos, vel = fib[FB_LENGTH, i], fib[FB_TENDON, i], fib[FB_COS, i], fib[FB_VELOCITY, i]
            kT, k_fa, k_fp, c_f = fib[FB_KT, i], fib[FB_KFA, i], fib[FB_KFP, i], fib[FB_CF, i]
        fib[FB_LENGTH, i] = l
        fib[FB_VELOCITY, i] = vel
        fib[FB_TENDON, i] = FT
        fib[FB_COS, i] = cos
        fib[FB_FORCE, i] = FT / max(cos, 1e-6)
        fib[FB_ACT_NEXT, i] = a_next
        fib[FB_KT, i], fib[FB_KFA, i], fib[FB_KFP, i], fib[FB_CF, i] = kT, k_fa, k_fp, c_f
        if compensate != COMPENSATE_NONE:
            mm[plan[P_GAIN] + stride * i] = 0.0
            mm[plan[P_BIAS] + stride * i] = -FT
        # the bounds at the larger of this and the next activation: the active parts scale with it (the
        # velocity part also through the activation's velocity scale 0.25 + 0.75 a)
        ab = max(a, a_next)
        sa = ab / a
        k_f = k_fp + sa * k_fa
        c_f = c_f * sa * (0.25 + 0.75 * a) / (0.25 + 0.75 * ab)
        kf_total = k_f + c_f
        r = kT / (kT + kf_total) if kT + kf_total > 0.0 else 0.0
        accumulate_bounds(d, di, plan, state, i, r * c_f * h, r * k_f)  # c_f (N/m) is the damping over h
        if kc >= 0 and dr != 0.0:
            dof = corr_adr[1, kc]
            extra[dof] += corr_sign * FT * dr
            mk = 0.0  # MuJoCo's moment arm of this actuator about the knee dof
            a0 = plan[P_MOMENT] + di[plan[P_ROWADR] + i]
            c0 = plan[P_COLIND] + di[plan[P_ROWADR] + i]
            for q_ in range(di[plan[P_ROWNNZ] + i]):
                if di[c0 + q_] == dof:
                    mk = d[a0 + q_]
            mt = mk - corr_sign * dr  # the corrected moment (dl_MT/dq)
            w = mt * mt - mk * mk
            state[S_DAMPING, dof] += r * c_f * h * w
            state[S_STIFFNESS, dof] += r * k_f * w
    finish_bounds(d, mm, plan, state, compensate)
    if compensate != COMPENSATE_NONE:  # (the same time again: qfrc_applied still holds them)
        for j in range(plan[P_NV]):
            d[plan[P_QFRC] + j] += extra[j]


def thelen_parameters(model: mujoco.MjModel) -> FloatArray:
    """The Thelen parameter table (shape ``(nu, TP_SIZE)``, ``TP_*`` columns) of a model built by
    :mod:`musclewalk.model.build` (its ``opensim_muscle_*`` and ``opensim_thelen_*`` numerics).

    Raises:
        KeyError: a muscle has no ``opensim_thelen_NAME`` numeric (a model built before musclewalk stored them:
            rebuild it with ``musclewalk model build``).
    """
    import mujoco

    from musclewalk.model.build import THELEN_PARAMETERS, THELEN_PARAMETERS_PREFIX
    from musclewalk.model.fiber import muscle_parameters

    mp = muscle_parameters(model)
    out = np.zeros((len(mp.names), TP_SIZE))
    for i, name in enumerate(mp.names):
        key = THELEN_PARAMETERS_PREFIX + name
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, key) < 0:
            raise KeyError(f"model has no numeric {key!r}: rebuild the MJCF with this musclewalk (`musclewalk model "
                           "build`) for the elastic-tendon physics")
        t = dict(zip(THELEN_PARAMETERS, np.asarray(model.numeric(key).data, dtype=np.float64)))
        lopt = mp.optimal_fiber_length[i]
        height = lopt * np.sin(mp.pennation_angle_at_optimal[i])
        out[i, TP_F0] = mp.max_isometric_force[i]
        out[i, TP_LOPT] = lopt
        out[i, TP_LTS] = mp.tendon_slack_length[i]
        out[i, TP_HEIGHT] = height
        out[i, TP_VMAX] = mp.max_contraction_velocity[i] * lopt
        out[i, TP_E0T] = t["FmaxTendonStrain"]
        out[i, TP_E0M] = t["FmaxMuscleStrain"]
        out[i, TP_KACT] = t["KshapeActive"]
        out[i, TP_KPE] = t["KshapePassive"]
        out[i, TP_AF] = t["Af"]
        out[i, TP_FLEN] = t["Flen"]
        out[i, TP_THRESH] = t["fv_linear_extrap_threshold"]
        out[i, TP_AMIN] = t["minimum_activation"]
        out[i, TP_TAU_A] = t["activation_time_constant"]
        out[i, TP_TAU_D] = t["deactivation_time_constant"]
        out[i, TP_LMIN] = max(height / np.sin(t["maximum_pennation_angle"]), 0.01 * lopt)
        e0, af, flen = t["FmaxTendonStrain"], t["Af"], t["Flen"]
        out[i, TP_ETOE] = E_TOE_FACTOR * e0
        out[i, TP_KLIN] = 0.67 / (e0 - E_TOE_FACTOR * e0)
        out[i, TP_IPDEN] = 1.0 / (np.exp(t["KshapePassive"]) - 1.0)
        out[i, TP_KPE_E0] = t["KshapePassive"] / t["FmaxMuscleStrain"]
        out[i, TP_IKACT] = 1.0 / t["KshapeActive"]
        out[i, TP_FTH], out[i, TP_WTH], out[i, TP_STH] = fv_constants(af, flen, t["fv_linear_extrap_threshold"])
        out[i, TP_ILTS] = 1.0 / mp.tendon_slack_length[i]
        out[i, TP_ILOPT] = 1.0 / lopt
    return out
