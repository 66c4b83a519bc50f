"""Kinematic read-outs of a built model: OpenSim coordinates, couplings, musculotendon lengths, moment arms.

These functions take a compiled ``mujoco.MjModel`` produced by :mod:`musclewalk.model.build`.
Coordinate values are in rad (rotational) or m (translational).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Coupling:
    """A joint equality ``slide - slide_ref = poly(coord - coord_ref)`` (qpos and dof addresses, polynomial)."""

    slide_qadr: int
    coord_qadr: int
    slide_dof: int
    coord_dof: int
    slide_ref: float
    coord_ref: float
    polycoef: tuple[float, float, float, float, float]

    def value(self, q: float) -> float:
        x = q - self.coord_ref
        a = self.polycoef
        return self.slide_ref + a[0] + x * (a[1] + x * (a[2] + x * (a[3] + x * a[4])))

    def slope(self, q: float) -> float:
        x = q - self.coord_ref
        a = self.polycoef
        return a[1] + x * (2 * a[2] + x * (3 * a[3] + x * 4 * a[4]))


def couplings(model: mujoco.MjModel) -> list[Coupling]:
    """The joint-coupling equalities of ``model`` (active joint equalities with two joints)."""
    out = []
    for i in range(model.neq):
        if model.eq_type[i] != mujoco.mjtEq.mjEQ_JOINT or model.eq_obj2id[i] < 0:
            continue
        j1, j2 = int(model.eq_obj1id[i]), int(model.eq_obj2id[i])
        a1, a2 = int(model.jnt_qposadr[j1]), int(model.jnt_qposadr[j2])
        out.append(Coupling(a1, a2, int(model.jnt_dofadr[j1]), int(model.jnt_dofadr[j2]),
                            float(model.qpos0[a1]), float(model.qpos0[a2]),
                            tuple(float(v) for v in model.eq_data[i, :5])))  # type: ignore[arg-type]
    return out


def set_coordinates(model: mujoco.MjModel, data: mujoco.MjData, values: Mapping[str, float],
                    velocities: Mapping[str, float] | None = None) -> None:
    """Set joint positions (and optionally velocities) by OpenSim coordinate name, then make every coupled
    slide consistent with its coordinate, and run ``mj_forward``'s position stage (``mj_fwdPosition``).
    """
    for name, v in values.items():
        data.qpos[model.joint(name).qposadr[0]] = v
    if velocities:
        for name, v in velocities.items():
            data.qvel[model.joint(name).dofadr[0]] = v
    apply_couplings(model, data)
    mujoco.mj_fwdPosition(model, data)


def apply_couplings(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Set every coupled slide's position and velocity from its driving coordinate (in place)."""
    for c in couplings(model):
        q = float(data.qpos[c.coord_qadr])
        data.qpos[c.slide_qadr] = c.value(q)
        data.qvel[c.slide_dof] = c.slope(q) * data.qvel[c.coord_dof]


def mtu_length_and_moment_arm(model: mujoco.MjModel, data: mujoco.MjData, tendon: str,
                              coordinate: str, step: float = 1e-6) -> tuple[float, float]:
    """Musculotendon length (m) of ``tendon`` and its moment arm about ``coordinate`` at the current
    qpos, with OpenSim's sign: ``moment_arm = -dL/dq``. The derivative is the total one through all
    couplings (central difference of step ``step``); ``data`` is left at the original configuration.
    """
    t = model.tendon(tendon).id
    cq = int(model.joint(coordinate).qposadr[0])
    q = float(data.qpos[cq])
    out = []
    for v in (q + step, q - step, q):
        data.qpos[cq] = v
        apply_couplings(model, data)
        mujoco.mj_fwdPosition(model, data)
        out.append(float(data.ten_length[t]))
    return out[2], -(out[0] - out[1]) / (2 * step)


def opensim_coordinates(model: mujoco.MjModel) -> list[str]:
    """The OpenSim coordinate names of a built model, in file order, locked ones included."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, "opensim_coordinates")
    if i < 0:
        raise KeyError("model has no 'opensim_coordinates' text: was it built by musclewalk?")
    adr, size = int(model.text_adr[i]), int(model.text_size[i])
    return bytes(model.text_data[adr : adr + size - 1]).decode().split(",")


def coordinate_reader(model: mujoco.MjModel) -> tuple[list[str], NDArray[np.intp], FloatArray]:
    """(names, qpos address or -1 per coordinate, locked values) for vectorised read-outs:
    ``values = np.where(adr >= 0, qpos[adr], locked)``."""
    names = opensim_coordinates(model)
    adr = np.full(len(names), -1, dtype=np.intp)
    locked = np.zeros(len(names))
    for k, n in enumerate(names):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
        if j >= 0:
            adr[k] = model.jnt_qposadr[j]
        else:
            locked[k] = float(model.numeric(f"locked_{n}").data[0])
    return names, adr, locked


def coordinate_values(model: mujoco.MjModel, qpos: ArrayLike) -> FloatArray:
    """OpenSim coordinate values (rad / m), shape (..., n_coordinates), from qpos of shape (..., nq)."""
    _, adr, locked = coordinate_reader(model)
    q = np.asarray(qpos, dtype=float)
    return np.where(adr >= 0, q[..., np.maximum(adr, 0)], locked)
