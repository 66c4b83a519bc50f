"""Metrics hand-checked on synthetic rollouts."""

from __future__ import annotations

import numpy as np
import pytest

from musclewalk.motion.gait_metrics import (
    bilateral_sum,
    cumulative_rmse_deg,
    heel_strikes_from_grf,
    mean_bilateral,
    per_dof_rmse,
    segment_cycles,
)

NAMES = ("pelvis_tilt", "pelvis_tx", "pelvis_ty", "knee_angle_r", "knee_angle_l")


def test_constant_offset_rmse_is_the_offset_in_degrees() -> None:
    t = np.linspace(0, 2, 201)
    ref = np.column_stack([np.sin(t), 1.2 * t + 3.0, 0.9 + 0 * t, np.cos(3 * t), -np.sin(2 * t)])
    q = ref + np.array([np.deg2rad(10.0), 0.0, 0.05, np.deg2rad(10.0), -np.deg2rad(10.0)])
    q[:, 1] = 1.2 * t  # forward progression compared as displacement: the start offset does not count
    per = per_dof_rmse(NAMES, q, ref)
    assert per["pelvis_tilt"] == pytest.approx(10.0)
    assert per["knee_angle_r"] == pytest.approx(10.0)
    assert per["knee_angle_l"] == pytest.approx(10.0)
    assert per["pelvis_tx"] == pytest.approx(0.0, abs=1e-12)
    assert per["pelvis_ty"] == pytest.approx(0.05)  # metres, not degrees
    assert cumulative_rmse_deg(per) == pytest.approx(30.0)  # sum over the rotational DoF only


def test_rmse_of_a_sine_error() -> None:
    t = np.linspace(0, 1, 10001)
    err = np.deg2rad(4.0) * np.sin(2 * np.pi * t)
    per = per_dof_rmse(("hip_flexion_r",), err[:, None], np.zeros((t.size, 1)))
    assert per["hip_flexion_r"] == pytest.approx(4.0 / np.sqrt(2), rel=1e-3)


def test_rmse_shape_mismatch_raises() -> None:
    with pytest.raises(ValueError):
        per_dof_rmse(("a", "b"), np.zeros((3, 2)), np.zeros((4, 2)))


def test_summed_right_plus_left() -> None:
    muscles = ("soleus_r", "vasti_r", "soleus_l", "vasti_l")
    x = np.array([[0.1, 0.2, 0.3, 0.4], [0.5, 0.6, 0.7, 0.8]])
    np.testing.assert_allclose(bilateral_sum(muscles, x, "soleus"), [0.4, 1.2])
    means = mean_bilateral(muscles, x, ("soleus", "vasti"))
    assert means["soleus"] == pytest.approx(0.8)
    assert means["vasti"] == pytest.approx(1.0)
    with pytest.raises(KeyError):
        bilateral_sum(muscles, x, "tib_ant")


def test_heel_strikes_on_a_periodic_grf() -> None:
    period, stance = 1.1, 0.6
    t = np.arange(0, 5.0, 0.01)
    phase = ((t - 0.25) % period) / period
    grf = np.where((phase < stance / period) & (t >= 0.25), 700 * np.sin(np.pi * phase * period / stance), 0.0)
    strikes = heel_strikes_from_grf(t, grf, threshold=50.0)
    # crossing 50 N on the rising sine: asin(50/700) * stance / pi after each contact onset
    delay = np.arcsin(50 / 700) * stance / np.pi
    expected = 0.25 + period * np.arange(5) + delay
    expected = expected[expected < t[-1]]
    np.testing.assert_allclose(strikes, expected, atol=0.01)
    cycles = segment_cycles(t, np.sin(2 * np.pi * (t - 0.25) / period), strikes, 101)
    assert cycles.shape == (len(strikes) - 1, 101)
    # every cycle starts at the same phase of the periodic signal
    np.testing.assert_allclose(cycles[:, 0], cycles[0, 0], atol=0.05)
    np.testing.assert_allclose(cycles[:, -1], cycles[:, 0], atol=0.05)


