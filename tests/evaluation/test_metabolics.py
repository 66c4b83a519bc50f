"""Umberger (2003) / Uchida (2016) metabolic rates checked against values derived by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from musclewalk.evaluation.metabolics import (
    MUSCLE_DENSITY,
    SLOW_TWITCH_RATIO,
    SPECIFIC_TENSION,
    bhargava_slow_twitch_recruitment,
    cost_of_transport,
    metabolic_power,
    muscle_mass,
    passive_force_length_multiplier,
    rates_from_observations,
    slow_twitch_ratios,
    umberger_rates,
)

F0, LOPT = 1000.0, 0.1
MASS = 1000.0 / 0.25e6 * 1059.7 * 0.1  # 0.42388 kg
S = 1.5  # aerobic scale


def one(a: float = 1.0, u: float | None = 1.0, length: float = LOPT, v: float = 0.0, force: float = 0.0,
        r: float = 0.5, **kw: object) -> dict[str, float]:
    """Rates (W) of a single muscle (F0 = 1000 N, l_opt = 0.1 m, v_max = 10 l_opt/s) at one instant."""
    out = umberger_rates([[a]], None if u is None else [[u]], [[length]], [[v]], [[force]], [F0], [LOPT], [r],
                         **kw)  # type: ignore[arg-type]
    assert all(x.shape == (1, 1) for x in out.values())
    return {k: float(x[0, 0]) for k, x in out.items()}


def test_constants_and_muscle_mass_by_hand() -> None:
    assert SPECIFIC_TENSION == 0.25e6 and MUSCLE_DENSITY == 1059.7
    assert muscle_mass(1000.0, 0.1) == pytest.approx(0.42388, rel=1e-12)
    m = muscle_mass(np.array([1000.0, 4000.0]), np.array([0.1, 0.05]))
    assert m == pytest.approx([0.42388, 4000 / 0.25e6 * 1059.7 * 0.05])


def test_slow_twitch_table() -> None:
    assert set(SLOW_TWITCH_RATIO) == {"abd", "add", "hamstrings", "bifemsh", "glut_max", "iliopsoas", "rect_fem",
                                      "vasti", "gastroc", "soleus", "tib_ant"}
    assert all(0.0 <= x <= 1.0 for x in SLOW_TWITCH_RATIO.values())
    assert slow_twitch_ratios(["soleus_r", "tib_ant_l", "rect_fem_r"]) == pytest.approx([0.803, 0.70, 0.3865])
    assert slow_twitch_ratios(["psoas_r"], default=0.5) == pytest.approx([0.5])
    with pytest.raises(KeyError, match="psoas_r"):
        slow_twitch_ratios(["psoas_r"])


def test_isometric_at_optimal_length_full_activation() -> None:
    # a = u = 1 -> A = (u + a)/2 = 1 and the Bhargava fraction equals r; at l_opt and v = 0 only the
    # activation-maintenance heat (128 (1 - r) + 25) S per kg is left.
    out = umberger_rates([[1.0, 1.0]], [[1.0, 1.0]], [[LOPT, LOPT]], [[0.0, 0.0]], [[700.0, 700.0]],
                         [F0, F0], [LOPT, LOPT], [0.5, 0.8])
    am = [MASS * (128 * 0.5 + 25) * S, MASS * (128 * 0.2 + 25) * S]  # 56.588, 32.172 W
    assert am == pytest.approx([56.58798, 32.172474])
    assert out["activation_maintenance"][0] == pytest.approx(am, rel=1e-12)
    assert out["shortening_lengthening"][0] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert out["mechanical_work"][0] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert out["total"][0] == pytest.approx(am, rel=1e-12)


def test_shortening_heat_and_positive_work() -> None:
    # v = -0.2 m/s -> v_n = -2 l_opt/s; alpha_S = 100 / (10 / 2.5) = 25, alpha_F = 153 / 10 = 15.3 W/kg/(l_opt/s)
    res = one(v=-0.2, force=600.0, r=0.8)
    sl = MASS * S * (0.8 * 25 * 2 + 0.2 * 15.3 * 2)  # 69.18 W/kg
    assert res["shortening_lengthening"] == pytest.approx(MASS * 69.18)
    assert res["shortening_lengthening"] == pytest.approx(sl)
    assert res["mechanical_work"] == pytest.approx(600.0 * 0.2)  # F |v| = 120 W
    assert res["total"] == pytest.approx(MASS * (128 * 0.2 + 25) * S + sl + 120.0)


def test_slow_twitch_shortening_heat_is_capped_at_100_w_per_kg() -> None:
    # v_n = -5: the slow-twitch part 25 * 5 = 125 W/kg is capped at 100; the fast part 15.3 * 5 = 76.5 is not.
    res = one(v=-0.5, r=0.5)
    assert res["shortening_lengthening"] == pytest.approx(MASS * S * (0.5 * 100 + 0.5 * 76.5))
    assert res["shortening_lengthening"] != pytest.approx(MASS * S * (0.5 * 125 + 0.5 * 76.5))


def test_shortening_heat_scales_with_a_squared_and_max_velocity() -> None:
    # A = 0.5 (u = a = 0.5, no recruitment model), v_max = 15: alpha_S = 100 / 6, alpha_F = 10.2.
    res = one(a=0.5, u=0.5, v=-0.1, r=0.5, max_contraction_velocity=15.0, bhargava_recruitment=False)
    assert res["shortening_lengthening"] == pytest.approx(MASS * S * 0.25 * (0.5 * 100 / 6 * 1 + 0.5 * 10.2 * 1))


def test_lengthening_coefficient_and_negative_work() -> None:
    # v = +0.1 m/s -> v_n = 1; alpha_L = 4 alpha_S = 100 W/kg/(l_opt/s) (Umberger 2003, negative work included).
    res = one(v=0.1, force=500.0, r=0.5)
    am = MASS * 89 * S
    assert res["shortening_lengthening"] == pytest.approx(MASS * S * 100.0)  # 63.58 W
    assert res["mechanical_work"] == pytest.approx(-50.0)  # -F v
    assert res["total"] == pytest.approx(am + MASS * 150.0 - 50.0)
    # Umberger (2010) as published: alpha_L = 0.3 alpha_S and no negative work.
    res = one(v=0.1, force=500.0, r=0.5, include_negative_work=False)
    assert res["shortening_lengthening"] == pytest.approx(MASS * S * 0.3 * 25.0)
    assert res["mechanical_work"] == 0.0
    assert res["total"] == pytest.approx(am + MASS * S * 7.5)


def test_negative_total_is_forbidden_by_raising_the_lengthening_heat() -> None:
    # F v = 200 W of negative work beats the heat 56.59 + 63.58 = 120.17 W: the lengthening heat is raised by the
    # 79.83 W deficit so the muscle's total is exactly 0.
    res = one(v=0.1, force=2000.0, r=0.5)
    am = MASS * 89 * S
    assert res["mechanical_work"] == pytest.approx(-200.0)
    assert res["shortening_lengthening"] == pytest.approx(200.0 - am)
    assert res["total"] == pytest.approx(0.0, abs=1e-9)
    assert res["minimum_heat_top_up"] == 0.0
    free = one(v=0.1, force=2000.0, r=0.5, forbid_negative_total=False)
    assert free["total"] == pytest.approx(am + MASS * 150.0 - 200.0)  # -79.83 W
    assert free["total"] < 0


def test_fiber_length_dependence_above_optimal_length_only() -> None:
    fiso = math.exp(-(0.2 ** 2) / 0.45)  # Thelen's curve at lN = 1.2 (KshapeActive 0.45): 0.91494
    res = one(length=1.2 * LOPT)
    assert res["activation_maintenance"] == pytest.approx(MASS * S * 89 * (0.4 + 0.6 * fiso))
    res = one(length=1.2 * LOPT, v=-0.2, r=0.5)  # shortening heat times F_iso too
    assert res["shortening_lengthening"] == pytest.approx(MASS * S * (0.5 * 50 + 0.5 * 30.6) * fiso)
    res = one(length=1.2 * LOPT, active_force_length=[[0.5]])  # a given F_iso is used
    assert res["activation_maintenance"] == pytest.approx(MASS * S * 89 * 0.7)
    res = one(length=0.8 * LOPT)  # below l_opt: no length dependence although F_iso < 1
    assert res["activation_maintenance"] == pytest.approx(MASS * S * 89)


def test_minimum_heat_rate_of_one_watt_per_kg() -> None:
    # A = 1e-4 with no recruitment model: AM = 1.5 * 1e-4^0.6 * 89 = 0.5315 W/kg < 1 -> heat floored at 1 W/kg.
    am_kg = S * 1e-4 ** 0.6 * 89
    assert am_kg == pytest.approx(0.53147, rel=1e-4)
    res = one(a=1e-4, u=1e-4, r=0.5, bhargava_recruitment=False)
    assert res["activation_maintenance"] == pytest.approx(MASS * am_kg)
    assert res["minimum_heat_top_up"] == pytest.approx(MASS * (1.0 - am_kg))
    assert res["total"] == pytest.approx(MASS * 1.0)
    res = one(a=0.0, u=0.0)  # silent muscle: exactly the floor
    assert res["activation_maintenance"] == 0.0 and res["total"] == pytest.approx(MASS)
    assert one(a=0.0, u=0.0, minimum_heat_rate=None)["total"] == 0.0


def test_activation_term_and_bhargava_recruitment() -> None:
    # A = u when u > a, else (u + a) / 2.
    assert one(a=0.2, u=0.8, bhargava_recruitment=False)["activation_maintenance"] == pytest.approx(
        MASS * S * 0.8 ** 0.6 * 89)
    assert one(a=0.8, u=0.2, bhargava_recruitment=False)["activation_maintenance"] == pytest.approx(
        MASS * S * 0.5 ** 0.6 * 89)
    assert one(a=0.3, u=None, bhargava_recruitment=False)["activation_maintenance"] == pytest.approx(
        MASS * S * 0.3 ** 0.6 * 89)
    # u = 0.5, r = 0.5: r_u = sin(pi/4) / (sin(pi/4) + 1 - cos(pi/4)) = 0.70711 of the recruited fibres are slow.
    r_u = math.sin(math.pi / 4) / (math.sin(math.pi / 4) + 1 - math.cos(math.pi / 4))
    assert r_u == pytest.approx(0.7071068, rel=1e-6)
    assert one(a=0.5, u=0.5)["activation_maintenance"] == pytest.approx(MASS * S * 0.5 ** 0.6 * (128 * (1 - r_u) + 25))
    got = bhargava_slow_twitch_recruitment(np.array([[0.0, 1.0, 1e-12]]), np.array([0.3, 0.3, 0.0]))
    assert got[0] == pytest.approx([1.0, 0.3, 0.0])


def test_metabolic_power_and_basal_term() -> None:
    totals = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    assert metabolic_power(totals, 75.0) == pytest.approx([3 + 90.0, 7 + 90.0, 11 + 90.0])  # 1.2 W/kg * 75 kg
    assert metabolic_power({"total": totals}, 75.0, basal=False) == pytest.approx([3.0, 7.0, 11.0])
    rates = umberger_rates(np.ones((2, 2)), None, np.full((2, 2), LOPT), np.zeros((2, 2)), np.zeros((2, 2)),
                           [F0, F0], [LOPT, LOPT], [0.5, 0.5])
    assert metabolic_power(rates, 70.0) == pytest.approx(np.full(2, 2 * MASS * 89 * S + 84.0))


def test_cost_of_transport_by_hand() -> None:
    # 300 W for 100 samples of 0.01 s = 300 J over 1.2 m by 75 kg -> 300 / 90 = 3.333 J/(kg m)
    assert cost_of_transport(np.full(100, 300.0), 0.01, 1.2, 75.0) == pytest.approx(10.0 / 3.0)
    assert cost_of_transport(np.array([100.0, 300.0]), 0.5, 2.0, 50.0) == pytest.approx(200.0 / 100.0)


def test_bad_input_names_the_argument() -> None:
    ok = dict(activation=np.ones((3, 2)), excitation=None, fiber_length=np.full((3, 2), LOPT),
              fiber_velocity=np.zeros((3, 2)), active_fiber_force=np.zeros((3, 2)), max_isometric_force=[F0, F0],
              optimal_fiber_length=[LOPT, LOPT], slow_twitch_ratio=[0.5, 0.5])
    cases = {"fiber_length": np.full((3, 3), LOPT), "fiber_velocity": np.zeros(3), "excitation": np.ones((2, 2)),
             "optimal_fiber_length": [LOPT], "max_isometric_force": [F0, -1.0], "activation": np.full((3, 2), 1.5),
             "slow_twitch_ratio": [0.5, 1.2], "active_fiber_force": np.full((3, 2), np.nan)}
    for name, bad in cases.items():
        with pytest.raises(ValueError, match=name):
            umberger_rates(**{**ok, name: bad})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_isometric_force"):
        muscle_mass(-1000.0, 0.1)
    with pytest.raises(ValueError, match="optimal_fiber_length"):
        muscle_mass(1000.0, 0.0)
    with pytest.raises(ValueError, match="body_mass"):
        metabolic_power(np.ones((2, 2)), -70.0)
    with pytest.raises(ValueError, match="rates"):
        metabolic_power(np.ones(2), 70.0)
    with pytest.raises(ValueError, match="distance_m"):
        cost_of_transport(np.ones(3), 0.01, 0.0, 70.0)
    with pytest.raises(ValueError, match="body_mass_kg"):
        cost_of_transport(np.ones(3), 0.01, 1.0, -1.0)
    with pytest.raises(ValueError, match="power_W"):
        cost_of_transport(np.ones((3, 2)), 0.01, 1.0, 70.0)


def _layout_and_parameters() -> tuple[object, object]:
    from musclewalk.envs.layout import walk_layout
    from musclewalk.model.fiber import MuscleParameters

    muscles = tuple(f"{m}_{s}" for s in "rl" for m in SLOW_TWITCH_RATIO)
    layout = walk_layout(muscles, tuple(f"q{i}" for i in range(17)))
    n = len(muscles)
    rng = np.random.default_rng(0)
    order = rng.permutation(n)  # the parameters list the muscles in another order than the layout
    params = MuscleParameters(names=tuple(muscles[i] for i in order),
                              max_isometric_force=np.linspace(500.0, 9000.0, n)[order],
                              optimal_fiber_length=np.linspace(0.04, 0.16, n)[order],
                              tendon_slack_length=np.full(n, 0.2), pennation_angle_at_optimal=np.zeros(n),
                              max_contraction_velocity=np.full(n, 15.0))
    return layout, params


def test_passive_curve_matches_the_thelen_kernel() -> None:
    from musclewalk.model.thelen import passive_force_length

    for ln, e0, kpe in [(0.9, 0.6, 5.0), (1.0, 0.6, 5.0), (1.2, 0.6, 5.0), (1.35, 1.0, 9.0), (1.5, 0.8, 5.0)]:
        assert passive_force_length_multiplier(ln, e0, kpe) == pytest.approx(passive_force_length(ln, e0, kpe)[0])


def test_rates_from_observations_reads_blocks_by_name_and_removes_passive_force() -> None:
    from musclewalk.model.thelen import TP_E0M, TP_KACT, TP_KPE, TP_SIZE

    layout, params = _layout_and_parameters()
    names = layout["muscle_activation"].labels  # type: ignore[attr-defined]
    pos = [params.names.index(m) for m in names]  # type: ignore[attr-defined]
    f0, lopt = params.max_isometric_force[pos], params.optimal_fiber_length[pos]  # type: ignore[attr-defined]
    n, t = len(names), 4
    rng = np.random.default_rng(1)
    act = rng.uniform(0.01, 1.0, (t, n))
    length = lopt * rng.uniform(0.8, 1.4, (t, n))
    vel = lopt * rng.uniform(-3.0, 3.0, (t, n))
    active = f0 * act * rng.uniform(0.2, 1.0, (t, n))
    passive = f0 * passive_force_length_multiplier(length / lopt, 0.6, 5.0)
    assert np.any(passive > 0.05 * f0)  # some muscles are stretched enough for the passive part to matter
    obs = np.zeros((t, layout.size))  # type: ignore[attr-defined]
    for block, x in [("muscle_activation", act), ("muscle_fiber_length", length), ("muscle_fiber_velocity", vel),
                     ("muscle_fiber_force", active + passive)]:
        obs[:, layout[block].slice] = x  # type: ignore[attr-defined]
    got = rates_from_observations(obs, layout, params)  # type: ignore[arg-type]
    want = umberger_rates(act, None, length, vel, active, f0, lopt, slow_twitch_ratios(names),
                          max_contraction_velocity=15.0)
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=1e-9, abs=1e-9), k
    # the dict form, in layout order
    blocks = {b: obs[:, layout[b].slice] for b in layout.names}  # type: ignore[attr-defined]
    got = rates_from_observations(blocks, layout, params)  # type: ignore[arg-type]
    assert got["total"] == pytest.approx(want["total"])
    # a Thelen table's passive / active curve parameters are used
    table = np.zeros((n, TP_SIZE))
    table[:, TP_E0M], table[:, TP_KPE], table[:, TP_KACT] = 1.0, 9.0, 0.5
    passive9 = f0 * passive_force_length_multiplier(length / lopt, 1.0, 9.0)
    obs[:, layout["muscle_fiber_force"].slice] = active + passive9  # type: ignore[attr-defined]
    got = rates_from_observations(obs, layout, params, thelen=table)  # type: ignore[arg-type]
    want = umberger_rates(act, None, length, vel, active, f0, lopt, slow_twitch_ratios(names),
                          max_contraction_velocity=15.0, kshape_active=0.5)
    assert got["total"] == pytest.approx(want["total"], rel=1e-9)
    with pytest.raises(ValueError, match="obs"):
        rates_from_observations(obs[:, :-1], layout, params)  # type: ignore[arg-type]
