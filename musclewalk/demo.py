"""``musclewalk demo``: the whole two-phase pipeline, small, on the embedded model and data.

Stages (each skips what a previous, interrupted demo in the same folder already finished, so a killed demo
resumes):

0. model: build gait14dof22musc from the embedded OpenSim file (checked equal to the committed MJCF), simulate
   standing and compare the first 0.5 s with OpenSim's passive drop; write the rollout as ``standing.mot``.
1. learn to see: collect observations with the reference-tracking behaviour policy (``see collect``), fit a
   66-dim autoencoder briefly and the PCA baseline (``see fit``), write the reconstruction table and the 2-D
   latent plot (``see report``).
2. learn to act: train PPO with the frozen AE in front of the policy, briefly (``act train``), evaluate it
   (``act evaluate``) and write the comparison report (``compare``).
3. a model that walks: the committed reflex walker (:data:`WALKER_PARAMS`, ``musclewalk control run``) walks
   ``walker_seconds`` on ``musclewalk/Walk2D-v2`` from the reference gait; its motion is written as
   ``walker.mot`` and, where an OpenGL backend starts, as ``walker.gif`` (bones, muscles coloured by
   activation, 25 frames per s of simulated time: every 4th control step), its gait metrics to ``walker.json``.

The figures of so short a run say that the pipeline works end to end, not how well the methods do: the study
trained for millions of steps. Stage 3 shows what a tuned controller of the same model does.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from musclewalk import __version__
from musclewalk.atomic_io import atomic_write_json, atomic_write_text
from musclewalk.envs import CURRENT_ENV_IDS
from musclewalk.model.assets import ASSETS_DIR, MODELS, PASSIVE_DROP_CSV
from musclewalk.model.build import build_xml
from musclewalk.model.build.compare import FITTED_FORCE_TOL, mjcf_differences
from musclewalk.model.kinematics import coordinate_values, opensim_coordinates
from musclewalk.model.simulate import constant_excitation, simulate, standing_state
from musclewalk.model.stepping import ThelenStepper
from musclewalk.motion.mot import table_from_rollout, write_mot

ENV_FOR_MODEL = {"gait14dof22musc": CURRENT_ENV_IDS["Walk3D"], "gait14dof22musc_planar": CURRENT_ENV_IDS["Walk2D"]}
#: stage 3's walker: the reflex controller tuned for 1.25 m/s on musclewalk/Walk2D-v2 (assets/controllers/README.md)
WALKER_PARAMS = ASSETS_DIR / "controllers" / "reflex_2d_1.25_v2_footflat.json"


@dataclass(frozen=True)
class DemoConfig:
    """Settings of the demo run (single source of its defaults and CLI help)."""

    out: str = field(default="musclewalk_demo", metadata={"help": "output folder (re-running resumes)"})
    model: str = field(default="gait14dof22musc", metadata={"help": "gait14dof22musc or gait14dof22musc_planar"})
    seconds: float = field(default=2.0, metadata={"help": "stage 0: seconds of standing"})
    excitation: float = field(default=0.05, metadata={"help": "stage 0: constant excitation while standing"})
    episodes: int = field(default=60, metadata={"help": "stage 1: episodes to collect"})
    stride: int = field(default=2, metadata={"help": "stage 1: keep every k-th step (0: from the autocorrelation)"})
    max_episode_steps: int = field(default=200, metadata={"help": "episode length limit (steps of 0.01 s)"})
    ae_epochs: int = field(default=300, metadata={"help": "stage 1: AE epochs (the study: 750)"})
    latent_epochs: int = field(default=50, metadata={"help": "stage 1: epochs of the 2-D AE / VAE of the plot"})
    ppo_timesteps: int = field(default=163840, metadata={"help": "stage 2: PPO environment steps"})
    n_envs: int = field(default=4, metadata={"help": "stage 2: parallel environments"})
    n_steps: int = field(default=1024, metadata={"help": "stage 2: PPO steps per env per rollout"})
    eval_episodes: int = field(default=3, metadata={"help": "stage 2: evaluation episodes"})
    seed: int = field(default=0, metadata={"help": "seed of every stage"})
    torch_threads: int = field(default=1, metadata={"help": "torch threads (see musclewalk.threads)"})
    phases: bool = field(default=True, metadata={"help": "run stages 1 and 2 (--no-phases: skip them)"})
    walker: bool = field(default=True, metadata={"help": "run stage 3, the reflex walker (--no-walker: skip it)"})
    walker_seconds: float = field(default=10.0, metadata={"help": "stage 3: seconds the reflex walker walks"})

def run_demo(cfg: DemoConfig) -> Path:
    """Run the demo; returns the path of the report (Markdown)."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    model_lines, summary = _model_stage(cfg, out)
    lines = ["# musclewalk demo report", "", "## Stage 0: the model", "", *model_lines]
    if cfg.phases:
        from musclewalk.threads import torch_threads

        with torch_threads(cfg.torch_threads):
            see_lines, summary["phase1"] = _phase1(cfg, out)
            act_lines, summary["phase2"] = _phase2(cfg, out)
        lines += ["", "## Stage 1: learn to see", "", *see_lines, "", "## Stage 2: learn to act", "", *act_lines]
    if cfg.walker:
        walk_lines, summary["walker"] = _walker_stage(cfg, out)
        lines += ["", "## Stage 3: a model that walks", "", *walk_lines]
    atomic_write_json(out / "summary.json", summary)
    report = out / "report.md"
    atomic_write_text(report, "\n".join(lines) + "\n")
    return report


