"""Exoskeleton-assisted walking: an impaired muscle-driven wearer, an exoskeleton, and a learned assistance policy.

- :mod:`musclewalk.exo.wearer`: the wearer's own controller (the reflex walker) and its healthy effort.
- :mod:`musclewalk.exo.env`: ``musclewalk/ExoWalk2D-v0`` / ``ExoWalk3D-v0`` (:class:`ExoWalkEnv`): the action is
  the exoskeleton's torques, the wearer walks with its own controller inside the env.
- :mod:`musclewalk.exo.commands`: the ``musclewalk exo`` group (``exo train`` / ``exo evaluate``), given the
  training and evaluation commands by the CLI.

The evaluation, healthy unassisted vs impaired unassisted vs impaired assisted side by side, is
:mod:`musclewalk.evaluation.exo` (formerly ``musclewalk.exo.evaluate``).

The device and impairment models live in :mod:`musclewalk.model.devices` and :mod:`musclewalk.model.impairments`.
"""
