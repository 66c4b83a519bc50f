"""Foot penetration and coupling drift of the 3-D model under the stability protocol (issue 2), per seed.

10 s of uniform random excitations changed every 0.01 s from the standing pose, and 2 s of quiet standing
(excitation 0.05). Prints the deepest foot-sphere penetration while the pelvis is above 0.6 m (target <= 10 mm)
and the largest distance of a coupled joint from its coupling polynomial (mm for slides, mrad for hinges).

    python benchmarks/check_contact.py [--seeds 10] [--seconds 10]
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from musclewalk.model.assets import load_model
from musclewalk.model.kinematics import couplings
from musclewalk.model.simulate import constant_excitation, random_excitation, simulate, standing_state


def coupling_drift(model: mujoco.MjModel, qpos: list[np.ndarray]) -> str:
    """Largest |q_coupled - coupling(q_coordinate)| over the logged configurations, for coupled slides (mm)
    and coupled hinges (mrad) apart."""
    worst = {mujoco.mjtJoint.mjJNT_SLIDE: 0.0, mujoco.mjtJoint.mjJNT_HINGE: 0.0}
    for c in couplings(model):
        kind = mujoco.mjtJoint(int(model.jnt_type[list(model.jnt_qposadr).index(c.slide_qadr)]))
        for q in qpos:
            worst[kind] = max(worst[kind], abs(q[c.slide_qadr] - c.value(q[c.coord_qadr])))
    return (f"slides {1e3 * worst[mujoco.mjtJoint.mjJNT_SLIDE]:.1f} mm, "
            f"hinges {1e3 * worst[mujoco.mjtJoint.mjJNT_HINGE]:.0f} mrad")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--seconds", type=float, default=10.0)
    a = p.parse_args()
    m = load_model()
    d = mujoco.MjData(m)
    print("| run | deepest penetration, pelvis > 0.6 m (mm) | coupling drift | MuJoCo warnings |")
    print("|---|---|---|---|")
    pen = []
    for seed in range(a.seeds):
        standing_state(m, d)
        log = simulate(m, d, random_excitation(m.nu, seed), a.seconds)
        pen.append(1e3 * log.max_penetration(0.6))
        print(f"| random, seed {seed} | {pen[-1]:.1f} | {coupling_drift(m, log.qpos)} | {log.warnings} |")
    standing_state(m, d)
    log = simulate(m, d, constant_excitation(m.nu, 0.05), 2.0)
    print(f"| standing 2 s | {1e3 * log.max_penetration(0.6):.1f} | {coupling_drift(m, log.qpos)} | "
          f"{log.warnings} |")
    print(f"\nrandom excitation: worst {max(pen):.1f} mm, median {np.median(pen):.1f} mm (target <= 10 mm)")


if __name__ == "__main__":
    main()
