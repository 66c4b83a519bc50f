"""WalkConfig.phase_observation (the reference phase in the observation) and max_tracking_rmse (early
termination on tracking error)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import musclewalk.envs  # noqa: F401  (registers the ids)
from musclewalk.envs.layout import PHASE_BLOCK

ENV = "musclewalk/Walk2D-v2"


def _roll(env, steps, seed=3):
    obs, info = env.reset(seed=seed)
    out, infos = [obs], [info]
    rng = np.random.default_rng(0)
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(rng.uniform(0, 1, env.action_space.shape).astype(np.float32))
        out.append(obs)
        infos.append(info)
        if term or trunc:
            break
    return np.array(out), infos


def test_phase_block_is_sin_cos_of_the_reference_phase_and_leaves_the_rest_unchanged():
    plain = gym.make(ENV, init="reference")
    phased = gym.make(ENV, init="reference", phase_observation=True)
    try:
        L = phased.unwrapped.observation_layout
        assert phased.observation_space.shape == (298,) and L[PHASE_BLOCK].slice == slice(296, 298)
        assert phased.unwrapped.observation_structure[PHASE_BLOCK] == 2
        assert L.names[:-1] == plain.unwrapped.observation_layout.names
        a, _ = _roll(plain, 30)
        b, infos = _roll(phased, 30)
        np.testing.assert_array_equal(b[:, :296], a)  # same physics, same numbers
        phase = np.array([i["phase"] for i in infos])
        np.testing.assert_allclose(b[:, 296], np.sin(2 * math.pi * phase), atol=1e-6)
        np.testing.assert_allclose(b[:, 297], np.cos(2 * math.pi * phase), atol=1e-6)
        # the phase advances by dt / cycle_duration per step
        u = phased.unwrapped
        obs, _ = phased.reset(seed=0, options={"phase": 0.25})
        assert obs[296] == pytest.approx(1.0, abs=1e-6) and obs[297] == pytest.approx(0.0, abs=1e-6)
        obs, *_ = phased.step(np.zeros(22, np.float32))
        step = 2 * math.pi * (0.25 + u.dt / u.reference.cycle_duration)
        assert obs[296] == pytest.approx(math.sin(step), abs=1e-6)
    finally:
        plain.close()
        phased.close()


def test_max_tracking_rmse_terminates_when_the_pose_error_exceeds_it():
    loose = gym.make(ENV, init="reference", max_tracking_rmse=10.0)
    tight = gym.make(ENV, init="reference", max_tracking_rmse=1e-4)
    try:
        _, infos = _roll(loose, 20)
        assert len(infos) == 21  # 10 rad: never
        obs, info = tight.reset(seed=3)
        _, _, term, trunc, info = tight.step(np.full(22, 0.5, np.float32))
        assert math.sqrt(info["mse_pos"]) > 1e-4 and term and not trunc
    finally:
        loose.close()
        tight.close()
    with pytest.raises(ValueError, match="max_tracking_rmse"):
        gym.make(ENV, max_tracking_rmse=-1.0)


def test_a_reference_in_degrees_flagged_as_radians_is_refused(tmp_path):
    """The packaged reference written with degree values under inDegrees=no: the env refuses it, naming the
    file, a coordinate and the value, instead of resetting the knee to tens of radians."""
    import dataclasses

    from musclewalk.motion.mot import read_mot, write_mot
    from musclewalk.motion.reference import DEFAULT_OVERGROUND_FILE, imitation_data_dir

    t = read_mot(imitation_data_dir() / DEFAULT_OVERGROUND_FILE)
    assert t.in_degrees  # the file holds degrees
    bad = tmp_path / "walk_deg_as_rad.mot"
    write_mot(bad, dataclasses.replace(t, in_degrees=False))
    with pytest.raises(ValueError, match=r"walk_deg_as_rad\.mot: \w+ reaches .* outside the model's range"):
        gym.make(ENV, reference=str(bad))
    good = tmp_path / "walk.mot"
    write_mot(good, t)
    gym.make(ENV, reference=str(good)).close()  # the same motion with the right flag is accepted


def test_init_phase_fixes_every_reset_as_the_phase_option_does_one():
    """init_phase: every reset starts at that phase and, for a reset seed, from exactly the start that
    reset(seed, options={"phase": p}) gives (the reset noise drawn the same way); the option still overrides."""
    fixed = gym.make(ENV, init="reference", init_phase=0.4, reset_noise_scale=0.01)
    free = gym.make(ENV, init="reference", reset_noise_scale=0.01)
    starts = []
    for seed in (0, 1):
        obs, info = fixed.reset(seed=seed)
        ref, rinfo = free.reset(seed=seed, options={"phase": 0.4})
        assert info["phase"] == pytest.approx(0.4) and rinfo["phase"] == pytest.approx(0.4)
        np.testing.assert_array_equal(obs, ref)
        starts.append(obs)
    assert not np.array_equal(starts[0], starts[1])  # the noise differs by seed
    assert fixed.reset(seed=0, options={"phase": 0.7})[1]["phase"] == pytest.approx(0.7)
    assert free.reset(seed=0)[1]["phase"] != pytest.approx(0.4)
    with pytest.raises(ValueError, match="init_phase must be in"):
        gym.make(ENV, init="reference", init_phase=1.0)
