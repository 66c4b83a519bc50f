"""Exoskeleton-assisted walking: an impaired muscle-driven wearer, an exoskeleton, and a learned assistance policy.

- :mod:`musclewalk.exo.wearer`: the wearer's own controller (the reflex walker) and its healthy effort.
- :mod:`musclewalk.exo.env`: ``musclewalk/ExoWalk2D-v0`` / ``ExoWalk3D-v0`` (:class:`ExoWalkEnv`): the action is
  the exoskeleton's torques, the wearer walks with its own controller inside the env.
- :mod:`musclewalk.exo.evaluate`: healthy unassisted vs impaired unassisted vs impaired assisted, side by side.
- :mod:`musclewalk.exo.commands`: ``musclewalk exo train`` / ``musclewalk exo evaluate``.

The device and impairment models live in :mod:`musclewalk.model.devices` and :mod:`musclewalk.model.impairments`.
"""
