"""The state machine on hand-made sensor sequences, the reflex modules against hand-derived values, and the
controller's sensors and excitation order in the real env."""

import math

import gymnasium as gym
import numpy as np
import pytest

import musclewalk.envs  # noqa: F401
from musclewalk.control import params as P
from musclewalk.control.params import ReflexParams
from musclewalk.control.reflex import (
    PLANAR_ABD,
    BodySensors,
    LegCommand,
    LegPhase,
    LegSensors,
    ReflexController,
    leg_commands,
    leg_stimulation,
    update_phase,
)

DEG = math.pi / 180


def leg(contact=True, contact_contra=True, phi_knee=175 * DEG, alpha=75 * DEG, dalpha=0.0, **kw):
    base = dict(load=1.0 if contact else 0.0, load_contra=1.0 if contact_contra else 0.0, contact=contact,
                contact_contra=contact_contra, phi_hip=alpha + phi_knee / 2, phi_knee=phi_knee, phi_ankle=90 * DEG,
                dphi_knee=0.0, alpha=alpha, dalpha=dalpha, alpha_f=90 * DEG, f_rf=0.0, f_vas=0.0, f_gas=0.0,
                f_sol=0.0)
    base.update(kw)
    return LegSensors(**base)


CMD = LegCommand(theta_tgt=0.0, alpha_tgt=70 * DEG, alpha_delta=5 * DEG, alpha_tgt_f=90 * DEG,
                 hip_tgt=70 * DEG + 87.5 * DEG, knee_tgt=175 * DEG, knee_sw_tgt=140 * DEG, knee_off_st=175 * DEG,
                 ankle_tgt=80 * DEG)


def test_state_machine_through_one_step_cycle():
    ph = LegPhase.start(contact=True)
    assert ph.stance and not ph.swing
    # double support, brain asks for swing: pre-swing
    ph = update_phase(ph, leg(contact=True, contact_contra=True), LegCommand(**{**CMD.__dict__, "swing_init": True}))
    assert ph.name == "pre-swing" and ph.stance_swing_init and not ph.stance_stay
    # lift-off: early swing, flex knee
    ph = update_phase(ph, leg(contact=False, phi_knee=170 * DEG, alpha=90 * DEG), CMD)
    assert ph.name == "swing: flex knee" and not ph.stance and not ph.stance_swing_init
    # knee flexed past knee_sw_tgt (140 deg): hold knee
    ph = update_phase(ph, leg(contact=False, phi_knee=130 * DEG, alpha=85 * DEG), CMD)
    assert ph.swing_hold_knee and not ph.swing_flex_knee and not ph.swing_stop_leg
    # leg swung to within alpha_delta of the target (< 75 deg): stop leg; still holding the knee (alpha > 70)
    ph = update_phase(ph, leg(contact=False, phi_knee=130 * DEG, alpha=72 * DEG, dalpha=-2.0), CMD)
    assert ph.swing_stop_leg and ph.swing_hold_knee and not ph.swing_hold_leg and ph.name == "swing: stop leg"
    # past the target (alpha < 70 deg): knee hold ends; the leg still moves forward (dalpha < 0): no hold leg
    ph = update_phase(ph, leg(contact=False, alpha=68 * DEG, dalpha=-1.0), CMD)
    assert not ph.swing_hold_knee and ph.swing_stop_leg and not ph.swing_hold_leg
    # the leg starts to retract (dalpha > 0): hold leg
    ph = update_phase(ph, leg(contact=False, alpha=68 * DEG, dalpha=0.5), CMD)
    assert ph.name == "swing: hold leg"
    # touch-down: stance, every swing flag cleared; the other foot off: single support
    ph = update_phase(ph, leg(contact=True, contact_contra=False), CMD)
    assert ph.stance and ph.stance_contra_swing and ph.stance_stay and not any(
        (ph.swing, ph.swing_flex_knee, ph.swing_hold_knee, ph.swing_stop_leg, ph.swing_hold_leg))


def test_flexion_subphase_blocks_stop_leg():
    # alpha already near the target but the knee not yet flexed: no stop-leg before the flexion phase ends
    ph = LegPhase.start(contact=False)
    ph = update_phase(ph, leg(contact=False, phi_knee=150 * DEG, alpha=60 * DEG), CMD)
    assert ph.swing_flex_knee and not ph.swing_stop_leg


def test_stance_without_lift_off_stays_stance():
    ph = LegPhase.start(contact=True)
    for _ in range(5):
        ph = update_phase(ph, leg(contact=True, contact_contra=False), CMD)
    assert ph.stance and ph.stance_contra_swing and not ph.swing