def test_bouncing_contact_is_one_strike_and_no_strike_means_no_cycle() -> None:
    t = np.arange(0, 1.0, 0.01)
    grf = np.zeros_like(t)
    grf[20:25] = 100
    grf[26:60] = 400  # a brief bounce 0.01 s after the first contact
    s = heel_strikes_from_grf(t, grf)
    assert s.size == 1
    assert segment_cycles(t, t, s).shape == (0, 101)
    assert heel_strikes_from_grf(t, np.full_like(t, 600.0)).size == 0  # loaded from the start: no strike


def test_a_toe_scuff_in_swing_is_no_strike() -> None:
    t = np.arange(0, 2.0, 0.01)
    grf = np.zeros_like(t)
    grf[10:60] = 600   # stance from 0.1 s
    grf[85:88] = 120   # a 30 ms scuff in swing, 0.75 s after the strike
    grf[110:160] = 600  # the next stance
    s = heel_strikes_from_grf(t, grf)
    np.testing.assert_allclose(s, [0.09 + 0.01 * 50 / 600, 1.09 + 0.01 * 50 / 600], atol=1e-9)
    # without the stance check the scuff would take the second stance's place (0.3 s apart)
    np.testing.assert_allclose(heel_strikes_from_grf(t, grf, min_stance=0.0), [s[0], 0.84 + 0.01 * 50 / 120])


def test_a_reset_building_up_its_contact_is_no_strike() -> None:
    """An episode reset with a foot on the ground: its force rises from 0 N over the first steps. No swing came
    before that crossing, so it is no strike; the first landing after a real swing is."""
    t = np.arange(0, 2.0, 0.01)
    grf = np.zeros_like(t)
    grf[1:40] = 600    # loaded from the second sample (the reset's first step): the first crossing is at 0.0x s
    grf[100:150] = 600  # a real landing at 1.0 s after 0.6 s in the air
    np.testing.assert_allclose(heel_strikes_from_grf(t, grf), [0.0 + 0.01 * 50 / 600 + 0.99], atol=1e-9)
    grf[3:40] = 0.0
    grf[4:40] = 600    # crossing at 0.03 s: still within min_swing (0.05 s) of the start
    assert heel_strikes_from_grf(t, grf).size == 1
    grf[:40] = 0.0
    grf[7:40] = 600    # crossing after 0.06 s unloaded from the start: a landing seen after a swing
    np.testing.assert_allclose(heel_strikes_from_grf(t, grf)[0], 0.06 + 0.01 * 50 / 600, atol=1e-9)


def test_a_one_sample_dropout_in_stance_is_no_strike() -> None:
    t = np.arange(0, 2.0, 0.01)
    grf = np.zeros_like(t)
    grf[10:110] = 600  # a 1 s stance with a 10 ms dropout 0.5 s in (a rebound read as 0 N)
    grf[60] = 0.0
    assert heel_strikes_from_grf(t, grf).size == 1
    assert heel_strikes_from_grf(t, grf, min_swing=0.0).size == 2


def test_stance_fraction_and_step_symmetry_hand_values():
    from musclewalk.motion.gait_metrics import stance_fraction, step_symmetry_index

    t = np.arange(0, 3.0, 0.01)
    # right foot: 1.0 s cycles, loaded for the first 0.6 s of each (strikes at 0, 1, 2)
    f = np.where((t % 1.0) < 0.6, 400.0, 0.0)
    assert stance_fraction(t, f, [0.0, 1.0, 2.0]) == pytest.approx(0.6, abs=0.011)
    assert np.isnan(stance_fraction(t, f, [1.0]))
    # right strikes at 0, 1, 2; left at 0.5, 1.5: symmetric steps of 0.5 s
    assert step_symmetry_index([0.0, 1.0, 2.0], [0.5, 1.5]) == pytest.approx(0.0)
    # left at 0.4, 1.4: right step (left -> right) 0.6 s, left step (right -> left) 0.4 s: 2 * 0.2 / 1.0
    assert step_symmetry_index([0.0, 1.0, 2.0], [0.4, 1.4]) == pytest.approx(0.4)
    assert np.isnan(step_symmetry_index([0.0, 1.0], []))
