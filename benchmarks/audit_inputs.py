"""Audit musclewalk's input boundary: feed it malformed and mismatched files of every kind it reads and classify
what happens ("Nothing bad gets through").

Every case is a small function of a :class:`Workspace` (a temp folder with valid tiny artifacts made by the real
tools: a run folder, one on a frozen PCA encoder, an AE and a PCA artifact, a dataset, a CMA-ES run folder, an
evaluation) returning ``(name, target, mention)``: ``target`` is a ``musclewalk`` argv (run in-process through
:func:`musclewalk.cli.main`, or with ``--subprocess`` as ``python -m musclewalk.cli``) or a Python callable, and
``mention`` what a good message names (the damaged file's name, the field). Each copy or file a case corrupts
has a name of its own, so a message that names it is not mistaken for one naming another file.

Outcomes:

- ``CLEAR``: a non-zero exit (or, for a callable, a ValueError / OSError / KeyError / TypeError) whose message
  names everything in ``mention``.
- ``VAGUE``: an error message that does not (without the file or the field).
- ``TRACEBACK``: an uncaught exception from library internals (a CLI printing a Python traceback, a callable
  raising anything else, or one of those types without naming what is wrong).
- ``SILENT``: accepted (exit 0), although the input is wrong.
- ``WARNED``: the expected outcome of a case marked ``warning=True`` (a model option musclewalk does not support,
  built as something else): a ``warnings.warn`` naming ``mention``; such a case that neither warns nor fails
  is ``SILENT``.

Run it from the repository root::

    python benchmarks/audit_inputs.py            # every case, a table and the counts
    python benchmarks/audit_inputs.py -k mot     # the cases whose name contains "mot"
    python benchmarks/audit_inputs.py --subprocess --keep /tmp/audit

It exits non-zero unless TRACEBACK == 0, SILENT == 0 and VAGUE <= 2. ``tests/test_audit_inputs.py`` runs every
case as a test.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import json
import logging
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
import zipfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

REPO = Path(__file__).resolve().parents[1]
CLEAR, VAGUE, TRACEBACK, SILENT, WARNED = "CLEAR", "VAGUE", "TRACEBACK", "SILENT", "WARNED"
OUTCOMES = (CLEAR, VAGUE, TRACEBACK, SILENT, WARNED)
#: Exceptions a callable may raise at the boundary (the CLI turns the first three into ``musclewalk: error:``).
BOUNDARY_ERRORS: tuple[type[BaseException], ...] = (ValueError, OSError, KeyError, TypeError)

ENV_3D = "musclewalk/Walk3D-v1"
ENV_2D = "musclewalk/Walk2D-v1"
REFLEX_FILE = REPO / "assets" / "controllers" / "reflex_2d_1.25_v2.json"
GOOD_MOT = REPO / "imitation_data" / "subject01_walk1_gait14dof22musc.mot"
OTHER_MOT = REPO / "imitation_data" / "raw" / "subject01_walk1_ik.mot"
CMU_ASF = REPO / "imitation_data" / "cmu" / "02.asf"
CMU_AMC = REPO / "imitation_data" / "cmu" / "02_01.amc"
MJCF = REPO / "assets" / "musculoskeletal" / "gait14dof22musc.xml"

#: A tiny valid run: 2 rollouts of 32 steps on one env, small MLPs, no checkpoint (as tests/evaluation).
TINY_RUN: dict[str, Any] = {"env_id": ENV_3D, "env_kwargs": {"init": "reference"}, "max_episode_steps": 40,
                            "n_envs": 1, "n_steps": 32, "batch_size": 32, "n_epochs": 1, "total_timesteps": 64,
                            "pi_layers": [16], "vf_layers": [16], "checkpoint_freq": 10**6, "progress_bar": False}
#: ``act train`` options that keep an accepted (silently wrong) training run short.
TINY_TRAIN_ARGS: dict[str, list[str]] = {
    "env_id": ["--env", ENV_2D], "n_envs": ["--n-envs", "1"], "n_steps": ["--n-steps", "16"],
    "batch_size": ["--batch-size", "16"], "n_epochs": ["--n-epochs", "1"],
    "total_timesteps": ["--total-timesteps", "16"], "pi_layers": ["--pi-layers", "8"],
    "vf_layers": ["--vf-layers", "8"], "max_episode_steps": ["--max-episode-steps", "8"],
    "checkpoint_freq": ["--checkpoint-freq", "1000000"], "progress_bar": ["--no-progress-bar"],
    "demo_episodes": ["--demo-episodes", "1"], "dagger_rounds": ["--dagger-rounds", "0"],
    "bc_epochs": ["--bc-epochs", "1"],
}
TINY_COLLECT_ARGS: dict[str, list[str]] = {
    "env_id": ["--env-id", ENV_2D], "episodes": ["--episodes", "1"], "max_episode_steps": ["--max-episode-steps", "3"],
    "progress": ["--no-progress"],
}
TINY_OPTIMIZE_ARGS: dict[str, list[str]] = {
    "popsize": ["--popsize", "2"], "generations": ["--generations", "1"], "episode_s": ["--episode-s", "0.03"],
    "workers": ["--workers", "1"], "progress": ["--no-progress"],
}

#: A two-body OpenSim 3.x model: a thigh on a pin joint below the ground and one Thelen muscle. ``{muscle}`` is
#: the muscle's class, ``{extra}`` goes into its element, ``{joint}`` is the joint's class.
TINY_OSIM = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="{version}">
  <Model name="tiny">
    <gravity> 0 -9.80665 0</gravity>
    <BodySet>
      <objects>
        <Body name="ground"><mass>0</mass><Joint /></Body>
        <Body name="thigh">
          <mass>5</mass><mass_center> 0 -0.2 0</mass_center>
          <inertia_xx>0.1</inertia_xx><inertia_yy>0.02</inertia_yy><inertia_zz>0.1</inertia_zz>
          <Joint>
            <{joint} name="hip_j">
              <parent_body>ground</parent_body>
              <location_in_parent> 0 1 0</location_in_parent>
              <CoordinateSet><objects>
                <Coordinate name="hip"><range>-1 1</range></Coordinate>
              </objects></CoordinateSet>
            </{joint}>
          </Joint>
        </Body>
      </objects>
    </BodySet>
    <ForceSet>
      <objects>
        <{muscle} name="flexor">
          <GeometryPath><PathPointSet><objects>
            <PathPoint name="flexor-P1"><location> 0.05 0.9 0</location><body>ground</body></PathPoint>
            <PathPoint name="flexor-P2"><location> 0.05 -0.1 0</location><body>thigh</body></PathPoint>
          </objects></PathPointSet>{wrap}</GeometryPath>
          <max_isometric_force>{f0}</max_isometric_force>
          <optimal_fiber_length>{l0}</optimal_fiber_length>
          <tendon_slack_length>0.05</tendon_slack_length>{extra}
        </{muscle}>
      </objects>
    </ForceSet>
  </Model>
</OpenSimDocument>
"""


def tiny_osim(*, muscle: str = "Thelen2003Muscle", joint: str = "PinJoint", version: str = "30000", f0: str = "1000",
              l0: str = "0.1", extra: str = "", wrap: str = "") -> str:
    return TINY_OSIM.format(muscle=muscle, joint=joint, version=version, f0=f0, l0=l0, extra=extra, wrap=wrap)


# ------------------------------------------------------------------------------------------------ workspace


class Workspace:
    """A temp folder with valid tiny artifacts (made on first use, by the real tools) and room for the cases'
    damaged copies (``cases/``)."""

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        (self.root / "fixtures").mkdir(parents=True, exist_ok=True)
        (self.root / "cases").mkdir(parents=True, exist_ok=True)

    # -- helpers for the cases ---------------------------------------------------------------------------------
    def path(self, name: str) -> Path:
        """``cases/NAME`` (its folder made), removed first if it exists."""
        p = self.root / "cases" / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def out(self, name: str) -> str:
        """A path for a command's output (not created)."""
        return str(self.path(name))

    def write(self, name: str, data: bytes | str) -> Path:
        p = self.path(name)
        p.write_bytes(data.encode() if isinstance(data, str) else data)
        return p

    def write_json(self, name: str, obj: Any) -> Path:
        return self.write(name, json.dumps(obj))

    def copy(self, src: Path, name: str) -> Path:
        dst = self.path(name)
        if src.is_dir():
            shutil.copytree(src, dst)
        else:
            shutil.copyfile(src, dst)
        return dst

    # -- the valid artifacts -----------------------------------------------------------------------------------
    def _fixture(self, name: str) -> Path:
        return self.root / "fixtures" / name

    @functools.cached_property
    def dataset(self) -> Path:
        """A see-collect dataset of 2 random-policy episodes of 20 steps on Walk3D-v1 (2 shards)."""
        from musclewalk.datasets.collect import CollectConfig, collect

        d = self._fixture("dataset")
        if not (d / "dataset.json").is_file():
            collect(CollectConfig(env_id=ENV_3D, episodes=2, max_episode_steps=20, episodes_per_shard=1, seed=7,
                                  progress=False), d)
        return d

    def _fit(self, kind: str, config: dict[str, Any]) -> Path:
        from musclewalk.datasets.fit import fit_encoder
        from musclewalk.datasets.preprocess import PreprocessConfig

        d = self._fixture(kind)
        if not (d / "artifact.json").is_file():
            fit_encoder(kind, self.dataset, d, config, PreprocessConfig(stride=1, outlier_z=None), progress=False)
        return d

    @functools.cached_property
    def pca(self) -> Path:
        """A 4-dim PCA encoder artifact fitted on :attr:`dataset`."""
        return self._fit("pca", {"latent_dim": 4})

    @functools.cached_property
    def ae(self) -> Path:
        """A 4-dim autoencoder artifact (2 layers, 1 epoch) fitted on :attr:`dataset`."""
        return self._fit("ae", {"latent_dim": 4, "n_layers": 2, "epochs": 1, "batch_size": 16})

    def _train(self, name: str, **over: Any) -> Path:
        from musclewalk.training.config import TrainConfig
        from musclewalk.training.train import train

        d = self._fixture(name)
        if not (d / "model.zip").is_file():
            train(TrainConfig.from_dict({**TINY_RUN, **over}), d)
        return d

    @functools.cached_property
    def run(self) -> Path:
        """A raw-observation PPO run folder (VecNormalize statistics included)."""
        return self._train("run")

    @functools.cached_property
    def run_pca(self) -> Path:
        """A PPO run folder on the frozen :attr:`pca` encoder (its copy in RUN/encoder)."""
        return self._train("run_pca", encoder=str(self.pca), seed=1)

    @functools.cached_property
    def evaluation(self) -> Path:
        """``act evaluate`` of :attr:`run`: 1 episode of 5 steps (evaluation.json and the rollouts)."""
        from musclewalk.evaluation.evaluate import evaluate_run

        d = self._fixture("evaluation")
        if not (d / "evaluation.json").is_file():
            with contextlib.redirect_stdout(io.StringIO()):
                evaluate_run(self.run, 1, out=d, max_steps=5)
        return d

    @functools.cached_property
    def cma(self) -> Path:
        """A CMA-ES run folder (``control optimize``) after 1 generation of 2 candidates of 0.05 s."""
        from musclewalk.control.optimize import OptimizeConfig, optimize

        d = self._fixture("cma")
        if not (d / "state.pkl").is_file():
            optimize(OptimizeConfig(popsize=2, generations=1, episode_s=0.05, workers=1, progress=False), d)
        return d

    @functools.cached_property
    def reflex(self) -> dict[str, Any]:
        """The 2-D reflex parameter file shipped in assets/controllers, as a dict."""
        return dict(json.loads(REFLEX_FILE.read_text()))

    @functools.cached_property
    def mot_lines(self) -> list[str]:
        """A valid gait14dof22musc .mot (the treadmill reference, degrees), line by line."""
        return GOOD_MOT.read_text().splitlines()

    @functools.cached_property
    def amc_head(self) -> str:
        """The first 4 frames of the CMU 02_01.amc walk."""
        out, frames = [], 0
        for line in CMU_AMC.read_text().splitlines():
            if line.strip().isdigit():
                frames += 1
                if frames > 4:
                    break
            out.append(line)
        return "\n".join(out) + "\n"

    # -- derived copies ----------------------------------------------------------------------------------------
    def run_copy(self, name: str, source: Path | None = None) -> Path:
        return self.copy(self.run if source is None else source, name)

    def edit_json(self, path: Path, **fields: Any) -> Path:
        d = json.loads(path.read_text())
        d.update(fields)
        path.write_text(json.dumps(d))
        return path

    def mot(self, name: str, lines: Sequence[str]) -> Path:
        return self.write(name, "\n".join(lines) + "\n")


