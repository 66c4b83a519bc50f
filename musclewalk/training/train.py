"""Phase 2 training: SB3 PPO on a walking env, writing a self-contained run folder (see
:mod:`musclewalk.envs.run_folder`).

    from musclewalk.training.config import TrainConfig
    from musclewalk.training.train import train, resume
    result = train(TrainConfig(env_kwargs={"init": "reference"}), "runs/raw")   # or encoder="runs/ae66"
    result = resume("runs/raw")    # after a crash: latest checkpoint, on to the same total_timesteps

SB3 is extended at its seams only: the VecEnv is built by :func:`musclewalk.training.vec.build_training_env`
(a reward wrapper can be inserted), the policy by ``policy_kwargs`` (frozen encoder extractor), and logging and
checkpoints are callbacks (:mod:`musclewalk.training.callbacks`).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from musclewalk.atomic_io import atomic_write_dir, atomic_write_json
from musclewalk.envs.make import make_env
from musclewalk.envs.run_folder import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    ENCODER_DIR,
    MODEL_FILE,
    MONITOR_DIR,
    TENSORBOARD_DIR,
    VERSIONS_FILE,
    check_model_file,
    checkpoints,
    monitor_session,
    vecnormalize_for,
)
from musclewalk.threads import torch_threads
from musclewalk.training.config import TrainConfig, policy_kwargs
from musclewalk.training.run import read_train_config
from musclewalk.training.vec import RewardPlugin, build_training_env, reward_plugin

TB_LOG_NAME = "PPO"


@dataclass(frozen=True)
class TrainResult:
    """What a :func:`train` / :func:`resume` call did."""

    run_dir: Path
    model_path: Path
    num_timesteps: int
    start_timesteps: int
    wall_s: float

    @property
    def steps_per_s(self) -> float:
        """Env steps per wall second of this call (learning included)."""
        return (self.num_timesteps - self.start_timesteps) / self.wall_s if self.wall_s > 0 else float("nan")


# --------------------------------------------------------------------------------------------- run metadata


def git_commit(cwd: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """``{"commit": sha or None, "dirty": bool or None}`` of the checkout holding this package (``git rev-parse
    HEAD``; None where git or the repository is unavailable)."""
    where = Path(cwd) if cwd is not None else Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, timeout=10,
                             check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return {"commit": os.environ.get("MUSCLEWALK_GIT_COMMIT"), "dirty": None}
    try:
        st = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=where,
                            capture_output=True, text=True, timeout=10, check=True).stdout
        dirty: bool | None = bool(st.strip())
    except (OSError, subprocess.SubprocessError):
        dirty = None
    return {"commit": sha or None, "dirty": dirty}


def versions(env_id: str) -> dict[str, Any]:
    """The content of ``versions.json``: package, env id and spec version, git commit, library versions."""
    import gymnasium as gym
    import mujoco
    import numpy as np
    import stable_baselines3
    import torch

    import musclewalk
    import musclewalk.envs  # noqa: F401  (registers the ids)

    try:
        spec = gym.spec(env_id)
        env_version = spec.version
    except gym.error.Error:
        env_version = None
    git = git_commit()
    return {
        "musclewalk": musclewalk.__version__,
        "env_id": env_id,
        "env_version": env_version,
        "git_commit": git["commit"],
        "git_dirty": git["dirty"],
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def recorded_config(config: TrainConfig, run_dir: Path) -> TrainConfig:
    """``config`` as ``RUN/config.json`` records it: the encoder artifact the run's copy was made from as a path
    relative to the run folder (``../enc_pca``), so a committed config holds no machine path; ``config.encoder``
    must be absolute (:meth:`TrainConfig.resolved`)."""
    if config.encoder is None:
        return config
    return dataclasses.replace(config, encoder=os.path.relpath(config.encoder, run_dir.resolve()))


def copy_encoder(source: str | os.PathLike[str], run_dir: Path) -> Path:
    """Copy the encoder artifact into ``RUN/encoder`` (through a hidden temporary folder and a rename,
    :func:`~musclewalk.atomic_io.atomic_write_dir`); an existing ``RUN/encoder`` is kept."""
    dest = run_dir / ENCODER_DIR
    if dest.exists():
        return dest
    src = Path(source)
    if not src.is_dir():
        raise FileNotFoundError(f"encoder {source}: no such artifact folder")
    return atomic_write_dir(dest, lambda tmp: shutil.copytree(src, tmp, dirs_exist_ok=True))


def check_encoder(encoder_dir: Path, config: TrainConfig) -> None:
    """Fail early if the artifact does not fit the env's observations (size, and layout where it records one);
    warn where it was fitted on another env's observations (its ``env_id``)."""
    from musclewalk.encoders import ENCODER_KINDS, load_encoder
    from musclewalk.encoders.base import read_artifact_meta

    env = make_env(config.env_id, config.effective_env_kwargs(), action_transform=config.action_transform)
    try:
        meta = read_artifact_meta(encoder_dir, ENCODER_KINDS)
        # the encoder sees the physics' observation; a phase block (phase_observation) is joined to its code
        u: Any = env.unwrapped  # the walking env behind the wrappers
        encoded = u.physics.layout
        layout = encoded if meta.get("layout") is not None else None
        load_encoder(encoder_dir, expected_layout=layout, expected_input_dim=encoded.size)
        fitted_on = meta.get("env_id")
    finally:
        env.close()
    if fitted_on is not None and fitted_on != config.env_id:
        import warnings

        warnings.warn(f"encoder {config.encoder}: fitted on observations of {fitted_on}, this run's env is "
                      f"{config.env_id} (the same layout, but the encoder's normalisation and code are those of "
                      f"{fitted_on}'s observations)", UserWarning, stacklevel=2)


