"""Demonstrations and behaviour cloning (musclewalk.training.demonstrations): hand-derived action inverses and
returns, the file contract, and a tiny cloning run on the committed reflex walker."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from musclewalk.envs.make import ExcitationAction, make_env
from musclewalk.training import demonstrations as demo
from tests.training._helpers import tiny_config

REFLEX = "assets/controllers/reflex_2d_1.25_v2.json"


def test_inverse_action_undoes_the_excitation_mapping():
    u = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(demo.inverse_action(u, "clip"), [-1.0, -0.5, 0.0, 0.5, 1.0])
    a = demo.inverse_action(u, "tanh")
    assert a[3] == pytest.approx(math.atanh(0.5), rel=1e-6) and a[2] == 0.0
    assert a[4] == pytest.approx(5.0, rel=1e-4) and a[0] == pytest.approx(-5.0, rel=1e-4)  # within the bound
    env = make_env("musclewalk/Walk2D-v2", action_transform="tanh")
    assert isinstance(env, ExcitationAction)
    np.testing.assert_allclose(env.action(a[1:4]), u[1:4], atol=1e-6)
    with pytest.raises(ValueError, match="transform"):
        demo.inverse_action(u, "sigmoid")


def test_discounted_returns_by_hand():
    # G2 = 3, G1 = 2 + 0.5 * 3 = 3.5, G0 = 1 + 0.5 * 3.5 = 2.75
    np.testing.assert_allclose(demo.discounted_returns(np.array([1.0, 2.0, 3.0]), 0.5), [2.75, 3.5, 3.0])


def _demos(n_eps=2, steps=3, obs_dim=4, nu=2):
    n = n_eps * steps
    return demo.Demonstrations(np.arange(n * obs_dim, dtype=np.float32).reshape(n, obs_dim),
                               np.zeros((n, nu), np.float32), np.ones(n, np.float32),
                               np.full(n_eps, steps, np.int64), np.full(n_eps, 1.2), np.arange(n_eps, dtype=np.int64))


def test_demonstrations_file_round_trip_and_errors(tmp_path):
    d = _demos()
    path = d.save(tmp_path / "d.npz")
    back = demo.Demonstrations.load(path, obs_dim=4, nu=2)
    np.testing.assert_array_equal(back.observations, d.observations)
    assert back.n_steps == 6 and not list(tmp_path.glob(".*"))  # no temp file left behind
    with pytest.raises(ValueError, match=r"d\.npz.*entries, the env has 298"):
        demo.Demonstrations.load(path, obs_dim=298)
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ValueError, match=r"cut\.npz"):
        demo.Demonstrations.load(cut)
    with pytest.raises(ValueError, match="episode_lengths"):
        demo.Demonstrations(d.observations, d.actions[:5], d.returns, d.episode_lengths, d.speeds, d.rounds)
    assert d.last_round == 1 and back.rounds.tolist() == [0, 1]


def test_demonstrator_spec_is_checked(tmp_path):
    with pytest.raises(ValueError, match="reflex:PATH"):
        demo.parse_demonstrator("expert.json")
    with pytest.raises(FileNotFoundError, match="no-such.json"):
        demo.parse_demonstrator("reflex:no-such.json")
    with pytest.raises(ValueError, match="demonstrations"):
        tiny_config(demonstrations="expert:x.json")


@pytest.mark.slow
def test_cloning_fits_the_reflex_walker(tmp_path):
    """A tiny run with demonstrations: the cached demonstrations answer the env's observations, cloning cuts the
    action error, and the cloned policy's mean action is near the demonstrated one."""
    from musclewalk.training.run import load_run
    from musclewalk.training.train import train

    cfg = tiny_config(env_id="musclewalk/Walk2D-v2", demonstrations=f"reflex:{REFLEX}", demo_episodes=2,
                      max_episode_steps=40, bc_epochs=40, dagger_rounds=1, total_timesteps=64, checkpoint_freq=64,
                      env_kwargs={"init": "reference", "phase_observation": True, "init_activation": 0.05})
    run = train(cfg, tmp_path / "run").run_dir
    bc = json.loads((run / demo.BC_FILE).read_text())
    d = demo.Demonstrations.load(run / demo.DEMO_FILE, obs_dim=298, nu=22)
    first, last = bc["rounds"][0], bc["rounds"][-1]
    assert first["samples"] == 80 and first["episodes"] == 2 and len(bc["rounds"]) == 2  # cloning + 1 DAgger
    assert first["action_mse_last"] < 0.25 * first["action_mse_first"]
    assert bc["samples"] == d.n_steps == 80 + int(d.episode_lengths[2:].sum())
    assert last["episodes"] == 4 and 1 <= last["learner_mean_episode_steps"] <= 40
    assert d.rounds.tolist() == [0, 0, 1, 1] and d.last_round == 1
    assert np.all(d.actions >= -1) and np.all(d.actions <= 1)
    # the demonstrations are the reflex controller's: replaying the first episode's actions reproduces it
    env = make_env("musclewalk/Walk2D-v2", cfg.env_kwargs, max_episode_steps=40)
    obs, _ = env.reset(seed=cfg.seed, options={"phase": 0.0})
    np.testing.assert_allclose(obs, d.observations[0], rtol=0, atol=0)
    for k in range(5):
        obs, *_ = env.step(d.actions[k])
    np.testing.assert_allclose(obs, d.observations[5], rtol=1e-5, atol=1e-5)
    env.close()
    assert load_run(run).model.num_timesteps == 64