# ----------------------------------------------------------------------------------------------------- cases

Target = list[str] | Callable[[], object]
#: What a message must name: a Path (the file or folder: its full path, or its name) or a string (a field, a
#: value, a word of the expectation), looked for in the message outside the Path mentions.
Mention = str | Path
CaseResult = tuple[str, Target, tuple[Mention, ...]]


@dataclass(frozen=True)
class Case:
    """A registered case builder: ``build(workspace) -> (name, target, mention)``."""

    build: Callable[[Workspace], CaseResult]
    family: str
    warning: bool = False
    slow: bool = False

    @property
    def name(self) -> str:
        return self.build.__name__.removeprefix("case_").replace("_", "-")


CASES: list[Case] = []


def case(family: str, *, warning: bool = False, slow: bool = False
         ) -> Callable[[Callable[[Workspace], CaseResult]], Callable[[Workspace], CaseResult]]:
    """Register a case builder of ``family``."""

    def register(fn: Callable[[Workspace], CaseResult]) -> Callable[[Workspace], CaseResult]:
        CASES.append(Case(fn, family, warning, slow))
        return fn

    return register


def _tiny(table: dict[str, list[str]], skip: Sequence[str] = ()) -> list[str]:
    return [a for k, v in table.items() if k not in skip for a in v]


def _truncate(p: Path) -> Path:
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    return p


def _gym_make(env_id: str, **kwargs: Any) -> Callable[[], object]:
    def make() -> object:
        import gymnasium as gym

        import musclewalk.envs  # noqa: F401  (registers the ids)

        env = gym.make(env_id, **kwargs)
        env.close()
        return env

    return make


# -- JSON configs: act train --config ------------------------------------------------------------------------


def _act_train(w: Workspace, cfg: Path, out: str, skip: Sequence[str] = ()) -> list[str]:
    return ["act", "train", "--config", str(cfg), "--out", out, *_tiny(TINY_TRAIN_ARGS, skip)]


@case("act-train-config")
def case_act_config_not_json(w: Workspace) -> CaseResult:
    p = w.write("act_notjson.json", '{"n_epochs": 1,')
    return "act train --config: truncated JSON", _act_train(w, p, w.out("act_notjson_run")), (p, "JSON")


@case("act-train-config")
def case_act_config_empty(w: Workspace) -> CaseResult:
    p = w.write("act_empty.json", "")
    return "act train --config: empty file", _act_train(w, p, w.out("act_empty_run")), (p,)


@case("act-train-config")
def case_act_config_list(w: Workspace) -> CaseResult:
    p = w.write_json("act_list.json", [1, 2])
    return "act train --config: a JSON list", _act_train(w, p, w.out("act_list_run")), (p, "object")


@case("act-train-config")
def case_act_config_directory(w: Workspace) -> CaseResult:
    p = w.path("act_cfgdir.json")
    p.mkdir()
    return "act train --config: a directory", _act_train(w, p, w.out("act_cfgdir_run")), (p, "directory")


@case("act-train-config")
def case_act_config_unknown_field(w: Workspace) -> CaseResult:
    p = w.write_json("act_unknown.json", {"n_epoch": 3})
    return "act train --config: unknown field", _act_train(w, p, w.out("act_unknown_run")), (p, "n_epoch")


@case("act-train-config")
def case_act_config_wrong_type(w: Workspace) -> CaseResult:
    p = w.write_json("act_type.json", {"n_epochs": "ten"})
    return "act train --config: n_epochs a string", _act_train(w, p, w.out("act_type_run"), ["n_epochs"]), \
        (p, "n_epochs")


@case("act-train-config")
def case_act_config_out_of_range(w: Workspace) -> CaseResult:
    p = w.write_json("act_gamma.json", {"gamma": 1.5})
    return "act train --config: gamma 1.5", _act_train(w, p, w.out("act_gamma_run")), (p, "gamma")


@case("act-train-config")
def case_act_config_layers_zero(w: Workspace) -> CaseResult:
    p = w.write_json("act_layers.json", {"pi_layers": [0]})
    return "act train --config: pi_layers [0]", _act_train(w, p, w.out("act_layers_run"), ["pi_layers"]), \
        (p, "pi_layers")


@case("act-train-config")
def case_act_config_env_kwargs_list(w: Workspace) -> CaseResult:
    p = w.write_json("act_envkw_list.json", {"env_kwargs": [1, 2]})
    return "act train --config: env_kwargs a list", _act_train(w, p, w.out("act_envkw_list_run")), \
        (p, "env_kwargs")


@case("act-train-config")
def case_act_config_env_kwargs_unknown(w: Workspace) -> CaseResult:
    p = w.write_json("act_envkw_unknown.json", {"env_kwargs": {"init_activatoin": 0.1}})
    return "act train --config: env_kwargs unknown WalkConfig field", \
        _act_train(w, p, w.out("act_envkw_unknown_run")), ("init_activatoin",)


@case("act-train-config")
def case_act_config_env_kwargs_wrong_type(w: Workspace) -> CaseResult:
    p = w.write_json("act_envkw_type.json", {"env_kwargs": {"init_activation": "high"}})
    return "act train --config: env_kwargs init_activation a string", \
        _act_train(w, p, w.out("act_envkw_type_run")), ("init_activation",)


@case("act-train-config")
def case_act_config_env_kwargs_reference_missing(w: Workspace) -> CaseResult:
    p = w.write_json("act_envkw_ref.json", {"env_kwargs": {"reference": str(w.root / "no_such_walk.mot")}})
    return "act train --config: env_kwargs reference .mot missing", \
        _act_train(w, p, w.out("act_envkw_ref_run")), ("no_such_walk.mot",)


@case("act-train-config")
def case_act_config_unknown_env(w: Workspace) -> CaseResult:
    p = w.write_json("act_env.json", {"env_id": "musclewalk/Walk9D-v1"})
    return "act train --config: unknown env id", _act_train(w, p, w.out("act_env_run"), ["env_id"]), \
        ("Walk9D-v1",)


@case("act-train-config")
def case_act_config_encoder_missing(w: Workspace) -> CaseResult:
    p = w.write_json("act_enc.json", {"encoder": str(w.root / "no_such_encoder")})
    return "act train --config: encoder folder missing", _act_train(w, p, w.out("act_enc_run")), \
        ("no_such_encoder",)


@case("act-train-config")
def case_act_config_demonstrations_missing(w: Workspace) -> CaseResult:
    p = w.write_json("act_demo.json", {"demonstrations": f"reflex:{w.root / 'no_such_params.json'}"})
    return "act train --config: demonstrator file missing", _act_train(w, p, w.out("act_demo_run")), \
        ("no_such_params.json",)


@case("act-train-config")
def case_act_config_reward_kwargs_unknown(w: Workspace) -> CaseResult:
    p = w.write_json("act_amp.json", {"reward": "amp", "reward_kwargs": {"style_wieght": 0.5}})
    return "act train --config: amp reward_kwargs unknown field", _act_train(w, p, w.out("act_amp_run")), \
        ("style_wieght",)


@case("act-train-config")
def case_act_config_not_utf8(w: Workspace) -> CaseResult:
    p = w.write("act_utf16.json", '{"n_epochs": 1}'.encode("utf-16"))
    return "act train --config: UTF-16 text", _act_train(w, p, w.out("act_utf16_run")), (p, "UTF-8")


# -- JSON configs: see collect / see fit --config --------------------------------------------------------------


def _collect(cfg: Path, out: str, skip: Sequence[str] = ()) -> list[str]:
    return ["see", "collect", "--config", str(cfg), "--out", out, *_tiny(TINY_COLLECT_ARGS, skip)]


@case("see-collect-config")
def case_collect_config_not_json(w: Workspace) -> CaseResult:
    p = w.write("collect_notjson.json", "{'episodes': 3}")
    return "see collect --config: not JSON", _collect(p, w.out("collect_notjson_ds")), (p, "JSON")


@case("see-collect-config")
def case_collect_config_wrong_type(w: Workspace) -> CaseResult:
    p = w.write_json("collect_type.json", {"episodes": "many"})
    return "see collect --config: episodes a string", _collect(p, w.out("collect_type_ds"), ["episodes"]), \
        (p, "episodes")


@case("see-collect-config")
def case_collect_config_unknown_field(w: Workspace) -> CaseResult:
    p = w.write_json("collect_unknown.json", {"episode": 3})
    return "see collect --config: unknown field", _collect(p, w.out("collect_unknown_ds")), (p, "episode")


@case("see-collect-config")
def case_collect_config_bad_policy(w: Workspace) -> CaseResult:
    p = w.write_json("collect_policy.json", {"policy": "sb4:run"})
    return "see collect --config: unknown policy", _collect(p, w.out("collect_policy_ds")), (p, "policy")


