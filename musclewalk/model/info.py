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


def describe_worn(model: str, device: str | None = None, impairment: str | None = None) -> str:
    """:func:`describe` of a model with an exoskeleton's cuffs and an impairment applied, preceded by the
    device's actuators (coordinate, peak torque, degree of freedom), cuffs and rate limit and the impairment's
    muscle factors."""
    from musclewalk.model.assets import load_spec, resolve_model
    from musclewalk.model.devices import add_cuffs, device_dofs, load_device
    from musclewalk.model.impairments import apply_impairment, load_impairment

    spec = load_spec(model)
    base = float(spec.compile().body_subtreemass[0])
    lines = []
    if impairment is not None:
        imp = load_impairment(impairment)
        try:
            apply_impairment(spec, imp)
        except ValueError as exc:  # a muscle the model lacks: say which model
            raise ValueError(f"{resolve_model(model)}: {exc}") from exc
        lines.append(f"impairment {imp.name}: {imp.description}")
        for m, f in imp.strength.items():
            lines.append(f"  {m:14s} max isometric force x {f:.2f}")
        if imp.activation_time_scale != 1.0:
            lines.append(f"  activation and deactivation time constants x {imp.activation_time_scale:.2f}")
    dev = None
    if device is not None:
        dev = load_device(device)
        add_cuffs(spec, dev)
    m = spec.compile()
    if dev is not None:
        dofs = device_dofs(m, dev)
        rate = "none" if dev.rate_limit is None else f"{dev.rate_limit:.0f} N m/s"
        lines.append(f"device {dev.name}: {dev.description}; torque rate limit {rate}")
        lines.append(f"  {'actuator':18s} {'peak (N m)':>10s} {'dof':>4s}")
        for (c, t), d in zip(dev.joints, dofs):
            lines.append(f"  {c:18s} {t:10.1f} {int(d):4d}")
        lines.append("  cuffs: " + ", ".join(f"exo_cuff_{b} {w:.2f} kg" for b, w in dev.cuffs))
        lines.append(f"  model mass {base:.3f} kg + {dev.added_mass:.3f} kg = {float(m.body_subtreemass[0]):.3f} kg")
    lines.append(describe(m))
    return "\n".join(lines)
