"""TrainConfig: the study's defaults, validation, file round trips and the reward / normalisation hooks."""

from __future__ import annotations

import json

import pytest

from musclewalk.cli import main
from musclewalk.training.config import TrainConfig, load_train_config, policy_kwargs
from tests.training._helpers import tiny_config


def test_study_preset_is_the_study_table():
    c = TrainConfig.from_preset("study")
    study = {  # Table 3.2, listed by hand
        "seed": 42, "n_envs": 20, "n_steps": 1024, "n_epochs": 4, "batch_size": 512, "gamma": 0.999,
        "gae_lambda": 0.9, "clip_range": 0.2, "ent_coef": 0.01, "learning_rate": 1e-3,
        "pi_layers": (312, 312, 312), "vf_layers": (312, 312, 312), "max_episode_steps": 1000,
        "log_std_init": 0.0, "env_kwargs": {}, "preset": "study",
    }
    assert {k: getattr(c, k) for k in study} == study
    assert c.env_id == "musclewalk/Walk3D-v2" and c.vec_env == "dummy" and c.action_transform == "clip"
    assert c.reward == "imitation" and c.encoder is None and c.obs_normalization == "auto"
    assert policy_kwargs(c)["net_arch"] == {"pi": [312] * 3, "vf": [312] * 3}
    assert policy_kwargs(c)["log_std_init"] == 0.0


def test_defaults_are_the_walk_preset():
    c = TrainConfig()
    walk = {  # the locomotion recipe, listed by hand
        "preset": "walk", "n_envs": 16, "n_steps": 1024, "n_epochs": 10, "batch_size": 4096, "gamma": 0.99,
        "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0, "learning_rate": 3e-4, "log_std_init": -1.0,
        "env_kwargs": {"init": "reference", "phase_observation": True},
    }
    assert {k: getattr(c, k) for k in walk} == walk
    assert TrainConfig.from_preset("walk") == c
    assert policy_kwargs(c)["log_std_init"] == -1.0
    with pytest.raises(ValueError, match="preset.*'jog'"):
        TrainConfig.from_preset("jog")
    with pytest.raises(ValueError, match="preset"):
        TrainConfig(preset="jog")


def test_cli_preset_precedence_and_json_merging(tmp_path):
    from musclewalk.cli import build_parser
    from musclewalk.training.commands import config_from_args

    parse = build_parser().parse_args
    # options override the preset; --env-kwargs is merged into the preset's env_kwargs
    cfg = config_from_args(parse(["act", "train", "--out", "x", "--gamma", "0.95",
                                  "--env-kwargs", '{"target_velocity": 1.2}']))
    assert cfg.preset == "walk" and cfg.gamma == 0.95 and cfg.n_epochs == 10
    assert cfg.env_kwargs == {"init": "reference", "phase_observation": True, "target_velocity": 1.2}
    cfg = config_from_args(parse(["act", "train", "--out", "x", "--preset", "study"]))
    assert cfg == TrainConfig.from_preset("study")
    # a file's preset applies when --preset is not given, its fields override the preset, options the file
    f = tmp_path / "ppo.json"
    f.write_text(json.dumps({"preset": "study", "n_epochs": 7, "env_kwargs": {"init": "reference"}}))
    cfg = config_from_args(parse(["act", "train", "--out", "x", "--config", str(f), "--n-epochs", "8"]))
    assert (cfg.preset, cfg.gamma, cfg.n_epochs, cfg.env_kwargs) == ("study", 0.999, 8, {"init": "reference"})
    cfg = config_from_args(parse(["act", "train", "--out", "x", "--config", str(f), "--preset", "walk"]))
    assert cfg.gamma == 0.99 and cfg.n_epochs == 7 and cfg.preset == "walk"
    assert cfg.env_kwargs == {"init": "reference", "phase_observation": True}


def test_resolution_of_normalisation_and_reward(tmp_path):
    assert TrainConfig().resolved().obs_normalization == "vecnormalize"
    enc = TrainConfig(encoder=str(tmp_path)).resolved()
    assert enc.obs_normalization == "none" and not enc.uses_vecnormalize and enc.encoder == str(tmp_path.resolve())
    with pytest.raises(ValueError, match="vecnormalize.*encoder"):
        TrainConfig(encoder="x", obs_normalization="vecnormalize")
    goal = TrainConfig(reward="goal", env_kwargs={"init": "reference"}).resolved()
    assert goal.env_kwargs == {"init": "reference", "imitation_weight": 0.0, "goal_weight": 1.0}
    assert goal.resolved() == goal


def test_missing_reward_plugin_is_a_clear_error(tmp_path, monkeypatch):
    from musclewalk.training import vec

    monkeypatch.setitem(vec.REWARD_PLUGINS, "amp", "musclewalk.training.no_such_module:reward_plugin")
    with pytest.raises(ValueError, match="no_such_module"):
        vec.reward_plugin(tiny_config(reward="amp"), tmp_path)


def test_validation_names_the_field():
    with pytest.raises(TypeError, match="n_steps"):
        TrainConfig(n_steps="many")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="vec_env"):
        TrainConfig(vec_env="threads")
    with pytest.raises(ValueError, match="batch_size"):
        TrainConfig(n_envs=1, n_steps=8, batch_size=16)
    assert TrainConfig(gamma=1).gamma == 1.0 and isinstance(TrainConfig(gamma=1).gamma, float)


def test_config_file_round_trip_and_errors(tmp_path):
    c = tiny_config(env_kwargs={"init": "reference"}, pi_layers=(64, 64))
    f = tmp_path / "c.json"
    f.write_text(json.dumps(c.to_dict()))
    assert load_train_config(f) == c
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"n_stepz": 64}))
    with pytest.raises(ValueError, match=r"bad\.json.*n_stepz"):
        load_train_config(bad)
    bad.write_text(json.dumps({"n_steps": "many"}))
    with pytest.raises(ValueError, match=r"bad\.json.*n_steps"):
        load_train_config(bad)


def test_cli_bad_config_field(tmp_path, capsys):
    bad = tmp_path / "ppo.json"
    bad.write_text(json.dumps({"learning_rat": 0.1}))
    assert main(["act", "train", "--config", str(bad), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "learning_rat" in err and "ppo.json" in err
    assert not (tmp_path / "run").exists()


def test_style_and_goal_weight_flags_reach_the_amp_reward_kwargs():
    from musclewalk.cli import build_parser
    from musclewalk.training.commands import config_from_args

    a = build_parser().parse_args(["act", "train", "--out", "x", "--reward", "amp", "--style-weight", "0.5",
                                   "--goal-weight", "0.5"])
    cfg = config_from_args(a)
    assert cfg.reward == "amp" and cfg.reward_kwargs == {"style_weight": 0.5, "goal_weight": 0.5}
    a = build_parser().parse_args(["act", "train", "--out", "x", "--style-weight", "0.5"])
    with pytest.raises(ValueError, match="apply to --reward amp only"):
        config_from_args(a)
