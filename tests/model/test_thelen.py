"""v2's muscles (musclewalk.model.thelen, ThelenStepper): Thelen2003 curves by hand, exact activation against an
ODE solver and OpenSim, the elastic-tendon equilibrium, and isometric forces and moments against OpenSim 4.6
(tests/data/gait14dof22musc_isometric.csv, gait14dof22musc_activation_step.csv)."""

import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from musclewalk.model import thelen as T
from musclewalk.model.assets import load_model
from musclewalk.model.fidelity import isometric_points, physics_model, step_response, summarise
from musclewalk.model.muscle import thelen_active_fl, thelen_fv, thelen_passive_fl
from musclewalk.model.simulate import random_excitation, simulate, standing_state
from musclewalk.model.stepping import ThelenStepper, make_stepper

from ._helpers import DATA


@pytest.fixture(scope="module")
def stepped():
    m = load_model()
    d = mujoco.MjData(m)
    return m, d, ThelenStepper(m, d)


# ------------------------------------------------------------------------------------------------ curves


@pytest.mark.parametrize("e0", [0.033, 0.049, 0.1])
def test_tendon_curve_by_hand(e0):
    e_toe = 99 * e0 * math.exp(3) / (166 * math.exp(3) - 67)
    assert e_toe == pytest.approx(0.609 * e0, rel=1e-3)  # the paper's rounded toe strain
    assert T.tendon_force(e0, e0)[0] == pytest.approx(1.0, abs=1e-12)  # F0 at FmaxTendonStrain
    assert T.tendon_force(e_toe, e0)[0] == pytest.approx(0.33, abs=1e-12)
    assert T.tendon_force(0.0, e0) == (0.0, 0.0) and T.tendon_force(-0.01, e0) == (0.0, 0.0)
    # C1 at the toe: the exponential's slope there equals the linear part's 0.67 / (e0 - e_toe)
    below = T.tendon_force(e_toe * (1 - 1e-9), e0)[1]
    assert below == pytest.approx(0.67 / (e0 - e_toe), rel=1e-6)
    assert T.tendon_force(0.5 * e_toe, e0)[0] == pytest.approx(0.33 / (math.exp(3) - 1) * (math.exp(1.5) - 1))


def test_fibre_curves_equal_the_builders_thelen_curves():
    """Two implementations: the compiled ones here and the vectorised ones the rigid-tendon fit uses."""
    for lN in np.linspace(0.3, 1.9, 33):
        assert T.active_force_length(lN, 0.45)[0] == pytest.approx(float(thelen_active_fl(lN, 0.45)), rel=1e-12)
        assert T.passive_force_length(lN, 0.6, 5.0)[0] == pytest.approx(float(thelen_passive_fl(lN, 0.6, 5.0)),
                                                                         rel=1e-12, abs=1e-15)
    for w in np.linspace(-0.99, 0.18, 27):  # below the eccentric extrapolation threshold (w < 0.1886)
        assert T.force_velocity(w, 0.25, 1.4, 0.95)[0] == pytest.approx(float(thelen_fv(w, 0.25, 1.4)), rel=1e-12)


def test_force_velocity_by_hand_and_its_extrapolation():
    fv = lambda w: T.force_velocity(w, 0.25, 1.4, 0.95)  # noqa: E731
    assert fv(0.0)[0] == 1.0 and fv(-1.0)[0] == 0.0
    assert fv(-0.5)[0] == pytest.approx(0.5 / 3.0)  # (1 + w) / (1 - w / Af)
    assert fv(0.1)[0] == pytest.approx(1.8 / 1.4)   # c = 1: (c Flen + Flen - 1) / (Flen - 1 + c)
    assert fv(-1.0)[1] == pytest.approx(0.2)        # Af / (1 + Af), and linear below
    assert fv(-2.0)[0] == pytest.approx(-0.2)
    # the threshold 0.95 Flen = 1.33 is reached at c = (Flen - 1)(1.33 - 1) / (Flen - 1.33), then linear
    w_th = 0.4 * 0.33 / 0.07 / 10.0
    assert fv(w_th)[0] == pytest.approx(1.33, rel=1e-12)
    s = fv(w_th + 1e-9)[1]
    assert fv(w_th + 1.0)[0] == pytest.approx(1.33 + s, rel=1e-9)
    for w in (-1.5, -0.7, -0.2, 0.05, 0.15, 0.5, 2.0):  # derivatives against central differences
        h = 1e-7
        assert fv(w)[1] == pytest.approx((fv(w + h)[0] - fv(w - h)[0]) / (2 * h), rel=1e-5)