def test_collect_reflex_keeps_a_fixed_start_phase():
    """With init_phase in the run's env kwargs the demonstrations start from that phase, perturbed per reset seed
    (seed + e), instead of phases spread over the cycle: episode e's first observation is the env's start at
    reset(seed + e) with the phase option."""
    kw = {"init_phase": 0.4, "reset_noise_scale": 0.01}
    d = demo.collect_reflex(REFLEX, "musclewalk/Walk2D-v2", kw, action_transform="clip", episodes=2, max_steps=3,
                            gamma=0.99, seed=5)
    assert d.episode_lengths.tolist() == [3, 3]
    env = make_env("musclewalk/Walk2D-v2", {"init": "reference", "init_activation": 0.05, **kw},
                   max_episode_steps=3)
    for e in range(2):
        obs, info = env.reset(seed=5 + e, options={"phase": 0.4})
        np.testing.assert_array_equal(obs, d.observations[3 * e])
    spread = demo.collect_reflex(REFLEX, "musclewalk/Walk2D-v2", {"reset_noise_scale": 0.01},
                                 action_transform="clip", episodes=2, max_steps=3, gamma=0.99, seed=5)
    assert not np.array_equal(spread.observations[3], d.observations[3])  # phase 0.5 there
    env.close()


class _Killed(BaseException):
    """A kill -9 stand-in: raised inside DAgger, with the run's clean-up switched off."""


def _dagger_config(**kw: object):
    base = {"env_id": "musclewalk/Walk2D-v2", "demonstrations": f"reflex:{REFLEX}", "demo_episodes": 2,
            "max_episode_steps": 20, "bc_epochs": 6, "dagger_epochs": 3, "dagger_rounds": 2, "total_timesteps": 64,
            "checkpoint_freq": 64,
            "env_kwargs": {"init": "reference", "phase_observation": True, "init_activation": 0.05}}
    return tiny_config(**{**base, **kw})


