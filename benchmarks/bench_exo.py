"""Throughput of the exoskeleton task (``musclewalk/ExoWalk2D-v0``) against its parts, on one core.

Prints steps/s (and simulated s per wall s) of, measured in the same run over the same starts:

- ``walk env``: ``musclewalk/Walk2D-v2`` stepped with the reflex controller's excitations computed beforehand
  (the physics and read-outs alone);
- ``walk + reflex wearer``: the same env with the reflex controller computing each step's excitations (what
  ``exo evaluate``'s unassisted conditions run);
- ``ExoWalk2D-v0``: the exo task with random torques in [-0.2, 0.2] of the peaks (the wearer inside, the exo
  torques, its reward terms), and its ratio to ``walk + reflex wearer`` (the exo task's own overhead).

    python benchmarks/bench_exo.py [--steps 5000]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import musclewalk.envs  # noqa: E402,F401  (registers the ids)
from musclewalk.exo.wearer import make_wearer  # noqa: E402

PHASES = (0.0, 0.2, 0.4, 0.6, 0.8)


def _walk(steps: int, with_controller: bool) -> float:
    env = gym.make("musclewalk/Walk2D-v2", init="reference", init_activation=0.05, max_episode_steps=10**9)
    ctrl = make_wearer("reflex:reflex_2d_1.25_v2")
    wall, done, k = 0.0, 0, 0
    while done < steps:
        obs, _ = env.reset(seed=k, options={"phase": PHASES[k % len(PHASES)]})
        ctrl.reset(env)
        # excitations of this start computed beforehand for the physics-only figure
        plan = []
        if not with_controller:
            probe = gym.make("musclewalk/Walk2D-v2", init="reference", init_activation=0.05)
            o, _ = probe.reset(seed=k, options={"phase": PHASES[k % len(PHASES)]})
            ctrl.reset(probe)
            for _ in range(min(1000, steps - done)):
                u = ctrl.act(o)
                plan.append(u)
                o, _, te, tr, _ = probe.step(u)
                if te or tr:
                    break
            ctrl.reset(env)
        n = 0
        t0 = time.perf_counter()
        while done < steps and n < 1000:
            u = ctrl.act(obs) if with_controller else plan[n] if n < len(plan) else plan[-1]
            obs, _, te, tr, _ = env.step(u)
            n += 1
            done += 1
            if te or tr:
                break
        wall += time.perf_counter() - t0
        k += 1
    return steps / wall


def _exo(steps: int) -> float:
    env = gym.make("musclewalk/ExoWalk2D-v0", max_episode_steps=10**9)
    rng = np.random.default_rng(0)
    wall, done, k = 0.0, 0, 0
    while done < steps:
        env.reset(seed=k, options={"phase": PHASES[k % len(PHASES)]})
        n = 0
        t0 = time.perf_counter()
        while done < steps and n < 1000:
            _, _, te, tr, _ = env.step(rng.uniform(-0.2, 0.2, env.action_space.shape).astype(np.float32))
            n += 1
            done += 1
            if te or tr:
                break
        wall += time.perf_counter() - t0
        k += 1
    return steps / wall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=5000)
    a = p.parse_args()
    physics = _walk(a.steps, with_controller=False)
    wearer = _walk(a.steps, with_controller=True)
    exo = _exo(a.steps)
    dt = 0.01
    print(f"{'':24s} {'steps/s':>9s} {'sim s / wall s':>15s}")
    for name, v in (("walk env", physics), ("walk + reflex wearer", wearer), ("ExoWalk2D-v0", exo)):
        print(f"{name:24s} {v:9.0f} {v * dt:15.1f}")
    print(f"exo task / (walk + reflex wearer): {wearer / exo:.2f}x the time per step; "
          f"reflex controller / env step: {(1 / wearer - 1 / physics) * physics:.2f}")


if __name__ == "__main__":
    main()