def _model_stage(cfg: DemoConfig, out: Path) -> tuple[list[str], dict[str, Any]]:
    xml_path, osim_path = MODELS[cfg.model]
    t0 = time.perf_counter()
    xml = build_xml(osim_path)
    build_s = time.perf_counter() - t0
    differences = mjcf_differences(xml_path.read_text(), xml)
    identical = not differences  # every line the same but the fitted curves, within FITTED_FORCE_TOL of F0
    atomic_write_text(out / f"{cfg.model}.xml", xml)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    stepper = ThelenStepper(model, data)  # the current environments' physics (v2)
    standing_state(model, data)
    t0 = time.perf_counter()
    log = simulate(model, data, constant_excitation(model.nu, cfg.excitation), cfg.seconds, stepper=stepper)
    wall = time.perf_counter() - t0
    names = opensim_coordinates(model)
    q = coordinate_values(model, np.asarray(log.qpos))
    write_mot(out / "standing.mot", table_from_rollout(np.asarray(log.time), names, q, name="standing"))

    with open(PASSIVE_DROP_CSV) as f:
        ref_rows = list(csv.DictReader(f))
    ref = {round(float(r["time"]), 2): float(r["pelvis_height_m"]) for r in ref_rows}
    ours = {round(t, 2): h for t, h in zip(log.time, log.pelvis_height)}
    drop_rows = [(t, ref[t], ours[t]) for t in (0.1, 0.2, 0.3, 0.4, 0.5) if t in ours and t in ref]
    summary = {
        "musclewalk_version": __version__,
        "config": asdict(cfg),
        "model": {"nq": model.nq, "nv": model.nv, "muscles": model.nu, "mass_kg": float(model.body_subtreemass[0]),
                  "rebuilt_matches_committed": identical,
                  "rebuilt_differences": differences, "build_s": round(build_s, 3)},
        "simulation": {"physics": "musclewalk", "simulated_s": cfg.seconds, "wall_s": round(wall, 4),
                       "realtime_factor": round(cfg.seconds / wall, 1), "nan": log.nan, "warnings": log.warnings,
                       "max_penetration_upright_mm": round(1e3 * log.max_penetration(0.6), 2),
                       "final_pelvis_height_m": round(log.pelvis_height[-1], 3)},
    }
    match_text = ("matches the committed MJCF: every line the same, the fitted MuJoCo muscle curves within "
                  f"{100 * FITTED_FORCE_TOL:g} % of max isometric force" if identical else
                  f"DIFFERENT from the committed MJCF in {len(differences)} lines, listed in summary.json")
    lines = [
        f"musclewalk {__version__}; model `{cfg.model}` built from `{osim_path.name}` in {build_s:.2f} s "
        f"({match_text}).", "",
        f"- {model.nu} muscles, {model.nv} DoF in MuJoCo (the free OpenSim coordinates + coupled helper joints), "
        f"mass {model.body_subtreemass[0]:.3f} kg",
        f"- {cfg.seconds} s of standing, excitation {cfg.excitation}: {wall:.3f} s wall "
        f"({cfg.seconds / wall:.0f}x real time), NaN: {log.nan}, MuJoCo warnings: {log.warnings}",
        f"- deepest foot penetration while upright: {1e3 * log.max_penetration(0.6):.1f} mm; final pelvis height "
        f"{log.pelvis_height[-1]:.3f} m (unexcited, the model folds as OpenSim's does)", "",
        "| t (s) | OpenSim pelvis height (m) | musclewalk (m) |", "|---|---|---|",
        *[f"| {t:.1f} | {a:.3f} | {b:.3f} |" for t, a, b in drop_rows], "",
        "Files: `standing.mot` (open in the OpenSim GUI), `summary.json`, "
        f"`{cfg.model}.xml`.",
    ]
    return lines, summary