def test_swing_leg_selection_in_double_support():
    p = P.physical(2, P.nominal(2))
    body = BodySensors(theta=0.0, dtheta=0.0, roll=0.0, droll=0.0, v_forward=1.0, v_left=0.0)
    cmd = leg_commands(p, body, {"r": leg(alpha=85 * DEG), "l": leg(alpha=65 * DEG)})
    assert cmd["r"].swing_init and not cmd["l"].swing_init  # the trailing (larger alpha) leg swings
    assert cmd["r"].alpha_tgt == pytest.approx(p["c0"] - p["cv"] * 1.0)
    cmd = leg_commands(p, body, {"r": leg(alpha=85 * DEG), "l": leg(contact=False, alpha=65 * DEG)})
    assert not cmd["r"].swing_init and not cmd["l"].swing_init


def test_steering_terms_of_the_frontal_placement_hand_derived():
    """alpha_tgt_f = c0_f +- cv_f (v_left + ch_f (v_left_world - v_left) + cy_f y_left) -+ roll."""
    x = P.nominal(3)
    names = P.names(3)
    x[names.index("ch_f")], x[names.index("cy_f")] = 0.5, 2.0
    p = P.physical(3, x)
    body = BodySensors(theta=0.0, dtheta=0.0, roll=1 * DEG, droll=0.0, v_forward=1.2, v_left=0.1,
                       v_left_world=0.3, y_left=-0.25)
    cmd = leg_commands(p, body, {"r": leg(), "l": leg(contact=False)})
    v_lat = 0.1 + 0.5 * (0.3 - 0.1) + 2.0 * -0.25                     # = -0.3 m/s
    c0_f, cv_f = 70 * DEG + 20 * DEG, 5 * DEG                          # nominal offsets + scales
    assert cmd["r"].alpha_tgt_f == pytest.approx(c0_f + cv_f * v_lat - 1 * DEG)
    assert cmd["l"].alpha_tgt_f == pytest.approx(c0_f - cv_f * v_lat + 1 * DEG)
    # nominal (steering off): the heading-frame lateral speed alone, whatever the displacement
    p0 = P.physical(3, P.nominal(3))
    cmd0 = leg_commands(p0, body, {"r": leg(), "l": leg(contact=False)})
    assert cmd0["r"].alpha_tgt_f == pytest.approx(c0_f + cv_f * 0.1 - 1 * DEG)


def test_controller_integrates_the_world_lateral_displacement():
    env = gym.make("musclewalk/Walk3D-v3", max_episode_steps=20)
    obs, _ = env.reset(seed=0)
    c = ReflexController(ReflexParams.nominal(3))
    c.reset(env)
    u = env.unwrapped
    i_vz = u.observation_layout.index("joint_vel", "pelvis_tz")
    expected = 0.0
    for k in range(5):
        o = np.array(obs, dtype=np.float64)
        o[i_vz] = -0.2 * (k + 1)                           # pelvis moving left (-Z is left) at 0.2 (k+1) m/s
        c.act(o)
        expected += 0.2 * (k + 1) * u.dt
    assert c.y_left == pytest.approx(expected) and u.dt == pytest.approx(0.01)
    c.reset(env)
    assert c.y_left == 0.0
    env.close()


def test_stance_reflexes_against_hand_derived_values():
    """Stance (single support), 3-D, nominal gains; every term worked out by hand."""
    p = P.physical(3, P.nominal(3))
    body = BodySensors(theta=5 * DEG, dtheta=0.2, roll=2 * DEG, droll=0.1, v_forward=1.2, v_left=0.0)
    s = leg(contact=True, contact_contra=False, load=0.8, load_contra=0.0, phi_knee=178 * DEG, phi_ankle=85 * DEG,
            f_vas=0.3, f_rf=0.2, f_sol=0.1, f_gas=0.25)
    ph = LegPhase(in_contact=True, stance=True, stance_contra_swing=True, stance_stay=True)
    out = leg_stimulation(p, s, body, ph, CMD, "r", frontal=True)
    glu3 = 0.8 * (2.0 * 5 * DEG + 0.5 * 0.2)               # load * (GLU_3_PG theta + GLU_3_DG dtheta)
    assert out["GLU"] == pytest.approx(0.01 + glu3)
    assert out["HAM"] == pytest.approx(0.01 + 1.0 * glu3)  # HAM_3_GLU = 1
    assert out["HFL"] == pytest.approx(0.01)                # -(2 theta + dtheta) < 0: off
    assert out["VAS"] == pytest.approx(0.01 + 1.0 * 0.3 - 2.0 * 3 * DEG)   # F feedback - hyperextension guard
    assert out["BFSH"] == pytest.approx(0.01 + 2.0 * 3 * DEG)
    assert out["RF"] == pytest.approx(0.01 + 0.3 * 0.2)
    assert out["SOL"] == pytest.approx(0.01 + 1.2 * 0.1)
    assert out["GAS"] == pytest.approx(0.01 + 1.2 * 0.25)
    assert out["TA"] == pytest.approx(0.01 + 2.0 * 5 * DEG - 0.5 * 1.2 * 0.1)  # M5 minus SOL inhibition
    # frontal: right leg, trunk rolled right (theta_f = +2 deg): adductor on, abductor off
    assert out["HAD"] == pytest.approx(0.01 + 0.8 * (2.0 * 2 * DEG + 0.3 * 0.1))
    assert out["HAB"] == pytest.approx(0.01)
    # the left leg sees the roll mirrored: abductor on, adductor off
    out_l = leg_stimulation(p, s, body, ph, CMD, "l", frontal=True)
    assert out_l["HAB"] == pytest.approx(0.01 + 0.8 * (2.0 * 2 * DEG + 0.3 * 0.1)) and out_l["HAD"] == 0.01


