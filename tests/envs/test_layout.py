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


# ------------------------------------------------------------------------------- the stored (dict) form


def test_canonical_layout_accepts_every_form():
    from musclewalk.envs.layout import canonical_layout, layout_size

    L = walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES)
    as_dicts = canonical_layout(L)
    assert as_dicts == L.to_list()  # an ObservationLayout (to_list), with labels
    assert canonical_layout(as_dicts) == as_dicts  # its own output
    assert canonical_layout(L.blocks) == as_dicts  # block objects
    assert json.loads(json.dumps(as_dicts)) == as_dicts
    assert canonical_layout([{"name": "q", "start": 0, "stop": 2, "units": "rad"}]) == \
        [{"name": "q", "start": 0, "stop": 2, "units": "rad"}]  # no labels: none added
    assert layout_size(L) == 296 and layout_size([]) == 0
    with pytest.raises(ValueError, match="layout block 0 .* needs keys name, start, stop, units"):
        canonical_layout([{"name": "q", "start": 0}])
    with pytest.raises(ValueError, match="needs 0 <= start < stop"):
        canonical_layout([{"name": "q", "start": 3, "stop": 3, "units": "m"}])


def test_first_layout_difference_names_the_block():
    from musclewalk.envs.layout import canonical_layout, first_layout_difference, layout_difference

    L = canonical_layout(walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES))
    assert first_layout_difference(L, L) is None
    unlabelled = [{k: v for k, v in b.items() if k != "labels"} for b in L]
    assert first_layout_difference(L, unlabelled) is None  # labels compared only when both have them
    other = [dict(b) for b in L]
    other[8] = {**other[8], "labels": ["x"] + other[8]["labels"][1:]}
    assert "block 8" in first_layout_difference(L, other) and "labels differ at 0" in first_layout_difference(L, other)
    diff = layout_difference(walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES), L[:-1])
    assert diff.startswith("block 15: artifact has {'name': 'foot_l_torque'") and "expected <no block>" in diff
    assert "(artifact 16 blocks / 296 dims, expected 15 blocks / 293 dims)" in diff


def test_check_compatible_raises_layout_mismatch():
    from musclewalk.envs.layout import LayoutMismatchError, canonical_layout, check_compatible

    L = walk_layout(MUSCLES, GAIT14DOF22MUSC_COORDINATES)
    rec = canonical_layout(L)
    check_compatible("artifact x", rec, 296, L, 296)  # matching: no error
    check_compatible("artifact x", None, 296)  # nothing expected: nothing checked
    with pytest.raises(LayoutMismatchError, match="^artifact x takes 296-dim observations, expected 300-dim$"):
        check_compatible("artifact x", rec, 296, expected_input_dim=300)
    with pytest.raises(LayoutMismatchError, match="^artifact x records no observation layout, expected 16 blocks"):
        check_compatible("artifact x", None, 296, L)
    with pytest.raises(LayoutMismatchError, match="^artifact x was fitted on a different observation layout: block 0"):
        check_compatible("artifact x", rec[1:], 296, L)
    assert issubclass(LayoutMismatchError, ValueError)