# ------------------------------------------------------------------------------------------------ activation


@pytest.mark.parametrize("a0,u", [(0.01, 1.0), (0.2, 0.7), (0.9, 0.95), (1.0, 0.0), (0.5, 0.1), (0.3, 0.3),
                                  (0.05, 0.0)])
def test_activation_step_is_the_exact_solution(a0, u):
    ta, td, amin, h = 0.01, 0.04, 0.01, 0.005

    def rhs(_t, a):
        tau = ta * (0.5 + 1.5 * a[0]) if u > a[0] else td / (0.5 + 1.5 * a[0])
        return [(u - a[0]) / tau]

    ref = solve_ivp(rhs, (0, h), [a0], rtol=1e-12, atol=1e-14).y[0, -1]
    assert T.activation_step(a0, u, h, ta, td, amin) == pytest.approx(max(ref, amin), abs=1e-10)
    # one step of 2h equals two of h (exact, not Euler)
    two = T.activation_step(T.activation_step(a0, u, h, ta, td, amin), u, h, ta, td, amin)
    assert T.activation_step(a0, u, 2 * h, ta, td, amin) == pytest.approx(two, abs=1e-10)


def test_activation_stays_in_its_range():
    assert T.activation_step(0.0, 0.0, 0.005, 0.01, 0.04, 0.01) == 0.01  # clamped at the minimum
    assert T.activation_step(0.02, 0.0, 10.0, 0.01, 0.04, 0.01) == 0.01
    assert T.activation_step(0.5, 2.0, 10.0, 0.01, 0.04, 0.01) == pytest.approx(1.0)  # u clipped to 1


def test_step_response_matches_opensim(stepped):
    m, _, _ = stepped
    rows = step_response(load_model(), DATA / "gait14dof22musc_activation_step.csv")
    assert len(rows) == 11
    for r in rows:
        assert r.activation_rmse <= 0.01
        assert abs(r.t50_on - r.t50_on_opensim) <= 0.5e-3
        assert abs(r.t50_off - r.t50_off_opensim) <= 0.5e-3
        assert r.force_rmse <= 0.02 * r.max_isometric_force


# ------------------------------------------------------------------------------------------------ fibre


def _independent_residual(l, lmt, a, lprev, h, p):
    """F_T - F_M cos(alpha) written again from the muscle module's curves (numpy)."""
    x = math.sqrt(l * l - p[T.TP_HEIGHT] ** 2)
    cos = x / l
    e0 = p[T.TP_E0T]
    e_toe = 99 * e0 * math.exp(3) / (166 * math.exp(3) - 67)
    e = (lmt - x) / p[T.TP_LTS] - 1
    fse = (0.67 / (e0 - e_toe) * (e - e_toe) + 0.33 if e > e_toe else
           0.33 / (math.exp(3) - 1) * (math.exp(3 * e / e_toe) - 1) if e > 0 else 0.0)
    lN = l / p[T.TP_LOPT]
    w = 0.0 if h == 0 else (l - lprev) / h / ((0.25 + 0.75 * a) * p[T.TP_VMAX])
    fv = 1.0 if h == 0 else float(thelen_fv(w, p[T.TP_AF], p[T.TP_FLEN]))
    fm = a * float(thelen_active_fl(lN, p[T.TP_KACT])) * fv + float(thelen_passive_fl(lN, p[T.TP_E0M], p[T.TP_KPE]))
    return p[T.TP_F0] * (fse - fm * cos)


def test_fibre_solve_satisfies_the_equilibrium(stepped):
    m, _, st = stepped
    rng = np.random.default_rng(0)
    for i in range(11):
        p = st.thelen[i]
        for _ in range(20):
            lmt = p[T.TP_LTS] + p[T.TP_LOPT] * rng.uniform(0.7, 1.4)
            a = rng.uniform(0.01, 1.0)
            l_static = T.solve_fiber(lmt, a, 0.0, 0.0, p, p[T.TP_LOPT])[0]
            assert _independent_residual(l_static, lmt, a, 0.0, 0.0, p) == pytest.approx(0.0, abs=1e-4 * p[T.TP_F0])
            lprev = l_static * rng.uniform(0.97, 1.03)
            l, ft = T.solve_fiber(lmt, a, lprev, 0.005, p, lprev)[:2]
            w = (l - lprev) / 0.005 / ((0.25 + 0.75 * a) * p[T.TP_VMAX])
            if -1 < w < 0.18:  # where thelen_fv is Thelen's own curve (no extrapolation)
                assert _independent_residual(l, lmt, a, lprev, 0.005, p) == pytest.approx(0.0, abs=1e-4 * p[T.TP_F0])