@pytest.mark.slow
@pytest.mark.parametrize("killed_in", ["collect", "fit"])
def test_a_run_killed_during_dagger_goes_on_as_if_it_had_not_stopped(tmp_path, monkeypatch, killed_in):
    """Killed while round 2 collects (the learner of round 1 saved) or while round 2's labels are fitted (its
    labels saved, its learner not): the resumed run restores round 1's learner, collects round 2 again from the
    same random state and ends with the uninterrupted run's aggregate and weights, bit for bit. A fresh fit on
    the aggregate (what a restart did before the learner was saved) would not: its figures differ."""
    import torch

    from musclewalk.training import train as train_mod
    from musclewalk.training.run import load_run

    whole = train_mod.train(_dagger_config(), tmp_path / "whole").run_dir

    real_collect, real_fit = demo.collect_reflex, demo.behaviour_clone

    def collect(*a, **k):
        if killed_in == "collect" and k.get("round_index") == 2:
            raise _Killed
        return real_collect(*a, **k)

    def fit(model, demos, **k):
        if killed_in == "fit" and demos.last_round == 2:
            raise _Killed
        return real_fit(model, demos, **k)

    monkeypatch.setattr(demo, "collect_reflex", collect)
    monkeypatch.setattr(demo, "behaviour_clone", fit)
    monkeypatch.setattr(train_mod, "_discard_start", lambda run, created: None)
    with pytest.raises(_Killed):
        train_mod.train(_dagger_config(), tmp_path / "killed")
    killed = tmp_path / "killed"
    left = demo.Demonstrations.load(killed / demo.DEMO_FILE)
    assert left.last_round == (1 if killed_in == "collect" else 2)
    assert torch.load(killed / demo.LEARNER_FILE, weights_only=True)["round"] == 1
    monkeypatch.setattr(demo, "collect_reflex", real_collect)
    monkeypatch.setattr(demo, "behaviour_clone", real_fit)

    train_mod.resume(killed)
    a, b = (demo.Demonstrations.load(r / demo.DEMO_FILE) for r in (whole, killed))
    for name in ("observations", "actions", "returns", "episode_lengths", "rounds"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    pa, pb = (load_run(r).model.policy.state_dict() for r in (whole, killed))
    assert all(torch.equal(pa[k], pb[k]) for k in pa)
    bc_a, bc_b = (json.loads((r / demo.BC_FILE).read_text())["rounds"] for r in (whole, killed))
    assert [r["round"] for r in bc_b] == [0, 1, "restored 0..1", 2]
    assert bc_b[3]["action_mse_last"] == bc_a[2]["action_mse_last"]
    assert bc_b[3]["learner_mean_episode_steps"] == bc_a[2]["learner_mean_episode_steps"]


def test_learner_files_that_do_not_fit_are_refused_or_ignored(tmp_path):
    """A corrupt learner file is an error naming it; one of other rounds than the aggregate's is not used."""
    from types import SimpleNamespace

    d = demo.Demonstrations(np.zeros((3, 2), np.float32), np.zeros((3, 1), np.float32), np.zeros(3, np.float32),
                            np.array([2, 1]), np.zeros(2), np.array([0, 1]))
    model = SimpleNamespace(policy=SimpleNamespace(device="cpu"))
    assert demo.restore_learner(model, tmp_path / "none.pt", d) is None
    bad = tmp_path / "dagger_policy.pt"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="dagger_policy.pt"):
        demo.restore_learner(model, bad, d)
    import torch

    torch.save({"round": 1, "samples": 4, "policy": {}, "torch_rng": torch.get_rng_state(), "rounds": []}, bad)
    assert demo.restore_learner(model, bad, d) is None  # round 1 has 3 samples here, not 4
    torch.save({"round": 5, "samples": 3, "policy": {}, "torch_rng": torch.get_rng_state(), "rounds": []}, bad)
    assert demo.restore_learner(model, bad, d) is None  # a later round than the aggregate's
    torch.save({"round": 1, "samples": 3, "policy": {"w": torch.zeros(2)}, "torch_rng": torch.get_rng_state(),
                "rounds": []}, bad)
    policy = torch.nn.Linear(2, 1)
    policy.device = "cpu"  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="dagger_policy.pt: the saved learner does not fit"):
        demo.restore_learner(SimpleNamespace(policy=policy), bad, d)
    assert d.up_to_round(0).n_steps == 2 and d.up_to_round(0).rounds.tolist() == [0]


def test_ppo_bc_steps_needs_demonstrations():
    with pytest.raises(ValueError, match="ppo_bc_steps 5 needs demonstrations"):
        tiny_config(ppo_bc_steps=5)
    with pytest.raises(ValueError, match="ppo_bc_steps must be >= 0"):
        tiny_config(ppo_bc_steps=-1, demonstrations=f"reflex:{REFLEX}")


