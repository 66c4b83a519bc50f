"""Compute OpenSim 4.6's Hunt-Crossley foot-ground force against depth and penetration rate (issue 11's
contact law).

Run once, with OpenSim's Python package (``pip install opensim``; not a musclewalk dependency), from the
repository root::

    python tests/data/make_opensim_contact.py

It reads the foot contact of ``assets/musculoskeletal/source/gait14dof22musc_20170320.osim`` (its
HuntCrossleyForce ``foot_r``: stiffness, dissipation, friction; the heel and toe ContactSphere radii), builds
for each sphere a one-body OpenSim model (the sphere on a vertical slider above the model's ContactHalfSpace,
with that force and those parameters), and writes ``opensim_hunt_crossley.csv`` next to this script: the
normal force OpenSim reports (``getRecordValues``) at depths 0-30 mm (0.5 mm steps) and penetration rates 0,
0.25, 0.5 and 1 m/s. Tests read only the CSV. Units: m, m/s, N.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

import opensim as osim

HERE = Path(__file__).resolve().parent
OSIM = HERE.parents[1] / "assets" / "musculoskeletal" / "source" / "gait14dof22musc_20170320.osim"
OUT = HERE / "opensim_hunt_crossley.csv"
DEPTHS = [0.0005 * i for i in range(61)]
RATES = [0.0, 0.25, 0.5, 1.0]


def foot_contact() -> tuple[dict[str, float], dict[str, float]]:
    """(HuntCrossleyForce foot_r parameters, {sphere name: radius}) of the model file."""
    model = osim.Model(str(OSIM))
    hc = osim.HuntCrossleyForce.safeDownCast(model.getForceSet().get("foot_r"))
    params = {"stiffness": hc.getStiffness(), "dissipation": hc.getDissipation(),
              "static_friction": hc.getStaticFriction(), "dynamic_friction": hc.getDynamicFriction(),
              "viscous_friction": hc.getViscousFriction(), "transition_velocity": hc.getTransitionVelocity()}
    radii = {}
    for name in ("r_heel", "r_toe1"):
        radii[name] = osim.ContactSphere.safeDownCast(model.getContactGeometrySet().get(name)).getRadius()
    return params, radii


def normal_force(radius: float, depth: float, rate: float, params: dict[str, float]) -> float:
    """OpenSim's vertical force on a sphere of ``radius`` whose lowest point is ``depth`` below the half-space,
    moving down at ``rate`` (N)."""
    m = osim.Model()
    m.setGravity(osim.Vec3(0, 0, 0))
    body = osim.Body("ball", 1.0, osim.Vec3(0), osim.Inertia(0.01))
    m.addBody(body)
    up = osim.Vec3(0, 0, math.pi / 2)  # the slider's x axis turned to ground y
    joint = osim.SliderJoint("slide", m.getGround(), osim.Vec3(0), up, body, osim.Vec3(0), up)
    m.addJoint(joint)
    m.addContactGeometry(osim.ContactHalfSpace(osim.Vec3(0), osim.Vec3(0, 0, -math.pi / 2), m.getGround(),
                                               "platform"))
    m.addContactGeometry(osim.ContactSphere(radius, osim.Vec3(0), body, "sphere"))
    hc = osim.HuntCrossleyForce()
    hc.setName("foot")
    hc.addGeometry("platform")
    hc.addGeometry("sphere")
    hc.setStiffness(params["stiffness"])
    hc.setDissipation(params["dissipation"])
    hc.setStaticFriction(params["static_friction"])
    hc.setDynamicFriction(params["dynamic_friction"])
    hc.setViscousFriction(params["viscous_friction"])
    hc.setTransitionVelocity(params["transition_velocity"])
    m.addForce(hc)
    state = m.initSystem()
    q = joint.getCoordinate()
    q.setValue(state, radius - depth)
    q.setSpeedValue(state, -rate)
    m.realizeDynamics(state)
    labels, values = hc.getRecordLabels(), hc.getRecordValues(state)
    return float(dict((labels.get(i), values.get(i)) for i in range(labels.size()))["foot.ball.force.Y"])


def main() -> None:
    params, radii = foot_contact()
    rows = [[name, radius, params["stiffness"], params["dissipation"], d, v, normal_force(radius, d, v, params)]
            for name, radius in radii.items() for v in RATES for d in DEPTHS]
    fd, tmp = tempfile.mkstemp(dir=HERE, prefix=".opensim_hc.", suffix=".tmp")
    with os.fdopen(fd, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sphere", "radius_m", "stiffness", "dissipation_s_m", "depth_m", "penetration_rate_m_s",
                    "normal_force_n"])
        w.writerows(rows)
    os.replace(tmp, OUT)
    print(f"{OUT.name}: {len(rows)} rows, {params}")


if __name__ == "__main__":
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()  # no opensim.log left behind
    main()
