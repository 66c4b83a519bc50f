"""``musclewalk act evaluate``: deterministic episodes of a trained policy, their recordings and the study's metrics.

Writes, in the run folder (or ``--out``), atomically::

    evaluation.json             metrics (definitions included) and the episode list
    evaluation.md               the same as Markdown tables
    rollouts/episode_NNN.npz    each rollout (radians, see musclewalk.envs.rollout.Rollout)
    rollouts/episode_NNN.mot    its 17 coordinates as an OpenSim motion (degrees, inDegrees=yes)

Metric definitions: :mod:`musclewalk.motion.gait_metrics`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

import musclewalk.envs as envs
from musclewalk.atomic_io import atomic_write_json, atomic_write_text
from musclewalk.configs import read_json_object
from musclewalk.envs.rollout import (  # episode_metrics, summarise live by the Rollout; imported from here too
    REWARD_TERMS,
    Rollout,
    episode_metrics,
    make_run_env,
    record_episode,
    summarise,
)
from musclewalk.envs.run_folder import RunConfig, load_run, read_run_config
from musclewalk.motion.gait_metrics import TABLE_MUSCLES

EVALUATION_FILE = "evaluation.json"
EVALUATION_MD = "evaluation.md"
ROLLOUT_DIR = "rollouts"

DEFINITIONS: dict[str, str] = {
    "mean_episode_duration_s": "mean over episodes of the simulated episode duration (steps x control_dt), s",
    "mean_cumulative_reward": "mean over episodes of the undiscounted sum of the env reward",
    "frames": "metrics average over the frames after each control step (the reset state is left out)",
    "rmse_per_dof": "per free coordinate, sqrt(mean over frames (q - q_ref)^2) against the reference mean cycle on "
                    "the env's phase clock, mean over episodes; rotational in deg, pelvis_ty in m, pelvis_tx and "
                    "pelvis_tz in m as displacements from the episode start",
    "cumulative_rmse_deg": "sum of the per-DoF RMSEs (deg) over the rotational free coordinates (the 3 pelvis "
                           "translations are excluded), mean over episodes (Table 4.2)",
    "activation_sum": "per muscle, mean over frames of activation right + left, mean over episodes (Table 4.3)",
    "fiber_force_sum_N": "per muscle, mean over frames of fibre force right + left (N), mean over episodes "
                         "(Table 4.4)",
    "heel_strikes": "vertical GRF of a foot crossing the threshold upwards (>= 0.3 s apart)",
    "stance_fraction": "per foot, share of time with vertical GRF above the threshold between its first and last "
                       "heel strike (NaN with < 2 strikes), mean over episodes that have one; human walking: ~0.60",
    "step_symmetry_index": "2 |T_r - T_l| / (T_r + T_l) of the mean right and left step times (0 = symmetric)",
    "speed_m_s": "forward pelvis displacement (pelvis_tx) over the episode / its duration, m/s",
    "walking_10s": "episodes that last the full time limit of at least 10 s without a fall, at 1.2 +- 0.2 m/s",
}


def run_label(run: RunConfig | str | os.PathLike[str]) -> str:
    """The run's variant: ``"AE"``, ``"VAE"``, ``"PCA"`` (the kind of its encoder, ``RUN/encoder``) or ``"PPO"``
    (raw observations), followed by its reward where that is not imitation (``"AMP"``, ``"AE-AMP"``,
    ``"PPO (goal only)"``), with ``" residual"`` on a residual task (``"PPO residual"``, ``musclewalk/ResidualWalk*``).
    ``run``: a run folder's typed config, or the folder
    (:func:`musclewalk.envs.run_folder.read_run_config`)."""
    config = run if isinstance(run, RunConfig) else read_run_config(run)
    label = "PPO" if config.encoder is None else config.encoder.kind.upper()
    residual = " residual" if config.env_id in envs.RESIDUAL_ENV_IDS else ""
    if config.reward == "amp":
        return ("AMP" if label == "PPO" else f"{label}-AMP") + residual
    if config.reward == "goal":
        return f"{label}{residual} (goal only)"
    return label + residual


def evaluate_run(run_dir: str | os.PathLike[str], episodes: int = 5, *, checkpoint: str | None = None,
                 out: str | os.PathLike[str] | None = None, seed: int = 0, max_steps: int | None = None,
                 grf_threshold: float = 50.0, env_overrides: dict[str, Any] | None = None) -> Path:
    """Evaluate ``run_dir``'s policy deterministically on ``episodes`` episodes (reset seeds ``seed + i``) and
    write the evaluation (see the module docstring); returns the path of ``evaluation.json``.

    ``env_overrides`` replace some of the run's env_kwargs for the evaluation only, e.g.
    ``{"max_tracking_rmse": None}`` to evaluate a policy trained with a tracking-error termination on the plain
    task (only a fall or the time limit ends an episode). They are checked as ``act train`` checks env_kwargs
    (the field and the value named) and recorded in the evaluation (``env_overrides``; ``env_kwargs`` holds the
    merged ones)."""
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    run = load_run(run_dir, checkpoint)
    overrides = dict(env_overrides or {})
    if overrides:
        from musclewalk.envs.make import check_env_kwargs

        check_env_kwargs(run.env_id, {**run.env_kwargs, **overrides}, "act evaluate --env-kwargs")
    out_dir = Path(out) if out is not None else Path(run_dir)
    (out_dir / ROLLOUT_DIR).mkdir(parents=True, exist_ok=True)
    env = make_run_env(run, overrides)
    label = run_label(run.config)
    eps = []
    try:
        for i in range(episodes):
            r = record_episode(env, run.predict, seed=seed + i, max_steps=max_steps)
            stem = f"episode_{i:03d}"
            r.save_npz(out_dir / ROLLOUT_DIR / f"{stem}.npz")
            r.write_mot(out_dir / ROLLOUT_DIR / f"{stem}.mot", name=f"{label} {Path(run_dir).name} {stem}")
            m = episode_metrics(r, grf_threshold)
            m["files"] = {"npz": f"{ROLLOUT_DIR}/{stem}.npz", "mot": f"{ROLLOUT_DIR}/{stem}.mot"}
            eps.append(m)
        dt = float(env.unwrapped.dt)
    finally:
        env.close()
    result: dict[str, Any] = {
        "run_dir": portable_path(run_dir), "label": label, "model_path": portable_path(run.model_path),
        "env_id": run.env_id, "env_kwargs": {**run.env_kwargs, **overrides}, "env_overrides": overrides,
        "max_episode_steps": run.config.max_episode_steps,
        "seed": seed, "control_dt_s": dt,
        "deterministic": True, "grf_threshold_N": grf_threshold, "table_muscles": list(TABLE_MUSCLES),
        "reward_terms": list(REWARD_TERMS), "definitions": DEFINITIONS,
        **summarise(eps), "episode_list": eps,
    }
    path = atomic_write_json(out_dir / EVALUATION_FILE, result)
    atomic_write_text(out_dir / EVALUATION_MD, evaluation_markdown(result))
    return path


def portable_path(path: str | os.PathLike[str]) -> str:
    """``path`` as written into an evaluation file: relative to the working directory where it lies below it
    (symbolic links resolved), else as given. Evaluations committed to a repository then hold no
    machine-specific absolute paths; a path outside the working directory is kept as it was passed."""
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def load_evaluation(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read ``evaluation.json`` (a file or the folder holding it); ``"_dir"`` is added (the folder). A file that
    is not a JSON object, or lacks a field its readers rely on (:data:`_EVALUATION_FIELDS`, the episodes'
    rollout files), is a ValueError naming it and the field."""
    p = Path(path)
    if p.is_dir():
        p = p / EVALUATION_FILE
    if not p.is_file():
        raise FileNotFoundError(f"no {EVALUATION_FILE} at {path}")
    d = read_json_object(p, "evaluation file")
    for key, kinds, expected in _EVALUATION_FIELDS:
        if key not in d:
            raise ValueError(f"{p}: field {key!r} is missing (expected {expected}, as act evaluate writes it)")
        v = d[key]
        if not isinstance(v, kinds) or isinstance(v, bool):
            raise ValueError(f"{p}: field {key!r} is {_brief(v)}, expected {expected}")
    for i, e in enumerate(d["episode_list"]):
        npz = e.get("files", {}).get("npz") if isinstance(e, dict) and isinstance(e.get("files"), dict) else None
        if not isinstance(npz, str):
            raise ValueError(f"{p}: field 'episode_list[{i}]' has no 'files.npz' path of its rollout")
    d["_dir"] = str(p.parent)
    return d