def _phase1(cfg: DemoConfig, out: Path) -> tuple[list[str], dict[str, Any]]:
    from musclewalk.datasets.collect import CollectConfig, collect
    from musclewalk.datasets.fit import fit_encoder
    from musclewalk.datasets.preprocess import PreprocessConfig
    from musclewalk.datasets.report import ReportConfig, reconstruction_row, write_report

    t0 = time.perf_counter()
    data = out / "dataset"
    ccfg = CollectConfig(env_id=ENV_FOR_MODEL[cfg.model], policy="reference", episodes=cfg.episodes,
                         max_episode_steps=cfg.max_episode_steps, episodes_per_shard=10, seed=cfg.seed)
    res = collect(ccfg, data)
    encoders = {}
    for kind, enc_cfg in (("ae", {"epochs": cfg.ae_epochs, "seed": cfg.seed}), ("pca", {})):
        d = out / "encoders" / kind
        if not (d / "artifact.json").is_file():
            fit_encoder(kind, data, d, enc_cfg, PreprocessConfig(stride=cfg.stride, split_seed=cfg.seed))
        encoders[kind] = d
    paths = write_report([str(d) for d in encoders.values()], out / "see_report", data,
                         ReportConfig(latent_epochs=cfg.latent_epochs, latent_seed=cfg.seed))
    rows = {k: reconstruction_row(d) for k, d in encoders.items()}
    wall = time.perf_counter() - t0
    table = paths["table_md"].read_text().strip().splitlines()
    lines = [f"Collected {res.n_rows} observations in {cfg.episodes} episodes "
             f"of at most {cfg.max_episode_steps} steps (reference-tracking policy) into `dataset/`; fitted a 66-dim "
             f"AE ({cfg.ae_epochs} epochs) and PCA; {wall:.0f} s.", "", *table, "",
             f"2-D latent densities: ![latent](see_report/{paths['latent_png'].name})" if "latent_png" in paths
             else ""]
    summary = {"dataset": str(data), "encoders": {k: str(d) for k, d in encoders.items()},
               "test_mse": {k: [r.mse_mean, r.mse_std] for k, r in rows.items()},
               "wall_s": round(wall, 1)}
    return lines, summary


