"""Tiny PPO runs: the run folder, the policy's shape, the frozen encoder, resume after a kill, load_run, CLI."""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import VecEnvWrapper
from torch import nn

from musclewalk.cli import main
from musclewalk.training.config import TrainConfig
from musclewalk.training.run import checkpoints, load_run, read_config
from musclewalk.training.train import latest_state, resume, train
from musclewalk.training.vec import MONITOR_KEYWORDS
from tests.training._helpers import TINY, tiny_config

REPO = Path(__file__).resolve().parents[2]


def _scalar_tags(tb: Path) -> set[str]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags: set[str] = set()
    for events in tb.rglob("events.out.tfevents.*"):
        acc = EventAccumulator(str(events))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    return tags


def _linears(seq: nn.Module) -> list[int]:
    return [m.out_features for m in seq.modules() if isinstance(m, nn.Linear)]


def test_run_folder_contents(raw_run):
    run = raw_run.run_dir
    assert raw_run.num_timesteps == 256 and raw_run.model_path == run / "model.zip"
    cfg = TrainConfig.from_dict(read_config(run))
    assert cfg == tiny_config().resolved() and cfg.obs_normalization == "vecnormalize"
    v = json.loads((run / "versions.json").read_text())
    assert v["env_id"] == "musclewalk/Walk2D-v1" and v["env_version"] == 1
    assert {"musclewalk", "git_commit", "mujoco", "stable_baselines3", "torch", "gymnasium"} <= set(v)
    assert (run / "model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    ck = checkpoints(run)
    assert [s for s, _ in ck] == [64, 128, 192]
    for _, p in ck:
        assert p.with_name(p.name.replace("ppo_", "vecnormalize_").replace(".zip", ".pkl")).is_file()
    assert not list(run.rglob("*.tmp"))
    monitors = sorted((run / "monitor").glob("*.monitor.csv"))
    assert len(monitors) == 2
    rows = list(csv.DictReader(monitors[0].read_text().splitlines()[1:]))
    assert rows and set(MONITOR_KEYWORDS) <= set(rows[0])
    assert 0.0 <= float(rows[0]["ep_imitation"]) <= 1.0
    tags = _scalar_tags(run / "tb")
    assert {"reward_terms/reward_imitation", "reward_terms/imitation", "reward_terms/mse_pos"} <= tags


def test_policy_shape_and_load_run(raw_run):
    loaded = load_run(raw_run.run_dir)
    pol = loaded.model.policy
    assert _linears(pol.mlp_extractor.policy_net) == [312, 312, 312]
    assert _linears(pol.mlp_extractor.value_net) == [312, 312, 312]
    assert pol.mlp_extractor.policy_net is not pol.mlp_extractor.value_net
    assert isinstance(pol.mlp_extractor.policy_net[1], nn.Tanh)
    assert loaded.vecnormalize is not None and loaded.model.num_timesteps == 256
    env = loaded.make_env(max_episode_steps=5)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        a = loaded.predict(obs, deterministic=False)
        assert env.action_space.contains(a.astype(np.float32))
        obs, *_ = env.step(a)
    env.close()


def test_frozen_encoder_run_is_self_contained(tmp_path, pca_dir):
    from musclewalk.encoders.features import FrozenEncoderExtractor

    res = train(tiny_config(encoder=str(pca_dir), total_timesteps=128, checkpoint_freq=128), tmp_path / "run")
    run = res.run_dir
    assert (run / "encoder" / "artifact.json").is_file() and not (run / "vecnormalize.pkl").exists()
    assert read_config(run)["obs_normalization"] == "none"
    # provenance relative to the run: no machine path in a config that gets committed
    assert read_config(run)["encoder"] == os.path.relpath(pca_dir.resolve(), run.resolve())
    assert not os.path.isabs(read_config(run)["encoder"])
    # the walk preset's phase observation: 296 entries to the encoder, the 2 phase entries joined to its code
    assert read_config(run)["env_kwargs"]["phase_observation"] is True
    fresh = FrozenEncoderExtractor(gym.spaces.Box(-np.inf, np.inf, (298,), np.float32), str(pca_dir),
                                   passthrough=2)
    moved = shutil.move(str(run), str(tmp_path / "moved"))  # the run does not depend on its old place
    loaded = load_run(moved)
    ext = loaded.model.policy.features_extractor
    assert isinstance(ext, FrozenEncoderExtractor) and ext.features_dim == 8 + 2 and ext.passthrough == 2
    assert Path(ext.encoder_dir) == (Path(moved) / "encoder").resolve()
    assert not any(p.requires_grad for p in ext.parameters())
    want = fresh.state_dict()
    got = ext.state_dict()
    assert want.keys() == got.keys()
    for k in want:  # trained weights of the encoder unchanged by PPO (and by SB3's orthogonal init)
        torch.testing.assert_close(got[k], want[k], rtol=0, atol=0)
    assert _linears(loaded.model.policy.mlp_extractor.policy_net) == [312] * 3
    obs, _ = loaded.make_env().reset(seed=1)
    assert loaded.model.action_space.contains(loaded.predict(obs).astype(np.float32))


def test_restart_before_the_first_checkpoint_keeps_the_relative_encoder(tmp_path, pca_dir, monkeypatch):
    """A run killed before its first checkpoint starts over from its own record, whose encoder path is relative
    to the run, wherever the resume is called from."""
    run = train(tiny_config(encoder=str(pca_dir), total_timesteps=128, checkpoint_freq=128), tmp_path / "a" / "run")
    run_dir = run.run_dir
    recorded = read_config(run_dir)["encoder"]
    (run_dir / "model.zip").unlink()
    shutil.rmtree(run_dir / "checkpoints")
    shutil.rmtree(run_dir / "encoder")           # the copy is made again from the recorded source
    monkeypatch.chdir(tmp_path / "a")            # a relative path read against the cwd would miss the artifact
    res = resume(run_dir.resolve())
    assert res.num_timesteps == 128 and read_config(run_dir)["encoder"] == recorded
    assert (run_dir / "encoder" / "artifact.json").is_file()


def test_latest_state_prefers_the_newest(tmp_path, raw_run):
    run = Path(shutil.copytree(raw_run.run_dir, tmp_path / "run"))
    assert latest_state(run, tiny_config()) == run / "model.zip"  # 256 steps, newer than ppo_192
    shutil.copy(run / "model.zip", run / "checkpoints" / "ppo_384_steps.zip")  # as after a resume to 512
    shutil.copy(run / "vecnormalize.pkl", run / "checkpoints" / "vecnormalize_384_steps.pkl")
    assert latest_state(run, tiny_config()) == run / "checkpoints" / "ppo_384_steps.zip"


def test_resume_after_losing_the_final_model(tmp_path, raw_run):
    run = Path(shutil.copytree(raw_run.run_dir, tmp_path / "run"))
    (run / "model.zip").unlink()
    (run / "vecnormalize.pkl").unlink()
    (run / "checkpoints" / ".ppo_999_steps.zip.abc123.tmp").write_bytes(b"half a zip")  # interrupted save
    (run / "checkpoints" / "vecnormalize_192_steps.pkl").unlink()  # killed between the two files
    assert latest_state(run, tiny_config()) == run / "checkpoints" / "ppo_128_steps.zip"
    res = resume(run)
    assert res.start_timesteps == 128 and res.num_timesteps == 256
    assert load_run(run).model.num_timesteps == 256
    assert not list(run.rglob("*.tmp"))
    v = json.loads((run / "versions.json").read_text())
    assert v["resumed"][-1]["from_steps"] == 128
    assert sorted((run / "monitor").glob("resume128_*.monitor.csv"))
    assert len(list((run / "tb").iterdir())) == 1  # one continued TensorBoard log


_KILLABLE = """
import sys, time
import musclewalk.training.callbacks as cb
from musclewalk.training.train import train
from tests.training._helpers import tiny_config
step = cb.RewardTermsCallback._on_step
def slow(self):
    time.sleep(0.01)
    return step(self)
cb.RewardTermsCallback._on_step = slow
train(tiny_config(), sys.argv[1])
"""


@pytest.mark.slow
def test_resume_after_kill_9(tmp_path):
    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", _KILLABLE, str(run)], cwd=REPO,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    try:
        deadline = time.monotonic() + 60
        while not checkpoints(run) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert checkpoints(run), "no checkpoint before the deadline"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert not (run / "model.zip").exists()
    res = resume(run)
    assert res.start_timesteps >= 64 and res.num_timesteps == TINY["total_timesteps"]
    assert load_run(run).model.num_timesteps == TINY["total_timesteps"]


def test_cli_end_to_end(tmp_path, capsys):
    conf = tmp_path / "ppo.json"
    conf.write_text(json.dumps({"n_epochs": 1, "n_envs": 3}))
    run = tmp_path / "run"
    args = ["act", "train", "--env", "musclewalk/Walk2D-v1", "--encoder", "none", "--out", str(run),
            "--config", str(conf), "--n-envs", "2", "--n-steps", "32", "--batch-size", "32",
            "--total-timesteps", "128", "--max-episode-steps", "50", "--checkpoint-freq", "64",
            "--env-kwargs", '{"init": "reference"}', "--pi-layers", "64", "64", "64"]
    assert main(args) == 0
    assert "128 steps" in capsys.readouterr().out
    cfg = read_config(run)
    assert cfg["n_epochs"] == 1 and cfg["n_envs"] == 2
    assert cfg["env_kwargs"] == {"init": "reference", "phase_observation": True}  # merged into the preset's
    assert cfg["encoder"] is None and cfg["pi_layers"] == [64, 64, 64] and cfg["progress_bar"] is True
    assert main(args) == 2 and "--resume" in capsys.readouterr().err  # refuses to overwrite a run
    assert main(["act", "train", "--resume", str(run), "--n-envs", "4"]) == 2
    assert "--n-envs" in capsys.readouterr().err
    assert main(["act", "train", "--resume", str(run), "--total-timesteps", "192", "--no-progress-bar"]) == 0
    assert load_run(run).model.num_timesteps == 192 and read_config(run)["total_timesteps"] == 192


def test_tanh_transform_bounds():
    from musclewalk.envs.make import make_env

    env = make_env("musclewalk/Walk2D-v1", action_transform="tanh")
    assert float(env.action_space.high[0]) == 5.0
    assert np.all((env.action(np.full(22, 100.0)) <= 1.0) & (env.action(np.full(22, -100.0)) >= 0.0))


class _Halve(VecEnvWrapper):
    """A toy reward plugin's VecEnv wrapper: halves the reward."""

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rew, done, infos = self.venv.step_wait()
        return obs, rew * 0.5, done, infos


class _Tag(gym.Wrapper):
    """A toy per-worker wrapper: marks every info."""

    def step(self, action):
        obs, rew, term, trunc, info = self.env.step(action)
        info["tagged"] = True
        return obs, rew, term, trunc, info


def toy_plugin(config, run_dir, resume_from):
    """A reward plugin exercising every seam (registered through REWARD_PLUGINS by the test)."""
    from stable_baselines3.common.callbacks import BaseCallback

    from musclewalk.training.vec import RewardPlugin

    class Check(BaseCallback):
        def _on_step(self):
            assert all(i.get("tagged") for i in self.locals["infos"])
            return True

    def save(model_path):
        (model_path.parent / model_path.name.replace("ppo_", "toy_").replace(".zip", ".txt")).write_text("x")

    return RewardPlugin(env_wrapper=_Tag, wrap_vec_env=_Halve, callbacks=[Check()], save=save)


def test_reward_plugin_seams(tmp_path, monkeypatch):
    from musclewalk.training import vec

    monkeypatch.setitem(vec.REWARD_PLUGINS, "amp", "tests.training.test_train:toy_plugin")
    res = train(tiny_config(reward="amp", total_timesteps=192, keep_checkpoints=1), tmp_path / "run")
    ck = res.run_dir / "checkpoints"
    assert sorted(p.name for p in ck.iterdir()) == ["ppo_128_steps.zip", "toy_128_steps.txt",
                                                    "vecnormalize_128_steps.pkl"]
    assert (res.run_dir / "model.txt").is_file()


def test_amp_reward_trains_and_resumes(tmp_path):
    small = {"hidden_sizes": [16, 16], "updates_per_rollout": 2, "batch_size": 32, "replay_size": 500}
    res = train(tiny_config(reward="amp", reward_kwargs=small, total_timesteps=192), tmp_path / "run")
    run = res.run_dir
    assert (run / "amp.pt").is_file() and (run / "checkpoints" / "amp_128_steps.pt").is_file()
    tags = _scalar_tags(run / "tb")
    assert any(t.startswith("amp/") for t in tags) and "reward_terms/goal" in tags
    (run / "model.zip").unlink()
    assert resume(run).num_timesteps == 192


def test_a_failed_start_leaves_nothing_that_blocks_a_re_run(tmp_path):
    run = tmp_path / "run"
    with pytest.raises(ValueError, match="init"):
        train(tiny_config(env_kwargs={"init": "sideways"}), run)
    assert not run.exists()  # the folder it created is gone
    run.mkdir()
    (run / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="init"):
        train(tiny_config(env_kwargs={"init": "sideways"}), run)
    assert sorted(p.name for p in run.iterdir()) == ["notes.txt"]  # a user's folder keeps only its own files
    res = train(tiny_config(total_timesteps=64, checkpoint_freq=64), run)
    assert res.num_timesteps == 64 and (run / "config.json").is_file()


@pytest.mark.slow
def test_critic_warmup_freezes_the_actor_only(tmp_path):
    """critic_warmup_steps: while frozen, PPO's updates leave the actor (policy branch, action head, log std)
    exactly as initialised and change the critic; past it, both learn."""
    from stable_baselines3 import PPO

    def params(path):
        sd = PPO.load(path, device="cpu").policy.state_dict()
        actor = {k: v for k, v in sd.items() if k.startswith(("mlp_extractor.policy_net", "action_net", "log_std"))}
        critic = {k: v for k, v in sd.items() if k.startswith(("mlp_extractor.value_net", "value_net"))}
        return actor, critic

    cfg = tiny_config(critic_warmup_steps=128, total_timesteps=256, checkpoint_freq=64, keep_checkpoints=4)
    run = train(cfg, tmp_path / "run").run_dir
    cks = dict(checkpoints(run))
    a64, c64 = params(cks[64])  # after the first rollout's update: frozen
    a128, c128 = params(cks[128])
    a256, _ = params(run / "model.zip")
    assert a64 and c64
    for k in a64:
        torch.testing.assert_close(a128[k], a64[k], rtol=0, atol=0)
    assert any(not torch.equal(c128[k], c64[k]) for k in c64)  # the critic learned meanwhile
    assert any(not torch.equal(a256[k], a128[k]) for k in a128)  # released after 128 steps