def test_swing_reflexes_against_hand_derived_values():
    p = P.physical(2, P.nominal(2))
    p["_planar_add"] = 0.088
    body = BodySensors(0.0, 0.0, 0.0, 0.0, 1.2, 0.0)
    s = leg(contact=False, phi_knee=150 * DEG, alpha=80 * DEG, dalpha=-0.2, phi_ankle=70 * DEG)
    ph = LegPhase(swing=True, swing_flex_knee=True)
    out = leg_stimulation(p, s, body, ph, CMD, "r", frontal=False)
    assert out["HFL"] == pytest.approx(0.01 + 1.0 * 10 * DEG + 0.5 * -0.2)   # HFL_6: PG (alpha - tgt) + DG dalpha
    assert out["GLU"] == pytest.approx(0.01 + 0.0)  # -(PG (alpha - tgt) + DG dalpha) = -(0.1745 - 0.02) < 0
    assert out["BFSH"] == pytest.approx(0.01 + 0.5 * 0.2 + 2.0 * 10 * DEG)   # BFSH_7
    assert out["VAS"] == 0.01 and out["SOL"] == 0.01 and out["TA"] == 0.01   # ankle below its target: TA off
    assert out["HAB"] == PLANAR_ABD and out["HAD"] == 0.088
    # clipping: a huge error saturates at 1
    s2 = leg(contact=False, phi_knee=179 * DEG, alpha=170 * DEG, dalpha=5.0)
    assert leg_stimulation(p, s2, body, ph, CMD, "r", frontal=False)["HFL"] == 1.0


def test_glu_swing_term():
    p = P.physical(2, P.nominal(2))
    p["_planar_add"] = 0.088
    body = BodySensors(0.0, 0.0, 0.0, 0.0, 1.2, 0.0)
    s = leg(contact=False, alpha=60 * DEG, dalpha=-0.5)  # leg ahead of the target, still moving forward
    out = leg_stimulation(p, s, body, LegPhase(swing=True, swing_hold_knee=True), CMD, "r", frontal=False)
    assert out["GLU"] == pytest.approx(0.01 + 1.0 * 10 * DEG + 0.1 * 0.5)
    assert out["HFL"] == pytest.approx(0.01)


@pytest.fixture(scope="module")
def env2d():
    env = gym.make("musclewalk/Walk2D-v1", init="reference", init_activation=0.1, max_episode_steps=50)
    yield env
    env.close()


def test_sensors_read_the_named_layout(env2d):
    u = env2d.unwrapped
    ctrl = ReflexController(ReflexParams.nominal(2))
    ctrl.reset(env2d)
    L = u.observation_layout
    obs = np.zeros(L.size)
    obs[L.index("joint_pos", "hip_flexion_r")] = 0.3
    obs[L.index("joint_pos", "knee_angle_r")] = -0.5
    obs[L.index("joint_pos", "ankle_angle_r")] = 0.1
    obs[L.index("joint_vel", "hip_flexion_r")] = 2.0
    obs[L.index("joint_vel", "knee_angle_r")] = -1.0
    obs[L.index("joint_pos", "pelvis_tilt")] = -0.05
    obs[L.index("joint_vel", "pelvis_tx")] = 1.3
    obs[L.index("foot_r_force", "y")] = 400.0
    fmax = dict(zip(u.muscles, u.physics.muscle_parameters.max_isometric_force))
    obs[L.index("muscle_fiber_force", "vasti_r")] = 0.5 * fmax["vasti_r"]
    s = ctrl.reader.leg(obs, "r")
    assert s.phi_hip == pytest.approx(math.pi - 0.3) and s.phi_knee == pytest.approx(math.pi - 0.5)
    assert s.phi_ankle == pytest.approx(math.pi / 2 - 0.1)
    assert s.alpha == pytest.approx(math.pi - 0.3 - (math.pi - 0.5) / 2)
    assert s.dalpha == pytest.approx(-2.0 + 0.5)   # hip flexion speed, not a locked coordinate's
    assert s.f_vas == pytest.approx(0.5)
    weight = float(np.sum(u.physics.model.body_mass)) * 9.81
    assert s.load == pytest.approx(400 / weight) and s.contact
    assert not ctrl.reader.leg(obs, "l").contact and ctrl.reader.leg(obs, "l").contact_contra
    b = ctrl.reader.body(obs)
    assert b.theta == pytest.approx(0.05) and b.v_forward == pytest.approx(1.3) and b.roll == 0.0


