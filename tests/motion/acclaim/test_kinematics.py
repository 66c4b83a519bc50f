"""Kinematics stage: a 2-bone chain with hand-computed positions.

Chain: root -> a (direction +X, length 2, dof rz, C = I) -> b (direction +X, length 1, dof rx, C = Rz(90 deg),
so b's local x is world +Y). Rotations by 90 deg: Rz maps +X to +Y; Rx maps +Y to +Z; Ry maps +X to -Z.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from musclewalk.motion.acclaim import AsfSkeleton, Kinematics, forward_kinematics, read_amc, read_asf

CHAIN_ASF = """\
:units
  length 1.0
  angle deg
:root
  order TX TY TZ {root_rotations}
  axis XYZ
  position 0 0 0
  orientation {orientation}
:bonedata
  begin
    name a
    direction 1 0 0
    length 2
    axis 0 0 0 XYZ
    dof rz
  end
  begin
    name b
    direction 1 0 0
    length 1
    axis 0 0 90 XYZ
    dof rx
  end
:hierarchy
  begin
    root a
    a b
  end
"""

Q = math.pi / 2
RZ90 = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]


def _chain(tmp_path: Path, root_rotations: str = "RX RY RZ", orientation: str = "0 0 0") -> AsfSkeleton:
    p = tmp_path / "chain.asf"
    p.write_text(CHAIN_ASF.format(root_rotations=root_rotations, orientation=orientation))
    return read_asf(p, metres_per_unit=1.0)


def test_rest_pose(tmp_path: Path) -> None:
    k = forward_kinematics(_chain(tmp_path), {}, n_frames=1)
    assert isinstance(k, Kinematics) and k.names == ("root", "a", "b")
    np.testing.assert_allclose(k.position("root")[0], [0, 0, 0])
    np.testing.assert_allclose(k.start[0, k.index("a")], [0, 0, 0])
    np.testing.assert_allclose(k.position("a")[0], [2, 0, 0])  # 2 m along +X
    np.testing.assert_allclose(k.start[0, k.index("b")], [2, 0, 0])  # b starts where a ends
    np.testing.assert_allclose(k.position("b")[0], [3, 0, 0])
    np.testing.assert_allclose(k.rotation[0], np.broadcast_to(np.eye(3), (3, 3, 3)), atol=1e-15)  # R = I at rest
    np.testing.assert_allclose(k.local_frame[0, k.index("b")], RZ90, atol=1e-15)  # R @ C = C
    assert not k.end.flags.writeable


def test_two_bone_chain_hand_computed(tmp_path: Path) -> None:
    sk = _chain(tmp_path)
    values = {
        "root": [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [1, 2, 3, 0, 0, 0]],
        "a": [[Q], [0], [Q], [0]],
        "b": [[0], [Q], [Q], [0]],
    }
    k = forward_kinematics(sk, values)
    # frame 0: a rz = 90 deg turns the whole chain onto +Y: a ends at (0, 2, 0), b at (0, 3, 0)
    np.testing.assert_allclose(k.position("a")[0], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(k.position("b")[0], [0, 3, 0], atol=1e-12)
    # frame 1: b rx = 90 deg about its local x (world +Y): C Rx C.T = Ry(90 deg), +X -> -Z
    np.testing.assert_allclose(k.position("a")[1], [2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(k.position("b")[1], [2, 0, -1], atol=1e-12)
    np.testing.assert_allclose(k.local_frame[1, k.index("b")], np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]) @ RZ90,
                               atol=1e-12)
    # frame 2: both: b's direction Rz(90) Ry(90) +X = Rz(90) (-Z) = -Z, from a's end (0, 2, 0)
    np.testing.assert_allclose(k.position("b")[2], [0, 2, -1], atol=1e-12)
    # frame 3: the root translation (1, 2, 3) m moves everything
    np.testing.assert_allclose(k.position("root")[3], [1, 2, 3])
    np.testing.assert_allclose(k.start[3, k.index("a")], [1, 2, 3])
    np.testing.assert_allclose(k.position("b")[3], [4, 2, 3])
    # bone lengths are kept
    for name, length in (("a", 2.0), ("b", 1.0)):
        j = k.index(name)
        np.testing.assert_allclose(np.linalg.norm(k.end[:, j] - k.start[:, j], axis=1), length)


@pytest.mark.parametrize(("rotations", "a_end"), [("RX RY RZ", [0, 2, 0]), ("RZ RY RX", [0, 0, 2])])
def test_root_rotations_apply_in_order_about_fixed_axes(tmp_path: Path, rotations: str, a_end: list[float]) -> None:
    # rx = rz = 90 deg. RX first: +X stays, then Rz: +Y. RZ first: +Y, then Rx: +Z.
    sk = _chain(tmp_path, rotations)
    k = forward_kinematics(sk, {"root": [[0, 0, 0, Q, 0, Q]]})  # columns in order: here rx/rz are both 90 deg
    np.testing.assert_allclose(k.position("a")[0], a_end, atol=1e-12)


def test_root_orientation_is_a_preset_rotation(tmp_path: Path) -> None:
    sk = _chain(tmp_path, orientation="0 0 90")  # O = Rz(90 deg): the rest pose along +Y
    k = forward_kinematics(sk, {}, n_frames=1)
    np.testing.assert_allclose(k.position("b")[0], [0, 3, 0], atol=1e-12)


def test_from_an_amc_motion(tmp_path: Path) -> None:
    sk = _chain(tmp_path)
    amc = tmp_path / "chain.amc"
    amc.write_text(":DEGREES\n1\nroot 1 2 3 0 0 0\na 90\nb 0\n2\nroot 0 0 0 0 0 0\na 0\nb 90\n")
    k = forward_kinematics(sk, read_amc(amc, sk))
    np.testing.assert_allclose(k.position("b"), [[1, 5, 3], [2, 0, -1]], atol=1e-12)


def test_bad_values(tmp_path: Path) -> None:
    sk = _chain(tmp_path)
    with pytest.raises(KeyError, match="no bone 'c' in skeleton"):
        forward_kinematics(sk, {"c": [[0.0]]})
    with pytest.raises(ValueError, match=r"values\['a'\] must have shape \(n, 1\), got \(1, 2\)"):
        forward_kinematics(sk, {"a": [[0.0, 0.0]]})
    with pytest.raises(ValueError, match=r"inconsistent or unknown number of frames: \[1, 2\]"):
        forward_kinematics(sk, {"a": [[0.0]], "b": [[0.0], [0.0]]})
    with pytest.raises(ValueError, match=r"inconsistent or unknown number of frames: \[\]"):
        forward_kinematics(sk, {})
    with pytest.raises(KeyError, match="no bone 'c' in the skeleton"):
        forward_kinematics(sk, {}, n_frames=1).index("c")