@case("see-collect-config")
def case_collect_config_sb3_run_missing(w: Workspace) -> CaseResult:
    p = w.write_json("collect_sb3.json", {"policy": f"sb3:{w.root / 'no_such_run'}"})
    return "see collect --config: sb3 run folder missing", _collect(p, w.out("collect_sb3_ds")), ("no_such_run",)


@case("see-collect-config")
def case_collect_config_reference_missing(w: Workspace) -> CaseResult:
    p = w.write_json("collect_ref.json", {"reference": str(w.root / "no_such_ref.mot")})
    return "see collect --config: reference .mot missing", _collect(p, w.out("collect_ref_ds")), ("no_such_ref.mot",)


@case("see-collect-config")
def case_collect_config_bad_init(w: Workspace) -> CaseResult:
    p = w.write_json("collect_init.json", {"init": "standing"})
    return "see collect --config: init 'standing'", _collect(p, w.out("collect_init_ds")), (p, "init")


@case("see-collect-config")
def case_collect_config_random_range(w: Workspace) -> CaseResult:
    p = w.write_json("collect_range.json", {"random_low": 0.9, "random_high": 0.1})
    return "see collect --config: random_low > random_high", _collect(p, w.out("collect_range_ds")), \
        (p, "random_low")


@case("see-collect-config")
def case_collect_config_negative_noise(w: Workspace) -> CaseResult:
    p = w.write_json("collect_noise.json", {"reset_noise_scale": -0.1})
    return "see collect --config: negative reset noise", _collect(p, w.out("collect_noise_ds")), \
        ("reset_noise_scale",)


@case("see-collect-config")
def case_collect_config_bool_string(w: Workspace) -> CaseResult:
    p = w.write_json("collect_bool.json", {"sb3_deterministic": "no"})
    return "see collect --config: a boolean given as a string", _collect(p, w.out("collect_bool_ds")), \
        (p, "sb3_deterministic")


def _fit(w: Workspace, cfg: Path, out: str, kind: str = "pca") -> list[str]:
    return ["see", "fit", "--kind", kind, "--data", str(w.dataset), "--out", out, "--config", str(cfg),
            "--no-progress", "--stride", "1"]


@case("see-fit-config")
def case_fit_config_not_json(w: Workspace) -> CaseResult:
    p = w.write("fit_notjson.json", '{"latent_dim": 4')
    return "see fit --config: truncated JSON", _fit(w, p, w.out("fit_notjson_enc")), (p, "JSON")


@case("see-fit-config")
def case_fit_config_wrong_type(w: Workspace) -> CaseResult:
    p = w.write_json("fit_type.json", {"latent_dim": "eight"})
    return "see fit --config: latent_dim a string", _fit(w, p, w.out("fit_type_enc")), (p, "latent_dim")


@case("see-fit-config")
def case_fit_config_unknown_field(w: Workspace) -> CaseResult:
    p = w.write_json("fit_unknown.json", {"latent": 4})
    return "see fit --config: unknown field", _fit(w, p, w.out("fit_unknown_enc")), (p, "latent")


@case("see-fit-config")
def case_fit_config_fraction(w: Workspace) -> CaseResult:
    p = w.write_json("fit_fraction.json", {"test_fraction": 1.5})
    return "see fit --config: test_fraction 1.5", _fit(w, p, w.out("fit_fraction_enc")), ("test_fraction",)


@case("see-fit-config")
def case_fit_config_outlier_stats(w: Workspace) -> CaseResult:
    p = w.write_json("fit_stats.json", {"outlier_stats": "median"})
    return "see fit --config: outlier_stats 'median'", _fit(w, p, w.out("fit_stats_enc")), ("outlier_stats",)


@case("see-fit-config")
def case_fit_config_latent_too_large(w: Workspace) -> CaseResult:
    p = w.write_json("fit_latent.json", {"latent_dim": 100000})
    return "see fit --config: latent_dim larger than the input", _fit(w, p, w.out("fit_latent_enc")), \
        ("latent_dim",)


# -- JSON configs: control optimize --config --------------------------------------------------------------------


def _optimize(cfg: Path, out: str, skip: Sequence[str] = ()) -> list[str]:
    return ["control", "optimize", "--config", str(cfg), "--out", out, *_tiny(TINY_OPTIMIZE_ARGS, skip)]


@case("control-optimize-config")
def case_optimize_config_not_json(w: Workspace) -> CaseResult:
    p = w.write("opt_notjson.json", '{"speed": 1.2,}')
    return "control optimize --config: trailing comma", _optimize(p, w.out("opt_notjson_run")), (p, "JSON")


@case("control-optimize-config")
def case_optimize_config_unknown_field(w: Workspace) -> CaseResult:
    p = w.write_json("opt_unknown.json", {"sigma": 0.2})
    return "control optimize --config: unknown field", _optimize(p, w.out("opt_unknown_run")), (p, "sigma")


@case("control-optimize-config")
def case_optimize_config_speed_string(w: Workspace) -> CaseResult:
    p = w.write_json("opt_speed.json", {"speed": "fast"})
    return "control optimize --config: speed a string", _optimize(p, w.out("opt_speed_run")), (p, "speed")


@case("control-optimize-config")
def case_optimize_config_env_number(w: Workspace) -> CaseResult:
    p = w.write_json("opt_env.json", {"env": 2})
    return "control optimize --config: env a number", _optimize(p, w.out("opt_env_run")), (p, "env")


@case("control-optimize-config")
def case_optimize_config_phases_strings(w: Workspace) -> CaseResult:
    p = w.write_json("opt_phases.json", {"phases": ["start"]})
    return "control optimize --config: phases of strings", _optimize(p, w.out("opt_phases_run")), \
        (p, "phases")


@case("control-optimize-config")
def case_optimize_config_activation_string(w: Workspace) -> CaseResult:
    p = w.write_json("opt_act.json", {"init_activation": "low"})
    return "control optimize --config: init_activation a string", _optimize(p, w.out("opt_act_run")), \
        (p, "init_activation")


@case("control-optimize-config")
def case_optimize_config_seed_string(w: Workspace) -> CaseResult:
    p = w.write_json("opt_seed.json", {"seed": "abc"})
    return "control optimize --config: seed a string", _optimize(p, w.out("opt_seed_run")), (p, "seed")


@case("control-optimize-config")
def case_optimize_config_progress_string(w: Workspace) -> CaseResult:
    p = w.write_json("opt_progress.json", {"fall_survival_only": "no"})
    return "control optimize --config: a boolean given as a string", _optimize(p, w.out("opt_progress_run")), \
        (p, "fall_survival_only")


@case("control-optimize-config")
def case_optimize_config_popsize(w: Workspace) -> CaseResult:
    p = w.write_json("opt_popsize.json", {"popsize": 1})
    return "control optimize --config: popsize 1", _optimize(p, w.out("opt_popsize_run"), ["popsize"]), \
        (p, "popsize")


@case("control-optimize-config")
def case_optimize_config_init_params_missing(w: Workspace) -> CaseResult:
    p = w.write_json("opt_init.json", {"init_params": str(w.root / "no_such_start.json")})
    return "control optimize --config: init_params missing", _optimize(p, w.out("opt_init_run")), \
        ("no_such_start.json",)


@case("control-optimize-config")
def case_optimize_config_reference_missing(w: Workspace) -> CaseResult:
    p = w.write_json("opt_ref.json", {"reference": str(w.root / "no_such_cycle.mot")})
    return "control optimize --config: reference .mot missing", _optimize(p, w.out("opt_ref_run")), \
        ("no_such_cycle.mot",)


# -- exoskeleton configs ----------------------------------------------------------------------------------------


def _exo_train(w: Workspace, name: str, env_kwargs: dict[str, Any]) -> tuple[Path, list[str]]:
    p = w.write_json(f"{name}.json", {"preset": "exo", "env_kwargs": env_kwargs})
    skip = ["env_id"]
    return p, ["exo", "train", "--config", str(p), "--out", w.out(f"{name}_run"), *_tiny(TINY_TRAIN_ARGS, skip)]


