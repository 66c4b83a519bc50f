"""The frontal-plane assistance (a 3-D curriculum's training aid): hand-derived forces, and its effect."""

import gymnasium as gym
import numpy as np
import pytest

import musclewalk.envs  # noqa: F401  (registers the ids)
from musclewalk.envs.assist import FRONTAL_ASSIST_GAINS, HEADING, assist_forces, assist_targets


def test_assist_forces_by_hand():
    q = np.array([0.1, 0.3, 0.5, -0.2, 0.0])
    qd = np.array([1.0, 0.0, -0.4, 0.0, 2.0])
    target = np.array([0.0, 0.2, 0.0, 0.0, 0.0])
    kp = np.array([1500.0, 300.0, 0.0, 500.0, 500.0])
    kd = np.array([150.0, 30.0, 300.0, 20.0, 20.0])
    f = assist_forces(q, qd, target, kp, kd, 0.5)
    # -0.5 (1500 * 0.1 + 150 * 1), -0.5 (300 * 0.1), -0.5 (0 + 300 * -0.4), -0.5 (500 * -0.2), -0.5 (20 * 2)
    np.testing.assert_allclose(f, [-150.0, -15.0, 60.0, 50.0, -20.0])
    assert not assist_forces(q, qd, target, kp, kd, 0.0).any()
    assert set(FRONTAL_ASSIST_GAINS) == {"pelvis_list", "pelvis_rotation", "pelvis_tz", "hip_adduction_r",
                                         "hip_adduction_l"}


def test_assist_targets_hold_the_heading_and_zero_the_rest():
    names = tuple(FRONTAL_ASSIST_GAINS)
    q0 = np.array([0.1, 0.7, 0.3, -0.2, 0.05])
    t = assist_targets(names, q0)
    assert HEADING == "pelvis_rotation" and names[1] == HEADING
    np.testing.assert_array_equal(t, [0.0, 0.7, 0.0, 0.0, 0.0])


def _list_after(assist, seconds=0.6):
    env = gym.make("musclewalk/Walk3D-v3", frontal_assist=assist, init="reference", init_activation=0.05,
                   disable_env_checker=True)
    u = env.unwrapped
    env.reset(seed=0, options={"phase": 0.0})
    p = u.physics
    il, ir = p.coordinates.index("pelvis_list"), p.coordinates.index("pelvis_rotation")
    yaw0 = p.coordinate_values()[ir]
    a = np.full(22, 0.05, np.float32)
    worst = 0.0
    for _ in range(int(seconds / u.dt)):
        env.step(a)
        q = p.coordinate_values()
        worst = max(worst, abs(q[il]), abs(q[ir] - yaw0))
    ext = p.external.copy()
    env.close()
    return worst, ext


def test_assist_holds_the_frontal_plane_and_is_off_by_default():
    free, ext0 = _list_after(0.0)
    held, ext1 = _list_after(1.0)
    assert not ext0.any()               # off: nothing applied besides the muscles
    assert np.count_nonzero(ext1) == 5  # on: exactly the five assisted coordinates
    assert held < 0.5 * free            # the pelvis stays nearer level and on heading while the body collapses


def test_assist_needs_the_3d_model():
    with pytest.raises(ValueError, match="frontal_assist needs the 3-D model"):
        gym.make("musclewalk/Walk2D-v2", frontal_assist=1.0)
    with pytest.raises(ValueError, match="frontal_assist"):
        gym.make("musclewalk/Walk3D-v3", frontal_assist=-1.0)