def _phase2(cfg: DemoConfig, out: Path) -> tuple[list[str], dict[str, Any]]:
    from musclewalk.evaluation.compare import compare_runs
    from musclewalk.evaluation.evaluate import evaluate_run, load_evaluation
    from musclewalk.training.config import TrainConfig
    from musclewalk.training.run import MODEL_FILE
    from musclewalk.training.train import resume, train

    t0 = time.perf_counter()
    run = out / "runs" / "ppo_ae"
    tcfg = TrainConfig(env_id=ENV_FOR_MODEL[cfg.model], env_kwargs={"init": "reference"},
                       max_episode_steps=cfg.max_episode_steps, encoder=str(out / "encoders" / "ae"),
                       seed=cfg.seed, n_envs=cfg.n_envs, n_steps=cfg.n_steps,
                       batch_size=min(512, cfg.n_envs * cfg.n_steps),
                       total_timesteps=cfg.ppo_timesteps, checkpoint_freq=max(cfg.ppo_timesteps // 2, 1),
                       progress_bar=False, torch_threads=cfg.torch_threads)
    if (run / "config.json").is_file() and not (run / MODEL_FILE).is_file():
        resume(run)  # an interrupted demo
    elif not (run / MODEL_FILE).is_file():
        train(tcfg, run)
    train_wall = time.perf_counter() - t0
    ev_path = evaluate_run(run, cfg.eval_episodes, seed=cfg.seed)
    ev = load_evaluation(ev_path)
    cmp = compare_runs([run], out / "compare")
    wall = time.perf_counter() - t0
    lines = [f"PPO with the frozen AE in front of the policy, {cfg.ppo_timesteps} steps on {cfg.n_envs} envs "
             f"({train_wall:.0f} s), evaluated on {cfg.eval_episodes} deterministic episodes: mean episode "
             f"duration {ev['mean_episode_duration_s']:.2f} s, mean cumulative reward "
             f"{ev['mean_cumulative_reward']:.1f}, cumulative RMSE {ev['cumulative_rmse_deg']:.1f} deg.", "",
             f"Run folder `runs/ppo_ae/` (config, checkpoints, Monitor and TensorBoard logs, model); evaluation "
             f"`{ev_path.relative_to(out)}` with the rollouts as OpenSim `.mot`; comparison report "
             f"`{cmp.relative_to(out)}` with the study's tables and figures."]
    summary = {"run": str(run), "evaluation": str(ev_path), "compare": str(cmp),
               "mean_episode_duration_s": ev["mean_episode_duration_s"],
               "mean_cumulative_reward": ev["mean_cumulative_reward"],
               "cumulative_rmse_deg": ev["cumulative_rmse_deg"], "wall_s": round(wall, 1)}
    return lines, summary


def _walker_stage(cfg: DemoConfig, out: Path) -> tuple[list[str], dict[str, Any]]:
    """Stage 3: :data:`WALKER_PARAMS` walks ``cfg.walker_seconds`` from the reference gait at phase 0; writes
    ``walker.mot``, ``walker.gif`` (where a GL backend starts) and ``walker.json`` (last: the stage is done)."""
    marker = out / "walker.json"
    if marker.is_file() and (out / "walker.mot").is_file():
        done = json.loads(marker.read_text())
        if done.get("seconds") == cfg.walker_seconds and (done["gif"] is None or (out / "walker.gif").is_file()):
            return _walker_lines(done), done
    from musclewalk.control.gait import gait_metrics, load_controller, record, reference_cycles
    from musclewalk.model.render import RenderingUnavailable, write_animation

    if cfg.walker_seconds <= 0:
        raise ValueError(f"walker_seconds must be > 0 s, got {cfg.walker_seconds}")
    t0 = time.perf_counter()
    ctrl = load_controller(WALKER_PARAMS)
    frames: list[np.ndarray] | None = []
    gif_skipped = None
    try:
        r, extra = record(ctrl, cfg.walker_seconds, 0.0, frames)
    except RenderingUnavailable as exc:  # raised at the first frame, before any stepping: run it unrendered
        frames, gif_skipped = None, str(exc)
        r, extra = record(ctrl, cfg.walker_seconds, 0.0)
    m, _ = gait_metrics(r, extra, reference_cycles(ctrl))
    r.write_mot(out / "walker.mot", name="reflex walker")
    gif = None
    if frames:
        fps = 25.0  # record() keeps every 4th control step of 0.01 s: real-time playback
        write_animation(frames, out / "walker.gif", fps=fps)
        gif = {"file": "walker.gif", "frames": len(frames), "fps": fps}
    x = r.coordinate("pelvis_tx")
    metrics = {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in m.items()}
    done = {"params": f"assets/controllers/{WALKER_PARAMS.name}", "env_id": ctrl.env_id,
            "env_kwargs": ctrl.env_kwargs, "seconds": cfg.walker_seconds,
            "distance_m": float(x[-1] - x[0]), "duration_s": r.duration, "speed_m_s": m["speed"],
            "fell": m["fell"], "mot": "walker.mot", "gif": gif, "gif_skipped": gif_skipped,
            "metrics": metrics, "wall_s": round(time.perf_counter() - t0, 1)}
    atomic_write_json(marker, done)
    return _walker_lines(done), done


def _walker_lines(w: dict[str, Any]) -> list[str]:
    """The report's stage 3 paragraph from ``walker.json``'s content."""
    m = w["metrics"]

    def f(key: str, nd: int = 2) -> str:
        a, b = m.get(f"{key}_r"), m.get(f"{key}_l")
        return " / ".join("n/a" if v is None else f"{v:.{nd}f}" for v in (a, b))

    end = "fell" if w["fell"] else "did not fall"
    lines = [f"The reflex controller `{w['params']}` (Song & Geyer-style reflexes, tuned by CMA-ES; "
             f"`musclewalk control run`) on `{w['env_id']}` (planar model, 22 Thelen muscles), started from the "
             f"reference gait at phase 0: it walked {w['distance_m']:.2f} m in {w['duration_s']:.2f} s "
             f"({w['speed_m_s']:.2f} m/s) and {end}; {w['wall_s']:.0f} s wall.", "",
             "| metric | right / left |", "|---|---|",
             f"| heel strikes | {m['strikes_r']} / {m['strikes_l']} |",
             f"| stride time (s) | {f('stride_time')} |",
             f"| stride length (m) | {f('stride_length')} |",
             f"| stance fraction (human about 0.60) | {f('stance_fraction')} |",
             f"| peak knee flexion in swing (deg) | {f('knee_swing_peak', 1)} |",
             f"| strikes heel first | {f('heel_strike_first')} |",
             f"| knee angle RMSE vs the human cycle (deg) | {f('rmse_knee_angle', 1)} |", "",
             f"Step symmetry index {_num(m['symmetry_index'], 3)}, trunk lean {_num(m['trunk_lean_mean'], 1)} deg "
             f"mean ({_num(m['trunk_lean_peak'], 1)} peak).", ""]
    files = ("Files: `walker.mot` (open it in the OpenSim GUI on `gait14dof22musc_planar_20170320.osim`), "
             "`walker.json` (all metrics)")
    if w["gif"] is not None:
        files += (f", `walker.gif` ({w['gif']['frames']} frames at {w['gif']['fps']:g} fps: bones, muscles blue at "
                  "rest to red when fully active, a camera following from the right).")
        lines += [files, "", "![the reflex walker](walker.gif)"]
    else:
        lines += [files + f". `walker.gif` was skipped: {w['gif_skipped']}"]
    return lines


def _num(v: float | None, nd: int) -> str:
    return "n/a" if v is None else f"{v:.{nd}f}"