def _aggregate_mse(run) -> float:
    import torch

    from musclewalk.training.run import load_run

    loaded = load_run(run)
    model, vn = loaded.model, loaded.vecnormalize
    d = demo.Demonstrations.load(run / demo.DEMO_FILE)
    x = torch.as_tensor(vn.normalize_obs(d.observations.astype(np.float64)), dtype=torch.float32)
    with torch.no_grad():
        return float(demo.actor_mse(model.policy, x, torch.as_tensor(d.actions)))


@pytest.mark.slow
def test_cloning_during_ppo_keeps_the_actor_near_its_demonstrator(tmp_path):
    """The same run (cloning, then PPO at a high learning rate) with and without ppo_bc_steps: with them the
    final actor's action error on the aggregate is lower; with them but a warm-up longer than the run (the actor
    frozen throughout) the actor's weights are the clone's, untouched by the cloning term as well."""
    import torch

    from musclewalk.training.run import load_run
    from musclewalk.training.train import train

    kw = {"dagger_rounds": 0, "learning_rate": 3e-3, "total_timesteps": 256, "checkpoint_freq": 256}
    plain = train(_dagger_config(**kw), tmp_path / "plain").run_dir
    bc = train(_dagger_config(ppo_bc_steps=20, **kw), tmp_path / "bc").run_dir
    frozen = train(_dagger_config(ppo_bc_steps=20, critic_warmup_steps=10_000, **kw), tmp_path / "frozen").run_dir
    cloned = json.loads((plain / demo.BC_FILE).read_text())["rounds"][0]["action_mse_last"]
    assert _aggregate_mse(bc) < 0.8 * _aggregate_mse(plain)
    assert _aggregate_mse(plain) > 1.2 * cloned  # PPO did move the actor away from the clone
    clone = torch.load(frozen / demo.LEARNER_FILE, weights_only=True)["policy"]  # the learner after cloning
    pf, pp = (load_run(r).model.policy.state_dict() for r in (frozen, plain))
    for k in ("action_net.weight", "mlp_extractor.policy_net.0.weight"):
        assert torch.equal(pf[k], clone[k]) and not torch.equal(pp[k], clone[k])


def test_freeze_obs_stats_is_checked():
    with pytest.raises(ValueError, match="freeze_obs_stats needs demonstrations"):
        tiny_config(freeze_obs_stats=True)
    with pytest.raises(ValueError, match="normalize_reward True"):
        tiny_config(freeze_obs_stats=True, demonstrations=f"reflex:{REFLEX}", normalize_reward=True)
    with pytest.raises(ValueError, match="obs_normalization 'none'"):
        tiny_config(freeze_obs_stats=True, demonstrations=f"reflex:{REFLEX}", obs_normalization="none")


@pytest.mark.slow
def test_frozen_obs_stats_stay_the_aggregates(tmp_path):
    """With freeze_obs_stats the run's VecNormalize statistics after PPO (and in its checkpoint) are the mean and
    variance of its DAgger aggregate, computed by hand; without it PPO's rollouts have moved them; a resumed frozen
    run keeps them frozen."""
    from musclewalk.envs.run_folder import read_vecnormalize
    from musclewalk.training.train import resume, train

    kw = {"dagger_rounds": 1, "total_timesteps": 128, "checkpoint_freq": 64}
    frozen = train(_dagger_config(freeze_obs_stats=True, **kw), tmp_path / "frozen").run_dir
    moving = train(_dagger_config(**kw), tmp_path / "moving").run_dir
    d = demo.Demonstrations.load(frozen / demo.DEMO_FILE).observations.astype(np.float64)
    f = read_vecnormalize(frozen / "vecnormalize.pkl").obs_rms
    np.testing.assert_allclose(f.mean, d.mean(axis=0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(f.var, d.var(axis=0), rtol=0, atol=1e-12)
    assert f.count == len(d)
    m = read_vecnormalize(moving / "vecnormalize.pkl").obs_rms
    assert m.count == len(d) + 128 + 2 and not np.allclose(m.mean, d.mean(axis=0))  # + each env's first reset
    resume(frozen, total_timesteps=192)
    again = read_vecnormalize(frozen / "vecnormalize.pkl").obs_rms
    np.testing.assert_array_equal(again.mean, f.mean)
    assert again.count == len(d)
