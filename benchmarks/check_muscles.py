"""Muscle-force fidelity of the Thelen physics (Thelen2003, elastic tendons, exact activation) against OpenSim 4.6.

Prints, from the OpenSim tables in ``tests/data/`` (``tests/data/make_opensim_reference.py`` computes them):

- isometric joint moments (as the stepper applies them: ``fidelity.applied_moment``) of the right-leg muscles at
  activation 1 and at the minimum (0.01) per swept
  coordinate over its walking range (hip flexion -30..60, knee -90..0, ankle -30..20, hip adduction -20..15 deg):
  the worst relative error where OpenSim's |M| >= 20 N m (target <= 5 % at activation 1), the worst absolute
  error (passive target: 10 % or 3 N m), and the worst tendon-force error per muscle as a fraction of its max
  isometric force (target <= 3 %);
- the same muscle model at OpenSim's own musculotendon lengths (the muscle model alone, geometry aside);
- the excitation step response (coordinates locked): activation RMSE (target <= 0.01), time to 50 % on and off
  against OpenSim's (target within 0.5 ms), tendon-force RMSE;
- the geometry: length and moment-arm RMSE of every muscle-coordinate pair over each coordinate's full range of
  motion (hip flexion -30..90, knee -120..10, ankle -40..20, hip adduction -30..20 deg) and of the bi-articular
  muscles on two-coordinate grids (target <= 3 mm).

    python benchmarks/check_muscles.py [--physics thelen_v4]

``--physics thelen_v4`` (default) is the v4 envs' physics; ``thelen`` is v2's and v3's, whose knee moment carries
the path correction with the wrong sign (``musclewalk.model.paths``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from musclewalk.model import thelen as T
from musclewalk.model.assets import load_model
from musclewalk.model.fidelity import (
    THELEN_PHYSICS,
    WALKING_RANGE_DEG,
    isometric_points,
    moment_arms_1d,
    moment_arms_2d,
    physics_model,
    read_isometric,
    step_response,
    summarise,
)
from musclewalk.model.paths import PATH_TABLES, KneePaths
from musclewalk.model.stepping import THELEN_VERSIONS

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"


def muscle_model_alone() -> float:
    """Worst |F_T - F_T,osim| / F0 of the static equilibrium at OpenSim's musculotendon lengths."""
    m = load_model()
    prm = T.thelen_parameters(m)
    names = [m.actuator(i).name for i in range(m.nu)]
    worst = 0.0
    for (_, _, act), rows in read_isometric(DATA / "gait14dof22musc_isometric.csv").items():
        for r in rows:
            p = prm[names.index(r["muscle"])]
            ft = T.solve_fiber(float(r["mtu_length_m"]), act, 0.0, 0.0, p, p[T.TP_LOPT])[1]
            worst = max(worst, abs(ft - float(r["tendon_force_N"])) / p[T.TP_F0])
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--physics", choices=THELEN_PHYSICS, default="thelen_v4")
    physics = ap.parse_args().physics
    points = isometric_points(physics_model(physics), DATA / "gait14dof22musc_isometric.csv", physics)
    print(f"Isometric joint moments as applied, walking range (physics {physics!r} vs OpenSim 4.6)\n")
    print("| coordinate | range (deg) | activation | poses | peak OpenSim |M| (N m) | worst rel. error (|M| >= 20) "
          "| worst abs. error (N m) | worst tendon force error (% F0) |")
    print("|---|---|---|---|---|---|---|---|")
    for s in summarise(points):
        lo, hi = WALKING_RANGE_DEG[s.coordinate]
        rel = "-" if np.isnan(s.worst_relative) else f"{100 * s.worst_relative:.1f} %"
        print(f"| {s.coordinate} | {lo:.0f}..{hi:.0f} | {s.activation:g} | {s.n} | {s.peak_opensim:.1f} | {rel} | "
              f"{s.worst_absolute:.1f} | {100 * s.worst_force:.2f} |")
    print(f"\nMuscle model alone (static equilibrium at OpenSim's musculotendon lengths, all poses): worst tendon "
          f"force error {100 * muscle_model_alone():.3f} % of F0")
    print("\nExcitation step response (0 -> 1 at 0 s, -> 0 at 0.2 s; 0.005 s steps; coordinates locked)\n")
    print("| muscle | activation RMSE | t50 on (ms) ours / OpenSim | t50 off (ms) ours / OpenSim | tendon force RMSE "
          "(% F0) |")
    print("|---|---|---|---|---|")
    for r in step_response(physics_model(physics), DATA / "gait14dof22musc_activation_step.csv", physics=physics):
        force = 100 * r.force_rmse / r.max_isometric_force
        print(f"| {r.muscle} | {r.activation_rmse:.5f} | {1e3 * r.t50_on:.2f} / {1e3 * r.t50_on_opensim:.2f} | "
              f"{1e3 * r.t50_off:.2f} / {1e3 * r.t50_off_opensim:.2f} | {force:.2f} |")
    geometry(physics)
    geometry(None)


FULL_RANGE_DEG = {"hip_flexion": (-30.0, 90.0), "knee_angle": (-120.0, 10.0), "ankle_angle": (-40.0, 20.0),
                  "hip_adduction": (-30.0, 20.0)}


def geometry(physics: str | None) -> None:
    """Lengths and moment arms of ``physics``' model and path tables (None: the committed model's tendons alone)."""
    m = physics_model(physics) if physics else load_model()
    paths = None if physics is None else KneePaths(m, PATH_TABLES[THELEN_VERSIONS[physics]])
    which = {None: "v0/v1 (MuJoCo's tendons alone)", "thelen": "v2 (MuJoCo's tendons + OpenSim's knee paths)",
             "thelen_v4": "v4 (no path movers; MuJoCo's tendons + OpenSim's knee and iliopsoas paths)"}[physics]
    one = moment_arms_1d(m, DATA / "gait14dof22musc_mtu_curves.csv", FULL_RANGE_DEG, paths)
    print(f"\nGeometry of {which}, full range of motion: {len(one)} muscle-coordinate pairs; worst length RMSE "
          f"{1e3 * max(g.length_rmse for g in one):.2f} mm, worst moment-arm RMSE "
          f"{1e3 * max(g.moment_arm_rmse[0] for g in one):.2f} mm; over 3 mm:")
    for g in sorted(one, key=lambda g: -max(g.length_rmse, g.moment_arm_rmse[0])):
        if max(g.length_rmse, g.moment_arm_rmse[0]) > 3e-3:
            print(f"  {g.muscle} / {g.coordinates[0]}: length {1e3 * g.length_rmse:.2f} mm, moment arm "
                  f"{1e3 * g.moment_arm_rmse[0]:.2f} mm")
    print("\n| bi-articular muscle | grid | poses | length RMSE (mm) | moment-arm RMSE (mm), each coordinate |")
    print("|---|---|---|---|---|")
    for g in moment_arms_2d(m, DATA / "gait14dof22musc_moment_arms_2d.csv", paths):
        arms = " / ".join(f"{1e3 * a:.2f}" for a in g.moment_arm_rmse)
        print(f"| {g.muscle} | {' x '.join(g.coordinates)} | {g.n} | {1e3 * g.length_rmse:.2f} | {arms} |")


if __name__ == "__main__":
    main()
