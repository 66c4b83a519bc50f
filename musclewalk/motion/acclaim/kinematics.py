"""Forward kinematics of an ASF skeleton: :func:`forward_kinematics` and :class:`Kinematics`.

With ``M`` the rotation from a bone's AMC values (its dofs applied in file order about the bone's local axes,
i.e. extrinsic in ``C``'s frame, ``C`` the bone's ``axis`` frame)::

    R_root = O @ M_root                       p_root = position + T_root
    R_bone = R_parent @ C @ M @ C.T           end = start + length * R_bone @ direction

where ``O`` is the root ``orientation``, ``T_root`` the root translation columns and ``start`` is the
parent's ``end`` (the root's position for the root's children). ``R_bone`` is the identity in the ASF rest
pose; ``R_bone @ C`` is the bone's local frame in world axes. Everything is in the file's world axes, in m.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from musclewalk.motion.acclaim._common import FloatArray, euler_matrix, read_only
from musclewalk.motion.acclaim.amc import AmcMotion
from musclewalk.motion.acclaim.asf import AsfRoot, AsfSkeleton

__all__ = ["Kinematics", "forward_kinematics"]


@dataclass(frozen=True)
class Kinematics:
    """Forward kinematics of a skeleton over ``n`` frames, in the file's world axes.

    Attributes:
        names: ``("root", *bone_names)``, length ``B``.
        start: shape ``(n, B, 3)``, proximal end of each bone (the root: its position), m.
        end: shape ``(n, B, 3)``, distal end of each bone (the root: its position), m.
        rotation: shape ``(n, B, 3, 3)``, global rotation ``R`` (identity in the rest pose).
        local_frame: shape ``(n, B, 3, 3)``, ``R @ C``: the bone's local axes (columns) in world axes.
    """

    names: tuple[str, ...]
    start: FloatArray
    end: FloatArray
    rotation: FloatArray
    local_frame: FloatArray

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no bone {name!r} in the skeleton") from None

    def position(self, name: str) -> FloatArray:
        """Distal end of bone ``name`` (the root's position for ``"root"``), shape ``(n, 3)``, m."""
        return self.end[:, self.index(name)]


def _checked_values(
    skeleton: AsfSkeleton, values: AmcMotion | Mapping[str, ArrayLike], n_frames: int | None
) -> tuple[dict[str, FloatArray], int]:
    """The values as float arrays (checked against the skeleton) and the number of frames."""
    vals: Mapping[str, ArrayLike] = values.values if isinstance(values, AmcMotion) else values
    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in vals.items()}
    for k, a in arrays.items():
        if k != "root" and k not in skeleton.bones:
            raise KeyError(f"no bone {k!r} in skeleton {skeleton.path}")
        if a.ndim != 2 or a.shape[1] != skeleton.n_values(k):
            raise ValueError(f"values[{k!r}] must have shape (n, {skeleton.n_values(k)}), got {a.shape}")
    sizes = {a.shape[0] for a in arrays.values()}
    if n_frames is not None:
        sizes.add(int(n_frames))
    if len(sizes) != 1:
        raise ValueError(f"inconsistent or unknown number of frames: {sorted(sizes)}")
    return arrays, sizes.pop()


def _root_pose(root: AsfRoot, rv: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Root rotation ``O @ M_root``, shape ``(n, 3, 3)``, and position ``position + T_root``, shape
    ``(n, 3)`` (m), from the root columns ``rv`` (shape ``(n, len(root.order))``, m / rad)."""
    n = rv.shape[0]
    trans = np.zeros((n, 3))
    angles = np.zeros((n, 3))
    seq = ""
    for j, t in enumerate(root.order):
        axis = "xyz".index(t[1])
        if t[0] == "t":
            trans[:, axis] = rv[:, j]
        else:
            angles[:, axis] = rv[:, j]
            seq += t[1]
    m_root = euler_matrix(seq.upper(), angles) if seq else np.broadcast_to(np.eye(3), (n, 3, 3))
    o = euler_matrix(root.axis_order, root.orientation)
    return o @ m_root, root.position + trans


def _dof_rotation(dof: tuple[str, ...], v: FloatArray) -> FloatArray:
    """``M``, shape ``(n, 3, 3)``: the bone's dof rotations ``v`` (shape ``(n, len(dof))``, rad) applied in
    ``dof`` order about fixed axes."""
    ang = np.zeros((v.shape[0], 3))
    seq = ""
    for k, d in enumerate(dof):
        ang[:, "xyz".index(d[1])] = v[:, k]
        seq += d[1]
    return euler_matrix(seq.upper(), ang)


def forward_kinematics(
    skeleton: AsfSkeleton, values: AmcMotion | Mapping[str, ArrayLike], *, n_frames: int | None = None
) -> Kinematics:
    """Global bone positions and orientations.

    Args:
        skeleton: the skeleton.
        values: an :class:`~musclewalk.motion.acclaim.amc.AmcMotion`, or bone name (and ``"root"``) ->
            shape ``(n, n_values)`` in the AMC column order, rad / m. Bones that are absent keep their rest
            pose (zeros).
        n_frames: number of frames when ``values`` is an empty mapping (e.g. ``{}`` with ``n_frames=1``
            gives the rest pose).

    Returns:
        :class:`Kinematics` in the file's world axes (m).

    Raises:
        KeyError: ``values`` names a bone that is not in the skeleton.
        ValueError: an array of the wrong shape, or an inconsistent or unknown number of frames.
    """
    arrays, n = _checked_values(skeleton, values, n_frames)
    names = ("root", *skeleton.bone_names)
    index = {nm: j for j, nm in enumerate(names)}
    B = len(names)
    start = np.zeros((n, B, 3))
    end = np.zeros((n, B, 3))
    rot = np.zeros((n, B, 3, 3))
    frame = np.zeros((n, B, 3, 3))

    rot[:, 0], start[:, 0] = _root_pose(skeleton.root, arrays.get("root", np.zeros((n, len(skeleton.root.order)))))
    frame[:, 0] = rot[:, 0]
    end[:, 0] = start[:, 0]

    for nm in skeleton.bone_names:
        b = skeleton.bones[nm]
        j, jp = index[nm], index[b.parent]
        c = b.local_frame
        if b.dof and nm in arrays:
            rot[:, j] = rot[:, jp] @ (c @ _dof_rotation(b.dof, arrays[nm]) @ c.T)
        else:
            rot[:, j] = rot[:, jp]
        frame[:, j] = rot[:, j] @ c
        start[:, j] = end[:, jp]
        end[:, j] = start[:, j] + b.length * (rot[:, j] @ b.direction)
    return Kinematics(names, read_only(start), read_only(end), read_only(rot), read_only(frame))
