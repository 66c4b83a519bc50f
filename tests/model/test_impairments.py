import json

import mujoco
import numpy as np
import pytest

from musclewalk.envs.config import WalkConfig
from musclewalk.envs.walk import WalkEnv
from musclewalk.model.assets import resolve_model
from musclewalk.model.fiber import muscle_parameters
from musclewalk.model.impairments import IMPAIRMENTS, Impairment, apply_impairment, load_impairment
from musclewalk.model.thelen import TP_F0, TP_TAU_A, TP_TAU_D, thelen_parameters

PLANAR = "gait14dof22musc_planar"


def _model(imp):
    spec = mujoco.MjSpec.from_file(str(resolve_model(PLANAR)))
    if imp is not None:
        apply_impairment(spec, imp)
    return spec.compile()


def test_stroke_scales_the_paretic_ankle_muscles_only():
    base, weak = _model(None), _model(IMPAIRMENTS["stroke_r"])
    f0, f1 = muscle_parameters(base).max_isometric_force, muscle_parameters(weak).max_isometric_force
    names = muscle_parameters(base).names
    for i, n in enumerate(names):
        expected = 0.4 if n in ("soleus_r", "gastroc_r", "tib_ant_r") else 1.0
        assert f1[i] == pytest.approx(expected * f0[i], rel=1e-12), n
        assert weak.actuator_gainprm[i, 2] == pytest.approx(expected * base.actuator_gainprm[i, 2], rel=1e-12)
        assert weak.actuator_biasprm[i, 2] == pytest.approx(expected * base.actuator_biasprm[i, 2], rel=1e-12)
    # the Thelen physics (v2) reads the impaired force
    np.testing.assert_allclose(thelen_parameters(weak)[:, TP_F0], f1)


def test_slow_activation_doubles_the_time_constants():
    base, slow = _model(None), _model(IMPAIRMENTS["slow_activation"])
    tb, ts = thelen_parameters(base), thelen_parameters(slow)
    np.testing.assert_allclose(ts[:, TP_TAU_A], 2 * tb[:, TP_TAU_A])
    np.testing.assert_allclose(ts[:, TP_TAU_D], 2 * tb[:, TP_TAU_D])
    np.testing.assert_allclose(slow.actuator_dynprm[:, :2], 2 * base.actuator_dynprm[:, :2])
    np.testing.assert_allclose(ts[:, TP_F0], tb[:, TP_F0])


def test_weak_muscle_force_scales_exactly_in_the_rigid_tendon_physics():
    # v1: force = F0 (a FL FV + FP) at the same state, so the impaired soleus pulls 0.4 as hard
    forces = []
    for imp in (None, "stroke_r"):
        env = WalkEnv(WalkConfig(model=PLANAR, init="reference", init_activation=0.3, impairment=imp))
        env.reset(seed=0, options={"phase": 0.1})
        p = env.physics
        forces.append(np.array(p.data.actuator_force))
        env.close()
    names = list(env.muscles)
    i, j = names.index("soleus_r"), names.index("soleus_l")
    assert forces[1][i] == pytest.approx(0.4 * forces[0][i], rel=1e-9)
    assert forces[1][j] == pytest.approx(forces[0][j], rel=1e-12)


def test_profile_file_and_bad_input(tmp_path):
    f = tmp_path / "mine.json"
    f.write_text(json.dumps({"name": "mine", "strength": {"vasti_l": 0.5}, "activation_time_scale": 1.5}))
    imp = load_impairment(str(f))
    assert imp.strength == {"vasti_l": 0.5} and imp.activation_time_scale == 1.5
    with pytest.raises(ValueError, match="neither a profile"):
        load_impairment("strok_r")
    (tmp_path / "bad.json").write_text(json.dumps({"strength": {"vasti_l": 0.0}}))
    with pytest.raises(ValueError, match=r"bad.json.*vasti_l.*\(0, 1.5\]"):
        load_impairment(str(tmp_path / "bad.json"))
    (tmp_path / "typo.json").write_text(json.dumps({"strenght": {}}))
    with pytest.raises(ValueError, match="unknown impairment field"):
        load_impairment(str(tmp_path / "typo.json"))
    spec = mujoco.MjSpec.from_file(str(resolve_model(PLANAR)))
    with pytest.raises(ValueError, match="'quads_r'"):
        apply_impairment(spec, Impairment("x", strength={"quads_r": 0.5}))
    with pytest.raises(ValueError, match="impairment"):
        WalkConfig(impairment="nope")
