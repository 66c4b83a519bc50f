import mujoco
import numpy as np
import pytest

from musclewalk.model.assets import resolve_model
from musclewalk.model.devices import (
    CUFF_LENGTH,
    CUFF_RADIUS,
    DEVICES,
    ExoDevice,
    add_cuffs,
    cuff_inertia,
    device_dofs,
    load_device,
    rate_limited,
)

PLANAR = "gait14dof22musc_planar"


@pytest.mark.parametrize("name", list(DEVICES))
def test_added_mass_shows_in_the_model(name):
    spec = mujoco.MjSpec.from_file(str(resolve_model(PLANAR)))
    base = spec.compile()
    dev = DEVICES[name]
    worn = add_cuffs(spec, dev).compile()
    assert worn.body_subtreemass[0] == pytest.approx(base.body_subtreemass[0] + dev.added_mass, abs=1e-9)
    for seg, m in dev.cuffs:
        b = worn.body(f"exo_cuff_{seg}")
        assert b.mass[0] == pytest.approx(m)
        assert worn.body(int(b.parentid[0])).name == seg
        # at the segment's centre of mass: the segment's own centre of mass does not move
        np.testing.assert_allclose(b.pos, base.body(seg).ipos, atol=1e-12)
    assert worn.nu == base.nu and worn.ngeom == base.ngeom  # no actuator, no contact geometry


def test_cuff_inertia_is_a_thin_walled_cylinder():
    ix, iy, iz = cuff_inertia(2.0)
    assert iy == pytest.approx(2.0 * CUFF_RADIUS ** 2)
    assert ix == iz == pytest.approx(2.0 * (CUFF_RADIUS ** 2 / 2 + CUFF_LENGTH ** 2 / 12))


def test_dofs_and_bad_devices():
    m = mujoco.MjModel.from_xml_path(str(resolve_model(PLANAR)))
    dev = DEVICES["hip_knee_ankle"]
    dofs = device_dofs(m, dev)
    for c, d in zip(dev.coordinates, dofs):
        assert m.joint(c).dofadr[0] == d
    with pytest.raises(ValueError, match="hip_adduction_r"):
        device_dofs(m, ExoDevice("x", "", (("hip_adduction_r", 10.0),)))
    with pytest.raises(ValueError, match="peak torque"):
        ExoDevice("x", "", (("knee_angle_r", -1.0),))
    with pytest.raises(ValueError, match="devices: hip"):
        load_device("hips")


def test_rate_limit():
    prev = np.array([0.0, 10.0, -5.0])
    cmd = np.array([60.0, 0.0, -5.5])
    np.testing.assert_allclose(rate_limited(prev, cmd, 20.0), [20.0, 0.0, -5.5])
    np.testing.assert_allclose(rate_limited(prev, cmd, None), cmd)