#: The fields of evaluation.json its readers rely on: (name, JSON types, what is expected).
_EVALUATION_FIELDS: tuple[tuple[str, tuple[type, ...], str], ...] = (
    ("episode_list", (list,), "a list of episodes"),
    ("mean_episode_duration_s", (int, float, type(None)), "a number"),
    ("mean_cumulative_reward", (int, float, type(None)), "a number"),
    ("cumulative_rmse_deg", (int, float, type(None)), "a number"),
    ("rmse_per_dof", (dict,), "an object"), ("rmse_units", (dict,), "an object"),
    ("activation_sum", (dict,), "an object"), ("fiber_force_sum_N", (dict,), "an object"),
)


def _brief(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else f"a JSON {type(v).__name__}"


def load_rollouts(evaluation: dict[str, Any]) -> list[Rollout]:
    """The recorded rollouts of an evaluation from :func:`load_evaluation` (a missing or damaged one is an error
    naming it)."""
    base = Path(evaluation["_dir"])
    return [Rollout.load_npz(base / e["files"]["npz"]) for e in evaluation["episode_list"]]


def _f(x: float, nd: int = 2) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{nd}f}"


def evaluation_markdown(ev: dict[str, Any]) -> str:
    """The evaluation as Markdown."""
    lines = [f"# Evaluation: {ev['label']} ({Path(ev['run_dir']).name})", "",
             f"Model `{ev['model_path']}`, env `{ev['env_id']}`, {ev['episodes']} deterministic episode(s), "
             f"reset seeds {ev['seed']}..{ev['seed'] + ev['episodes'] - 1}.", "",
             "| metric | value |", "|---|---|",
             f"| mean episode duration (s) | {_f(ev['mean_episode_duration_s'])} "
             f"± {_f(ev['std_episode_duration_s'])} |",
             f"| mean cumulative reward | {_f(ev['mean_cumulative_reward'])} ± {_f(ev['std_cumulative_reward'])} |",
             f"| cumulative RMSE (deg, sum over rotational DoF) | {_f(ev['cumulative_rmse_deg'])} |",
             f"| episodes with >= 2 heel strikes of one foot | {ev['walking_episodes']} / {ev['episodes']} |",
             f"| mean forward speed (m/s) | {_f(ev.get('mean_speed_m_s', float('nan')))} |",
             f"| episodes walking 10 s at 1.2 ± 0.2 m/s | {ev.get('walking_10s', 'n/a')} / {ev['episodes']} |",
             f"| stance fraction r / l (human ~0.60) | {_f(ev['stance_fraction_r'])} / "
             f"{_f(ev['stance_fraction_l'])} |",
             f"| step symmetry index | {_f(ev['step_symmetry_index'], 3)} |", "",
             "## Per-DoF RMSE against the reference (Table 4.2)", "", "| coordinate | RMSE | unit |", "|---|---|---|"]
    for c, v in ev["rmse_per_dof"].items():
        lines.append(f"| {c} | {_f(v, 3)} | {ev['rmse_units'][c]} |")
    lines += ["", "## Summed right + left muscle read-outs, mean over time (Tables 4.3, 4.4)", "",
              "| muscle | activation (r+l) | fibre force (r+l, N) |", "|---|---|---|"]
    for m in ev["table_muscles"]:
        lines.append(f"| {m} | {_f(ev['activation_sum'][m], 3)} | {_f(ev['fiber_force_sum_N'][m], 1)} |")
    lines += ["", "## Reward terms (mean per step)", "", "| term | value |", "|---|---|"]
    lines += [f"| {k} | {_f(v, 4)} |" for k, v in ev["reward_terms_per_step"].items()]
    lines += ["", "## Episodes", "", "| # | seed | steps | duration (s) | speed (m/s) | reward | cum. RMSE (deg) "
              "| heel strikes r/l | end | files |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, e in enumerate(ev["episode_list"]):
        end = "unstable" if e["sim_unstable"] else "fell" if e["terminated"] else "time limit"
        lines.append(f"| {i} | {e['seed']} | {e['steps']} | {_f(e['duration_s'])} | "
                     f"{_f(e.get('speed_m_s', float('nan')))} | {_f(e['total_reward'])} | "
                     f"{_f(e['cumulative_rmse_deg'])} | {len(e['heel_strikes_r'])}/{len(e['heel_strikes_l'])} | "
                     f"{end} | `{e['files']['mot']}`, `{e['files']['npz']}` |")
    lines += ["", "## Definitions", ""] + [f"- **{k}**: {v}" for k, v in ev["definitions"].items()]
    if ev["walking_episodes"] < ev["episodes"]:
        lines += ["", f"Note: {ev['episodes'] - ev['walking_episodes']} episode(s) have fewer than 2 heel strikes "
                  "of either foot, so no complete gait cycle: the agent does not walk (yet)."]
    return "\n".join(lines) + "\n"