def test_backward_euler_settles_on_the_static_equilibrium(stepped):
    _, _, st = stepped
    p = st.thelen[9]  # soleus: the longest, most compliant tendon
    lmt = p[T.TP_LTS] * 1.02 + p[T.TP_LOPT]
    l_static, f_static = T.solve_fiber(lmt, 1.0, 0.0, 0.0, p, p[T.TP_LOPT])[:2]
    l = 1.3 * p[T.TP_LOPT]
    for _ in range(400):
        l, f = T.solve_fiber(lmt, 1.0, l, 0.005, p, l)[:2]
    assert l == pytest.approx(l_static, rel=1e-5) and f == pytest.approx(f_static, rel=1e-5)


def test_slack_path_gives_no_force(stepped):
    _, _, st = stepped
    p = st.thelen[2]
    l, ft = T.solve_fiber(0.5 * p[T.TP_LTS], 1.0, 0.0, 0.0, p, p[T.TP_LOPT])[:2]
    assert ft == 0.0 and l == p[T.TP_LMIN]


# ------------------------------------------------------------------------------------------------ against OpenSim


@pytest.fixture(scope="module")
def isometric():
    """v4's physics: the moments the stepper applies match OpenSim's (v2's knee does not: see below)."""
    return isometric_points(physics_model("thelen_v4"), DATA / "gait14dof22musc_isometric.csv", "thelen_v4")


@pytest.fixture(scope="module")
def isometric_v2():
    return isometric_points(load_model(), DATA / "gait14dof22musc_isometric.csv")


def test_muscle_model_alone_reproduces_opensims_equilibrium():
    """At OpenSim's own musculotendon lengths the static equilibrium gives OpenSim's tendon force."""
    import csv

    m = load_model()
    prm = T.thelen_parameters(m)
    names = [m.actuator(i).name for i in range(m.nu)]
    with open(DATA / "gait14dof22musc_isometric.csv") as f:
        for r in csv.DictReader(f):
            p = prm[names.index(r["muscle"])]
            l, ft = T.solve_fiber(float(r["mtu_length_m"]), float(r["activation"]), 0.0, 0.0, p, p[T.TP_LOPT])[:2]
            assert ft == pytest.approx(float(r["tendon_force_N"]), abs=2e-4 * p[T.TP_F0])
            assert l == pytest.approx(float(r["fiber_length_m"]), abs=2e-5)


def test_tendon_forces_within_3_percent_of_f0(isometric):
    """Over the walking range of every swept coordinate, at activation 1 and at the minimum."""
    summary = summarise(isometric)
    assert len(summary) == 8
    assert max(s.worst_force for s in summary) <= 0.03


@pytest.mark.parametrize("coordinate", ["hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_adduction_r"])
def test_isometric_moments_within_5_percent(isometric, coordinate):
    rows = {s.activation: s for s in summarise(isometric) if s.coordinate == coordinate}
    assert rows[1.0].worst_relative <= 0.05
    assert rows[0.01].worst_absolute <= max(3.0, 0.1 * rows[0.01].peak_opensim)


def test_v2_applies_the_knee_correction_with_the_wrong_sign(isometric_v2):
    """v2's knee moment, as its stepper applies it, is off OpenSim's by up to half at full activation (its paths
    predict OpenSim's: the correction's moment had the wrong sign); its other coordinates are within 1 %. Kept so
    v2 and v3 runs reproduce; v4 is within 0.5 % everywhere."""
    rows = {(s.coordinate, s.activation): s for s in summarise(isometric_v2)}
    assert rows[("knee_angle_r", 1.0)].worst_relative > 0.3
    assert max(abs(p.path_moment - p.opensim_moment) for p in isometric_v2 if p.coordinate == "knee_angle_r") < 2.0
    for c in ("hip_flexion_r", "ankle_angle_r", "hip_adduction_r"):
        assert rows[(c, 1.0)].worst_relative <= 0.01


def test_v4_moments_within_half_a_percent(isometric):
    assert max(s.worst_relative for s in summarise(isometric) if not math.isnan(s.worst_relative)) <= 0.005
    assert max(s.worst_absolute for s in summarise(isometric)) <= 1.0


