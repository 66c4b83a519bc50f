"""``musclewalk control ...``: tune, run and evaluate the reflex controller.

    musclewalk control optimize --env Walk2D --speed 1.25 --out runs/reflex2d          # re-run to resume
    musclewalk control optimize --env Walk3D --init-params assets/controllers/reflex_2d_1.25.json --out runs/r3d
    musclewalk control run assets/controllers/reflex_2d_1.25.json --out walk.mot --gif walk.gif
    musclewalk control evaluate assets/controllers/reflex_2d_1.25.json --out eval_dir
    musclewalk control evaluate FILE --phases 0.4 --reset-noise 0.01 --perturbed 5   # 5 perturbed starts

Precedence for optimize: OptimizeConfig defaults < ``--config FILE`` (JSON, any subset of the fields) < options.
"""

from __future__ import annotations

import argparse
import json
from typing import Any


def _optimize_config(a: argparse.Namespace) -> Any:
    from musclewalk.configs import dataclass_from_namespace, read_json_object
    from musclewalk.control.optimize import OptimizeConfig

    base = OptimizeConfig.from_dict(read_json_object(a.config), a.config) if a.config else OptimizeConfig()
    try:
        return dataclass_from_namespace(OptimizeConfig, a, base=base)
    except TypeError as exc:
        raise ValueError(str(exc)) from exc


def _cmd_optimize(a: argparse.Namespace) -> int:
    from musclewalk.control.optimize import command_line, optimize

    cfg = _optimize_config(a)
    r = optimize(cfg, a.out, command=command_line())
    best = r.best_results
    t = sum(x.duration for x in best) / len(best)
    v = sum(x.speed for x in best) / len(best)
    print(f"{r.run_dir}: generation {r.generation}, {r.episodes} episodes, {r.wall_s / 60:.1f} min; best cost "
          f"{r.best_cost:.3f} (survival {t:.1f} s, speed {v:.2f} m/s) -> {r.run_dir / 'best.json'}")
    return 0


def _cmd_run(a: argparse.Namespace) -> int:
    import sys

    from musclewalk.control.gait import run_controller
    from musclewalk.model.render import RenderingUnavailable

    try:
        r = run_controller(a.params, seconds=a.seconds, phase=a.phase, env=a.env, mot=a.out, gif=a.gif,
                           init_activation=a.init_activation)
    except RenderingUnavailable as exc:
        print(f"musclewalk control run: {exc}", file=sys.stderr)
        return 2
    print(f"{a.params}: {r.duration:.2f} s ({'fell' if r.terminated else 'no fall'}), "
          f"{(r.coordinate('pelvis_tx')[-1] - r.coordinate('pelvis_tx')[0]) / max(r.duration, 1e-9):.2f} m/s"
          + (f"; wrote {a.out}" if a.out else "") + (f", {a.gif}" if a.gif else ""))
    return 0


def _cmd_evaluate(a: argparse.Namespace) -> int:
    from musclewalk.control.gait import evaluate_params, random_phases

    if a.random_starts is not None and a.phases is not None:
        raise ValueError("control evaluate: give --phases or --random-starts, not both")
    phases = (random_phases(a.random_starts, a.seed) if a.random_starts is not None
              else tuple(a.phases if a.phases is not None else (0.0, 0.2, 0.4, 0.6, 0.8)))
    ev = evaluate_params(a.params, seconds=a.seconds, phases=phases, env=a.env, out=a.out,
                         init_activation=a.init_activation, reset_noise=a.reset_noise,
                         reset_seeds=tuple(range(a.perturbed)))
    print(json.dumps(ev["summary"], indent=2))
    if a.out:
        print(f"wrote {a.out}/evaluation.json, {a.out}/evaluation.md, {a.out}/gait_cycles.png")
    return 0


def add_control_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``control optimize``, ``control run`` and ``control evaluate``."""
    from musclewalk.configs import add_dataclass_arguments
    from musclewalk.control.optimize import OptimizeConfig

    o = sub.add_parser("optimize", help="tune the reflex controller with CMA-ES (resumable)", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    o.add_argument("--out", required=True, help="run folder (created; an existing one is resumed)")
    o.add_argument("--config", help="JSON file of OptimizeConfig fields (overridden by the options below)")
    add_dataclass_arguments(o, OptimizeConfig)
    o.set_defaults(func=_cmd_optimize)

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("params", help="reflex parameter file (JSON, musclewalk.reflex format)")
        p.add_argument("--env", default=None, help="env id or Walk2D/Walk3D (default: the file's env_id)")
        p.add_argument("--seconds", type=float, default=None, help="episode length (s; default 30 in 2-D, 20 in 3-D)")
        p.add_argument("--init-activation", type=float, default=None,
                       help="muscle activation at reset (default: the file's env_kwargs)")

    r = sub.add_parser("run", help="one episode of a parameter file: .mot and GIF")
    common(r)
    r.add_argument("--phase", type=float, default=0.0, help="reference phase of the start (0..1)")
    r.add_argument("--out", help=".mot file to write (OpenSim, degrees)")
    r.add_argument("--gif", help="GIF to write (needs a GL backend: MUJOCO_GL=egl or osmesa)")
    r.set_defaults(func=_cmd_run)
    e = sub.add_parser("evaluate", help="gait metrics over several starts, gait cycles against the reference")
    common(e)
    e.add_argument("--phases", type=float, nargs="+", default=None,
                   help="reference phases of the starts (default: 0 0.2 0.4 0.6 0.8)")
    e.add_argument("--random-starts", type=int, default=None, metavar="N",
                   help="instead: N start phases drawn uniformly by numpy's default_rng(--seed)")
    e.add_argument("--seed", type=int, default=0, help="seed of --random-starts (default 0)")
    e.add_argument("--reset-noise", type=float, default=0.0, metavar="S",
                   help="perturb each start: U(-S, S) rad and rad/s on every free rotational coordinate and its speed "
                        "(the env's reset_noise_scale; default 0: the reference state)")
    e.add_argument("--perturbed", type=int, default=1, metavar="N",
                   help="episodes per start phase, with env reset seeds 0..N-1 (each a different perturbation; needs "
                        "--reset-noise; default 1)")
    e.add_argument("--out", help="folder for evaluation.json / .md, gait_cycles.png and the rollouts")
    e.set_defaults(func=_cmd_evaluate)
