"""Human-readable description of a built model (``musclewalk model info``)."""

from __future__ import annotations

import math

import mujoco

from musclewalk.model.kinematics import opensim_coordinates


def describe(model: mujoco.MjModel) -> str:
    """Bodies, free coordinates, locked coordinates, muscles with their parameters, as text."""
    lines = []
    total = float(model.body_subtreemass[0])
    lines.append(f"bodies: {model.nbody - 1} (mass {total:.3f} kg), nq={model.nq} nv={model.nv} "
                 f"timestep={model.opt.timestep} s")
    for i in range(1, model.nbody):
        b = model.body(i)
        if b.mass[0] > 1e-3:
            lines.append(f"  {b.name:12s} {b.mass[0]:8.4f} kg  parent {model.body(b.parentid[0]).name}")
    coords = opensim_coordinates(model)
    free = [c for c in coords if _has_joint(model, c)]
    lines.append(f"coordinates: {len(coords)} ({len(free)} free)")
    for c in coords:
        if _has_joint(model, c):
            j = model.joint(c)
            unit = "m" if j.type[0] == mujoco.mjtJoint.mjJNT_SLIDE else "rad"
            lines.append(f"  {c:18s} free    ({unit})")
        else:
            v = model.numeric(f"locked_{c}").data[0]
            lines.append(f"  {c:18s} locked  at {v:+.4f} ({math.degrees(v):+.2f} deg if rotational)")
    lines.append(f"muscles: {model.nu}")
    lines.append(f"  {'name':14s} {'F0 (N)':>9s} {'tau_act':>8s} {'tau_deact':>9s} {'lengthrange (m)':>20s}")
    for i in range(model.nu):
        a = model.actuator(i)
        lines.append(f"  {a.name:14s} {a.biasprm[2]:9.1f} {a.dynprm[0]:8.3f} {a.dynprm[1]:9.3f} "
                     f"{a.lengthrange[0]:9.4f}..{a.lengthrange[1]:.4f}")
    lines.append(f"equality couplings: {model.neq}, tendons: {model.ntendon} "
                 f"({model.nu} muscle paths, {model.ntendon - model.nu} joint-limit springs)")
    return "\n".join(lines)


def _has_joint(model: mujoco.MjModel, name: str) -> bool:
    try:
        model.joint(name)
        return True
    except KeyError:
        return False