def test_the_ankle_is_no_longer_rigid_tendon(isometric):
    """The issue's numbers: plantarflexion at -40 deg about -23 N m (rigid tendons gave about -222), passive
    moment at +20 deg about -44 N m (rigid: -309)."""
    at = {(round(math.degrees(p.value)), p.activation): p for p in isometric if p.coordinate == "ankle_angle_r"}
    assert at[(-40, 1.0)].moment == pytest.approx(-23.0, abs=1.5)
    assert at[(20, 0.01)].moment == pytest.approx(-44.1, abs=1.5)


def test_v2_geometry_matches_opensim_off_its_calibration_poses():
    """The knee path correction is calibrated with the other coordinates at 0; on OpenSim's hip x knee and
    knee x ankle grids (bi-articular muscles) and over every coordinate's full range it holds to < 1 mm, where
    MuJoCo's tendons alone are 3-4.3 mm off at the knee (tests/model/test_opensim_curves.py bounds those)."""
    from musclewalk.model.fidelity import moment_arms_1d, moment_arms_2d
    from musclewalk.model.paths import KneePaths

    m = load_model()
    paths = KneePaths(m)
    assert sorted(m.actuator(int(a)).name for a in paths.actuators) == sorted(
        f"{x}_{s}" for x in ("hamstrings", "bifemsh", "rect_fem", "vasti", "gastroc") for s in "rl")
    two = moment_arms_2d(m, DATA / "gait14dof22musc_moment_arms_2d.csv", paths)
    assert len(two) == 3
    for g in two:
        assert g.length_rmse <= 0.5e-3 and max(g.moment_arm_rmse) <= 1e-3, g
    full = {"hip_flexion": (-30, 90), "knee_angle": (-120, 10), "ankle_angle": (-40, 20), "hip_adduction": (-30, 20)}
    one = moment_arms_1d(m, DATA / "gait14dof22musc_mtu_curves.csv", full, paths)
    assert len(one) == 40
    assert max(max(g.length_rmse, g.moment_arm_rmse[0]) for g in one) <= 1e-3


def test_v2_knee_correction_reaches_the_knee(stepped):
    """v2's stepper: at rest after a reset the knee's applied force is exactly its correction, -F_T dr summed
    over the corrected muscles (the damping compensation is D qvel = 0). That sign is v2's error, kept so its
    runs reproduce (v4 applies +F_T dr: tests/model/test_paths.py checks both against OpenSim)."""
    m, d, st = stepped
    standing_state(m, d)
    d.act[:] = 0.6
    st.forward()
    kp = st.knee_paths
    expected = np.zeros(m.nv)
    for k, a in enumerate(kp.actuators):
        dr = kp.at(k, float(d.qpos[kp.qpos_adr[k]]))[1]
        expected[kp.dof_adr[k]] -= st.fiber[T.FB_TENDON, a] * dr
    assert np.count_nonzero(expected) == 2 and np.max(np.abs(expected)) > 1.0  # N m: both knees, not nothing
    np.testing.assert_allclose(d.qfrc_applied, expected, atol=1e-9)


# ------------------------------------------------------------------------------------------------ the stepper


def test_stepper_bookkeeping(stepped):
    m, d, st = stepped
    standing_state(m, d)
    d.act[:] = 0.2
    st.forward()
    rng = np.random.default_rng(3)
    for _ in range(30):
        u = rng.uniform(0, 1, m.nu)
        d.ctrl[:] = u
        a_before = d.act.copy()
        st.step(2)
        st.prepare()
        mujoco.mj_fwdActuation(m, d)
        # the activation followed the exact law over both steps
        for i in range(m.nu):
            p = st.thelen[i]
            a = T.activation_step(T.activation_step(a_before[i], u[i], 0.005, p[T.TP_TAU_A], p[T.TP_TAU_D],
                                                    p[T.TP_AMIN]), u[i], 0.005, p[T.TP_TAU_A], p[T.TP_TAU_D],
                                  p[T.TP_AMIN])
            assert d.act[i] == pytest.approx(a, abs=1e-12)
        np.testing.assert_allclose(-d.actuator_force, st.fiber[T.FB_TENDON], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(st.fiber[T.FB_FORCE] * st.fiber[T.FB_COS], st.fiber[T.FB_TENDON], rtol=1e-9)
        np.testing.assert_allclose(st.fiber[T.FB_VELOCITY],
                                   (st.fiber[T.FB_LENGTH] - st.fiber[T.FB_PREV]) / 0.005, rtol=1e-9, atol=1e-12)


def test_random_excitation_is_stable_and_feet_stay_up():
    m = load_model()
    d = mujoco.MjData(m)
    st = ThelenStepper(m, d)
    for seed in range(3):
        standing_state(m, d)
        log = simulate(m, d, random_excitation(m.nu, seed), 4.0, stepper=st)
        assert log.warnings == 0
        assert log.max_penetration(0.6) <= 0.01
        assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(st.fiber))


