"""Does a yaw pathway through the stance hip help a 3-D reflex walker? (issue 12, a lever measured by hand)

gait14dof22musc's hips cannot rotate, so the only muscles that turn the pelvis about the vertical over a planted
foot are the hip abductors and adductors: the adduction axis turns with the hip's flexion, so an adduction moment
``tau`` at hip flexion ``phi`` has a vertical component ``tau sin(phi)``. This probe adds that pathway to a 3-D
parameter file's controller without changing the package: each step the stance leg's HAD (``u > 0``) or HAB
(``u < 0``) stimulation grows by ``|u|`` with

    u = stance * load * side * sin(hip_flexion) * (kp * pelvis_rotation + kd * d pelvis_rotation / dt)

(``side`` +1 right, -1 left; rad and rad/s; clipped to [0.01, 1] as every stimulation), and prints, per pair of
gains, how many of ``--starts`` random reference phases (``numpy.random.default_rng(--seed)``, ``--seconds`` each)
walk, the mean survival and the median over starts of the largest |pelvis yaw|.

    python benchmarks/probe_3d_yaw.py [--params FILE] [--starts 16] [--seed 7] [--gains 0,0 0.5,0 " -1,0"]

(a pair that starts with a minus needs a leading space, or argparse reads it as an option)
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from probe_3d_falls import probe_parser, start_phases  # the sibling probe (run as python benchmarks/...)

from musclewalk.control.params import ReflexParams
from musclewalk.control.reflex import PRE_STIM, SIDES, ReflexController


class YawReflexController(ReflexController):
    """The reflex controller with the stance-hip yaw term of the module docstring (gains ``kp`` 1/rad, ``kd`` s/rad)."""

    def __init__(self, params: ReflexParams, kp: float, kd: float) -> None:
        super().__init__(params)
        self.kp, self.kd = kp, kd

    def bind(self, env: object) -> None:
        super().bind(env)
        u = env.unwrapped  # type: ignore[attr-defined]
        lay, muscles = u.observation_layout, list(u.muscles)
        self._yaw = (lay.index("joint_pos", "pelvis_rotation"), lay.index("joint_vel", "pelvis_rotation"))
        self._hip = {s: lay.index("joint_pos", f"hip_flexion_{s}") for s in SIDES}
        self._load = {s: lay.index(f"foot_{s}_force", "y") for s in SIDES}
        self._col = {s: (muscles.index(f"add_{s}"), muscles.index(f"abd_{s}")) for s in SIDES}

    def act(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        out = super().act(obs)
        assert self.reader is not None
        yaw, dyaw = float(obs[self._yaw[0]]), float(obs[self._yaw[1]])
        for side in SIDES:
            if not self.phases[side].stance:
                continue
            load = float(obs[self._load[side]]) / self.reader.body_weight
            sign = 1.0 if side == "r" else -1.0
            u = load * sign * math.sin(float(obs[self._hip[side]])) * (self.kp * yaw + self.kd * dyaw)
            add, abd = self._col[side]
            col = add if u > 0 else abd
            out[col] = min(max(float(out[col]) + abs(u), PRE_STIM), 1.0)
        return out


def episode(p: ReflexParams, phase: float, seconds: float, kp: float, kd: float) -> tuple[bool, float, float]:
    """(fell, duration s, largest |pelvis yaw| deg) of one episode from reference phase ``phase``."""
    c = YawReflexController(p, kp, kd)
    env = c.make_env(int(round(seconds / 0.01)))
    obs, _ = env.reset(seed=0, options={"phase": phase})
    c.reset(env)
    iy = env.unwrapped.observation_layout.index("joint_pos", "pelvis_rotation")
    steps, yaw_max, fell = 0, 0.0, False
    while True:
        obs, _, term, trunc, _ = env.step(c.act(obs))
        steps += 1
        yaw_max = max(yaw_max, abs(float(obs[iy])))
        if term or trunc:
            fell = bool(term)
            break
    env.close()
    return fell, steps * 0.01, math.degrees(yaw_max)


def main() -> None:
    ap = probe_parser(__doc__)
    ap.add_argument("--gains", nargs="+", default=["0,0", "0.3,0", "0.5,0", "1,0", "3,0", "-1,0", "0,0.2", "0,0.5",
                                                   "0,-0.5", "0.5,0.2"], help="kp,kd pairs (1/rad, s/rad)")
    a = ap.parse_args()
    p = ReflexParams.load(a.params)
    phases = start_phases(a)
    print(f"{a.params}: {a.starts} random starts (seed {a.seed}), {a.seconds:g} s each")
    print("| kp (1/rad) | kd (s/rad) | walks | mean survival (s) | largest |yaw|, median (deg) |")
    print("|---|---|---|---|---|")
    for g in a.gains:
        kp, kd = (float(v) for v in g.split(","))
        runs = [episode(p, ph, a.seconds, kp, kd) for ph in phases]
        walks = sum(not r[0] for r in runs)
        print(f"| {kp:g} | {kd:g} | {walks} / {len(runs)} | {np.mean([r[1] for r in runs]):.2f} | "
              f"{np.median([r[2] for r in runs]):.0f} |", flush=True)


if __name__ == "__main__":
    main()