def test_excitations_in_actuator_order(env2d):
    ctrl = ReflexController(ReflexParams.nominal(2))
    obs, _ = env2d.reset(seed=0, options={"phase": 0.3})
    ctrl.reset(env2d)
    a = ctrl.act(obs)
    m = list(env2d.unwrapped.muscles)
    assert a.shape == (22,) and a.dtype == np.float32 and np.all((a >= 0.01) & (a <= 1.0))
    assert a[m.index("abd_r")] == pytest.approx(PLANAR_ABD) and a[m.index("abd_l")] == pytest.approx(PLANAR_ABD)
    for side in "rl":
        assert a[m.index(f"soleus_{side}")] == pytest.approx(ctrl.stimulation[side]["SOL"])
        assert a[m.index(f"iliopsoas_{side}")] == pytest.approx(ctrl.stimulation[side]["HFL"])
    # the machine starts from the feet's loads: at phase 0.3 the right foot is loaded, the left one swings
    L = env2d.unwrapped.observation_layout
    assert obs[L.index("foot_r_force", "y")] > 100 and obs[L.index("foot_l_force", "y")] == 0
    assert ctrl.phases["r"].stance and ctrl.phases["l"].swing
    # an observation without any ground force (contacts not yet loaded): the lower foot stands, the other swings
    for low, high in (("r", "l"), ("l", "r")):
        ctrl.reset(env2d)
        unloaded = obs.copy()
        unloaded[L["foot_r_force"].slice] = 0
        unloaded[L["foot_l_force"].slice] = 0
        for b in ("calcn", "toes"):
            unloaded[L.index("body_pos", f"{b}_{low}.y")] = 0.02
            unloaded[L.index("body_pos", f"{b}_{high}.y")] = 0.10
        ctrl.act(unloaded)
        assert ctrl.phases[low].stance and ctrl.phases[high].swing


def test_nominal_params_take_steps(env2d):
    """Nominal parameters from activation 0.1 keep the model up for the 0.5 s episode and take a step."""
    ctrl = ReflexController(ReflexParams.nominal(2))
    obs, _ = env2d.reset(seed=0, options={"phase": 0.3})
    ctrl.reset(env2d)
    phases, term = set(), False
    for _ in range(50):
        obs, _, term, trunc, _ = env2d.step(ctrl.act(obs))
        phases.add(ctrl.phases["l"].name)
        if term or trunc:
            break
    assert not term
    assert "swing: flex knee" in phases or "swing: hold knee" in phases


def test_dimension_mismatch_is_refused(env2d):
    with pytest.raises(ValueError, match="3-D reflex parameters need a 3-D env"):
        ReflexController(ReflexParams.nominal(3)).reset(env2d)
    with pytest.raises(RuntimeError, match="reset"):
        ReflexController(ReflexParams.nominal(2)).act(np.zeros(296))


def test_start_phase_of_an_airborne_leg_follows_its_posture():
    # leg behind, knee straight: early swing; knee flexed past knee_sw_tgt: hold knee; leg forward: late swing
    assert LegPhase.start(False, leg(contact=False, alpha=90 * DEG, phi_knee=170 * DEG), CMD).name == "swing: flex knee"
    assert LegPhase.start(False, leg(contact=False, alpha=90 * DEG, phi_knee=130 * DEG), CMD).name == "swing: hold knee"
    late = LegPhase.start(False, leg(contact=False, alpha=72 * DEG, phi_knee=160 * DEG), CMD)
    assert late.name == "swing: stop leg" and not late.swing_flex_knee
    assert LegPhase.start(False).name == "swing: flex knee" and LegPhase.start(True).name == "stance"
