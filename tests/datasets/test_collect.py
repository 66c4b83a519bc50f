import json
import shutil

import numpy as np
import pytest

import musclewalk.envs  # noqa: F401
from musclewalk.datasets.collect import (
    DATASET_FILE,
    CollectConfig,
    collect,
    load_dataset,
    shard_path,
)
from musclewalk.envs.layout import ObservationLayout
from tests.datasets._helpers import TINY


def test_tiny_dataset_shapes_dtype_provenance(tiny_dataset):
    ds = load_dataset(tiny_dataset)
    assert ds.observations.dtype == np.float32 and ds.observations.shape[1] == 296
    assert ds.episode.dtype == np.int64 and ds.step.dtype == np.int64
    assert sorted(set(ds.episode.tolist())) == [0, 1, 2]
    for e in range(3):  # steps 0..T within each episode, T <= max_episode_steps
        st = ds.step[ds.episode == e]
        assert st[0] == 0 and np.array_equal(st, np.arange(len(st))) and len(st) <= TINY.max_episode_steps + 1
    meta = json.loads((tiny_dataset / DATASET_FILE).read_text())
    assert meta["complete"] is True and meta["n_rows"] == len(ds) and meta["n_episodes"] == 3
    assert meta["env"]["id"] == "musclewalk/Walk3D-v2" and meta["env"]["version"] == 2
    assert meta["env"]["kwargs"] == {"init": "reference", "reset_noise_scale": 0.05}
    assert meta["policy"]["kind"] == "random" and meta["policy"]["tau_s"] == 0.1
    assert meta["config"]["seed"] == 7 and meta["config"]["max_episode_steps"] == 40
    assert ObservationLayout.from_list(meta["layout"]).size == 296 and ds.layout.names[0] == "body_pos"
    assert [s["file"] for s in meta["shards"]] == [f"shards/shard-0000{i}.npz" for i in range(3)]
    # the reset observation is stored: activations start at MuJoCo's default, joint positions from the reference
    assert np.isfinite(ds.observations).all()


def test_resume_after_interruption_does_not_duplicate(tiny_dataset, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dataset, out)
    ref = load_dataset(out)
    shard_path(out, 2).unlink()  # the interrupted run never finished the last shard ...
    (out / "shards" / ".shard-00002.npz.abc.tmp").write_bytes(b"half")  # ... and left its temporary file
    meta = json.loads((out / DATASET_FILE).read_text())
    meta["complete"] = False
    (out / DATASET_FILE).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="unfinished"):
        load_dataset(out)
    r = collect(TINY, out)
    assert (r.shards_written, r.shards_skipped) == (1, 2)
    ds = load_dataset(out)
    assert np.array_equal(ds.observations, ref.observations) and np.array_equal(ds.episode, ref.episode)
    assert not list((out / "shards").glob(".*"))
    r = collect(TINY, out)  # all done: nothing rewritten
    assert (r.shards_written, r.shards_skipped) == (0, 3)


def test_interrupted_collection_leaves_no_partial_files(tmp_path):
    cfg = CollectConfig(episodes=2, max_episode_steps=10, episodes_per_shard=1, progress=False)

    def stop(shard):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        collect(cfg, tmp_path / "ds", on_shard=stop)
    assert sorted(p.name for p in (tmp_path / "ds" / "shards").iterdir()) == ["shard-00000.npz"]
    assert json.loads((tmp_path / "ds" / DATASET_FILE).read_text())["complete"] is False
    assert collect(cfg, tmp_path / "ds").shards_written == 1


def test_resume_with_other_config_names_the_field(tiny_dataset, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dataset, out)
    with pytest.raises(ValueError, match="'seed' is 7"):
        collect(CollectConfig(**{**TINY.__dict__, "seed": 8}), out)


def test_bad_input_errors_name_file_and_field(tiny_dataset, tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_dataset(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="dataset.json is missing"):
        load_dataset(tmp_path / "empty")
    out = tmp_path / "ds"
    shutil.copytree(tiny_dataset, out)
    meta = json.loads((out / DATASET_FILE).read_text())
    meta["layout"] = meta["layout"][:-1]  # a 293-dim layout against 296-column shards
    meta["observation"]["size"] = 293
    (out / DATASET_FILE).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"shard-00000\.npz: array 'observations' has shape .* field 'layout'"):
        load_dataset(out)
    with pytest.raises(ValueError, match="field 'layout' differs"):
        collect(TINY, out)


def test_walk2d_and_sb3_policy(tmp_path):
    from musclewalk.training.config import TrainConfig
    from musclewalk.training.train import train

    run = train(TrainConfig.from_dict({  # a run folder as act train writes it: one rollout of 8 steps
        "env_id": "musclewalk/Walk2D-v1", "env_kwargs": {"init": "reference"}, "n_envs": 1, "n_steps": 8,
        "batch_size": 8, "n_epochs": 1, "total_timesteps": 8, "pi_layers": [16], "vf_layers": [16],
        "checkpoint_freq": 10**6, "progress_bar": False}), tmp_path / "run").run_dir
    cfg = CollectConfig(policy=f"sb3:{run}", episodes=2, max_episode_steps=15, progress=False)
    collect(cfg, tmp_path / "ds")
    ds = load_dataset(tmp_path / "ds")
    assert ds.env_id == "musclewalk/Walk2D-v1" and ds.meta["policy"]["kind"] == "sb3"
    assert ds.meta["env"]["kwargs"] == {"init": "reference"} and ds.observations.shape[1] == 296


