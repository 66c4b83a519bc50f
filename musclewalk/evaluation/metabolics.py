"""Muscle metabolic energy rates: Umberger et al. (2003) with the modifications of Uchida et al. (2016).

This is the model OpenSim's ``Umberger2010MuscleMetabolicsProbe`` evaluates with its default settings
(``use_Bhargava_recruitment_model``, ``include_negative_mechanical_work``, ``forbid_negative_total_power`` and
``enforce_minimum_heat_rate_per_muscle`` all true, ``aerobic_factor`` 1.5, ``basal_coefficient`` 1.2,
``basal_exponent`` 1), written here from the probe's documentation and the papers, in numpy.

References:
    Umberger, Gerritsen, Martin (2003). A model of human muscle energy expenditure. Comput Methods Biomech
    Biomed Engin 6:99-111.
    Umberger (2010). Stance and swing phase costs in human walking. J R Soc Interface 7:1329-1340.
    Bhargava, Pandy, Anderson (2004). A phenomenological model for estimating metabolic energy consumption in
    muscle contraction. J Biomech 37:81-88.
    Uchida, Hicks, Dembia, Delp (2016). Stretching your energetic budget: how tendon compliance affects the
    metabolic cost of running. PLoS ONE 11:e0150378.
    Johnson, Polgar, Weightman, Appleton (1973). Data on the distribution of fibre types in thirty-six human
    muscles. J Neurol Sci 18:111-129.

**Per muscle** (mass ``m`` in kg, rates first per kg of muscle, then times ``m``; fibre velocity ``v`` in m/s,
lengthening > 0; ``v_n = v / l_opt`` in optimal fibre lengths per s, *not* ``v / v_max``; ``lN = l / l_opt``;
``S`` the aerobic scale; ``F_iso`` the active force-length multiplier at ``lN``):

1. Muscle mass ``m = F0 / sigma * rho * l_opt`` (``sigma`` = 0.25 MPa, ``rho`` = 1059.7 kg/m^3).
2. Activation term ``A = u`` when ``u > a``, else ``A = (u + a) / 2`` (excitation ``u``, activation ``a``).
3. Recruited slow-twitch fraction (Bhargava et al. 2004 orderly recruitment, Uchida et al. 2016):
   ``r_u = r sin(pi u / 2) / (r sin(pi u / 2) + (1 - r)(1 - cos(pi u / 2)))``, 1 at ``u = 0``; ``r`` the
   muscle's slow-twitch fraction (equal to ``r`` at ``u = 1``).
4. Activation + maintenance heat ``AM = S A^0.6 h_AM`` with ``h_AM = 128 (1 - r_u) + 25`` W/kg for
   ``lN <= 1``, and ``h_AM (0.4 + 0.6 F_iso)`` for ``lN > 1``.
5. Shortening / lengthening heat, with ``alpha_F = 153 / v_max`` and ``alpha_S = 100 / (v_max / 2.5)``
   (W/kg per l_opt/s; ``v_max`` in l_opt/s):
   shortening or isometric (``v <= 0``): ``SL = S A^2 [r_u min(-alpha_S v_n, 100) + (1 - r_u)(-alpha_F v_n)]``
   (the slow-twitch part capped at 100 W/kg, as the probe does);
   lengthening (``v > 0``): ``SL = S A alpha_L v_n`` with ``alpha_L = 4 alpha_S`` (Umberger 2003; the 2010
   value 0.3 alpha_S when negative work is excluded); both times ``F_iso`` when ``lN > 1``.
6. Mechanical work rate of the contractile element ``W = -F_CE v / m`` (positive when shortening, negative when
   lengthening: negative work included, Uchida 2016 / Umberger 2003; 0 for ``v > 0`` when excluded),
   ``F_CE >= 0`` the active fibre force (clamped at 0).
7. No negative total (Uchida 2016, after Constable et al. 1997): when ``AM + SL + W < 0`` the shortening /
   lengthening heat is raised by the deficit, ``SL -= AM + SL + W``, so the muscle's total is 0.
8. Heat floor (Umberger 2003, p. 104): the muscle's total *heat* ``AM + SL`` is not allowed below 1 W/kg; the
   amount added is reported as ``minimum_heat_top_up`` (the probe leaves ``AM`` and ``SL`` as they were).
9. Muscle total ``E = (max(AM + SL, 1) + W) m`` (W). Rule 7 runs before rule 8, as in the probe, so ``E >= 0``
   always and ``E >= 1 W/kg * m`` whenever ``W >= 0`` (shortening or isometric); a lengthening muscle whose
   negative work eats into the floor can total below ``1 W/kg * m``.

**Whole body**: ``Edot = B + sum_muscles E`` with the basal rate ``B = 1.2 * M_body^1`` W (the probe's
``basal_coefficient`` and ``basal_exponent``); cost of transport ``int Edot dt / (M_body d)`` J/(kg m).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from musclewalk.envs.layout import ObservationLayout
    from musclewalk.model.fiber import MuscleParameters

FloatArray = NDArray[np.float64]

#: Specific tension of mammalian muscle (Pa), the probe's default.
SPECIFIC_TENSION = 0.25e6
#: Density of mammalian muscle (kg/m^3), the probe's default.
MUSCLE_DENSITY = 1059.7
#: Basal rate coefficient (W/kg^exponent) and exponent, the probe's defaults (Umberger 2003, p. 105).
BASAL_COEFFICIENT = 1.2
BASAL_EXPONENT = 1.0
#: Per-muscle floor of the total heat rate (W/kg of muscle; Umberger 2003, p. 104).
MINIMUM_HEAT_RATE = 1.0
#: Cap of the unscaled slow-twitch shortening heat rate (W/kg), as the probe applies it.
SLOW_TWITCH_SHORTENING_CAP = 100.0
#: OpenSim Thelen2003Muscle defaults used when no Thelen parameter table is given: KshapeActive,
#: KshapePassive, FmaxMuscleStrain.
THELEN_KSHAPE_ACTIVE, THELEN_KSHAPE_PASSIVE, THELEN_FMAX_MUSCLE_STRAIN = 0.45, 5.0, 0.6

#: Slow-twitch fibre fraction of each gait14dof22musc muscle (base name, without ``_r`` / ``_l``).
#: Values as tabulated by Uchida et al. (2016) for the OpenSim gait models, mostly from Johnson et al. (1973)
#: (transcribed per muscle in antoinefalisse/3dpredictsim ``MetabolicEnergy/getSlowTwitchRatios.m``, which uses
#: 0.5 where there were no data). The lumped muscles of gait14dof22musc take the value of the muscle they stand
#: for, or the plain mean of the muscles they lump:
SLOW_TWITCH_RATIO: dict[str, float] = {
    "abd": 0.55,         # gluteus medius (glut_med1-3: 0.55)
    "add": 0.552,        # adductor magnus (add_mag1-3: 0.552)
    "hamstrings": 0.4867,  # mean of semimembranosus 0.4925, semitendinosus 0.425, biceps femoris long head 0.5425
    "bifemsh": 0.529,    # biceps femoris short head
    "glut_max": 0.55,    # gluteus maximus (glut_max1-3: 0.55)
    "iliopsoas": 0.5,    # iliacus / psoas: no data in that table, 0.5 assumed (not sourced)
    "rect_fem": 0.3865,  # rectus femoris
    "vasti": 0.5003,     # mean of vastus medialis 0.503, intermedius 0.543, lateralis 0.455
    "gastroc": 0.5365,   # mean of medial 0.566 and lateral 0.507 gastrocnemius
    "soleus": 0.803,     # soleus
    "tib_ant": 0.70,     # tibialis anterior
}

RATE_KEYS: tuple[str, ...] = ("activation_maintenance", "shortening_lengthening", "mechanical_work",
                              "minimum_heat_top_up", "total")


# --------------------------------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------------------------------
def _finite(name: str, x: ArrayLike) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (has NaN or inf)")
    return a


def _time_by_muscle(name: str, x: ArrayLike, shape: tuple[int, ...] | None) -> FloatArray:
    a = _finite(name, x)
    if a.ndim != 2:
        raise ValueError(f"{name} must have shape (T, n) (time x muscles), got shape {a.shape}")
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name} has shape {a.shape}, expected {shape} like activation")
    return a


def _per_muscle(name: str, x: ArrayLike, n: int, positive: bool = False) -> FloatArray:
    a = _finite(name, x)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},) (one per muscle), got shape {a.shape}")
    if positive and np.any(a <= 0):
        raise ValueError(f"{name} must be > 0, got {a}")
    return a


def _in_unit_interval(name: str, a: FloatArray) -> None:
    if np.any(a < 0.0) or np.any(a > 1.0):
        raise ValueError(f"{name} must lie in [0, 1], got values in [{a.min():g}, {a.max():g}]")


# --------------------------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------------------------
def muscle_base_name(name: str) -> str:
    """``"soleus_r"`` -> ``"soleus"``: the name without a trailing ``_r`` / ``_l`` side suffix."""
    return name[:-2] if name.endswith(("_r", "_l")) else name


def slow_twitch_ratios(names: Sequence[str], default: float | None = None) -> FloatArray:
    """Slow-twitch fractions (shape ``(len(names),)``, in [0, 1]) of muscles named like ``"soleus_r"``.

    Args:
        names: muscle names, with or without a ``_r`` / ``_l`` suffix.
        default: the fraction for a muscle not in :data:`SLOW_TWITCH_RATIO`; None: such a muscle raises.

    Raises:
        KeyError: a muscle not in :data:`SLOW_TWITCH_RATIO` and no ``default``.
    """
    out = []
    for n in names:
        base = muscle_base_name(n)
        if base in SLOW_TWITCH_RATIO:
            out.append(SLOW_TWITCH_RATIO[base])
        elif default is not None:
            out.append(float(default))
        else:
            raise KeyError(f"no slow-twitch fraction for muscle {n!r} (known: {', '.join(SLOW_TWITCH_RATIO)}); "
                           "pass default=")
    return np.asarray(out, dtype=np.float64)


def muscle_mass(max_isometric_force: ArrayLike, optimal_fiber_length: ArrayLike,
                specific_tension: float = SPECIFIC_TENSION, density: float = MUSCLE_DENSITY) -> FloatArray:
    """Muscle mass (kg) ``F0 / sigma * rho * l_opt``, as the probe computes it.

    Args:
        max_isometric_force: ``F0``, N, any shape (e.g. ``(n,)``).
        optimal_fiber_length: ``l_opt``, m, the same shape (or broadcastable).
        specific_tension: ``sigma``, Pa (N/m^2).
        density: ``rho``, kg/m^3.

    Returns:
        The masses, kg, of the broadcast shape.

    Raises:
        ValueError: a non-positive or non-finite argument (named in the message).
    """
    f0 = _finite("max_isometric_force", max_isometric_force)
    lopt = _finite("optimal_fiber_length", optimal_fiber_length)
    for name, v in (("max_isometric_force", f0), ("optimal_fiber_length", lopt),
                    ("specific_tension", np.asarray(specific_tension, dtype=np.float64)),
                    ("density", np.asarray(density, dtype=np.float64))):
        if not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise ValueError(f"{name} must be finite and > 0, got {v}")
    return np.asarray(f0 / specific_tension * density * lopt, dtype=np.float64)


def active_force_length_multiplier(normalized_fiber_length: ArrayLike,
                                   kshape_active: ArrayLike = THELEN_KSHAPE_ACTIVE) -> FloatArray:
    """Thelen (2003)'s active force-length curve ``exp(-(lN - 1)^2 / KshapeActive)`` (dimensionless, in (0, 1]).

    Args:
        normalized_fiber_length: ``lN = l / l_opt``, any shape, e.g. ``(T, n)``.
        kshape_active: KshapeActive, a scalar or shape ``(n,)`` (broadcast over the last axis).
    """
    ln = np.asarray(normalized_fiber_length, dtype=np.float64)
    return np.asarray(np.exp(-((ln - 1.0) ** 2) / np.asarray(kshape_active, dtype=np.float64)), dtype=np.float64)


def passive_force_length_multiplier(normalized_fiber_length: ArrayLike,
                                    fmax_muscle_strain: ArrayLike = THELEN_FMAX_MUSCLE_STRAIN,
                                    kshape_passive: ArrayLike = THELEN_KSHAPE_PASSIVE) -> FloatArray:
    """Thelen (2003)'s passive force-length curve (dimensionless): 0 for ``lN <= 1``, else
    ``(exp(KshapePassive (lN - 1) / FmaxMuscleStrain) - 1) / (exp(KshapePassive) - 1)``; the vectorised form of
    :func:`musclewalk.model.thelen.passive_force_length`.

    Args:
        normalized_fiber_length: ``lN = l / l_opt``, any shape, e.g. ``(T, n)``.
        fmax_muscle_strain: FmaxMuscleStrain, a scalar or shape ``(n,)``.
        kshape_passive: KshapePassive, a scalar or shape ``(n,)``.
    """
    ln = np.asarray(normalized_fiber_length, dtype=np.float64)
    e0 = np.asarray(fmax_muscle_strain, dtype=np.float64)
    kpe = np.asarray(kshape_passive, dtype=np.float64)
    stretch = np.maximum(ln - 1.0, 0.0)
    return np.asarray(np.expm1(kpe * stretch / e0) / np.expm1(kpe), dtype=np.float64)


def bhargava_slow_twitch_recruitment(excitation: ArrayLike, slow_twitch_ratio: ArrayLike) -> FloatArray:
    """Fraction of the *recruited* fibres that are slow twitch at excitation ``u`` (Bhargava et al. 2004):
    ``r sin(pi u / 2) / (r sin(pi u / 2) + (1 - r)(1 - cos(pi u / 2)))``, 1 at ``u = 0``, ``r`` at ``u = 1``.

    Args:
        excitation: ``u`` in [0, 1], shape ``(T, n)``.
        slow_twitch_ratio: ``r`` in [0, 1], shape ``(n,)`` (or broadcastable to ``(T, n)``).

    Returns:
        Shape ``(T, n)``, in [0, 1].
    """
    u = np.asarray(excitation, dtype=np.float64)
    r = np.asarray(slow_twitch_ratio, dtype=np.float64)
    x = 0.5 * np.pi * u
    slow = r * np.sin(x)
    fast = (1.0 - r) * 2.0 * np.sin(0.5 * x) ** 2  # (1 - r)(1 - cos x), without the cancellation at small u
    den = slow + fast
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(den > 0.0, slow / np.where(den > 0.0, den, 1.0), 1.0)
    return np.asarray(np.where(u == 0.0, 1.0, frac), dtype=np.float64)


# --------------------------------------------------------------------------------------------------------------
# Rates
# --------------------------------------------------------------------------------------------------------------
def umberger_rates(activation: ArrayLike, excitation: ArrayLike | None, fiber_length: ArrayLike,
                   fiber_velocity: ArrayLike, active_fiber_force: ArrayLike, max_isometric_force: ArrayLike,
                   optimal_fiber_length: ArrayLike, slow_twitch_ratio: ArrayLike,
                   max_contraction_velocity: ArrayLike = 10.0, aerobic_scale: float = 1.5, *,
                   active_force_length: ArrayLike | None = None,
                   kshape_active: ArrayLike = THELEN_KSHAPE_ACTIVE,
                   muscle_mass_kg: ArrayLike | None = None,
                   specific_tension: float = SPECIFIC_TENSION, density: float = MUSCLE_DENSITY,
                   bhargava_recruitment: bool = True, include_negative_work: bool = True,
                   forbid_negative_total: bool = True, minimum_heat_rate: float | None = MINIMUM_HEAT_RATE,
                   effort_scale: float = 1.0) -> dict[str, FloatArray]:
    """Per-muscle metabolic rates (W) of Umberger et al. (2003) with Uchida et al. (2016)'s modifications.

    Implements, in this order, the rules 1-9 of the module docstring, i.e. the OpenSim
    ``Umberger2010MuscleMetabolicsProbe`` defaults: the ``A`` term (``u`` when ``u > a``, else ``(u + a) / 2``);
    Bhargava recruitment of the slow-twitch fraction (``bhargava_recruitment``); activation-maintenance heat
    ``S A^0.6 (128 (1 - r_u) + 25)`` W/kg, scaled by ``0.4 + 0.6 F_iso`` above ``l_opt``; shortening heat
    ``S A^2 [r_u min(-alpha_S v_n, 100) + (1 - r_u)(-alpha_F v_n)]`` and lengthening heat ``S A 4 alpha_S v_n``
    (``0.3 alpha_S`` without negative work), times ``F_iso`` above ``l_opt``; work ``-F_CE v`` including
    negative work (``include_negative_work``); the shortening/lengthening heat raised so that no muscle's total
    is negative (``forbid_negative_total``); then the muscle's total *heat* (activation-maintenance +
    shortening/lengthening) floored at ``minimum_heat_rate`` W/kg (the probe's
    ``enforce_minimum_heat_rate_per_muscle``). So each muscle's total is >= 0, and >= ``minimum_heat_rate * m``
    whenever it does not lengthen; the floor is on the heat, not on heat + work, as the probe applies it.

    Args:
        activation: ``a``, shape ``(T, n)`` (time x muscles), in [0, 1].
        excitation: ``u``, shape ``(T, n)``, in [0, 1]; None: the activation is used as the excitation (then
            ``A = a`` and the recruitment follows ``a``).
        fiber_length: ``l_M``, shape ``(T, n)``, m.
        fiber_velocity: ``v_M``, shape ``(T, n)``, m/s, lengthening > 0.
        active_fiber_force: ``F_CE``, shape ``(T, n)``, N along the fibre (the contractile element's tension,
            passive force excluded; negative values are taken as 0).
        max_isometric_force: ``F0``, shape ``(n,)``, N (for the muscle mass).
        optimal_fiber_length: ``l_opt``, shape ``(n,)``, m.
        slow_twitch_ratio: ``r``, shape ``(n,)`` (or a scalar), the muscle's slow-twitch fibre fraction in [0, 1].
        max_contraction_velocity: ``v_max``, shape ``(n,)`` or a scalar, in optimal fibre lengths per s
            (OpenSim's ``max_contraction_velocity``; gait14dof22musc has 15).
        aerobic_scale: ``S`` (1.5 aerobic, 1.0 anaerobic), dimensionless.
        active_force_length: ``F_iso``, shape ``(T, n)``, the active force-length multiplier at the current fibre
            length (dimensionless); None: Thelen's ``exp(-(lN - 1)^2 / kshape_active)``.
        kshape_active: Thelen's KshapeActive, scalar or ``(n,)``, used only when ``active_force_length`` is None.
        muscle_mass_kg: shape ``(n,)``, kg, the masses to use (the probe's ``provided_muscle_mass``); None:
            :func:`muscle_mass` of ``F0``, ``l_opt``, ``specific_tension`` (Pa) and ``density`` (kg/m^3).
        specific_tension: Pa. density: kg/m^3.
        bhargava_recruitment: the Bhargava (2004) recruitment model of the slow-twitch fraction (False: ``r``).
        include_negative_work: negative work in ``W`` and ``alpha_L = 4 alpha_S`` (False: ``W = 0`` when
            lengthening and ``alpha_L = 0.3 alpha_S``, Umberger 2010 as published).
        forbid_negative_total: raise the shortening/lengthening heat so that no muscle's total is negative.
        minimum_heat_rate: W/kg of muscle, the floor of each muscle's total heat rate; None: no floor.
        effort_scale: multiplies activation, excitation and active fibre force (the probe's
            ``muscle_effort_scaling_factor``), dimensionless.

    Returns:
        ``{"activation_maintenance", "shortening_lengthening", "mechanical_work", "minimum_heat_top_up",
        "total"}``, each shape ``(T, n)``, W. ``shortening_lengthening`` includes the rise of the no-negative-
        total rule; ``minimum_heat_top_up`` (>= 0) is what the heat floor added; ``total`` is the sum of the other
        four.

    Raises:
        ValueError: a shape mismatch, a non-finite value, an activation / excitation / slow-twitch fraction
            outside [0, 1] or a non-positive parameter; the message names the argument.
    """
    a = _time_by_muscle("activation", activation, None)
    shape = a.shape
    n = shape[1]
    u = a.copy() if excitation is None else _time_by_muscle("excitation", excitation, shape)
    length = _time_by_muscle("fiber_length", fiber_length, shape)
    vel = _time_by_muscle("fiber_velocity", fiber_velocity, shape)
    force = _time_by_muscle("active_fiber_force", active_fiber_force, shape)
    f0 = _per_muscle("max_isometric_force", max_isometric_force, n, positive=True)
    lopt = _per_muscle("optimal_fiber_length", optimal_fiber_length, n, positive=True)
    r = _per_muscle("slow_twitch_ratio", slow_twitch_ratio, n)
    vmax = _per_muscle("max_contraction_velocity", max_contraction_velocity, n, positive=True)
    _in_unit_interval("activation", a)
    _in_unit_interval("excitation", u)
    _in_unit_interval("slow_twitch_ratio", r)
    if not np.isfinite(aerobic_scale) or aerobic_scale <= 0:
        raise ValueError(f"aerobic_scale must be finite and > 0, got {aerobic_scale}")
    if not np.isfinite(effort_scale) or effort_scale < 0:
        raise ValueError(f"effort_scale must be finite and >= 0, got {effort_scale}")
    if minimum_heat_rate is not None and (not np.isfinite(minimum_heat_rate) or minimum_heat_rate < 0):
        raise ValueError(f"minimum_heat_rate must be finite and >= 0 (W/kg) or None, got {minimum_heat_rate}")
    if muscle_mass_kg is None:
        mass = muscle_mass(f0, lopt, specific_tension, density)
    else:
        mass = _per_muscle("muscle_mass_kg", muscle_mass_kg, n, positive=True)
    ln = length / lopt
    if active_force_length is None:
        fiso = active_force_length_multiplier(ln, _per_muscle("kshape_active", kshape_active, n, positive=True))
    else:
        fiso = _time_by_muscle("active_force_length", active_force_length, shape)

    a, u, force = effort_scale * a, effort_scale * u, effort_scale * np.maximum(force, 0.0)
    big_a = np.where(u > a, u, 0.5 * (u + a))
    r_u = bhargava_slow_twitch_recruitment(u, r) if bhargava_recruitment else np.broadcast_to(r, shape)
    stretched = ln > 1.0
    s = float(aerobic_scale)

    # Activation + maintenance heat (W/kg).
    h_am = 128.0 * (1.0 - r_u) + 25.0
    am = s * big_a ** 0.6 * np.where(stretched, h_am * (0.4 + 0.6 * fiso), h_am)

    # Shortening / lengthening heat (W/kg); v_n in l_opt/s, alphas in W/kg per (l_opt/s).
    vn = vel / lopt
    alpha_fast = 153.0 / vmax
    alpha_slow = 100.0 / (vmax / 2.5)
    alpha_len = (4.0 if include_negative_work else 0.3) * alpha_slow
    shortening = vn <= 0.0
    slow_part = np.minimum(-alpha_slow * vn, SLOW_TWITCH_SHORTENING_CAP)
    sh_short = s * big_a ** 2 * (r_u * slow_part + (1.0 - r_u) * (-alpha_fast * vn))
    sh_long = s * big_a * alpha_len * vn
    sl = np.where(shortening, sh_short, sh_long)
    sl = np.where(stretched, sl * fiso, sl)

    # Mechanical work rate of the contractile element (W/kg).
    work = -force * vel / mass
    if not include_negative_work:
        work = np.where(shortening, work, 0.0)

    if forbid_negative_total:
        deficit = np.minimum(am + sl + work, 0.0)
        sl = sl - deficit
    heat = am + sl
    top_up = np.zeros(shape) if minimum_heat_rate is None else np.maximum(minimum_heat_rate - heat, 0.0)
    out = {
        "activation_maintenance": am * mass,
        "shortening_lengthening": sl * mass,
        "mechanical_work": work * mass,
        "minimum_heat_top_up": top_up * mass,
    }
    out["total"] = (heat + top_up + work) * mass
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}


def metabolic_power(rates: Mapping[str, ArrayLike] | ArrayLike, body_mass: float, basal: bool = True,
                    basal_coefficient: float = BASAL_COEFFICIENT, basal_exponent: float = BASAL_EXPONENT
                    ) -> FloatArray:
    """Whole-body metabolic power (W): the muscles' totals summed, plus the probe's basal rate.

    Args:
        rates: the dict of :func:`umberger_rates` (its ``"total"`` is used) or the per-muscle totals, shape
            ``(T, n)``, W.
        body_mass: the whole body's mass, kg.
        basal: add the basal rate ``basal_coefficient * body_mass ** basal_exponent`` (1.2 W/kg * mass by
            default).
        basal_coefficient: W / kg^basal_exponent. basal_exponent: dimensionless.

    Returns:
        Shape ``(T,)``, W.

    Raises:
        ValueError: a non-positive ``body_mass``, ``rates`` not of shape ``(T, n)``, or no ``"total"`` key.
    """
    if isinstance(rates, Mapping):
        if "total" not in rates:
            raise ValueError(f"rates has no 'total' entry (keys: {', '.join(map(str, rates))})")
        totals = _time_by_muscle("rates['total']", rates["total"], None)
    else:
        totals = _time_by_muscle("rates", rates, None)
    if not np.isfinite(body_mass) or body_mass <= 0:
        raise ValueError(f"body_mass must be finite and > 0 (kg), got {body_mass}")
    power = totals.sum(axis=1)
    if basal:
        power = power + basal_coefficient * float(body_mass) ** basal_exponent
    return np.asarray(power, dtype=np.float64)


def cost_of_transport(power_W: ArrayLike, dt: float, distance_m: float, body_mass_kg: float) -> float:
    """Metabolic cost of transport (J/(kg m)): ``dt * sum_t P(t) / (body_mass_kg * distance_m)``.

    The energy is the rectangle rule over the samples, each held for one step ``dt`` (one sample per control
    step of a rollout: ``T`` samples span ``T * dt`` s).

    Args:
        power_W: shape ``(T,)``, whole-body metabolic power, W (e.g. :func:`metabolic_power`).
        dt: the sample interval, s.
        distance_m: the distance travelled over those ``T * dt`` s, m (> 0).
        body_mass_kg: kg.

    Raises:
        ValueError: ``power_W`` not 1-D or not finite, or a non-positive ``dt``, ``distance_m`` or
            ``body_mass_kg`` (named in the message).
    """
    p = _finite("power_W", power_W)
    if p.ndim != 1:
        raise ValueError(f"power_W must have shape (T,), got shape {p.shape}")
    for name, v in (("dt", dt), ("distance_m", distance_m), ("body_mass_kg", body_mass_kg)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be finite and > 0, got {v}")
    return float(p.sum() * dt / (body_mass_kg * distance_m))


# --------------------------------------------------------------------------------------------------------------
# From observations
# --------------------------------------------------------------------------------------------------------------
_OBS_BLOCKS = ("muscle_activation", "muscle_fiber_length", "muscle_fiber_velocity", "muscle_fiber_force")


def rates_from_observations(obs: ArrayLike | Mapping[str, ArrayLike], layout: ObservationLayout | None,
                            muscle_parameters: MuscleParameters, *, excitation: ArrayLike | None = None,
                            thelen: ArrayLike | None = None, slow_twitch_ratio: ArrayLike | None = None,
                            **kwargs: Any) -> dict[str, FloatArray]:
    """:func:`umberger_rates` of a rollout's observations.

    Reads activation, fibre length (m), fibre velocity (m/s, lengthening > 0) and fibre force (N, total tension
    along the fibre) by block name, takes the active fibre force as the total minus Thelen's passive force
    ``F0 fpe(l / l_opt)`` (clamped at 0), and Thelen's active force-length curve as ``F_iso``. The passive and
    active curve parameters come from ``thelen`` (:func:`musclewalk.model.thelen.thelen_parameters`); without it
    OpenSim's Thelen2003Muscle defaults (FmaxMuscleStrain 0.6, KshapePassive 5, KshapeActive 0.45), which
    differ from gait14dof22musc's rect_fem / vasti / hamstrings values. The passive part is exact for the
    Thelen (``-v2``) physics; for a physics whose passive force is another curve it is an approximation.

    Args:
        obs: shape ``(T, layout.size)`` (or ``(layout.size,)`` for one sample), or a dict of the blocks
            ``"muscle_activation"``, ``"muscle_fiber_length"``, ``"muscle_fiber_velocity"``,
            ``"muscle_fiber_force"``, each shape ``(T, n)``: in the layout's muscle order when ``layout`` is
            given, else in ``muscle_parameters`` order.
        layout: the observation's layout (:class:`~musclewalk.envs.layout.ObservationLayout`); its muscle labels
            set the muscle order of the output, and ``muscle_parameters`` is matched to them by name. May be None
            when ``obs`` is a dict.
        muscle_parameters: the model's :class:`~musclewalk.model.fiber.MuscleParameters` (N, m, l_opt/s).
        excitation: shape ``(T, n)`` in the output's muscle order, in [0, 1]; None: the activation.
        thelen: shape ``(n, TP_SIZE)``, the Thelen parameter table in ``muscle_parameters`` order.
        slow_twitch_ratio: shape ``(n,)`` in the output's muscle order; None: :data:`SLOW_TWITCH_RATIO` by name.
        **kwargs: passed on to :func:`umberger_rates` (``aerobic_scale``, ``include_negative_work``, ...).

    Returns:
        As :func:`umberger_rates`: per-muscle rates, each shape ``(T, n)``, W.

    Raises:
        ValueError: ``obs`` of the wrong size or a missing block; KeyError: a layout muscle that
            ``muscle_parameters`` does not name.
    """
    names = tuple(muscle_parameters.names)
    if isinstance(obs, Mapping):
        missing = [b for b in _OBS_BLOCKS if b not in obs]
        if missing:
            raise ValueError(f"obs has no block(s) {', '.join(missing)}")
        blocks = {b: np.atleast_2d(np.asarray(obs[b], dtype=np.float64)) for b in _OBS_BLOCKS}
        order = np.arange(len(names))
        if layout is not None:
            labels = layout["muscle_activation"].labels
            order = _order(labels, names)
    else:
        if layout is None:
            raise ValueError("layout is required when obs is an array")
        x = np.asarray(obs, dtype=np.float64)
        if x.ndim == 1:
            x = x[None, :]
        if x.ndim != 2 or x.shape[1] != layout.size:
            raise ValueError(f"obs must have shape (T, {layout.size}) for this layout, got shape {x.shape}")
        blocks = {b: x[:, layout[b].slice] for b in _OBS_BLOCKS}
        labels = layout["muscle_activation"].labels
        for b in _OBS_BLOCKS[1:]:
            if layout[b].labels != labels:
                raise ValueError(f"layout block {b!r} lists other muscles than 'muscle_activation'")
        order = _order(labels, names)
    n = len(order)
    for b, v in blocks.items():
        if v.ndim != 2 or v.shape[1] != n:
            raise ValueError(f"obs block {b!r} must have shape (T, {n}), got shape {v.shape}")

    f0 = muscle_parameters.max_isometric_force[order]
    lopt = muscle_parameters.optimal_fiber_length[order]
    vmax = muscle_parameters.max_contraction_velocity[order]
    if thelen is None:
        e0 = np.full(n, THELEN_FMAX_MUSCLE_STRAIN)
        kpe = np.full(n, THELEN_KSHAPE_PASSIVE)
        kact = np.full(n, THELEN_KSHAPE_ACTIVE)
    else:
        from musclewalk.model.thelen import TP_E0M, TP_KACT, TP_KPE, TP_SIZE

        table = np.asarray(thelen, dtype=np.float64)
        if table.shape != (len(names), TP_SIZE):
            raise ValueError(f"thelen must have shape ({len(names)}, {TP_SIZE}), got shape {table.shape}")
        e0, kpe, kact = table[order, TP_E0M], table[order, TP_KPE], table[order, TP_KACT]
    if slow_twitch_ratio is None:
        slow_twitch_ratio = slow_twitch_ratios([names[i] for i in order])

    length = blocks["muscle_fiber_length"]
    ln = length / lopt
    active = np.maximum(blocks["muscle_fiber_force"] - f0 * passive_force_length_multiplier(ln, e0, kpe), 0.0)
    kwargs.setdefault("active_force_length", active_force_length_multiplier(ln, kact))
    return umberger_rates(np.clip(blocks["muscle_activation"], 0.0, 1.0), excitation, length,
                          blocks["muscle_fiber_velocity"], active, f0, lopt, slow_twitch_ratio,
                          max_contraction_velocity=vmax, **kwargs)


def _order(labels: Sequence[str], names: Sequence[str]) -> NDArray[np.intp]:
    """Index into ``names`` of each of ``labels``."""
    pos = {n: i for i, n in enumerate(names)}
    missing = [lab for lab in labels if lab not in pos]
    if missing:
        raise KeyError(f"muscle_parameters has no muscle(s) {', '.join(missing)} of the layout")
    return np.asarray([pos[lab] for lab in labels], dtype=np.intp)
