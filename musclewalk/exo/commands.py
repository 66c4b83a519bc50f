"""``musclewalk exo train`` / ``musclewalk exo evaluate`` (exoskeleton assistance).

    musclewalk exo train --out runs/exo2d                      # preset exo: musclewalk/ExoWalk2D-v0, stroke_r
    musclewalk exo train --out runs/exo2d --env-kwargs '{"device": "ankle", "impairment": "stroke_l"}'
    musclewalk exo evaluate runs/exo2d --wearer stroke_r       # healthy / impaired / impaired + exo

``exo train`` is ``act train --preset exo``: every ``act train`` option applies (the env's fields, including the
reward weights ``style_weight``, ``goal_weight``, ``participation_weight``, ``torque_weight``, go in
``--env-kwargs``).
"""

from __future__ import annotations

import argparse


def _cmd_evaluate(a: argparse.Namespace) -> int:
    from musclewalk.exo.evaluate import exo_evaluate

    path = exo_evaluate(a.run, a.wearer, episodes=a.episodes, seconds=a.seconds, out=a.out, seed=a.seed,
                        checkpoint=a.checkpoint, phases=a.phases, random_phases=a.random_phases)
    print(path.with_name("exo_evaluation.md").read_text())
    print(f"written: {path}")
    return 0


def add_exo_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``exo train`` and ``exo evaluate``."""
    from musclewalk.training.commands import add_train_parser

    add_train_parser(sub, "train", "train an exoskeleton assistance policy (act train --preset exo)", __doc__,
                     default_preset="exo")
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
    e.set_defaults(func=_cmd_evaluate)