def test_old_models_are_refused_by_name():
    spec = mujoco.MjSpec.from_file(str(load_model.__globals__["model_path"]("gait14dof22musc")))
    for n in list(spec.numerics):
        if n.name.startswith("opensim_thelen_"):
            spec.delete(n)
    m = spec.compile()
    with pytest.raises(KeyError, match="opensim_thelen_abd_r"):
        ThelenStepper(m, mujoco.MjData(m))


def test_joint_bounds_are_the_musculotendon_stiffness_over_a_step():
    """The implicit joint terms equal, by finite differences of the fibre solve, the discrete-time stiffness of
    each musculotendon over one step (tendon in series with the fibre's elasticity and its damping over h):
    ``h D_j + h^2 K_j = h^2 sum_i (dF_T/dl_MT)_i m_ij^2`` (where no active stiffness is clipped)."""
    from musclewalk.model import muscle_kernels as K

    m = load_model()
    d = mujoco.MjData(m)
    st = ThelenStepper(m, d)
    standing_state(m, d)
    d.act[:] = 0.5
    d.ctrl[:] = 0.5  # no activation change: the bound is the stiffness at this activation
    st.forward()
    st.step(3)
    st.prepare()
    h = m.opt.timestep
    moment = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    kp = st.knee_paths  # OpenSim's knee paths: length and knee moment arm corrections
    dlen = np.zeros(m.nu)
    for k, a in enumerate(kp.actuators):
        dl, dr = kp.at(k, float(d.qpos[kp.qpos_adr[k]]))
        dlen[a] = dl
        moment[a, kp.dof_adr[k]] += dr
    expected = np.zeros(m.nv)
    checked = 0
    for i in range(m.nu):
        p = st.thelen[i]
        kT, kfa, kfp, cf = (st.fiber[r, i] for r in (T.FB_KT, T.FB_KFA, T.FB_KFP, T.FB_CF))
        ks = kT * (kfa + kfp + cf) / (kT + kfa + kfp + cf)  # the series stiffness the kernel applies
        expected += ks * moment[i] ** 2
        lmt = float(d.actuator_length[i]) + dlen[i]
        lprev, l = float(st.fiber[T.FB_PREV, i]), float(st.fiber[T.FB_LENGTH, i])
        if l / p[T.TP_LOPT] < 0.98:  # ascending limb: the active stiffness is not clipped
            eps = 1e-7
            ft = [T.solve_fiber(lmt + s_ * eps, 0.5, lprev, h, p, l)[1] for s_ in (1, -1)]
            assert ks == pytest.approx((ft[0] - ft[1]) / (2 * eps), rel=0.02), m.actuator(i).name
            checked += 1
    assert checked >= 6
    got = h * st.state[K.S_DAMPING] + h * h * st.state[K.S_STIFFNESS]
    np.testing.assert_allclose(got, h * h * expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("physics", ["thelen", "thelen_v4"])
def test_passive_drop_collapses_as_opensims(physics):
    """Standing at activation 0.05 with no excitation, the model collapses as OpenSim 4.6's passive drop does
    (assets/musculoskeletal/opensim_reference): pelvis at 1.0 s 0.375 m in OpenSim; v2 and v4 within 4 cm (v1's
    rigid tendons hold it at 0.52 m). A stepper whose implicit damping were too large would freeze it up."""
    import csv

    from musclewalk.model.assets import PASSIVE_DROP_CSV
    from musclewalk.model.simulate import constant_excitation

    with open(PASSIVE_DROP_CSV) as f:
        ref = {round(float(r["time"]), 2): float(r["pelvis_height_m"]) for r in csv.DictReader(f)}
    m = physics_model(physics)
    d = mujoco.MjData(m)
    st = make_stepper(physics, m, d)
    standing_state(m, d)
    d.act[:] = 0.05
    st.forward()
    log = simulate(m, d, constant_excitation(m.nu, 0.0), 1.0, stepper=st)
    assert log.warnings == 0
    assert log.pelvis_height[-1] == pytest.approx(ref[1.0], abs=0.04)
    assert np.all(d.act >= 0.01) and np.allclose(d.act, 0.01, atol=1e-3)  # deactivated to the minimum