# ----------------------------------------------------------------------------------------------------- train


def _callbacks(config: TrainConfig, run_dir: Path, plugin: RewardPlugin | None) -> list[Any]:
    from musclewalk.training.callbacks import (
        AtomicCheckpointCallback,
        BehaviourCloningCallback,
        CriticWarmupCallback,
        RewardTermsCallback,
    )
    from musclewalk.training.demonstrations import DEMO_FILE
    from musclewalk.training.vec import logged_terms

    extra = None if plugin is None else plugin.save
    own: list[Any] = [RewardTermsCallback(logged_terms(config.env_id))]
    if config.critic_warmup_steps > 0:  # before the cloning term: the actor is released first
        own.append(CriticWarmupCallback(config.critic_warmup_steps))
    if config.ppo_bc_steps > 0:  # before the checkpoint: a checkpoint holds the weights after both updates
        own.append(BehaviourCloningCallback(run_dir / DEMO_FILE, config.ppo_bc_steps, config.bc_learning_rate,
                                            config.batch_size, after_steps=config.critic_warmup_steps,
                                            seed=config.seed))
    own.append(AtomicCheckpointCallback(run_dir, config.checkpoint_freq, config.keep_checkpoints, extra))
    if config.eval_freq > 0:  # after the checkpoint: a kill while validating loses no checkpoint
        from musclewalk.training.callbacks import BestPolicyCallback

        own.append(BestPolicyCallback(
            run_dir, lambda: make_env(config.env_id, dict(config.env_kwargs), action_transform=config.action_transform,
                                      max_episode_steps=config.max_episode_steps),
            config.eval_freq, config.eval_episodes, config.eval_seed, config.eval_patience))
    return own + ([] if plugin is None else list(plugin.callbacks))