@case("exo-config")
def case_exo_config_unknown_device(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_device", {"device": "jetpack"})
    return "exo train --config: unknown device", argv, ("jetpack",)


@case("exo-config")
def case_exo_config_unknown_field(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_unknown", {"torque_wieght": 0.1})
    return "exo train --config: unknown exo field", argv, ("torque_wieght",)


@case("exo-config")
def case_exo_config_negative_weight(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_weight", {"style_weight": -1.0})
    return "exo train --config: negative style_weight", argv, ("style_weight",)


@case("exo-config")
def case_exo_config_weight_string(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_weight_type", {"torque_weight": "low"})
    return "exo train --config: torque_weight a string", argv, ("torque_weight",)


@case("exo-config")
def case_exo_config_wearer_missing(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_wearer", {"wearer": f"reflex:{w.root / 'no_such_wearer.json'}"})
    return "exo train --config: wearer parameter file missing", argv, ("no_such_wearer.json",)


@case("exo-config")
def case_exo_config_wearer_spec(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_wearer_spec", {"wearer": "human"})
    return "exo train --config: wearer not reflex:/sb3:", argv, ("human",)


@case("exo-config")
def case_exo_config_healthy_effort(w: Workspace) -> CaseResult:
    _, argv = _exo_train(w, "exo_effort", {"healthy_effort": 0})
    return "exo train --config: healthy_effort 0", argv, ("healthy_effort",)


@case("exo-config")
def case_exo_env_bad_wearer_file(w: Workspace) -> CaseResult:
    bad = w.write_json("exo_wearer_bad.json", {**w.reflex, "dimension": 5})
    return "gym.make ExoWalk2D: wearer file of dimension 5", \
        _gym_make("musclewalk/ExoWalk2D-v0", wearer=f"reflex:{bad}"), (bad, "dimension")


# -- impairment profiles ----------------------------------------------------------------------------------------


def _impairment(p: Path) -> list[str]:
    return ["model", "info", "--impairment", str(p)]


@case("impairment")
def case_impairment_not_json(w: Workspace) -> CaseResult:
    p = w.write("imp_notjson.json", "strength: soleus_r 0.4")
    return "impairment profile: not JSON", _impairment(p), (p, "JSON")


@case("impairment")
def case_impairment_empty(w: Workspace) -> CaseResult:
    p = w.write("imp_empty.json", "")
    return "impairment profile: empty file", _impairment(p), (p,)


@case("impairment")
def case_impairment_list(w: Workspace) -> CaseResult:
    p = w.write_json("imp_list.json", [{"soleus_r": 0.4}])
    return "impairment profile: a JSON list", _impairment(p), (p, "object")


@case("impairment")
def case_impairment_unknown_muscle(w: Workspace) -> CaseResult:
    p = w.write_json("imp_muscle.json", {"strength": {"soleus_x": 0.4}})
    return "impairment profile: unknown muscle", _impairment(p), ("soleus_x",)


@case("impairment")
def case_impairment_strength_zero(w: Workspace) -> CaseResult:
    p = w.write_json("imp_zero.json", {"strength": {"soleus_r": 0.0}})
    return "impairment profile: strength 0", _impairment(p), (p, "soleus_r")


@case("impairment")
def case_impairment_strength_string(w: Workspace) -> CaseResult:
    p = w.write_json("imp_str.json", {"strength": {"soleus_r": "weak"}})
    return "impairment profile: strength a string", _impairment(p), (p, "soleus_r")


@case("impairment")
def case_impairment_strength_not_object(w: Workspace) -> CaseResult:
    p = w.write_json("imp_strlist.json", {"strength": [0.4, 0.5]})
    return "impairment profile: strength a list", _impairment(p), (p, "strength")


@case("impairment")
def case_impairment_time_scale(w: Workspace) -> CaseResult:
    p = w.write_json("imp_tau.json", {"activation_time_scale": -2})
    return "impairment profile: negative activation_time_scale", _impairment(p), (p, "activation_time_scale")


@case("impairment")
def case_impairment_unknown_field(w: Workspace) -> CaseResult:
    p = w.write_json("imp_field.json", {"strenght": {"soleus_r": 0.4}})
    return "impairment profile: unknown field", _impairment(p), (p, "strenght")


@case("impairment")
def case_impairment_name_number(w: Workspace) -> CaseResult:
    p = w.write_json("imp_name.json", {"name": 7, "strength": {"soleus_r": 0.4}})
    return "impairment profile: name a number", _impairment(p), (p, "name")


@case("impairment")
def case_impairment_env_missing(w: Workspace) -> CaseResult:
    return "gym.make impairment=missing file", _gym_make(ENV_2D, impairment=str(w.root / "no_such_profile.json")), \
        ("no_such_profile.json",)


# -- reflex parameter files -------------------------------------------------------------------------------------


def _control_run(p: Path) -> list[str]:
    return ["control", "run", str(p), "--seconds", "0.03"]


def _reflex(w: Workspace, name: str, **fields: Any) -> Path:
    return w.write_json(name, {**w.reflex, **fields})


@case("reflex-params")
def case_reflex_not_json(w: Workspace) -> CaseResult:
    p = w.write("rx_notjson.json", REFLEX_FILE.read_text()[:300])
    return "control run: truncated parameter file", _control_run(p), (p, "JSON")


@case("reflex-params")
def case_reflex_wrong_format(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_format.json", format="osim-rl")
    return "control run: wrong format", _control_run(p), (p, "format")


@case("reflex-params")
def case_reflex_dimension(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_dim.json", dimension=4)
    return "control run: dimension 4", _control_run(p), (p, "dimension")


@case("reflex-params")
def case_reflex_missing_param(w: Workspace) -> CaseResult:
    params = dict(w.reflex["params"])
    params.pop("GLU_3_PG")
    p = _reflex(w, "rx_missing.json", params=params)
    return "control run: a parameter missing", _control_run(p), (p, "GLU_3_PG")


@case("reflex-params")
def case_reflex_nan_param(w: Workspace) -> CaseResult:
    params = {**w.reflex["params"], "VAS_1_FG": float("nan")}
    p = _reflex(w, "rx_nan.json", params=params)
    return "control run: a NaN parameter", _control_run(p), (p, "VAS_1_FG")


@case("reflex-params")
def case_reflex_string_param(w: Workspace) -> CaseResult:
    params = {**w.reflex["params"], "c0": "0.8"}
    p = _reflex(w, "rx_str.json", params=params)
    return "control run: a string parameter", _control_run(p), (p, "c0")


@case("reflex-params")
def case_reflex_3d_missing_frontal(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_3d.json", dimension=3, env_id="musclewalk/Walk3D-v3")
    return "control run: dimension 3 without frontal parameters", _control_run(p), (p, "c0_f")


@case("reflex-params")
def case_reflex_env_kwargs_list(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_envkw.json", env_kwargs=["init", "reference"])
    return "control run: env_kwargs a list", _control_run(p), (p, "env_kwargs")


@case("reflex-params")
def case_reflex_env_kwargs_unknown(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_envkw_unknown.json", env_kwargs={"init": "reference", "init_activatoin": 0.1})
    return "control run: env_kwargs unknown field", _control_run(p), (p, "init_activatoin")


@case("reflex-params")
def case_reflex_unknown_env(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_env.json", env_id="musclewalk/Walk9D-v1")
    return "control run: unknown env_id", _control_run(p), (p, "env_id")


@case("reflex-params")
def case_reflex_env_number(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_envnum.json", env_id=2)
    return "control run: env_id a number", _control_run(p), (p, "env_id")


@case("reflex-params")
def case_reflex_env_of_other_dimension(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_env3d.json", env_id="musclewalk/Walk3D-v3")
    return "control run: a 2-D file naming a 3-D env", _control_run(p), (p, "env_id")


@case("reflex-params")
def case_reflex_provenance_list(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_prov.json", provenance=["cma", 3])
    return "control run: provenance a list", _control_run(p), (p, "provenance")


@case("reflex-params")
def case_reflex_speed_string(w: Workspace) -> CaseResult:
    p = _reflex(w, "rx_speed.json", target_speed="fast")
    return "control run: target_speed a string", _control_run(p), (p, "target_speed")


@case("reflex-params")
def case_reflex_evaluate_directory(w: Workspace) -> CaseResult:
    p = w.path("rx_dir.json")
    p.mkdir()
    return "control evaluate: a directory", ["control", "evaluate", str(p), "--seconds", "0.03", "--phases", "0"], \
        (p,)


@case("reflex-params")
def case_reflex_init_params_bad(w: Workspace) -> CaseResult:
    bad = _reflex(w, "rx_init.json", params={"theta_tgt": 1.0})
    cfg = w.write_json("rx_init_cfg.json", {"init_params": str(bad)})
    return "control optimize: bad --init-params file", _optimize(cfg, w.out("rx_init_run")), (bad, "params")


@case("reflex-params")
def case_reflex_demonstrator_bad(w: Workspace) -> CaseResult:
    bad = _reflex(w, "rx_demo.json", format="musclewalk.reflex2")
    cfg = w.write_json("rx_demo_cfg.json", {"demonstrations": f"reflex:{bad}"})
    return "act train: bad demonstrator parameter file", _act_train(w, cfg, w.out("rx_demo_run")), \
        (bad, "format")


@case("reflex-params")
def case_reflex_collect_policy_bad(w: Workspace) -> CaseResult:
    bad = _reflex(w, "rx_collect.json", dimension="2")
    cfg = w.write_json("rx_collect_cfg.json", {"policy": f"reflex:{bad}"})
    return "see collect: bad reflex policy file", _collect(cfg, w.out("rx_collect_ds")), (bad, "dimension")


# -- npz: dataset shards and dataset.json ------------------------------------------------------------------------


def _see_fit_data(w: Workspace, d: Path, name: str) -> list[str]:
    return ["see", "fit", "--kind", "pca", "--data", str(d), "--out", w.out(f"{name}_enc"), "--latent-dim", "4",
            "--no-progress", "--stride", "1"]


def _shard(d: Path, k: int = 0) -> Path:
    return d / "shards" / f"shard-{k:05d}.npz"


def _rewrite_shard(p: Path, **arrays: Any) -> None:
    import numpy as np

    with np.load(p) as f:
        data = dict(f)
    data.update(arrays)
    for k in [k for k, v in data.items() if v is None]:
        data.pop(k)
    with open(p, "wb") as fh:
        np.savez(fh, **data)


@case("dataset")
def case_shard_truncated(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_trunc")
    _truncate(_shard(d))
    return "see fit: truncated shard", _see_fit_data(w, d, "ds_trunc"), (d, "shard-00000.npz")


@case("dataset")
def case_shard_garbage(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_garbage")
    _shard(d).write_bytes(b"PK\x03\x04garbage" * 50)
    return "see fit: garbage shard", _see_fit_data(w, d, "ds_garbage"), (d, "shard-00000.npz")


@case("dataset")
def case_shard_missing_array(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_noarray")
    _rewrite_shard(_shard(d), step=None)
    return "see fit: shard without 'step'", _see_fit_data(w, d, "ds_noarray"), (d, "step")


@case("dataset")
def case_shard_wrong_columns(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.dataset, "ds_cols")
    with np.load(_shard(d)) as f:
        x = f["observations"]
    _rewrite_shard(_shard(d), observations=np.ascontiguousarray(x[:, :10]))
    return "see fit: shard with 10 columns", _see_fit_data(w, d, "ds_cols"), (d, "observations")


@case("dataset")
def case_shard_float64(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.dataset, "ds_f64")
    with np.load(_shard(d)) as f:
        x = f["observations"]
    _rewrite_shard(_shard(d), observations=x.astype(np.float64))
    return "see fit: float64 shard", _see_fit_data(w, d, "ds_f64"), (d, "float32")


@case("dataset")
def case_shard_pickled_object(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.dataset, "ds_pickle")
    _rewrite_shard(_shard(d), observations=np.array([{"a": 1}], dtype=object))
    return "see fit: shard holding a pickled object array", _see_fit_data(w, d, "ds_pickle"), \
        (d, "shard-00000.npz")


@case("dataset")
def case_shard_listed_missing(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_gone")
    _shard(d, 1).unlink()
    return "see fit: a listed shard missing", _see_fit_data(w, d, "ds_gone"), (d, "shard-00001.npz")


@case("dataset")
def case_dataset_json_missing(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_nometa")
    (d / "dataset.json").unlink()
    return "see fit: dataset.json missing", _see_fit_data(w, d, "ds_nometa"), (d, "dataset.json")


@case("dataset")
def case_dataset_json_layout(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_layout")
    w.edit_json(d / "dataset.json", layout=[{"name": "qpos", "start": 0}])
    return "see fit: dataset.json bad layout", _see_fit_data(w, d, "ds_layout"), (d, "layout")


@case("dataset")
def case_dataset_json_incomplete(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_incomplete")
    w.edit_json(d / "dataset.json", complete=False)
    return "see fit: unfinished collection", _see_fit_data(w, d, "ds_incomplete"), (d, "complete")


@case("dataset")
def case_dataset_json_size(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_size")
    meta = json.loads((d / "dataset.json").read_text())
    meta["observation"]["size"] = "many"
    (d / "dataset.json").write_text(json.dumps(meta))
    return "see fit: dataset.json observation.size a string", _see_fit_data(w, d, "ds_size"), \
        (d, "observation.size")


@case("dataset")
def case_dataset_resume_other_config(w: Workspace) -> CaseResult:
    d = w.copy(w.dataset, "ds_resume")
    argv = ["see", "collect", "--out", str(d), "--env-id", ENV_3D, "--episodes", "2", "--max-episode-steps", "20",
            "--episodes-per-shard", "1", "--seed", "8", "--no-progress"]
    return "see collect: resume with another seed", argv, (d, "seed")


# -- npz: encoder normalisation ----------------------------------------------------------------------------------


def _load_encoder(d: Path) -> Callable[[], object]:
    def load() -> object:
        from musclewalk.encoders import load_encoder

        return load_encoder(d)

    return load


def _see_report(w: Workspace, d: Path, name: str) -> list[str]:
    return ["see", "report", str(d), "--out", w.out(f"{name}_report"), "--no-latent"]


def _norm(d: Path, **arrays: Any) -> None:
    _rewrite_shard(d / "normalisation.npz", **arrays)


@case("encoder-npz")
def case_norm_truncated(w: Workspace) -> CaseResult:
    d = w.copy(w.pca, "enc_norm_trunc")
    _truncate(d / "normalisation.npz")
    return "see report: truncated normalisation.npz", _see_report(w, d, "enc_norm_trunc"), \
        (d, "normalisation.npz")


@case("encoder-npz")
def case_norm_single_array(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.pca, "enc_norm_npy")
    with open(d / "normalisation.npz", "wb") as f:
        np.save(f, np.zeros(296))
    return "load_encoder: normalisation.npz a single .npy", _load_encoder(d), (d, "normalisation.npz")


@case("encoder-npz")
def case_norm_wrong_shape(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.pca, "enc_norm_shape")
    _norm(d, mean=np.zeros(100, np.float32))
    return "load_encoder: normalisation mean of 100 entries", _load_encoder(d), (d, "mean")


@case("encoder-npz")
def case_norm_zero_std(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.pca, "enc_norm_std")
    _norm(d, std=np.zeros(296, np.float32))
    return "load_encoder: normalisation std 0", _load_encoder(d), (d, "std")


@case("encoder-npz")
def case_norm_nan_mean(w: Workspace) -> CaseResult:
    import numpy as np

    d = w.copy(w.pca, "enc_norm_nan")
    _norm(d, mean=np.full(296, np.nan, np.float32))
    return "load_encoder: NaN normalisation mean", _load_encoder(d), (d, "mean")


@case("encoder-npz")
def case_norm_missing_array(w: Workspace) -> CaseResult:
    d = w.copy(w.pca, "enc_norm_missing")
    _norm(d, constant=None)
    return "load_encoder: normalisation without 'constant'", _load_encoder(d), (d, "constant")


@case("encoder-npz")
def case_norm_in_run_copy(w: Workspace) -> CaseResult:
    d = w.copy(w.run_pca, "run_enc_norm")
    (d / "encoder" / "normalisation.npz").write_bytes(b"")
    return "act evaluate: empty normalisation.npz in RUN/encoder", \
        ["act", "evaluate", str(d), "--episodes", "1", "--max-steps", "3"], (d, "normalisation.npz")


@case("encoder-npz")
def case_artifact_json_kind(w: Workspace) -> CaseResult:
    d = w.copy(w.pca, "enc_kind")
    w.edit_json(d / "artifact.json", kind="umap")
    return "load_encoder: artifact.json kind 'umap'", _load_encoder(d), (d, "kind")


@case("encoder-npz")
def case_artifact_json_latent_dim(w: Workspace) -> CaseResult:
    d = w.copy(w.pca, "enc_latent")
    w.edit_json(d / "artifact.json", latent_dim=7)
    return "load_encoder: artifact.json latent_dim disagrees with config", _load_encoder(d), \
        (d, "latent_dim")


@case("encoder-npz", warning=True)
def case_encoder_of_other_env(w: Workspace) -> CaseResult:
    d = w.copy(w.pca, "enc_env2d")
    argv = ["act", "train", "--encoder", str(d), "--out", w.out("enc_env2d_run"), *_tiny(TINY_TRAIN_ARGS)]
    return "act train: an encoder fitted on Walk3D-v1 in Walk2D-v1 (warns)", argv, (d, ENV_3D, ENV_2D)


# -- torch weights ---------------------------------------------------------------------------------------------


@case("torch-weights")
def case_weights_truncated(w: Workspace) -> CaseResult:
    d = w.copy(w.ae, "ae_trunc")
    _truncate(d / "weights.pt")
    return "load_encoder: truncated weights.pt", _load_encoder(d), (d, "weights.pt")


@case("torch-weights")
def case_weights_garbage(w: Workspace) -> CaseResult:
    d = w.copy(w.ae, "ae_garbage")
    (d / "weights.pt").write_bytes(b"\x80\x04garbage" * 40)
    return "see report: garbage weights.pt", _see_report(w, d, "ae_garbage"), (d, "weights.pt")


@case("torch-weights")
def case_weights_other_architecture(w: Workspace) -> CaseResult:
    import torch

    d = w.copy(w.ae, "ae_arch")
    sd = torch.load(d / "weights.pt", weights_only=True)
    torch.save({k: torch.zeros(3, 3) for k in sd}, d / "weights.pt")
    return "load_encoder: weights.pt of another architecture", _load_encoder(d), (d, "weights.pt")


@case("torch-weights")
def case_weights_not_a_state_dict(w: Workspace) -> CaseResult:
    import torch

    d = w.copy(w.ae, "ae_obj")
    torch.save([1, 2, 3], d / "weights.pt")
    return "load_encoder: weights.pt holding a list", _load_encoder(d), (d, "weights.pt")


@case("torch-weights")
def case_weights_pickle_code(w: Workspace) -> CaseResult:
    d = w.copy(w.ae, "ae_code")
    (d / "weights.pt").write_bytes(pickle.dumps(Path("/")))
    return "load_encoder: weights.pt a pickle of an arbitrary object", _load_encoder(d), (d, "weights.pt")


@case("torch-weights")
def case_weights_missing(w: Workspace) -> CaseResult:
    d = w.copy(w.ae, "ae_noweights")
    (d / "weights.pt").unlink()
    return "load_encoder: weights.pt missing", _load_encoder(d), (d, "weights.pt")


@case("torch-weights")
def case_pca_joblib_truncated(w: Workspace) -> CaseResult:
    d = w.copy(w.pca, "pca_trunc")
    _truncate(d / "pca.joblib")
    return "load_encoder: truncated pca.joblib", _load_encoder(d), (d, "pca.joblib")


@case("torch-weights")
def case_pca_joblib_wrong_size(w: Workspace) -> CaseResult:
    import joblib
    import numpy as np
    from sklearn.decomposition import PCA

    d = w.copy(w.pca, "pca_size")
    joblib.dump(PCA(2).fit(np.random.default_rng(0).normal(size=(20, 5))), d / "pca.joblib")
    return "load_encoder: pca.joblib fitted on 5 columns", _load_encoder(d), (d, "pca.joblib")


# -- pickles: vecnormalize.pkl, CMA state.pkl --------------------------------------------------------------------


def _evaluate(d: Path) -> list[str]:
    return ["act", "evaluate", str(d), "--episodes", "1", "--max-steps", "3"]


@case("pickle")
def case_vecnorm_truncated(w: Workspace) -> CaseResult:
    d = w.run_copy("run_vn_trunc")
    _truncate(d / "vecnormalize.pkl")
    return "act evaluate: truncated vecnormalize.pkl", _evaluate(d), (d, "vecnormalize.pkl")


@case("pickle")
def case_vecnorm_garbage(w: Workspace) -> CaseResult:
    d = w.run_copy("run_vn_garbage")
    (d / "vecnormalize.pkl").write_bytes(b"not a pickle at all")
    return "act evaluate: garbage vecnormalize.pkl", _evaluate(d), (d, "vecnormalize.pkl")


@case("pickle")
def case_vecnorm_wrong_object(w: Workspace) -> CaseResult:
    d = w.run_copy("run_vn_dict")
    (d / "vecnormalize.pkl").write_bytes(pickle.dumps({"obs_rms": None}))
    return "act evaluate: vecnormalize.pkl holding a dict", _evaluate(d), (d, "vecnormalize.pkl")


@case("pickle")
def case_vecnorm_other_shape(w: Workspace) -> CaseResult:
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    d = w.run_copy("run_vn_shape")

    class Small(gym.Env):  # type: ignore[type-arg]
        observation_space = gym.spaces.Box(-1.0, 1.0, (5,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    vn = VecNormalize(DummyVecEnv([Small]))
    vn.save(str(d / "vecnormalize.pkl"))
    return "act evaluate: vecnormalize.pkl of 5 observations", _evaluate(d), (d, "vecnormalize.pkl")


@case("pickle")
def case_vecnorm_nan(w: Workspace) -> CaseResult:
    import numpy as np

    from musclewalk.envs.run_folder import read_vecnormalize

    d = w.run_copy("run_vn_nan")
    vn = read_vecnormalize(d / "vecnormalize.pkl")
    vn.obs_rms.var = np.full_like(vn.obs_rms.var, np.nan)
    vn.venv, vn.class_attributes, vn.returns = None, {}, None
    (d / "vecnormalize.pkl").write_bytes(pickle.dumps(vn))
    return "act evaluate: NaN variance in vecnormalize.pkl", _evaluate(d), (d, "vecnormalize.pkl")


@case("pickle")
def case_vecnorm_missing(w: Workspace) -> CaseResult:
    d = w.run_copy("run_vn_missing")
    (d / "vecnormalize.pkl").unlink()
    return "act evaluate: vecnormalize.pkl missing", _evaluate(d), (d, "vecnormalize.pkl")


def _resume_cma(d: Path) -> list[str]:
    return ["control", "optimize", "--out", str(d), "--config", str(d / "config.json"), "--generations", "2",
            "--no-progress"]


@case("pickle")
def case_cma_state_truncated(w: Workspace) -> CaseResult:
    d = w.copy(w.cma, "cma_trunc")
    _truncate(d / "state.pkl")
    return "control optimize (resume): truncated state.pkl", _resume_cma(d), (d, "state.pkl")


@case("pickle")
def case_cma_state_empty(w: Workspace) -> CaseResult:
    d = w.copy(w.cma, "cma_empty")
    (d / "state.pkl").write_bytes(b"")
    return "control optimize (resume): empty state.pkl", _resume_cma(d), (d, "state.pkl")


@case("pickle")
def case_cma_state_garbage(w: Workspace) -> CaseResult:
    d = w.copy(w.cma, "cma_garbage")
    (d / "state.pkl").write_bytes(b"\x80\x05garbage\x00\xff" * 20)
    return "control optimize (resume): garbage state.pkl", _resume_cma(d), (d, "state.pkl")


@case("pickle")
def case_cma_state_wrong_object(w: Workspace) -> CaseResult:
    d = w.copy(w.cma, "cma_dict")
    (d / "state.pkl").write_bytes(pickle.dumps({"generation": 1}))
    return "control optimize (resume): state.pkl holding a dict", _resume_cma(d), (d, "state.pkl")


@case("pickle")
def case_cma_state_other_dimension(w: Workspace) -> CaseResult:
    from musclewalk.control.optimize import _thaw

    d = w.copy(w.cma, "cma_dim")
    st = _thaw((d / "state.pkl").read_bytes())
    st.best_x = (st.best_x or [])[:10]
    (d / "state.pkl").write_bytes(pickle.dumps(st))
    return "control optimize (resume): state.pkl best_x of 10 parameters", _resume_cma(d), (d, "state.pkl")


@case("pickle")
def case_cma_config_malformed(w: Workspace) -> CaseResult:
    d = w.copy(w.cma, "cma_cfg")
    (d / "config.json").write_text('{"env": "Walk2D", ')
    argv = ["control", "optimize", "--out", str(d), *_tiny(TINY_OPTIMIZE_ARGS, ["generations", "popsize"]),
            "--popsize", "2", "--generations", "2"]
    return "control optimize (resume): malformed RUN/config.json", argv, (d, "config.json")


@case("pickle")
def case_cma_config_changed(w: Workspace) -> CaseResult:
    d = w.copy(w.cma, "cma_changed")
    argv = ["control", "optimize", "--out", str(d), "--config", str(d / "config.json"), "--speed", "1.5",
            "--generations", "2", "--no-progress"]
    return "control optimize (resume): another speed", argv, (d, "speed")


# -- zips: model.zip -------------------------------------------------------------------------------------------


def _rezip(p: Path, drop: Sequence[str] = (), replace: dict[str, bytes] | None = None) -> None:
    with zipfile.ZipFile(p) as z:
        members = {n: z.read(n) for n in z.namelist()}
    for n in drop:
        members.pop(n, None)
    members.update(replace or {})
    with zipfile.ZipFile(p, "w") as z:
        for n, data in members.items():
            z.writestr(n, data)


@case("model-zip")
def case_model_truncated(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_trunc")
    _truncate(d / "model.zip")
    return "act evaluate: truncated model.zip", _evaluate(d), (d, "model.zip")


@case("model-zip")
def case_model_garbage(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_garbage")
    (d / "model.zip").write_bytes(b"this is no zip" * 30)
    return "act evaluate: garbage model.zip", _evaluate(d), (d, "model.zip")


@case("model-zip")
def case_model_no_policy(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_nopolicy")
    _rezip(d / "model.zip", drop=["policy.pth"])
    return "act evaluate: model.zip without policy.pth", _evaluate(d), (d, "policy.pth")


@case("model-zip")
def case_model_data_not_json(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_data")
    _rezip(d / "model.zip", replace={"data": b"{not json"})
    return "act evaluate: model.zip 'data' not JSON", _evaluate(d), (d, "data")


@case("model-zip")
def case_model_policy_garbage(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_pth")
    _rezip(d / "model.zip", replace={"policy.pth": b"garbage" * 10})
    return "act evaluate: model.zip policy.pth garbage", _evaluate(d), (d, "model.zip")


@case("model-zip")
def case_model_policy_other_shape(w: Workspace) -> CaseResult:
    import torch

    d = w.run_copy("run_zip_shape")
    with zipfile.ZipFile(d / "model.zip") as z:
        sd = torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True)
    buf = io.BytesIO()
    torch.save({k: torch.zeros(2, 2) for k in sd}, buf)
    _rezip(d / "model.zip", replace={"policy.pth": buf.getvalue()})
    return "act evaluate: policy.pth of another network", _evaluate(d), (d, "model.zip")


@case("model-zip")
def case_model_empty_zip(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_empty")
    with zipfile.ZipFile(d / "model.zip", "w"):
        pass
    return "act evaluate: an empty zip", _evaluate(d), (d, "model.zip")


@case("model-zip")
def case_model_checkpoint_missing(w: Workspace) -> CaseResult:
    d = w.run_copy("run_ckpt_missing")
    argv = [*_evaluate(d), "--checkpoint", str(d / "checkpoints" / "ppo_999_steps.zip")]
    return "act evaluate: --checkpoint missing", argv, ("ppo_999_steps.zip",)


@case("model-zip")
def case_model_checkpoint_directory(w: Workspace) -> CaseResult:
    d = w.run_copy("run_ckpt_dir")
    (d / "ckptdir.zip").mkdir()
    return "act evaluate: --checkpoint a directory", [*_evaluate(d), "--checkpoint", str(d / "ckptdir.zip")], \
        ("ckptdir.zip",)


@case("model-zip")
def case_model_of_encoder_run(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_swap")
    shutil.copyfile(w.run_pca / "model.zip", d / "model.zip")
    return "act evaluate: model.zip of an encoder run in a raw run", _evaluate(d), (d, "model.zip")


@case("model-zip")
def case_model_render(w: Workspace) -> CaseResult:
    d = w.run_copy("run_zip_render")
    _truncate(d / "model.zip")
    return "act render: truncated model.zip", ["act", "render", str(d), "--out", w.out("render.gif"),
                                                "--max-steps", "2"], (d, "model.zip")


# -- run folders: config.json, encoder copy, evaluation files ----------------------------------------------------


@case("run-folder")
def case_run_config_missing(w: Workspace) -> CaseResult:
    d = w.run_copy("run_nocfg")
    (d / "config.json").unlink()
    return "act evaluate: config.json missing", _evaluate(d), (d, "config.json")


@case("run-folder")
def case_run_config_not_json(w: Workspace) -> CaseResult:
    d = w.run_copy("run_cfg_json")
    _truncate(d / "config.json")
    return "act evaluate: truncated config.json", _evaluate(d), (d, "config.json")


@case("run-folder")
def case_run_config_transform(w: Workspace) -> CaseResult:
    d = w.run_copy("run_cfg_transform")
    w.edit_json(d / "config.json", action_transform="relu")
    return "act evaluate: action_transform 'relu'", _evaluate(d), (d, "action_transform")


@case("run-folder")
def case_run_config_steps(w: Workspace) -> CaseResult:
    d = w.run_copy("run_cfg_steps")
    w.edit_json(d / "config.json", max_episode_steps=0)
    return "act evaluate: max_episode_steps 0", _evaluate(d), (d, "max_episode_steps")


@case("run-folder")
def case_run_config_obs_auto(w: Workspace) -> CaseResult:
    d = w.run_copy("run_cfg_obs")
    w.edit_json(d / "config.json", obs_normalization="auto")
    return "act evaluate: obs_normalization unresolved", _evaluate(d), (d, "obs_normalization")


@case("run-folder")
def case_run_config_env_kwargs_unknown(w: Workspace) -> CaseResult:
    d = w.run_copy("run_cfg_kw")
    w.edit_json(d / "config.json", env_kwargs={"init": "reference", "init_activatoin": 0.1})
    return "act evaluate: env_kwargs unknown field", _evaluate(d), (d, "init_activatoin")


@case("run-folder")
def case_run_config_env_kwargs_phase(w: Workspace) -> CaseResult:
    d = w.run_copy("run_cfg_phase")
    (d / "vecnormalize.pkl").unlink()
    w.edit_json(d / "config.json", obs_normalization="none",
                env_kwargs={"init": "reference", "phase_observation": True})
    return "act evaluate: config.json adds the phase observation", _evaluate(d), (d, "model.zip")


@case("run-folder")
def case_run_encoder_copy_missing(w: Workspace) -> CaseResult:
    d = w.copy(w.run_pca, "run_enc_gone")
    shutil.rmtree(d / "encoder")
    return "act evaluate: RUN/encoder missing", _evaluate(d), (d, "encoder")


@case("run-folder")
def case_run_encoder_artifact_damaged(w: Workspace) -> CaseResult:
    d = w.copy(w.run_pca, "run_enc_meta")
    (d / "encoder" / "artifact.json").write_text("[]")
    return "act evaluate: RUN/encoder/artifact.json a list", _evaluate(d), (d, "artifact.json")


@case("run-folder")
def case_run_resume_config_damaged(w: Workspace) -> CaseResult:
    d = w.run_copy("run_resume")
    w.edit_json(d / "config.json", n_steps="many")
    return "act train --resume: config.json n_steps a string", ["act", "train", "--resume", str(d)], \
        (d, "n_steps")


@case("run-folder")
def case_evaluation_json_malformed(w: Workspace) -> CaseResult:
    d = w.copy(w.evaluation, "eval_json")
    _truncate(d / "evaluation.json")
    return "compare: truncated evaluation.json", ["compare", str(d), "--out", w.out("eval_json_report")], \
        (d, "evaluation.json")


@case("run-folder")
def case_evaluation_json_fields(w: Workspace) -> CaseResult:
    d = w.copy(w.evaluation, "eval_fields")
    (d / "evaluation.json").write_text(json.dumps({"label": "x"}))
    return "compare: evaluation.json without its fields", ["compare", str(d), "--out", w.out("eval_fields_report")], \
        (d, "evaluation.json")


@case("run-folder")
def case_evaluation_rollout_truncated(w: Workspace) -> CaseResult:
    d = w.copy(w.evaluation, "eval_npz")
    for p in d.glob("rollouts/*.npz"):
        _truncate(p)
    return "compare: truncated rollout .npz", ["compare", str(d), "--out", w.out("eval_npz_report")], \
        (d, ".npz")


# -- .mot / .sto -------------------------------------------------------------------------------------------------


def _motion_info(p: Path) -> list[str]:
    return ["motion", "info", str(p)]


def _reference_env(p: Path) -> Callable[[], object]:
    return _gym_make(ENV_2D, reference=str(p))


def _header_end(lines: Sequence[str]) -> int:
    return next(i for i, s in enumerate(lines) if s.strip().lower() == "endheader")


@case("mot")
def case_mot_truncated(w: Workspace) -> CaseResult:
    p = w.mot("mot_trunc.mot", w.mot_lines[:40])
    return "motion info: truncated .mot", _motion_info(p), (p, "nRows")


@case("mot")
def case_mot_truncated_mid_row(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    p = w.write("mot_midrow.mot", "\n".join(lines[:-1]) + "\n" + lines[-1][: len(lines[-1]) // 2])
    return "motion info: .mot cut in the middle of a row", _motion_info(p), (p,)


@case("mot")
def case_mot_no_endheader(w: Workspace) -> CaseResult:
    p = w.mot("mot_noend.mot", [s for s in w.mot_lines if s.strip() != "endheader"])
    return "motion info: no endheader", _motion_info(p), (p, "endheader")


@case("mot")
def case_mot_no_nrows(w: Workspace) -> CaseResult:
    p = w.mot("mot_nonrows.sto", [s for s in w.mot_lines if not s.startswith("nRows")])
    return "motion info: .sto without nRows", _motion_info(p), (p, "nRows")


@case("mot")
def case_mot_ncolumns(w: Workspace) -> CaseResult:
    p = w.mot("mot_ncols.mot", [("nColumns=12" if s.startswith("nColumns") else s) for s in w.mot_lines])
    return "motion info: nColumns disagrees", _motion_info(p), (p, "nColumns")


@case("mot")
def case_mot_in_degrees_maybe(w: Workspace) -> CaseResult:
    p = w.mot("mot_indeg.mot", [("inDegrees=maybe" if s.startswith("inDegrees") else s) for s in w.mot_lines])
    return "motion info: inDegrees=maybe", _motion_info(p), (p, "inDegrees")


@case("mot")
def case_mot_degrees_as_radians_convert(w: Workspace) -> CaseResult:
    p = w.mot("mot_degrad.mot", [("inDegrees=no" if s.startswith("inDegrees") else s) for s in w.mot_lines])
    return "motion convert: degrees flagged as radians", \
        ["motion", "convert", str(p), "--out", w.out("mot_degrad_out.mot")], (p, "inDegrees")


@case("mot")
def case_mot_degrees_as_radians_reference(w: Workspace) -> CaseResult:
    p = w.mot("mot_degrad_ref.mot", [("inDegrees=no" if s.startswith("inDegrees") else s) for s in w.mot_lines])
    return "gym.make reference: degrees flagged as radians", _reference_env(p), (p, "inDegrees")


@case("mot")
def case_mot_nan(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    k = _header_end(lines) + 5
    lines[k] = "\t".join([lines[k].split("\t")[0], "nan", *lines[k].split("\t")[2:]])
    p = w.mot("mot_nan.mot", lines)
    return "motion info: a NaN value", _motion_info(p), (p, "pelvis_tilt")


@case("mot")
def case_mot_non_numeric(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    k = _header_end(lines) + 3
    cells = lines[k].split("\t")
    cells[3] = "abc"
    lines[k] = "\t".join(cells)
    p = w.mot("mot_abc.mot", lines)
    return "motion info: a non-numeric value", _motion_info(p), (p,)


@case("mot")
def case_mot_time_backwards(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    k = _header_end(lines) + 4
    lines[k], lines[k + 1] = lines[k + 1], lines[k]
    p = w.mot("mot_time.mot", lines)
    return "motion info: time not increasing", _motion_info(p), (p, "time")


@case("mot")
def case_mot_missing_coordinate_convert(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    h = _header_end(lines)
    names = lines[h + 1].split("\t")
    j = names.index("knee_angle_l")
    rows = ["\t".join(c for i, c in enumerate(s.split("\t")) if i != j) for s in lines[h + 1:]]
    head = [("nColumns=17" if s.startswith("nColumns") else s) for s in lines[: h + 1]]
    p = w.mot("mot_noknee.mot", head + rows)
    return "motion convert: knee_angle_l missing", ["motion", "convert", str(p), "--out", w.out("mot_noknee_o.mot")], \
        (p, "knee_angle_l")


@case("mot")
def case_mot_missing_coordinate_reference(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    h = _header_end(lines)
    names = lines[h + 1].split("\t")
    j = names.index("hip_flexion_r")
    rows = ["\t".join(c for i, c in enumerate(s.split("\t")) if i != j) for s in lines[h + 1:]]
    head = [("nColumns=17" if s.startswith("nColumns") else s) for s in lines[: h + 1]]
    p = w.mot("mot_nohip.mot", head + rows)
    return "gym.make reference: hip_flexion_r missing", _reference_env(p), (p, "hip_flexion_r")


@case("mot")
def case_mot_other_model_reference(w: Workspace) -> CaseResult:
    p = w.copy(OTHER_MOT, "mot_othermodel.mot")
    return "gym.make reference: another model's .mot (knee flexion positive)", _reference_env(p), (p,)


@case("mot")
def case_mot_directory(w: Workspace) -> CaseResult:
    p = w.path("mot_dir.mot")
    p.mkdir()
    return "motion info: a directory", _motion_info(p), (p, "folder")


@case("mot")
def case_mot_empty(w: Workspace) -> CaseResult:
    p = w.write("mot_empty.mot", "")
    return "motion info: empty file", _motion_info(p), (p, "empty")


@case("mot")
def case_mot_binary(w: Workspace) -> CaseResult:
    p = w.write("mot_binary.mot", bytes(range(256)) * 4)
    return "motion info: binary garbage", _motion_info(p), (p,)


@case("mot")
def case_mot_reference_standing(w: Workspace) -> CaseResult:
    lines = list(w.mot_lines)
    h = _header_end(lines)
    rows = lines[h + 2:]
    first = rows[0].split("\t")
    body = ["\t".join([r.split("\t")[0], *first[1:]]) for r in rows]
    p = w.mot("mot_still.mot", lines[: h + 2] + body)
    return "gym.make reference: a motion without a gait cycle", _reference_env(p), (p,)


@case("mot")
def case_mot_mapping_bad(w: Workspace) -> CaseResult:
    m = w.write_json("mot_mapping.json", {"knee_angle_r": 3})
    return "motion convert --from: mapping of numbers", \
        ["motion", "convert", str(GOOD_MOT), "--from", str(m), "--out", w.out("mot_map_o.mot")], (m,)


@case("mot")
def case_mot_mapping_column_missing(w: Workspace) -> CaseResult:
    m = w.write_json("mot_mapcol.json", {"knee_angle_r": "knee_flexion_r"})
    return "motion convert --from: mapped column not in the file", \
        ["motion", "convert", str(GOOD_MOT), "--from", str(m), "--out", w.out("mot_mapcol_o.mot")], \
        ("knee_flexion_r", GOOD_MOT)


# -- ASF / AMC ---------------------------------------------------------------------------------------------------


def _amc_info(amc: Path, asf: Path | None) -> list[str]:
    return ["motion", "info", str(amc), *(["--asf", str(asf)] if asf is not None else [])]


@case("asf-amc")
def case_amc_without_asf(w: Workspace) -> CaseResult:
    amc = w.write("amc_noasf.amc", w.amc_head)
    return "motion info: .amc without --asf", _amc_info(amc, None), (amc, "--asf")


@case("asf-amc")
def case_asf_truncated(w: Workspace) -> CaseResult:
    asf = w.write("asf_trunc.asf", CMU_ASF.read_text()[:2500])
    amc = w.write("asf_trunc.amc", w.amc_head)
    return "motion info: truncated .asf", _amc_info(amc, asf), (asf,)


@case("asf-amc")
def case_asf_binary(w: Workspace) -> CaseResult:
    asf = w.write("asf_binary.asf", bytes(range(256)) * 8)
    amc = w.write("asf_binary.amc", w.amc_head)
    return "motion info: binary .asf", _amc_info(amc, asf), (asf,)


@case("asf-amc")
def case_asf_directory(w: Workspace) -> CaseResult:
    asf = w.path("asf_dir.asf")
    asf.mkdir()
    amc = w.write("asf_dir.amc", w.amc_head)
    return "motion info: --asf a directory", _amc_info(amc, asf), (asf,)


@case("asf-amc")
def case_amc_bad_frame(w: Workspace) -> CaseResult:
    lines = w.amc_head.splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith("rtibia"))
    lines[k] = "rtibia 1.0 2.0 3.0"
    amc = w.write("amc_frame.amc", "\n".join(lines) + "\n")
    return "motion info: .amc frame with 3 values for rtibia", _amc_info(amc, CMU_ASF), (amc, "rtibia")


@case("asf-amc")
def case_amc_unknown_bone(w: Workspace) -> CaseResult:
    lines = w.amc_head.splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith("rtibia"))
    lines.insert(k, "rwing 1.0")
    amc = w.write("amc_bone.amc", "\n".join(lines) + "\n")
    return "motion info: .amc bone not in the .asf", _amc_info(amc, CMU_ASF), (amc, "rwing")


@case("asf-amc")
def case_amc_empty(w: Workspace) -> CaseResult:
    amc = w.write("amc_empty.amc", "")
    return "motion info: empty .amc", _amc_info(amc, CMU_ASF), (amc,)


@case("asf-amc")
def case_amc_convert_nan(w: Workspace) -> CaseResult:
    lines = w.amc_head.splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith("rfemur"))
    lines[k] = "rfemur nan 0 0"
    amc = w.write("amc_nan.amc", "\n".join(lines) + "\n")
    return "motion convert: .amc with a NaN angle", ["motion", "convert", str(amc), "--asf", str(CMU_ASF), "--out",
                                                      w.out("amc_nan_o.mot")], (amc, "rfemur")


# -- .osim -------------------------------------------------------------------------------------------------------


def _build(p: Path, w: Workspace) -> list[str]:
    return ["model", "build", "--osim", str(p), "--out", w.out(p.stem + "_out.xml")]


@case("osim", warning=True)
def case_osim_millard_muscle(w: Workspace) -> CaseResult:
    p = w.write("osim_millard.osim", tiny_osim(muscle="Millard2012EquilibriumMuscle"))
    return "model build: a Millard2012EquilibriumMuscle (warns, built as Thelen)", _build(p, w), \
        ("flexor", "Millard2012EquilibriumMuscle", "Thelen2003Muscle")


@case("osim")
def case_osim_unsupported_muscle(w: Workspace) -> CaseResult:
    p = w.write("osim_schutte.osim", tiny_osim(muscle="Schutte1993Muscle_Deprecated"))
    return "model build: a Schutte1993Muscle_Deprecated", _build(p, w), (p, "Schutte1993Muscle_Deprecated")


@case("osim")
def case_osim_malformed_xml(w: Workspace) -> CaseResult:
    p = w.write("osim_xml.osim", tiny_osim()[:700])
    return "model build: truncated XML", _build(p, w), (p, "XML")


@case("osim")
def case_osim_unsupported_joint(w: Workspace) -> CaseResult:
    p = w.write("osim_ball.osim", tiny_osim(joint="BallJoint"))
    return "model build: a BallJoint", _build(p, w), (p, "BallJoint")


@case("osim")
def case_osim_missing_force(w: Workspace) -> CaseResult:
    p = w.write("osim_nof0.osim", tiny_osim().replace("<max_isometric_force>1000</max_isometric_force>", ""))
    return "model build: muscle without max_isometric_force", _build(p, w), (p, "max_isometric_force")


@case("osim")
def case_osim_negative_length(w: Workspace) -> CaseResult:
    p = w.write("osim_l0.osim", tiny_osim(l0="-0.1"))
    return "model build: negative optimal_fiber_length", _build(p, w), (p, "optimal_fiber_length")


@case("osim")
def case_osim_non_numeric(w: Workspace) -> CaseResult:
    p = w.write("osim_f0.osim", tiny_osim(f0="strong"))
    return "model build: max_isometric_force 'strong'", _build(p, w), (p, "max_isometric_force")


@case("osim")
def case_osim_version4(w: Workspace) -> CaseResult:
    p = w.write("osim_v4.osim", tiny_osim(version="40000"))
    return "model build: OpenSim 4 document version", _build(p, w), (p, "Version")


@case("osim")
def case_osim_path_wrap(w: Workspace) -> CaseResult:
    wrap = "<PathWrapSet><objects><PathWrap name=\"w\"><wrap_object>cyl</wrap_object></PathWrap></objects>" \
           "</PathWrapSet>"
    p = w.write("osim_wrap.osim", tiny_osim(wrap=wrap))
    return "model build: path wrapping", _build(p, w), (p, "wrap")


@case("osim")
def case_osim_not_opensim(w: Workspace) -> CaseResult:
    p = w.write("osim_mjcf.osim", "<mujoco model=\"x\"><worldbody/></mujoco>")
    return "model build: an MJCF file as .osim", _build(p, w), (p, "OpenSimDocument")


@case("osim")
def case_osim_missing(w: Workspace) -> CaseResult:
    p = w.root / "cases" / "no_such_model.osim"
    return "model build: .osim missing", _build(p, w), (p,)


@case("osim")
def case_osim_directory(w: Workspace) -> CaseResult:
    p = w.path("osim_dir.osim")
    p.mkdir()
    return "model build: .osim a directory", _build(p, w), (p,)


# -- MJCF --------------------------------------------------------------------------------------------------------


@case("mjcf")
def case_mjcf_not_xml(w: Workspace) -> CaseResult:
    p = w.write("mjcf_notxml.xml", "this is not xml <mujoco")
    return "model info: MJCF not XML", ["model", "info", "--model", str(p)], (p,)


@case("mjcf")
def case_mjcf_missing(w: Workspace) -> CaseResult:
    p = w.root / "cases" / "no_such_model.xml"
    return "model info: MJCF missing", ["model", "info", "--model", str(p)], (p,)


@case("mjcf")
def case_mjcf_no_actuators_env(w: Workspace) -> CaseResult:
    import re

    text = re.sub(r"<actuator>.*?</actuator>", "", MJCF.read_text(), flags=re.S)
    p = w.write("mjcf_noact.xml", text)
    return "gym.make model=MJCF without actuators", _gym_make(ENV_3D, model=str(p)), (p, "muscle")


@case("mjcf")
def case_mjcf_no_actuators_info(w: Workspace) -> CaseResult:
    import re

    text = re.sub(r"<actuator>.*?</actuator>", "", MJCF.read_text(), flags=re.S)
    p = w.write("mjcf_noact_info.xml", text)
    return "model info --impairment stroke_r: MJCF without actuators", \
        ["model", "info", "--model", str(p), "--impairment", "stroke_r"], (p, "soleus_r")


@case("mjcf")
def case_mjcf_other_model_env(w: Workspace) -> CaseResult:
    p = w.write("mjcf_tiny.xml", "<mujoco model=\"tiny\"><worldbody><body name=\"b\"><freejoint/>"
                                 "<geom size=\"0.1\"/></body></worldbody></mujoco>")
    return "gym.make model=an unrelated MJCF", _gym_make(ENV_3D, model=str(p)), (p,)


@case("mjcf")
def case_mjcf_unknown_model_name(w: Workspace) -> CaseResult:
    return "model info --model unknown name", ["model", "info", "--model", "gait14dof22musc_4d"], \
        ("gait14dof22musc_4d",)


@case("mjcf")
def case_mjcf_device_unknown(w: Workspace) -> CaseResult:
    return "model info --device unknown", ["model", "info", "--device", "jetpack"], ("jetpack",)


@case("mjcf")
def case_mjcf_render_not_xml(w: Workspace) -> CaseResult:
    p = w.write("mjcf_render.xml", "<mujoco><worldbody><body></mujoco>")
    return "model render: MJCF not well-formed", ["model", "render", "--model", str(p), "--out", w.out("r.png")], \
        (p,)


# ------------------------------------------------------------------------------------------------------ running


@dataclass(frozen=True)
class Result:
    """The outcome of one case: its ``name``, ``outcome`` (one of :data:`OUTCOMES`) and ``message`` (what it
    printed or raised, shortened)."""

    case: Case
    name: str
    outcome: str
    message: str
    seconds: float


def _names_all(text: str, mention: Sequence[Mention]) -> bool:
    """Whether ``text`` names every Path of ``mention`` (its full path or its name) and, outside those, every
    string (case-insensitive): a field named ``env`` is not found in a file name ``opt_env.json``."""
    rest = text
    for m in mention:
        if isinstance(m, Path):
            full, name = str(m), m.name
            if full in rest:
                rest = rest.replace(full, " ")
            elif name in rest:
                rest = rest.replace(name, " ")
            else:
                return False
    low = rest.lower()
    return all(m.lower() in low for m in mention if isinstance(m, str))


def _short(text: str, n: int = 240) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[: n - 3] + "..."


@contextlib.contextmanager
def _captured() -> Iterator[tuple[io.StringIO, io.StringIO, list[warnings.WarningMessage]]]:
    out, err = io.StringIO(), io.StringIO()
    root = logging.getLogger()
    handler = logging.StreamHandler(err)
    root.addHandler(handler)
    try:
        with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(err):
            warnings.simplefilter("always")
            yield out, err, caught
    finally:
        root.removeHandler(handler)


def _classify_error(exc: BaseException, mention: Sequence[Mention]) -> tuple[str, str]:
    msg = f"{type(exc).__name__}: {exc}"
    if isinstance(exc, BOUNDARY_ERRORS) and _names_all(str(exc), mention):
        return CLEAR, msg
    if isinstance(exc, (ValueError, OSError, KeyError)):
        return VAGUE, msg
    return TRACEBACK, msg + " | " + _short("".join(traceback.format_tb(exc.__traceback__)[-2:]), 300)


def _warned(c: Case, caught: Sequence[warnings.WarningMessage], mention: Sequence[Mention]) -> str | None:
    if not c.warning:
        return None
    for wm in caught:
        if _names_all(str(wm.message), mention):
            return f"warning: {wm.message}"
    return None


def run_case(c: Case, w: Workspace, *, subprocess_cli: bool = False) -> Result:
    """Build case ``c`` in workspace ``w``, run it and classify the outcome."""
    t0 = time.perf_counter()
    name, target, mention = c.build(w)
    if callable(target):
        with _captured() as (_, err, caught):
            try:
                target()
            except Exception as exc:  # noqa: BLE001  (what it raises is what is classified)
                outcome, msg = _classify_error(exc, mention)
                return Result(c, name, outcome, _short(msg, 400), time.perf_counter() - t0)
        warned = _warned(c, caught, mention)
        return Result(c, name, WARNED if warned else SILENT, _short(warned or err.getvalue() or "accepted"),
                      time.perf_counter() - t0)
    if subprocess_cli:
        env = {**os.environ, "PYTHONWARNINGS": "always"}
        p = subprocess.run([sys.executable, "-m", "musclewalk.cli", *target], capture_output=True, text=True,
                           cwd=REPO, env=env, timeout=600)
        err = p.stderr
        dt = time.perf_counter() - t0
        if "Traceback (most recent call last)" in err:
            return Result(c, name, TRACEBACK, _short(err[-400:], 400), dt)
        if p.returncode != 0:
            return Result(c, name, CLEAR if _names_all(err, mention) else VAGUE, _short(err), dt)
        if c.warning and _names_all(err, mention) and "Warning" in err:
            return Result(c, name, WARNED, _short(err), dt)
        return Result(c, name, SILENT, _short(err or p.stdout or "exit 0"), dt)
    from musclewalk.cli import main

    with _captured() as (_, err, caught):
        try:
            rc = main(target)
        except SystemExit as exc:  # argparse refusing an option value
            rc = exc.code if isinstance(exc.code, int) else 2
        except Exception as exc:  # noqa: BLE001  (the CLI would print this traceback)
            msg = f"{type(exc).__name__}: {exc}"
            tb = _short("".join(traceback.format_tb(exc.__traceback__)[-2:]), 300)
            return Result(c, name, TRACEBACK, _short(msg, 400) + " | " + tb, time.perf_counter() - t0)
    dt = time.perf_counter() - t0
    text = err.getvalue()
    if "Traceback (most recent call last)" in text:
        return Result(c, name, TRACEBACK, _short(text[-400:], 400), dt)
    if rc != 0:
        return Result(c, name, CLEAR if _names_all(text, mention) else VAGUE, _short(text), dt)
    warned = _warned(c, caught, mention)
    return Result(c, name, WARNED if warned else SILENT, _short(warned or text or "exit 0"), dt)


def expected_outcome(c: Case) -> str:
    """What a case must give: WARNED for a ``warning`` case, else CLEAR."""
    return WARNED if c.warning else CLEAR


def counts(results: Sequence[Result]) -> dict[str, int]:
    return {o: sum(r.outcome == o for r in results) for o in OUTCOMES}


def passed(results: Sequence[Result]) -> bool:
    n = counts(results)
    wrong_warn = sum(r.outcome == WARNED and not r.case.warning for r in results)
    return n[TRACEBACK] == 0 and n[SILENT] == 0 and n[VAGUE] <= 2 and wrong_warn == 0


def table(results: Sequence[Result], width: int = 110) -> str:
    lines = [f"{'case':44s} {'family':24s} {'outcome':9s} {'s':>5s}  message", "-" * width]
    for r in results:
        lines.append(f"{r.case.name[:44]:44s} {r.case.family[:24]:24s} {r.outcome:9s} {r.seconds:5.1f}  "
                     f"{r.message[: max(20, width - 88)]}")
    n = counts(results)
    lines += ["-" * width, f"{len(results)} cases: " + ", ".join(f"{o} {n[o]}" for o in OUTCOMES)]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-k", dest="select", default=None, help="only the cases whose name or family contains this")
    p.add_argument("--subprocess", action="store_true", help="run CLI cases as `python -m musclewalk.cli`")
    p.add_argument("--keep", default=None, help="workspace folder to use and keep (default: a temp folder)")
    p.add_argument("--full", action="store_true", help="print whole messages")
    a = p.parse_args(argv)
    cases = [c for c in CASES if a.select is None or a.select in c.name or a.select in c.family]
    with contextlib.ExitStack() as stack:
        root = a.keep or stack.enter_context(tempfile.TemporaryDirectory(prefix="musclewalk_audit_"))
        w = Workspace(root)
        results = []
        for c in cases:
            r = run_case(c, w, subprocess_cli=a.subprocess)
            results.append(r)
            print(f"{r.outcome:9s} {r.seconds:5.1f}s {r.case.name}: {r.message if a.full else r.message[:160]}",
                  file=sys.stderr, flush=True)
    print(table(results, width=10**6 if a.full else 160))
    return 0 if passed(results) else 1


if __name__ == "__main__":
    sys.exit(main())
