import mujoco
import numpy as np
import pytest

from musclewalk.model.build.compare import FITTED_FORCE_TOL, muscle_force_grid
from musclewalk.model.muscle import (
    FIT_RANGE,
    Pennation,
    fit_mujoco_muscle,
    mujoco_fv,
    mujoco_gain_length,
    mujoco_isometric_force,
    mujoco_passive_length,
    thelen_active_fl,
    thelen_fv,
    thelen_passive_fl,
    thelen_tendon_force,
)


def test_thelen_curves_hand_values():
    assert thelen_active_fl(1.0) == pytest.approx(1.0)
    assert thelen_active_fl(1.5) == pytest.approx(np.exp(-0.25 / 0.45))
    assert thelen_passive_fl(1.0) == 0.0
    assert thelen_passive_fl(1.6) == pytest.approx(1.0)  # e0 = 0.6 reaches F0 at 1 + e0
    assert thelen_passive_fl(0.8) == 0.0
    assert thelen_fv(0.0) == pytest.approx(1.0)
    assert thelen_fv(-1.0) == pytest.approx(0.0)
    assert thelen_fv(-0.5) == pytest.approx(0.5 / 3.0)  # (1 + v) / (1 - v / 0.25)
    assert thelen_fv(50.0) == pytest.approx(1.4, rel=2e-2)  # approaches Flen


def test_numpy_curves_equal_mujoco_engine():
    rng = np.random.default_rng(1)
    prm = np.array([0.3, 1.8, 1000.0, 1.0, -0.1, 1.9, 11.0, 1.5, 1.4])
    lr = np.array([0.1, 0.3])
    for length, vel in zip(rng.uniform(0.08, 0.32, 50), rng.uniform(-2.0, 2.0, 50)):
        L0 = (lr[1] - lr[0]) / (prm[1] - prm[0])
        L = prm[0] + (length - lr[0]) / L0
        V = vel / (L0 * prm[6])
        ours = -prm[2] * mujoco_gain_length(np.array([L]), prm[4], prm[5])[0] * mujoco_fv(V, prm[8])
        assert ours == pytest.approx(mujoco.mju_muscleGain(length, vel, lr, 1.0, prm), abs=1e-9)
        bias = -prm[2] * mujoco_passive_length(L, prm[5], prm[7])
        assert bias == pytest.approx(mujoco.mju_muscleBias(length, lr, 1.0, prm), abs=1e-9)


def test_fitted_isometric_force_within_5_percent_of_thelen(osim3d):
    """Active + passive force along the tendon, full activation, over the fitted fibre-length range."""
    l = np.linspace(*FIT_RANGE, 101)
    for m in osim3d.muscles:
        p = fit_mujoco_muscle(m)
        pen = Pennation(m.optimal_fiber_length, m.pennation_angle_at_optimal)
        fa, fp = thelen_tendon_force(m, l)
        ours = mujoco_isometric_force(p, pen.mtu_from_fibre(l, m.tendon_slack_length))
        err = np.abs(ours - fa - fp) / m.max_isometric_force
        assert err.max() <= 0.05, (m.name, err.max())
        # and it is a muscle: peak active force near the optimal length, close to F0 * cos(alpha0)
        active = mujoco_isometric_force(p, pen.mtu_from_fibre(1.0, m.tendon_slack_length)) - p.biasprm[2] * 0
        assert active == pytest.approx(m.max_isometric_force * np.cos(m.pennation_angle_at_optimal), rel=0.06)


def test_compiled_actuators_reproduce_the_fit(model3d, osim3d):
    """The committed model's actuators give the fitted force (engine check, not a re-derivation).

    The fit's parameters move by up to a few 1e-3 between machines (a flat objective); its forces, through
    MuJoCo's own ``mju_muscleGain`` / ``mju_muscleBias``, agree within 1 % of F0 over the length range and
    +/- 0.5 m/s."""
    for m in osim3d.muscles:
        p = fit_mujoco_muscle(m)
        a = model3d.actuator(m.name)
        np.testing.assert_allclose(a.lengthrange, p.lengthrange, rtol=1e-5)
        committed = muscle_force_grid(a.gainprm[:9].copy(), a.biasprm[:9].copy(), a.lengthrange.copy())
        fitted = muscle_force_grid(np.array(p.gainprm), np.array(p.biasprm), a.lengthrange.copy())
        assert np.abs(committed - fitted).max() <= FITTED_FORCE_TOL * m.max_isometric_force, m.name
        assert np.abs(committed).max() >= 0.5 * m.max_isometric_force  # a real muscle, not two zero curves
        assert a.dynprm[:2].tolist() == [0.01, 0.04]
