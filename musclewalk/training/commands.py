"""``musclewalk act train`` (phase 2).

    musclewalk act train --env musclewalk/Walk3D-v2 --encoder runs/ae66 --out runs/ppo_ae66
    musclewalk act train --encoder none --env-kwargs '{"init": "reference"}' --out runs/ppo_raw --config ppo.json
    musclewalk act train --resume runs/ppo_raw            # after a crash: on from the latest checkpoint
    musclewalk act train --reward amp --style-weight 0.7 --goal-weight 0.3 --out runs/amp

``--style-weight`` and ``--goal-weight`` set w_S and w_G of the AMP reward (shortcuts for
``--reward-kwargs '{"style_weight": ..., "goal_weight": ...}'``; the defaults are AMPConfig's, 0.7 / 0.3).

Presets: ``--preset walk`` (the default: a locomotion recipe) or ``--preset study`` (the study's Table 3.2).
Precedence: the preset < ``--config FILE`` (JSON, any subset of the fields) < command-line options; the JSON
fields ``--env-kwargs`` / ``--reward-kwargs`` are merged key by key into the preset's and the file's. The
resolved config is printed and saved as ``RUN/config.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from musclewalk.configs import json_object_arg


def config_from_args(a: argparse.Namespace) -> Any:
    """The resolved TrainConfig: preset < ``--config FILE`` < options (``--style-weight``/``--goal-weight``
    go into ``reward_kwargs``). The preset is ``--preset``, else the file's ``preset``, else ``walk``."""
    from musclewalk.configs import read_json_object
    from musclewalk.training.config import TrainConfig

    file = read_json_object(a.config) if a.config is not None else {}
    given = {k: (tuple(v) if isinstance(v, list) else v) for k, v in vars(a).items()
             if k in TrainConfig.__dataclass_fields__}
    preset = given.get("preset", file.get("preset", getattr(a, "default_preset", "walk")))
    source = f"{a.config} and the command line" if a.config is not None else "command line"
    try:
        cfg = TrainConfig.from_layers(str(preset), file, given, source=source)
    except TypeError as exc:
        raise ValueError(str(exc)) from exc
    weights = {k: getattr(a, k) for k in ("style_weight", "goal_weight") if getattr(a, k, None) is not None}
    if weights:
        if cfg.reward != "amp":
            raise ValueError("--style-weight / --goal-weight apply to --reward amp only")
        cfg = dataclasses.replace(cfg, reward_kwargs={**cfg.reward_kwargs, **weights})
    from musclewalk.envs.make import check_env_kwargs

    check_env_kwargs(cfg.env_id, cfg.effective_env_kwargs(), source)  # before a run folder is made
    return cfg


def _cmd_train(a: argparse.Namespace) -> int:
    from musclewalk.training.config import TrainConfig
    from musclewalk.training.train import resume, train

    given = {k for k in vars(a) if k in {f for f in TrainConfig.__dataclass_fields__}}
    if a.resume is not None:
        extra = sorted(given - {"total_timesteps", "progress_bar"})
        extra += [k for k in ("style_weight", "goal_weight") if getattr(a, k, None) is not None]
        if extra or a.config is not None or (a.out is not None and a.out != a.resume):
            raise ValueError("--resume RUN continues with RUN/config.json; only --total-timesteps may change "
                             f"(got {', '.join('--' + e.replace('_', '-') for e in extra) or '--config/--out'})")
        result = resume(a.resume, getattr(a, "total_timesteps", None))
    else:
        if a.out is None:
            raise ValueError("act train needs --out RUN (or --resume RUN)")
        cfg = config_from_args(a)
        print(json.dumps(cfg.resolved().to_dict(), indent=1))
        result = train(cfg, a.out)
    print(f"{result.run_dir}: {result.num_timesteps} steps, model {result.model_path} "
          f"({result.steps_per_s:.0f} env steps/s)")
    return 0


def add_act_training_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``act train``."""
    add_train_parser(sub, "train", "train a PPO walking policy (raw or frozen-encoder observations)", __doc__,
                     default_preset="walk")


def add_train_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser], name: str, help: str,
                     description: str | None, default_preset: str) -> argparse.ArgumentParser:
    """A PPO training command (``act train``, ``exo train``): every TrainConfig field as an option, the
    preset ``default_preset`` unless ``--preset`` or the config file names one."""
    from musclewalk.configs import add_dataclass_arguments
    from musclewalk.training.config import PRESETS, TrainConfig

    t = sub.add_parser(name, help=help, description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    t.set_defaults(default_preset=default_preset)
    env_default = PRESETS[default_preset].get("env_id", TrainConfig.env_id)
    t.add_argument("--out", help="run folder to create (see musclewalk.envs.run_folder)")
    t.add_argument("--config", help="JSON file of TrainConfig fields (overridden by the options below)")
    t.add_argument("--resume", metavar="RUN", help="continue RUN from its latest checkpoint")
    t.add_argument("--env", "--env-id", dest="env_id", default=argparse.SUPPRESS,
                   help=f"gymnasium id of the environment (default: {env_default})")
    from musclewalk.training.config import JSON_FIELDS

    for name in JSON_FIELDS:
        f = TrainConfig.__dataclass_fields__[name]
        t.add_argument(f"--{name.replace('_', '-')}", dest=name, type=json_object_arg, default=argparse.SUPPRESS,
                       metavar="JSON", help=f"{f.metadata.get('help', '')} (default: {{}})")
    add_dataclass_arguments(t, TrainConfig, skip=("env_id", *JSON_FIELDS))
    t.add_argument("--style-weight", type=float, default=None, help="w_S of --reward amp (default: 0.7)")
    t.add_argument("--goal-weight", type=float, default=None, help="w_G of --reward amp (default: 0.3)")
    t.set_defaults(func=_cmd_train)
    return t