# -- perturbed behaviour (action_noise_max) -----------------------------------------------------------------
def test_action_noise_level_and_draws_are_per_episode_and_reproducible():
    from musclewalk.datasets.collect import ActionNoise

    assert ActionNoise.for_episode(0, 3, 0.0) is None
    a, b = ActionNoise.for_episode(0, 3, 0.1), ActionNoise.for_episode(0, 3, 0.1)
    assert a is not None and b is not None and 0.0 <= a.sd <= 0.1 and a.sd == b.sd
    # the level is U(0, sd_max): its first draw from default_rng([seed, episode, 2]), as the docstring says
    assert a.sd == pytest.approx(0.1 * np.random.default_rng([0, 3, 2]).uniform())
    zeros, lo, hi = np.zeros(20000), np.full(20000, -np.inf), np.full(20000, np.inf)
    da, db = a.apply(zeros, lo, hi), b.apply(zeros, lo, hi)
    assert np.array_equal(da, db) and da.dtype == np.float32
    assert abs(float(da.mean())) < 4 * a.sd / np.sqrt(20000) and float(da.std()) == pytest.approx(a.sd, rel=0.03)
    other = ActionNoise.for_episode(0, 4, 0.1)
    assert other is not None and other.sd != a.sd
    clipped = ActionNoise(0.5, np.random.default_rng(0)).apply(np.full(1000, 0.99), np.zeros(1000), np.ones(1000))
    assert clipped.min() >= 0.0 and clipped.max() <= 1.0 and (clipped == 1.0).sum() > 300


def test_rollout_sends_the_perturbed_actions_to_the_env():
    import gymnasium as gym

    from musclewalk.datasets.collect import ActionNoise, rollout

    class Record(gym.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.sent = []

        def step(self, action):
            self.sent.append(np.array(action, dtype=np.float64))
            return self.env.step(action)

    class Half:
        def reset(self, env, rng):
            pass

        def act(self, obs):
            return np.full(22, 0.5, dtype=np.float32)

    env = Record(gym.make("musclewalk/Walk2D-v2", max_episode_steps=30))
    try:
        ep = rollout(env, Half(), 1, np.random.default_rng(0), ActionNoise(0.05, np.random.default_rng(9)))
    finally:
        env.close()
    sent = np.stack(env.sent)
    assert sent.shape == (ep.length, 22)
    expected = np.clip(0.5 + np.random.default_rng(9).normal(0.0, 0.05, sent.shape), 0.0, 1.0)
    np.testing.assert_allclose(sent, expected.astype(np.float32), atol=1e-7)


def test_collect_with_action_noise_is_reproducible_and_changes_the_data(tiny_dataset, tmp_path):
    cfg = CollectConfig(**{**TINY.__dict__, "episodes": 2, "action_noise_max": 0.2})
    a, b = load_dataset(collect(cfg, tmp_path / "a").path), load_dataset(collect(cfg, tmp_path / "b").path)
    assert np.array_equal(a.observations, b.observations)
    clean = load_dataset(tiny_dataset)
    first = clean.episode == 0
    n = min(int(first.sum()), int((a.episode == 0).sum()))
    assert np.array_equal(a.observations[0], clean.observations[0])  # the same reset ...
    assert not np.allclose(a.observations[1:n], clean.observations[first][1:n])  # ... then other actions
    assert json.loads((tmp_path / "a" / DATASET_FILE).read_text())["config"]["action_noise_max"] == 0.2
    with pytest.raises(ValueError, match="action_noise_max"):
        CollectConfig(action_noise_max=-0.1)
    with pytest.raises(ValueError, match="action_noise_max"):
        CollectConfig(action_noise_max=float("nan"))


def test_init_phase_fixes_every_start(tiny_dataset, tmp_path):
    """init_phase 0.4 without reset noise: every episode starts from the same reference state (the random-phase
    tiny dataset does not), the env keywords say so, and a dataset collected without the field keeps its
    config (no init_phase key: it resumes as before)."""
    cfg = CollectConfig(**{**TINY.__dict__, "episodes": 2, "init_phase": 0.4, "reset_noise_scale": 0.0})
    ds = load_dataset(collect(cfg, tmp_path / "a").path)
    starts = ds.observations[ds.step == 0]
    assert len(starts) == 2 and np.array_equal(starts[0], starts[1])
    meta = json.loads((tmp_path / "a" / DATASET_FILE).read_text())
    assert meta["env"]["kwargs"]["init_phase"] == 0.4 and meta["config"]["init_phase"] == 0.4
    clean = load_dataset(tiny_dataset)
    assert not np.array_equal(*clean.observations[clean.step == 0][:2])
    assert "init_phase" not in json.loads((tiny_dataset / DATASET_FILE).read_text())["config"]
    with pytest.raises(ValueError, match="init_phase must be a cycle fraction"):
        CollectConfig(init_phase=1.0)
    with pytest.raises(ValueError, match="init_phase 0.4 needs init 'reference'"):
        CollectConfig(init_phase=0.4, init="default")
