"""musclewalk's foot contact during walking against OpenSim's Hunt-Crossley law at the same depths (issue 11).

Rolls out shipped reflex walkers (default: the 2-D and 3-D demo walkers, 10 s each from reference phase 0)
and, after every control step, reads each loaded foot sphere's contact: depth below the ground (m), the rate
it moves in (m/s, from the sphere's vertical velocity) and MuJoCo's normal force (N), all of one consistent
state (``mj_forward`` of a scratch copy of the data: after a step, ``data`` holds the next sub-step's
contacts before the solver has filled their forces). For the same samples it
computes OpenSim's force (:func:`musclewalk.model.contact_law.hunt_crossley_normal_force`, the .osim's
stiffness 5e5 and dissipation 1; checked against OpenSim itself by the tests). Prints, per depth band of 2 mm
over 0-10 mm: samples, median MuJoCo force, median Hunt-Crossley force and their ratio; then the deepest
penetration, the largest sphere and foot forces, and how deep the Hunt-Crossley law would let that foot force
push the foot (a heel and two toes sharing it as they did).

    python benchmarks/check_contact_law.py [--params FILE ...] [--seconds 10] [--phase 0] [--reset-noise 0]
        [--seeds 0] [--env-kwargs '{"physics_timestep": 0.0025}']

Each file's walk uses the file's own env and env kwargs, updated by ``--env-kwargs`` (e.g. a smaller physics
timestep); ``--reset-noise`` > 0 perturbs the start as ``control evaluate --reset-noise`` does, once per reset seed
of ``--seeds``. The figures are over all of a file's episodes; an episode that falls is reported.
"""

from __future__ import annotations

import argparse
import json

import mujoco
import numpy as np

from musclewalk.control.gait import load_controller
from musclewalk.model.contact_law import depth_for_force, hunt_crossley_normal_force

WALKERS = ("assets/controllers/reflex_2d_1.25_v2_footflat.json", "assets/controllers/reflex_3d_1.25_v3_draft.json")
BANDS_MM = (0.0, 2.0, 4.0, 6.0, 8.0, 10.0)


def samples(params_file: str, seconds: float, phase: float = 0.0, seed: int = 0, reset_noise: float = 0.0,
            env_kwargs: dict[str, object] | None = None) -> tuple[np.ndarray, list[str], list[float], float, float]:
    """``(n, 5)`` rows of (sphere index, radius m, depth m, rate m/s, MuJoCo normal force N), the sphere names and
    radii (m), the largest total force on one foot (N) and the simulated time walked (s)."""
    c = load_controller(params_file, reset_noise=reset_noise)  # from the reference state, perturbed if asked
    c.env_kwargs.update(env_kwargs or {})
    env = c.make_env(int(round(seconds / 0.01)))
    u = env.unwrapped
    ph = u.physics
    m, d = ph.model, ph.data
    geoms = [int(g) for g in ph._spheres]
    names = list(ph.contact_spheres)
    index = {g: k for k, g in enumerate(geoms)}
    rows, foot_peak = [], 0.0
    obs, _ = env.reset(seed=seed, options={"phase": phase})
    c.reset(env)
    vel, f = np.zeros(6), np.zeros(6)
    s = mujoco.MjData(m)
    walked = 0.0
    for _ in range(int(round(seconds / 0.01))):
        obs, _, term, trunc, _ = env.step(c.act(obs))
        loads = ph.sphere_loads()
        for side in ("r", "l"):
            foot_peak = max(foot_peak, float(sum(v for n, v in zip(names, loads) if n.startswith(side + "_"))))
        mujoco.mj_copyData(s, m, d)
        mujoco.mj_forward(m, s)
        for i in range(s.ncon):
            con = s.contact[i]
            g = index.get(int(con.geom1), index.get(int(con.geom2)))
            if g is None or con.efc_address < 0 or con.dist >= 0:
                continue
            mujoco.mj_contactForce(m, s, i, f)
            mujoco.mj_objectVelocity(m, s, mujoco.mjtObj.mjOBJ_GEOM, geoms[g], vel, 0)
            rows.append((g, float(m.geom_size[geoms[g], 0]), -float(con.dist), -float(vel[4]), float(f[0])))
        walked += float(u.dt)
        if term or trunc:
            break
    env.close()
    return np.asarray(rows), names, [float(m.geom_size[g, 0]) for g in geoms], foot_peak, walked


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", nargs="+", default=list(WALKERS))
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--phase", type=float, default=0.0, help="reference phase of every start (cycles)")
    ap.add_argument("--reset-noise", type=float, default=0.0, help="start perturbation (rad, rad/s; 0: none)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="reset seeds, one episode each")
    ap.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON object over the files' env kwargs")
    a = ap.parse_args()
    for path in a.params:
        runs = [samples(path, a.seconds, a.phase, seed, a.reset_noise, a.env_kwargs) for seed in a.seeds]
        rows = np.concatenate([r[0] for r in runs])
        names, radii, foot_peak = runs[0][1], runs[0][2], max(r[3] for r in runs)
        walked = [r[4] for r in runs]
        hc = np.array([float(hunt_crossley_normal_force(r, dep, rate)) for _, r, dep, rate, _ in rows])
        fell = [f"seed {sd}: {w:.2f} s" for sd, w in zip(a.seeds, walked) if w < a.seconds - 1e-9]
        print(f"\n{path} {a.env_kwargs or ''}: {len(rows)} sphere-contact samples over {len(runs)} episode(s) of "
              f"{a.seconds:g} s (phase {a.phase:g}, reset noise {a.reset_noise:g}); fell: {', '.join(fell) or 'none'}")
        print("depth band (mm) | samples | MuJoCo force, median (N) | Hunt-Crossley at the same samples (N) | ratio")
        depth_mm = rows[:, 2] * 1e3
        for lo, hi in zip(BANDS_MM, BANDS_MM[1:]):
            sel = (depth_mm >= lo) & (depth_mm < hi)
            if not sel.any():
                print(f"{lo:.0f}-{hi:.0f} | 0 | | |")
                continue
            mj, h = float(np.median(rows[sel, 4])), float(np.median(hc[sel]))
            print(f"{lo:.0f}-{hi:.0f} | {int(sel.sum())} | {mj:.0f} | {h:.1f} | {mj / max(h, 1e-9):.0f}x")
        print(f"deepest penetration {depth_mm.max():.1f} mm (95th percentile {np.percentile(depth_mm, 95):.1f} mm); "
              f"largest sphere force {rows[:, 4].max():.0f} N; largest foot force {foot_peak:.0f} N")
        # the static depth at which a heel and two toes carry the peak foot force, split as heel : toes ~ 1 : 1
        r_heel, r_toe = (radii[next(k for k, n in enumerate(names) if part in n)] for part in ("heel", "toe"))
        dep = max(float(depth_for_force(r_heel, foot_peak / 2)), float(depth_for_force(r_toe, foot_peak / 4)))
        print(f"Hunt-Crossley depth for that foot force (heel half, each toe a quarter): {1e3 * dep:.0f} mm")


if __name__ == "__main__":
    main()
