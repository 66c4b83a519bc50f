import json

import pytest

from musclewalk.envs.layout import BLOCK_NAMES, BODIES, Block, ObservationLayout, walk_layout
from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES

MUSCLES = [f"m{k}" for k in range(22)]

# The golden list: block name and size, in vector order (osim-rl's state_desc for gait14dof22musc).
GOLDEN = [
    ("body_pos", 39), ("body_vel", 39), ("body_pos_rot", 39), ("body_vel_rot", 39),
    ("muscle_fiber_force", 22), ("muscle_fiber_length", 22), ("muscle_fiber_velocity", 22),
    ("muscle_activation", 22), ("joint_pos", 17), ("joint_vel", 17), ("mass_center_pos", 3),
    ("mass_center_vel", 3), ("foot_r_force", 3), ("foot_r_torque", 3), ("foot_l_force", 3), ("foot_l_torque", 3),
]


def test_layout_matches_the_golden_list_and_sums_to_296():
    L = walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES)
    assert [(b.name, b.size) for b in L] == GOLDEN
    assert L.names == BLOCK_NAMES
    assert L.size == 156 + 88 + 34 + 6 + 12 == 296
    assert len(L.labels) == 296 and len(set(L.labels)) == 296


def test_index_and_labels():
    L = walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES)
    assert L.index("body_pos", "pelvis.x") == 0
    assert L.index("body_pos", "head.z") == 38
    assert L.index("body_vel", "femur_r.x") == 39 + 3
    assert L.index("joint_pos", "pelvis_tilt") == 244
    assert L.index("joint_vel", "lumbar_extension") == 277
    assert L.index("foot_l_torque", "z") == 295
    assert L["muscle_activation"].slice == slice(222, 244)
    assert L.labels[L.index("body_pos_rot", "calcn_l.y")] == "body_pos_rot/calcn_l.y"
    assert BODIES[4] == "calcn_r"
    with pytest.raises(KeyError, match="no observation block 'nope'"):
        L["nope"]
    with pytest.raises(KeyError, match="has no element"):
        L.index("joint_pos", "knee")


def test_round_trip_through_json():
    L = walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES)
    back = ObservationLayout.from_list(json.loads(json.dumps(L.to_list())))
    assert [(b.name, b.start, b.stop, b.units, b.labels) for b in back] == \
        [(b.name, b.start, b.stop, b.units, b.labels) for b in L]


def test_gaps_and_duplicates_are_rejected():
    with pytest.raises(ValueError, match="does not continue"):
        ObservationLayout((Block("a", 0, 2, "m", ("x", "y")), Block("b", 3, 4, "m", ("z",))))
    with pytest.raises(ValueError, match="unique"):
        ObservationLayout((Block("a", 0, 1, "m", ("x",)), Block("a", 1, 2, "m", ("y",))))
