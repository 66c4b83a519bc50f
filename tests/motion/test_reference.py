"""Tests for ReferenceMotion: gait events, the periodic mean cycle and its sampling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion.convert import GAIT14DOF22MUSC_COORDINATES, imitation_data_dir
from musclewalk.motion.mot import read_mot
from musclewalk.motion.reference import (
    ReferenceMotion,
    detect_heel_strikes,
    load_default,
    load_treadmill,
    mirror_coordinates,
)

CSV_DIR = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def overground() -> ReferenceMotion:
    return load_default()


@pytest.fixture(scope="module")
def treadmill() -> ReferenceMotion:
    return load_treadmill()


def _csv(name: str) -> np.ndarray:
    return np.genfromtxt(CSV_DIR / name, delimiter=",", names=True)


def test_basic_shapes_and_units(overground: ReferenceMotion) -> None:
    r = overground
    assert r.coordinate_names == GAIT14DOF22MUSC_COORDINATES
    assert r.sample_rate == pytest.approx(100.0)
    assert r.positions.shape == r.velocities.shape == (238, 17)
    assert r.time.shape == (238,)
    assert r.cycle_positions.shape == r.cycle_positions_std.shape == (100, 17)
    assert r.cycle_phase[0] == 0.0 and r.cycle_phase[-1] < 1.0
    # radians: knee flexion about -72 deg = -1.26 rad
    assert r.positions[:, r.index("knee_angle_r")].min() == pytest.approx(np.deg2rad(-72.2), abs=0.01)
    raw = read_mot(imitation_data_dir() / "subject_walk_armless_gait14dof22musc.mot")
    np.testing.assert_allclose(r.positions[:, r.index("pelvis_tx")], raw.column("pelvis_tx"))


def test_overground_cycle(overground: ReferenceMotion) -> None:
    r = overground
    assert 1.1 <= r.cycle_duration <= 1.25
    assert 1.2 <= r.forward_speed <= 1.3
    assert r.stride_length == pytest.approx(r.forward_speed * r.cycle_duration)
    assert {c.side for c in r.cycles} == {"r", "l"}  # one right cycle and one mirrored left cycle
    for c in r.cycles:
        assert 1.1 <= c.duration <= 1.2 and 1.4 <= c.stride_length <= 1.5


def test_treadmill_cycle(treadmill: ReferenceMotion) -> None:
    r = treadmill
    assert r.sample_rate == pytest.approx(60.0, rel=1e-5)
    assert 1.15 <= r.cycle_duration <= 1.3
    assert 1.0 <= r.forward_speed <= 1.25
    assert len(r.cycles) == 3


@pytest.mark.parametrize("which", ["overground", "treadmill"])
def test_periodic_sampling(which: str, request: pytest.FixtureRequest) -> None:
    r: ReferenceMotion = request.getfixturevalue(which)
    p0, v0 = r.sample(0.0)
    p1, v1 = r.sample(1.0)
    assert p0.shape == v0.shape == (17,)
    np.testing.assert_array_equal(p0, p1)
    np.testing.assert_array_equal(v0, v1)
    p2, v2 = r.sample(np.array([-1.0, 3.0, 0.25, 1.25]))
    np.testing.assert_allclose(p2[0], p0)
    np.testing.assert_allclose(p2[1], p0)
    np.testing.assert_allclose(p2[2], p2[3], atol=1e-12)
    assert r.sample(0.0)[0][r.index("pelvis_tx")] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("which", ["overground", "treadmill"])
def test_continuous_across_wrap(which: str, request: pytest.FixtureRequest) -> None:
    r: ReferenceMotion = request.getfixturevalue(which)
    eps = 1e-7
    before, vb = r.sample(1.0 - eps)
    after, va = r.sample(1.0 + eps)
    j = r.index("pelvis_tx")
    other = [i for i in range(r.n_coords) if i != j]
    np.testing.assert_allclose(before[other], after[other], atol=1e-6)
    np.testing.assert_allclose(vb, va, atol=1e-4)  # velocities are periodic for every coordinate
    # wrapped pelvis_tx restarts at the cycle start; cumulative pelvis_tx is continuous
    assert before[j] - after[j] == pytest.approx(r.stride_length, abs=1e-5)
    cb, _ = r.sample(1.0 - eps, cumulative=True)
    ca, _ = r.sample(1.0 + eps, cumulative=True)
    np.testing.assert_allclose(cb, ca, atol=1e-6)
    # second derivative continuity: velocity slopes on both sides agree
    h, e = 1e-6, 1e-9
    acc_b = (r.sample(1.0 - e)[1] - r.sample(1.0 - e - h)[1]) / h
    acc_a = (r.sample(1.0 + e + h)[1] - r.sample(1.0 + e)[1]) / h
    np.testing.assert_allclose(acc_b, acc_a, atol=1e-3 * (1.0 + np.abs(acc_a).max()))


@pytest.mark.parametrize("which", ["overground", "treadmill"])
def test_velocities_match_finite_differences(which: str, request: pytest.FixtureRequest) -> None:
    r: ReferenceMotion = request.getfixturevalue(which)
    phase = np.linspace(-0.3, 1.7, 401)
    h = 1e-6
    _, vel = r.sample(phase, cumulative=True)
    fd = (r.sample(phase + h, cumulative=True)[0] - r.sample(phase - h, cumulative=True)[0]) / (2 * h)
    fd /= r.cycle_duration
    np.testing.assert_allclose(vel, fd, atol=1e-5 * (1 + np.abs(vel).max()))
    # via sample_at_time, which tracks beyond the end of the recording
    t = np.linspace(0.0, 5.0 * r.duration, 300)
    pos_t, vel_t = r.sample_at_time(t, phase_offset=0.3)
    dt = 1e-6
    fd_t = (r.sample_at_time(t + dt, phase_offset=0.3)[0] - r.sample_at_time(t - dt, phase_offset=0.3)[0])
    fd_t /= 2 * dt
    np.testing.assert_allclose(vel_t, fd_t, atol=1e-4 * (1 + np.abs(vel_t).max()))
    j = r.index("pelvis_tx")
    assert (pos_t[-1, j] - pos_t[0, j]) / (t[-1] - t[0]) == pytest.approx(r.forward_speed, rel=0.02)
    # mean forward speed over a cycle is the reported forward speed
    v_cycle = r.cycle_velocities[:, j]
    assert v_cycle.mean() == pytest.approx(r.forward_speed, rel=1e-3)


def test_recording_velocities_are_central_differences(overground: ReferenceMotion) -> None:
    r = overground
    k = r.index("hip_flexion_r")
    i = 100
    fd = (r.positions[i + 1, k] - r.positions[i - 1, k]) / (r.time[i + 1] - r.time[i - 1])
    assert r.velocities[i, k] == pytest.approx(fd, rel=1e-9)


def test_mean_cycle_matches_reference_csv(overground: ReferenceMotion) -> None:
    ref = _csv("subject_walk_armless_mean_cycle.csv")
    r = overground
    knee = np.rad2deg(r.cycle_positions[:, r.index("knee_angle_r")])
    peak_csv = -ref["knee_angle_r"].min()
    assert peak_csv == pytest.approx(72.4, abs=0.1)
    assert abs(-knee.min() - peak_csv) < 3.0
    assert abs(np.argmin(knee) - np.argmin(ref["knee_angle_r"])) <= 2  # peak timing, % of cycle
    # whole-cycle agreement for the joint angles (deg)
    for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "knee_angle_l",
              "pelvis_tilt", "pelvis_list", "pelvis_rotation", "lumbar_extension"):
        ours = np.rad2deg(r.cycle_positions[:, r.index(c)])
        rms = float(np.sqrt(np.mean((ours - ref[c][:100]) ** 2)))
        assert rms < 1.5, (c, rms)
    np.testing.assert_allclose(r.cycle_positions[:, r.index("pelvis_ty")], ref["pelvis_ty_m"][:100],
                               atol=0.005)
    np.testing.assert_allclose(r.cycle_velocities[:, r.index("pelvis_tx")], ref["pelvis_v_fwd_mps"][:100],
                               atol=0.05)


def test_treadmill_mean_cycle_matches_reference_csv(treadmill: ReferenceMotion) -> None:
    ref = _csv("subject01_walk1_mean_cycle.csv")
    knee = np.rad2deg(treadmill.cycle_positions[:, treadmill.index("knee_angle_r")])
    assert abs(knee.min() - ref["knee_angle_r"].min()) < 3.0
    np.testing.assert_allclose(treadmill.cycle_velocities[:, treadmill.index("pelvis_tx")],
                               ref["pelvis_v_fwd_mps"][:100], atol=0.08)


def test_detect_heel_strikes_synthetic() -> None:
    # knee flexion (deg): a swing peak of 65 deg every 1.1 s, minimum 0.25 s after each peak
    t = np.arange(0.0, 4.0, 0.01)
    period = 1.1
    phase = (t % period) / period
    flex = 35.0 + 30.0 * np.cos(2 * np.pi * (phase - 0.2))
    events = detect_heel_strikes(t, np.deg2rad(flex), window=0.6)
    # minimum at phase 0.7 of each period
    expected = 0.2 * period + 0.5 * period + period * np.arange(3)
    np.testing.assert_allclose(events, expected, atol=2e-3)
    # peaks below threshold: no events
    assert detect_heel_strikes(t, np.deg2rad(flex * 0.5)).size == 0


def test_mirror_is_an_involution() -> None:
    names = GAIT14DOF22MUSC_COORDINATES
    q = np.random.default_rng(1).normal(size=(5, len(names)))
    m = mirror_coordinates(names, q)
    np.testing.assert_allclose(mirror_coordinates(names, m), q)
    assert m[0, names.index("knee_angle_r")] == q[0, names.index("knee_angle_l")]
    assert m[0, names.index("pelvis_list")] == -q[0, names.index("pelvis_list")]
    assert m[0, names.index("pelvis_tx")] == q[0, names.index("pelvis_tx")]
    with pytest.raises(ValueError):
        mirror_coordinates(("knee_angle_r",), q[:, :1])


def test_right_only_option() -> None:
    path = imitation_data_dir() / "subject01_walk1_gait14dof22musc.mot"
    r = ReferenceMotion.from_mot(path, mirror_left=False, n_phase=50)
    assert {c.side for c in r.cycles} == {"r"} and r.n_phase == 50
    assert 1.0 <= r.forward_speed <= 1.25


def test_too_short_recording_raises() -> None:
    table = read_mot(imitation_data_dir() / "subject01_walk1_gait14dof22musc.mot")
    short = table.with_data(table.data[:40])
    with pytest.raises(ValueError, match="no complete gait cycle"):
        ReferenceMotion.from_table(short)


def test_arrays_are_read_only(overground: ReferenceMotion) -> None:
    with pytest.raises(ValueError):
        overground.positions[0, 0] = 1.0
    with pytest.raises(ValueError):
        overground.cycle_positions[0, 0] = 1.0