def _learn(model: Any, config: TrainConfig, run_dir: Path, start: int, t0: float,
           plugin: RewardPlugin | None) -> TrainResult:
    import warnings

    from musclewalk.training.callbacks import save_model

    remaining = config.total_timesteps - model.num_timesteps
    try:
        if remaining > 0:
            with warnings.catch_warnings():  # SB3's progress bar is tqdm.rich, which warns it is experimental
                warnings.filterwarnings("ignore", message="rich is experimental")
                model.learn(remaining, callback=_callbacks(config, run_dir, plugin), tb_log_name=TB_LOG_NAME,
                            reset_num_timesteps=model.num_timesteps == 0,  # a resumed run continues its TB log
                            progress_bar=config.progress_bar)
        path = save_model(model, run_dir / MODEL_FILE, None if plugin is None else plugin.save)
    finally:
        model.get_env().close()
    return TrainResult(run_dir, path, int(model.num_timesteps), start, time.perf_counter() - t0)


def is_run(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a run (its config, final model or a checkpoint): one to resume, not to start."""
    return (run_dir / CONFIG_FILE).exists() or (run_dir / MODEL_FILE).exists() or bool(checkpoints(run_dir))


def train(config: TrainConfig, run_dir: str | os.PathLike[str]) -> TrainResult:
    """Train a fresh PPO run into ``run_dir`` (which must not hold a run already; see :func:`resume`)."""
    with torch_threads(config.torch_threads):
        return _train(config, run_dir)


def _train(config: TrainConfig, run_dir: str | os.PathLike[str], restart: bool = False) -> TrainResult:
    from stable_baselines3 import PPO

    t0 = time.perf_counter()
    run = Path(run_dir)
    if not restart and is_run(run):
        raise ValueError(f"{run} already holds a run; continue it with --resume {run} or choose another --out")
    created = not run.exists()
    run.mkdir(parents=True, exist_ok=True)
    if restart and config.encoder is not None:  # the run's own record: its encoder path is relative to the run
        config = dataclasses.replace(config, encoder=str(run / config.encoder))
    cfg = config.resolved()
    venv = None
    try:
        encoder_dir = None
        if cfg.encoder is not None:
            encoder_dir = copy_encoder(cfg.encoder, run).resolve()
            check_encoder(encoder_dir, cfg)
        plugin = reward_plugin(cfg, run)
        venv = build_training_env(cfg, run, seed=cfg.seed, plugin=plugin)
        model = PPO("MlpPolicy", venv, learning_rate=cfg.learning_rate, n_steps=cfg.n_steps,
                    batch_size=cfg.batch_size, n_epochs=cfg.n_epochs, gamma=cfg.gamma, gae_lambda=cfg.gae_lambda,
                    clip_range=cfg.clip_range, ent_coef=cfg.ent_coef, vf_coef=cfg.vf_coef,
                    max_grad_norm=cfg.max_grad_norm, policy_kwargs=policy_kwargs(cfg, encoder_dir),
                    tensorboard_log=str(run / TENSORBOARD_DIR), seed=cfg.seed, device=cfg.device, verbose=0)
        # from here on the folder is a run: a kill leaves config.json, and --resume starts it again
        atomic_write_json(run / CONFIG_FILE, recorded_config(cfg, run).to_dict())
        atomic_write_json(run / VERSIONS_FILE, versions(cfg.env_id))
        if cfg.demonstrations is not None:
            _clone(model, cfg, run, venv)
    except BaseException:
        if venv is not None:
            venv.close()
        if not restart:
            _discard_start(run, created)
        raise
    return _learn(model, cfg, run, 0, t0, plugin)


def _discard_start(run: Path, created: bool) -> None:
    """Undo a start that failed before learning: the folder if this call created it, else what it wrote, so a
    re-run with the same ``--out`` is not refused."""
    if created:
        shutil.rmtree(run, ignore_errors=True)
        return
    for name in (CONFIG_FILE, VERSIONS_FILE):
        (run / name).unlink(missing_ok=True)
    for name in (TENSORBOARD_DIR, MONITOR_DIR):
        shutil.rmtree(run / name, ignore_errors=True)


def _clone(model: Any, cfg: TrainConfig, run: Path, venv: Any) -> None:
    """Behaviour cloning and DAgger of the fresh ``model`` on the run's demonstrator. The aggregate of the labels
    is kept in ``RUN/demonstrations.npz`` and the learner fitted on it in ``RUN/dagger_policy.pt`` after every
    round: a restart goes on from the last fitted round as if it had not stopped (an aggregate without its learner
    is fitted afresh). The figures and wall times go to ``RUN/bc.json``."""
    from musclewalk.training import demonstrations as demo

    assert cfg.demonstrations is not None
    _, params = demo.parse_demonstrator(cfg.demonstrations)
    obs_dim, nu = int(venv.observation_space.shape[0]), int(venv.action_space.shape[0])
    path, learner_path = run / demo.DEMO_FILE, run / demo.LEARNER_FILE

    def collect(learner: Any = None, round_: int = 0) -> Any:
        return demo.collect_reflex(params, cfg.env_id, cfg.effective_env_kwargs(),
                                   action_transform=cfg.action_transform, episodes=cfg.demo_episodes,
                                   max_steps=cfg.max_episode_steps, gamma=cfg.gamma,
                                   seed=cfg.seed + 1000 * round_, learner=learner, round_index=round_)

    def fit(demos: Any, epochs: int = cfg.bc_epochs) -> dict[str, Any]:
        return demo.behaviour_clone(model, demos, epochs=epochs, learning_rate=cfg.bc_learning_rate,
                                    batch_size=cfg.batch_size, seed=cfg.seed)

    t0 = time.perf_counter()
    rounds: list[dict[str, Any]] = []
    restored = None
    if path.is_file():  # a restart: the saved learner goes on, or (without one) a fit on what was collected
        demos = demo.Demonstrations.load(path, obs_dim, nu)
        restored = demo.restore_learner(model, learner_path, demos)
        if restored is None:
            rounds.append({"round": f"cached 0..{demos.last_round}", **fit(demos)})
        else:
            on_disk, (demos, rounds) = demos, restored
            rounds.append({"round": f"restored 0..{demos.last_round}"})
            if demos.n_steps != on_disk.n_steps:  # a round collected but not fitted: it is collected again
                demos.save(path)
    else:
        demos = collect()
        demos.save(path)
        rounds.append({"round": 0, "collect_wall_s": round(time.perf_counter() - t0, 2), **fit(demos)})
    if restored is None:
        demo.save_learner(model, learner_path, demos, rounds)
    for r in range(demos.last_round + 1, cfg.dagger_rounds + 1):
        t1 = time.perf_counter()
        new = collect(demo.policy_actor(model, deterministic=False), r)
        learner = {"learner_mean_episode_steps": float(new.episode_lengths.mean()),
                   "learner_mean_speed_m_s": float(new.speeds.mean()),
                   "collect_wall_s": round(time.perf_counter() - t1, 2)}
        demos = demo.concatenate([demos, new])
        demos.save(path)  # each round kept: a run killed during DAgger resumes at the next round
        rounds.append({"round": r, **learner, **fit(demos, cfg.dagger_epochs)})
        demo.save_learner(model, learner_path, demos, rounds)
    atomic_write_json(run / demo.BC_FILE, {"demonstrations": cfg.demonstrations, "samples": demos.n_steps,
                                           "wall_s": round(time.perf_counter() - t0, 2), "rounds": rounds})


def latest_state(run_dir: str | os.PathLike[str], config: TrainConfig) -> Path | None:
    """The model file a resume starts from: the newest of ``model.zip`` and the checkpoints that is complete
    (with its VecNormalize statistics where the run uses them); None if there is none."""
    run = Path(run_dir)
    candidates = checkpoints(run)
    if (run / MODEL_FILE).is_file():  # the final model; a resume to a larger total may have newer checkpoints
        candidates.append((saved_timesteps(run / MODEL_FILE), run / MODEL_FILE))
    for _, path in sorted(candidates, key=lambda c: (c[0], c[1].name == MODEL_FILE), reverse=True):
        if not config.uses_vecnormalize or vecnormalize_for(path).is_file():
            return path
    return None


def load_for_training(path: Path, venv: Any, config: TrainConfig, run_dir: Path) -> Any:
    """``PPO.load`` of a run's model file onto ``venv``, with the policy kwargs and TensorBoard folder of the
    run's current location (the run folder may have moved since it was written)."""
    from stable_baselines3 import PPO

    enc = run_dir / ENCODER_DIR if config.encoder is not None else None
    custom = {"policy_kwargs": policy_kwargs(config, None if enc is None else enc.resolve()),
              "tensorboard_log": str(run_dir / TENSORBOARD_DIR)}
    return PPO.load(path, env=venv, device=config.device, custom_objects=custom)


def resume(run_dir: str | os.PathLike[str], total_timesteps: int | None = None) -> TrainResult:
    """Continue the run in ``run_dir`` from its latest state (:func:`latest_state`), with the config of
    ``RUN/config.json``, up to its ``total_timesteps`` (or the given larger one, recorded in config.json).

    A run killed before its first checkpoint starts again from scratch with its config. Monitor CSVs of the
    continued part go to ``monitor/resume<steps>_<i>.monitor.csv``; TensorBoard continues the same log.
    """
    run = Path(run_dir)
    with torch_threads(read_train_config(run).torch_threads):
        return _resume(run, total_timesteps)


def _resume(run_dir: str | os.PathLike[str], total_timesteps: int | None) -> TrainResult:
    from stable_baselines3.common.utils import set_random_seed

    from musclewalk.atomic_io import remove_temp_files

    t0 = time.perf_counter()
    run = Path(run_dir)
    cfg = read_train_config(run)
    if total_timesteps is not None and total_timesteps != cfg.total_timesteps:
        cfg = TrainConfig.from_dict({**cfg.to_dict(), "total_timesteps": int(total_timesteps)},
                                    source="--total-timesteps")
        atomic_write_json(run / CONFIG_FILE, cfg.to_dict())
    remove_temp_files(run / CHECKPOINT_DIR)
    remove_temp_files(run)
    if cfg.encoder is not None and not (run / ENCODER_DIR).is_dir():
        copy_encoder(run / cfg.encoder, run)  # relative to the run (an absolute path of older runs stays)
    path = latest_state(run, cfg)
    if path is None:  # killed before the first checkpoint: start over with the recorded config
        shutil.rmtree(run / TENSORBOARD_DIR, ignore_errors=True)
        return _train(cfg, run, restart=True)
    start = saved_timesteps(path)
    seed = cfg.seed + start  # fresh episodes, reproducible per resume point
    stats = vecnormalize_for(path) if cfg.uses_vecnormalize else None
    plugin = reward_plugin(cfg, run, resume_from=path)
    venv = build_training_env(cfg, run, seed=seed, session=monitor_session(start), vecnormalize_stats=stats,
                              plugin=plugin)
    try:
        model = load_for_training(path, venv, cfg, run)
    except BaseException:
        venv.close()
        raise
    model.set_random_seed(seed)
    set_random_seed(seed)
    _record_resume(run, start, path)
    return _learn(model, cfg, run, start, t0, plugin)


def saved_timesteps(path: str | os.PathLike[str]) -> int:
    """``num_timesteps`` of a saved SB3 model, read from the zip's ``data`` JSON (no model is built), after
    checking the file (:func:`musclewalk.envs.run_folder.check_model_file`: a truncated or corrupt checkpoint is
    an error naming it)."""
    return check_model_file(path)


def _record_resume(run: Path, start: int, path: Path) -> None:
    vpath = run / VERSIONS_FILE
    v = json.loads(vpath.read_text()) if vpath.is_file() else versions(TrainConfig().env_id)
    entry = {**versions(v.get("env_id", TrainConfig().env_id)), "from_steps": start, "from_file": path.name}
    v.setdefault("resumed", []).append(entry)
    atomic_write_json(vpath, v)
