"""Path corrections (musclewalk.model.paths) as the stepper applies them: the generalised force a corrected
muscle puts on its coordinate is its tendon force times OpenSim's moment arm (v4), read from OpenSim 4.6's tables;
v2's stepper keeps its sign error; the path movers are removed without moving any path point."""

import mujoco
import numpy as np
import pytest

from musclewalk.model import thelen as T
from musclewalk.model.assets import load_spec
from musclewalk.model.kinematics import set_coordinates
from musclewalk.model.paths import (
    HIP_PATHS_CSV,
    KNEE_PATHS_CSV,
    V4_PATH_TABLES,
    KneePaths,
    read_knee_paths,
    remove_path_movers,
)
from musclewalk.model.stepping import ThelenStepper, physics_spec

OPENSIM = {**read_knee_paths(KNEE_PATHS_CSV), **read_knee_paths(HIP_PATHS_CSV)}


def _no_movers(name: str = "gait14dof22musc") -> mujoco.MjModel:
    return physics_spec("thelen_v4", load_spec(name)).compile()


def _muscle_moments(m: mujoco.MjModel, d: mujoco.MjData, dof: int) -> float:
    """The muscles' generalised force on ``dof`` (N m) at rest: MuJoCo's actuator moments times the actuator
    forces plus the stepper's applied correction (its damping compensation is D qvel = 0 at rest)."""
    M = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(M, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    return float(M[:, dof] @ d.actuator_force + d.qfrc_applied[dof])


def _at_rest(m, d, st, pose, act):
    mujoco.mj_resetData(m, d)
    set_coordinates(m, d, {**pose, "pelvis_ty": 1.5})  # in the air: no contact forces
    d.qvel[:] = 0.0
    d.act[:] = act
    d.ctrl[:] = act
    st.forward()


@pytest.fixture(scope="module")
def v4():
    m = _no_movers()
    d = mujoco.MjData(m)
    return m, d, ThelenStepper(m, d, version=4)


def test_remove_path_movers_keeps_every_path_point():
    """10 coupled joints on massless bodies and their 10 couplings go; at the rest pose every site, and so every
    musculotendon length, is where it was (the movers are at 0 there)."""
    for name, nv in (("gait14dof22musc", 24), ("gait14dof22musc_planar", 19)):
        full = load_spec(name).compile()
        spec = load_spec(name)
        assert remove_path_movers(spec) == 10
        lean = spec.compile()
        assert (full.nv, lean.nv, full.neq, lean.neq) == (nv, nv - 10, 10, 0)
        df, dl = mujoco.MjData(full), mujoco.MjData(lean)
        mujoco.mj_forward(full, df)
        mujoco.mj_forward(lean, dl)
        sites = [full.site(i).name for i in range(full.nsite)]
        np.testing.assert_allclose(dl.site_xpos[[lean.site(s).id for s in sites]], df.site_xpos, atol=1e-12)
        np.testing.assert_allclose(dl.ten_length, df.ten_length, atol=1e-12)


def test_remove_path_movers_needs_a_musclewalk_model():
    spec = mujoco.MjSpec.from_string("<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="opensim_coordinates"):
        remove_path_movers(spec)


def test_v4_tables_are_the_knee_muscles_and_iliopsoas(v4):
    m, _, st = v4
    names = sorted(m.actuator(int(a)).name for a in st.knee_paths.actuators)
    assert names == sorted(f"{x}_{s}" for x in ("hamstrings", "bifemsh", "rect_fem", "vasti", "gastroc", "iliopsoas")
                           for s in "rl")
    with pytest.raises(ValueError, match="already in another path table"):
        KneePaths(m, (KNEE_PATHS_CSV, KNEE_PATHS_CSV))
    assert V4_PATH_TABLES == (KNEE_PATHS_CSV, HIP_PATHS_CSV)


@pytest.mark.parametrize("knee_deg", [-11.0, -45.5, -86.0, -112.3])
def test_v4_knee_moment_is_opensims(v4, knee_deg):
    """The knee muscles' moment at the knee equals sum F_T r_OpenSim (r interpolated in OpenSim's 1-deg table at
    an off-grid angle), though the model's own paths (no movers) are up to 4 cm off OpenSim's there."""
    m, d, st = v4
    q = np.radians(knee_deg)
    _at_rest(m, d, st, {"knee_angle_r": q}, 0.5)
    dof = int(m.joint("knee_angle_r").dofadr[0])
    FT = st.fiber[T.FB_TENDON]
    expected = own = 0.0
    M = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(M, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    for mus in ("hamstrings_r", "bifemsh_r", "rect_fem_r", "vasti_r", "gastroc_r"):
        coord, grid, _, arm = OPENSIM[mus]
        a = m.actuator(mus).id
        expected += FT[a] * float(np.interp(q, grid, arm))
        own += -M[a, dof] * FT[a]
    assert expected > 20.0  # N m: the test measures something
    got = _muscle_moments(m, d, dof)
    assert got == pytest.approx(expected, rel=1e-4, abs=1e-3)
    assert abs(own - expected) > 0.02 * expected  # the correction is doing the work


@pytest.mark.parametrize("hip_deg", [-17.5, 20.2, 64.0])
def test_v4_iliopsoas_hip_moment_is_opensims(v4, hip_deg):
    m, d, st = v4
    q = np.radians(hip_deg)
    _at_rest(m, d, st, {"hip_flexion_r": q}, 0.8)
    dof = int(m.joint("hip_flexion_r").dofadr[0])
    a = m.actuator("iliopsoas_r").id
    M = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(M, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    own = float(M[a, dof] * d.actuator_force[a])  # MuJoCo's part of iliopsoas' hip moment
    FT = st.fiber[T.FB_TENDON, a]
    _, grid, _, arm = OPENSIM["iliopsoas_r"]
    expected = FT * float(np.interp(q, grid, arm))
    assert abs(expected) > 5.0
    # iliopsoas is the only corrected muscle at the hip: the applied force there is its correction alone
    assert own + d.qfrc_applied[dof] == pytest.approx(expected, rel=1e-4, abs=1e-3)


def test_v2_stepper_keeps_its_sign(v4):
    """Version 2 on the same model applies F_T (r_model - dr): off OpenSim's knee moment by 2 sum F_T dr, the
    behaviour v2 and v3 shipped with (kept so their runs reproduce)."""
    m = _no_movers()
    d = mujoco.MjData(m)
    st = ThelenStepper(m, d, version=2)
    q = np.radians(-45.5)
    _at_rest(m, d, st, {"knee_angle_r": q}, 0.5)
    dof = int(m.joint("knee_angle_r").dofadr[0])
    kp = st.knee_paths
    FT = st.fiber[T.FB_TENDON]
    expected = twice_dr = 0.0
    for k, a in enumerate(kp.actuators):
        if kp.dof_adr[k] == dof:
            mus = m.actuator(int(a)).name
            _, grid, _, arm = OPENSIM[mus]
            dr = kp.at(k, q)[1]
            expected += FT[a] * float(np.interp(q, grid, arm))
            twice_dr += 2.0 * FT[a] * dr
    assert abs(twice_dr) > 0.1 * abs(expected)
    assert _muscle_moments(m, d, dof) == pytest.approx(expected - twice_dr, rel=1e-4, abs=1e-3)
    with pytest.raises(ValueError, match="version must be 2 or 4"):
        ThelenStepper(m, mujoco.MjData(m), version=3)


def test_physics_spec_and_fidelity_models_refuse_unknown_physics():
    from musclewalk.model.fidelity import physics_model

    with pytest.raises(ValueError, match="physics must be one of"):
        physics_spec("thelen_v5", load_spec())
    with pytest.raises(ValueError, match="need a Thelen physics"):
        physics_model("musclewalk")
    assert physics_model("thelen_v4").nv == 14 and physics_model("thelen").nv == 24
