"""Raw physics throughput of the musclewalk models on one core, under random excitations.

Prints MuJoCo steps/s and simulated seconds per wall-clock second for the 3-D and planar models, each stepped
four ways: with v4's physics (the same on the model without path movers, ``physics_spec("thelen_v4", ...)``),
with v2's physics (``ThelenStepper``: Thelen2003 muscles with elastic tendons and exact activation on
musclewalk's stepping), with v1's (``HillStepper``: discrete integrator, the rigid-tendon muscles' damping on the
joints) and as built (plain ``mj_step``: MuJoCo's muscles, implicitfast), and, when
the reference folder ``../shared/reference/mjcf`` is present, for MyoConverter's "cvt3" 3-D conversion of the
same OpenSim model measured in the same run (ratios = musclewalk / cvt3). Excitations are uniform random in
[0, 1], changed every 0.01 s; each model is reset to standing first.

    python benchmarks/bench_sim.py [--seconds 20]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import mujoco
import numpy as np

from musclewalk.model.assets import model_path
from musclewalk.model.simulate import standing_state
from musclewalk.model.stepping import make_stepper, physics_spec

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "mjcf"


def throughput(model: mujoco.MjModel, seconds: float, standing: bool,
               physics: str = "mujoco") -> tuple[float, float]:
    """(steps per wall s, simulated s per wall s) over ``seconds`` of simulated time, stepped with ``physics``
    (:func:`~musclewalk.model.stepping.make_stepper`, which converts ``model``; ``"mujoco"``: ``mj_step``)."""
    d = mujoco.MjData(model)
    stepper = make_stepper(physics, model, d)
    if standing:
        standing_state(model, d)
    elif model.nkey:
        mujoco.mj_resetDataKeyframe(model, d, 0)
    if stepper is not None:
        stepper.forward()
    n_sub = max(1, int(round(0.01 / model.opt.timestep)))
    controls = np.random.default_rng(0).uniform(0.0, 1.0, (int(seconds / 0.01), model.nu))
    t0 = time.perf_counter()
    for u in controls:
        d.ctrl[:] = u
        if stepper is not None:
            stepper.step(n_sub)
        else:
            mujoco.mj_step(model, d, n_sub)
    wall = time.perf_counter() - t0
    steps = len(controls) * n_sub
    return steps / wall, seconds / wall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=20.0)
    a = p.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    rows = []
    for name in ("gait14dof22musc", "gait14dof22musc_planar"):
        for physics, how in (("thelen_v4", "v4 physics, no path movers"), ("thelen", "v2 physics, elastic tendons"),
                             ("musclewalk", "v1 physics"), ("mujoco", "as built, mj_step")):
            m = physics_spec(physics, mujoco.MjSpec.from_file(str(model_path(name)))).compile()
            rows.append((f"{name} ({how})", m.opt.timestep, m.nv, *throughput(m, a.seconds, True, physics)))
    cvt = REFERENCE / "gait14dof22musc_cvt3_Right_Toeless_3D.xml"
    if cvt.exists():
        m = mujoco.MjModel.from_xml_path(str(cvt))
        rows.append(("MyoConverter cvt3 3-D", m.opt.timestep, m.nv, *throughput(m, min(a.seconds, 5.0), False)))
    print(f"{'model':50s} {'dt (s)':>7s} {'nv':>4s} {'steps/s':>10s} {'sim s / wall s':>15s}")
    for name, dt, nv, sps, rtf in rows:
        print(f"{name:50s} {dt:7.4f} {nv:4d} {sps:10.0f} {rtf:15.1f}")
    if cvt.exists():
        print(f"ratio 3-D musclewalk / cvt3 (same run): v4 {rows[0][4] / rows[-1][4]:.1f}x, "
              f"v2 {rows[1][4] / rows[-1][4]:.1f}x, v1 {rows[2][4] / rows[-1][4]:.1f}x")
    print("targets: >= 200 sim s / wall s for the 3-D model with v1's physics, >= 10x cvt3 with v2's and v4's "
          "(OpenSim 4.6: ~2.1 sim s / wall s)")


if __name__ == "__main__":
    main()
