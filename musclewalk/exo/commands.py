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
from collections.abc import Callable
from typing import Any

#: ``sub`` -> None: registers a command in it.
Register = Callable[["argparse._SubParsersAction[argparse.ArgumentParser]"], None]


def add_exo_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser], *, add_train_parser: Callable[..., Any],
                     add_evaluate_command: Register) -> None:
    """Register ``exo train`` and ``exo evaluate`` in the ``exo`` group's ``sub``, with what the CLI hands in
    (commands of higher floors than exo's): ``add_train_parser`` (``musclewalk.training.commands``: the PPO
    training command, here with the ``exo`` preset) and ``add_evaluate_command``
    (``musclewalk.evaluation.commands.add_exo_evaluate_command``)."""
    add_train_parser(sub, "train", "train an exoskeleton assistance policy (act train --preset exo)", __doc__,
                     default_preset="exo")
    add_evaluate_command(sub)
