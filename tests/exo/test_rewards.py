import math

import pytest

from musclewalk.exo.rewards import joint_power, participation_reward, torque_cost, total_exo_reward


def test_participation_is_capped_share_of_healthy_effort():
    assert participation_reward(1.5, 3.0) == 0.5
    assert participation_reward(4.0, 3.0) == 1.0
    assert participation_reward(-1.0, 3.0) == 0.0
    with pytest.raises(ValueError, match="healthy_effort"):
        participation_reward(1.0, 0.0)


def test_torque_cost_and_power_by_hand():
    # (30/60)^2 = 0.25, (-50/50)^2 = 1 -> mean 0.625
    assert torque_cost([30.0, -50.0], [60.0, 50.0]) == pytest.approx(0.625)
    # powers 30*2 = 60 W, -50*1 = -50 W, 10*-3 = -30 W
    assert joint_power([30.0, -50.0, 10.0], [2.0, 1.0, -3.0]) == (60.0, -80.0)


def test_total_reward_by_hand():
    r = total_exo_reward(0.8, 0.5, 1.0, 0.25, 0.5, 0.3, 0.2, 0.2)
    assert r == pytest.approx(0.4 + 0.15 + 0.2 - 0.05)
    with pytest.raises(ValueError):
        total_exo_reward(math.nan, 0, 0, 0, 1, 1, 1, 1)


def test_step_timer_symmetry_by_hand():
    from musclewalk.exo.rewards import StepTimer

    st = StepTimer()
    # 100 Hz samples: right strikes at 0.50 and 1.60 s, left at 1.00 s (foot unloaded 0.2 s before each strike)
    def load(t, strikes):
        return 700.0 if any(s <= t < s + 0.3 for s in strikes) else 0.0

    struck = []
    for k in range(200):
        t = k * 0.01
        side = st.update(t, load(t, [0.5, 1.6]), load(t, [1.0]))
        if side:
            struck.append((round(t, 2), side))
    assert struck == [(0.5, "r"), (1.0, "l"), (1.6, "r")]
    # left step 1.0 - 0.5 = 0.5 s, right step 1.6 - 1.0 = 0.6 s: 2 * 0.1 / 1.1
    assert st.symmetry == pytest.approx(2 * 0.1 / 1.1)
    st.reset()
    assert st.symmetry == 0.0


def test_total_reward_symmetry_term_is_capped():
    assert total_exo_reward(0, 0, 0, 0, 1, 1, 1, 1, symmetry=3.0, symmetry_weight=0.5) == -0.5


def test_total_reward_effort_term():
    # a healthy wearer assisted to 80 % of its effort: -0.3 * 0.8
    assert total_exo_reward(0, 0, 0, 0, 1, 1, 1, 1, effort_ratio=0.8, effort_weight=0.3) == pytest.approx(-0.24)
