"""``musclewalk act evaluate``, ``musclewalk act render``, ``musclewalk act sweep``, ``musclewalk compare`` and
``musclewalk exo evaluate``.

Heavy packages (SB3, torch, matplotlib, mujoco) are imported inside the handlers only.
"""

from __future__ import annotations

import argparse
import sys

from musclewalk.configs import json_object_arg


def _cmd_evaluate(a: argparse.Namespace) -> int:
    from musclewalk.evaluation.evaluate import EVALUATION_MD, evaluate_run

    path = evaluate_run(a.run, a.episodes, checkpoint=a.checkpoint, out=a.out, seed=a.seed, max_steps=a.max_steps,
                        grf_threshold=a.grf_threshold, env_overrides=a.env_kwargs)
    print((path.parent / EVALUATION_MD).read_text())
    print(f"evaluation written to {path}")
    return 0


def _cmd_render(a: argparse.Namespace) -> int:
    from musclewalk.evaluation.render import render_run
    from musclewalk.model.render import RenderingUnavailable

    try:
        path = render_run(a.run, a.out, checkpoint=a.checkpoint, seed=a.seed, max_steps=a.max_steps, every=a.every)
    except RenderingUnavailable as exc:
        print(f"musclewalk act render: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


def _cmd_compare(a: argparse.Namespace) -> int:
    from musclewalk.evaluation.compare import compare_runs

    path = compare_runs(a.runs, a.out, episodes=a.episodes, max_steps=a.max_steps)
    print(path.read_text())
    print(f"report written to {path}")
    return 0


def _cmd_sweep(a: argparse.Namespace) -> int:
    import dataclasses

    from musclewalk.evaluation.sweep_report import baseline_ppo, write_report
    from musclewalk.training.commands import config_from_args
    from musclewalk.training.sweep import base_record, plan_sweep, run_sweep

    per_job = [f"--{k}" for k in ("encoder", "seed", "resume") if getattr(a, k, None) is not None]
    if per_job:
        raise ValueError(f"act sweep sets {', '.join(per_job)} per job: use --encoders and --seeds (a re-run of the "
                         "same command resumes the sweep)")
    if a.out is None:
        raise ValueError("act sweep needs --out SWEEP (the folder of its runs)")
    base = dataclasses.replace(config_from_args(a), progress_bar=False)  # several runs at once: no bars
    encoders = [None if e.lower() == "none" else e for e in a.encoders]
    jobs = plan_sweep(base, encoders, a.seeds)
    if a.baseline_sweep is not None:  # checked now, not after the runs
        if None in encoders:
            raise ValueError("--baseline-sweep is for a sweep without raw-observation runs: drop 'none' from "
                             "--encoders, or drop --baseline-sweep")
        baseline_ppo(base_record(base), a.baseline_sweep)
    print(f"act sweep: {len(jobs)} runs ({', '.join(j.name for j in jobs)}) into {a.out}, {a.workers} at a time",
          flush=True)

    def show(name: str, state: dict[str, object]) -> None:
        print(f"{name}: {state}", flush=True)

    record = run_sweep(jobs, a.out, a.workers, on_job=show)
    failed = [j["name"] for j in record["jobs"] if j["state"] != "done"]
    path = write_report(a.out, a.episodes, baseline=a.baseline_sweep)
    print(path.read_text())
    print(f"report written to {path}")
    if failed:
        print(f"act sweep: {len(failed)} run(s) failed: {', '.join(failed)} (their errors are in sweep.json)",
              file=sys.stderr)
        return 1
    return 0


def add_act_sweep_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``act sweep``: every ``act train`` option for the shared config, and the grid."""
    from musclewalk.training.commands import add_train_parser
    from musclewalk.training.sweep import __doc__ as sweep_doc

    t = add_train_parser(sub, "sweep", "variants x seeds of act train in a process pool, then their report",
                         sweep_doc, default_preset="walk")
    t.add_argument("--encoders", nargs="+", required=True, metavar="ENCODER",
                   help="encoder artifacts, 'none' for raw observations (PPO+IL): one variant each")
    t.add_argument("--seeds", nargs="+", type=int, required=True, help="seeds of every variant")
    t.add_argument("--workers", type=_positive_int, default=1, help="runs trained at once (processes)")
    t.add_argument("--episodes", type=_positive_int, default=5, help="evaluation episodes per run for the report")
    t.add_argument("--baseline-sweep", metavar="SWEEP", default=None,
                   help="another sweep folder (same settings, with its sweep_report.json) whose PPO+IL runs are the "
                        "baseline of the gains, for a sweep without 'none' in --encoders")
    t.set_defaults(func=_cmd_sweep)


def _cmd_exo_evaluate(a: argparse.Namespace) -> int:
    from musclewalk.evaluation.exo import EVALUATION_MD, exo_evaluate

    path = exo_evaluate(a.run, a.wearer, episodes=a.episodes, seconds=a.seconds, out=a.out, seed=a.seed,
                        checkpoint=a.checkpoint, phases=a.phases, random_phases=a.random_phases)
    print(path.with_name(EVALUATION_MD).read_text())
    print(f"written: {path}")
    return 0


def _positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def add_act_evaluation_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``act evaluate`` and ``act render``."""
    e = sub.add_parser("evaluate", help="deterministic episodes: .mot/.npz rollouts, evaluation.json and .md",
                       description="Run deterministic episodes of a trained policy; write each rollout as an OpenSim "
                                   ".mot (degrees) and a compressed .npz, and the metrics (episode duration, "
                                   "reward, per-DoF and cumulative RMSE, summed r+l muscle read-outs) as "
                                   "evaluation.json and evaluation.md in RUN (or --out).")
    e.add_argument("run", metavar="RUN", help="run folder (musclewalk act train --out RUN)")
    e.add_argument("--episodes", type=_positive_int, default=5, help="episodes (default: 5)")
    e.add_argument("--checkpoint", help="a model file to use instead of RUN/model.zip")
    e.add_argument("--out", help="folder for the results (default: RUN)")
    e.add_argument("--seed", type=int, default=0, help="reset seed of the first episode (then +1; default: 0)")
    e.add_argument("--max-steps", type=_positive_int, help="cap each episode at this many steps")
    e.add_argument("--grf-threshold", type=float, default=50.0,
                   help="vertical ground reaction (N) whose upward crossing is a heel strike (default: 50)")
    e.add_argument("--env-kwargs", type=json_object_arg, default=None, metavar="JSON",
                   help="replace some of the run's env_kwargs for this evaluation, e.g. "
                        "'{\"max_tracking_rmse\": null}' (a policy trained with a tracking-error termination, "
                        "evaluated on the plain task)")
    e.set_defaults(func=_cmd_evaluate)

    r = sub.add_parser("render", help="a GIF/MP4 of one deterministic episode (MUJOCO_GL=egl or osmesa)")
    r.add_argument("run", metavar="RUN", help="run folder")
    r.add_argument("--out", required=True, help="FILE.gif (or FILE.mp4, needs ffmpeg)")
    r.add_argument("--checkpoint", help="a model file to use instead of RUN/model.zip")
    r.add_argument("--seed", type=int, default=0, help="reset seed (default: 0)")
    r.add_argument("--max-steps", type=_positive_int, help="cap the episode at this many steps")
    r.add_argument("--every", type=_positive_int, default=4, help="keep every N-th control step (default: 4)")
    r.set_defaults(func=_cmd_render)


def add_compare_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register the top-level ``compare``."""
    c = sub.add_parser("compare", help="tables and figures across runs (Markdown, CSV, PNG)",
                       description="Compare evaluated runs: the study's Tables 4.2-4.4 side by side with its "
                                   "figures, learning curves, gait cycles against the reference and fibre forces. "
                                   "A RUN without evaluation.json is evaluated first (into OUT/evaluations).")
    c.add_argument("runs", metavar="RUN", nargs="+", help="run folders or evaluation folders")
    c.add_argument("--out", required=True, help="report folder")
    c.add_argument("--episodes", type=_positive_int, default=1,
                   help="episodes for a RUN that has no evaluation yet (default: 1)")
    c.add_argument("--max-steps", type=_positive_int, help="cap those episodes at this many steps")
    c.set_defaults(func=_cmd_compare)


def add_exo_evaluate_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``exo evaluate`` (:mod:`musclewalk.evaluation.exo`) in the ``exo`` group's ``sub``."""
    e = sub.add_parser("evaluate", help="healthy unassisted vs impaired unassisted vs impaired assisted")
    e.add_argument("run", help="an exo train run folder")
    e.add_argument("--wearer", default=None, help="impairment profile (stroke_r, stroke_l, elderly, "
                   "slow_activation), a JSON profile, or 'healthy' (none); default: the run's own")
    e.add_argument("--episodes", type=int, default=5, help="episodes per condition (default 5)")
    e.add_argument("--seconds", type=float, default=20.0, help="episode length in s (default 20)")
    e.add_argument("--seed", type=int, default=0, help="first reset seed (default 0)")
    e.add_argument("--phases", type=float, nargs="+", default=None,
                   help="start phase of each episode (default: evenly spaced, i / episodes)")
    e.add_argument("--random-phases", action="store_true", help="a random start phase per reset seed instead")
    e.add_argument("--checkpoint", default=None, help="a checkpoint of the run instead of its final model")
    e.add_argument("--out", default=None, help="output folder (default RUN/exo_eval_PROFILE)")
    e.set_defaults(func=_cmd_exo_evaluate)
