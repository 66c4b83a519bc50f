"""Foot penetration and coupling drift of the 3-D model under the stability protocol (issue 2), per seed.

10 s of uniform random excitations changed every 0.01 s from the standing pose, and 2 s of quiet standing
(excitation 0.05). Prints the deepest foot-sphere penetration while the pelvis is above 0.6 m (target <= 10 mm)
and the largest distance of a coupled joint from its coupling polynomial (mm for slides, mrad for hinges).

``--physics musclewalk`` (the default) steps with :class:`musclewalk.model.stepping.HillStepper`, the
environments' physics (v1); ``--physics mujoco`` runs the MJCF as built with ``mj_step`` (MuJoCo's muscles,
``implicitfast``; ``--integrator`` overrides the latter's integrator). The last line gives the physics
throughput of the random-excitation runs.

    python benchmarks/check_contact.py [--seeds 10] [--seconds 10] [--physics mujoco [--integrator discrete]]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from musclewalk.model.assets import load_spec
from musclewalk.model.build import integrator_enum
from musclewalk.model.kinematics import couplings
from musclewalk.model.simulate import constant_excitation, random_excitation, simulate, standing_state
from musclewalk.model.stepping import PHYSICS, make_stepper, physics_spec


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
    p.add_argument("--physics", choices=PHYSICS, default="musclewalk")
    p.add_argument("--integrator", default=None, help="with --physics mujoco: an integrator instead of the model's")
    a = p.parse_args()
    m = physics_spec(a.physics, load_spec()).compile()
    d = mujoco.MjData(m)
    stepper = make_stepper(a.physics, m, d)
    if a.integrator:
        if stepper is not None:
            p.error("--integrator goes with --physics mujoco")
        m.opt.integrator = integrator_enum(a.integrator)
    print(f"physics {a.physics}: integrator {mujoco.mjtIntegrator(m.opt.integrator).name}, "
          f"timestep {m.opt.timestep} s\n")
    print("| run | deepest penetration, pelvis > 0.6 m (mm) | coupling drift | MuJoCo warnings |")
    print("|---|---|---|---|")
    pen = []
    wall = 0.0
    for seed in range(a.seeds):
        standing_state(m, d)
        t0 = time.perf_counter()
        log = simulate(m, d, random_excitation(m.nu, seed), a.seconds, stepper=stepper)
        wall += time.perf_counter() - t0
        pen.append(1e3 * log.max_penetration(0.6))
        print(f"| random, seed {seed} | {pen[-1]:.1f} | {coupling_drift(m, log.qpos)} | {log.warnings} |")
    standing_state(m, d)
    log = simulate(m, d, constant_excitation(m.nu, 0.05), 2.0, stepper=stepper)
    print(f"| standing 2 s | {1e3 * log.max_penetration(0.6):.1f} | {coupling_drift(m, log.qpos)} | "
          f"{log.warnings} |")
    print(f"\nrandom excitation: worst {max(pen):.1f} mm, median {np.median(pen):.1f} mm (target <= 10 mm); "
          f"{a.seeds * a.seconds / wall:.0f} simulated s per wall s (with the logging)")


if __name__ == "__main__":
    main()
