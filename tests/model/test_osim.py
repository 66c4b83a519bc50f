import csv
import math

import pytest

from musclewalk.model.osim import (
    ConditionalPathPoint,
    MovingPathPoint,
    OsimError,
    read_osim,
)

from ._helpers import DATA


def test_counts_and_names(osim3d):
    assert len(osim3d.bodies) == 13
    assert len(osim3d.muscles) == 22
    assert len(osim3d.coordinates) == 17
    locked = [c.name for c in osim3d.coordinates if c.locked]
    assert locked == ["hip_rotation_r", "hip_rotation_l", "lumbar_extension"]
    assert osim3d.total_mass == pytest.approx(75.1646, abs=1e-4)
    kinds = [type(p) for m in osim3d.muscles for p in m.path]
    assert kinds.count(ConditionalPathPoint) == 10
    assert kinds.count(MovingPathPoint) == 4


def test_bodies_match_parsed_table(osim3d):
    rows = {r["body"]: r for r in csv.DictReader(open(DATA / "gait14dof22musc_bodies.csv")) if r["body"] != "ground"}
    for b in osim3d.bodies:
        r = rows[b.name]
        assert b.mass == pytest.approx(float(r["mass"]))
        inertia = [float(v) for v in r["inertia_xx_yy_zz_xy_xz_yz"].strip("()").split(",")]
        assert list(b.inertia) == pytest.approx(inertia)


def test_muscle_parameters_and_defaults(osim3d):
    rows = {r["name"]: r for r in csv.DictReader(open(DATA / "gait14dof22musc_muscles.csv"))}
    for m in osim3d.muscles:
        r = rows[m.name]
        assert m.max_isometric_force == pytest.approx(float(r["max_isometric_force"]))
        assert m.tendon_slack_length == pytest.approx(float(r["tendon_slack_length"]))
        assert m.FmaxMuscleStrain == pytest.approx(float(r["FmaxMuscleStrain"].split()[0]))
        assert m.activation_time_constant == 0.01 and m.deactivation_time_constant == 0.04


def test_limit_forces_converted_to_si(osim3d):
    clf = {c.name: c for c in osim3d.coordinate_limit_forces}["KneeLimit_r"]
    assert clf.upper_limit == 0.0
    assert clf.lower_limit == pytest.approx(math.radians(-140))
    assert clf.upper_stiffness == pytest.approx(20 * 180 / math.pi)
    assert clf.damping == pytest.approx(0.25 * 180 / math.pi)


def _write(tmp_path, text):
    p = tmp_path / "bad.osim"
    p.write_text(text)
    return p


def _mutate(osim_path, tmp_path, old, new):
    text = open(osim_path).read()
    assert old in text
    return _write(tmp_path, text.replace(old, new, 1))


def test_unsupported_element_names_element_name_and_line(tmp_path):
    from musclewalk.model.assets import MODELS

    src = MODELS["gait14dof22musc"][1]
    p = _mutate(src, tmp_path, '<PinJoint name="ankle_r">', '<BallJoint name="ankle_r">')
    p.write_text(p.read_text().replace("</PinJoint>\n\t\t\t\t\t</Joint>", "</BallJoint>\n\t\t\t\t\t</Joint>", 1))
    with pytest.raises(OsimError, match=r"bad\.osim:\d+: <BallJoint> name='ankle_r': unsupported joint type"):
        read_osim(p)


def test_non_numeric_and_dangling_reference(tmp_path):
    from musclewalk.model.assets import MODELS

    src = MODELS["gait14dof22musc"][1]
    p = _mutate(src, tmp_path, "<max_isometric_force>4460.290481", "<max_isometric_force>lots")
    with pytest.raises(OsimError, match=r"<max_isometric_force> is not numeric: 'lots'"):
        read_osim(p)
    p = _mutate(src, tmp_path, "<body>femur_r</body>", "<body>femur_x</body>")
    with pytest.raises(OsimError, match=r"<PathPoint> name='glut_med2_r-P2': body 'femur_x' does not exist"):
        read_osim(p)


def test_malformed_and_missing_files(tmp_path):
    with pytest.raises(OsimError, match="malformed XML"):
        read_osim(_write(tmp_path, "<OpenSimDocument Version='30000'><Model>"))
    with pytest.raises(OsimError, match="cannot read"):
        read_osim(tmp_path / "nope.osim")
    with pytest.raises(OsimError, match="only the OpenSim 3.x layout"):
        read_osim(_write(tmp_path, "<OpenSimDocument Version='40000'><Model/></OpenSimDocument>"))
