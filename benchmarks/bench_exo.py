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
from collections.abc import Callable

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import musclewalk.envs  # noqa: E402,F401  (registers the ids)
from musclewalk.exo.wearer import make_wearer  # noqa: E402

PHASES = (0.0, 0.2, 0.4, 0.6, 0.8)


def _timed(env: gym.Env, steps: int, act: Callable[[np.ndarray, int], np.ndarray],
           on_reset: Callable[[int], None] = lambda k: None) -> float:
    """Steps/s of ``env`` over ``steps`` steps in episodes of at most 1000 from the starts :data:`PHASES` (reset
    seed ``k`` for the k-th episode), actions ``act(obs, n)`` (``n``: the step in the episode); resets untimed."""
    wall, done, k = 0.0, 0, 0
    while done < steps:
        obs, _ = env.reset(seed=k, options={"phase": PHASES[k % len(PHASES)]})
        on_reset(k)
        n = 0
        t0 = time.perf_counter()
        while done < steps and n < 1000:
            obs, _, te, tr, _ = env.step(act(obs, n))
            n += 1
            done += 1
            if te or tr:
                break
        wall += time.perf_counter() - t0
        k += 1
    return steps / wall


def _walk_env() -> gym.Env:
    return gym.make("musclewalk/Walk2D-v2", init="reference", init_activation=0.05, max_episode_steps=10**9)


def _walk(steps: int, with_controller: bool) -> float:
    env = _walk_env()
    ctrl = make_wearer("reflex:reflex_2d_1.25_v2")
    plan: list[np.ndarray] = []

    def on_reset(k: int) -> None:
        ctrl.reset(env)
        if with_controller:
            return
        # the excitations of this start computed beforehand: the physics-only figure
        probe = _walk_env()
        o, _ = probe.reset(seed=k, options={"phase": PHASES[k % len(PHASES)]})
        ctrl.reset(probe)
        plan.clear()
        for _ in range(1000):
            plan.append(ctrl.act(o))
            o, _, te, tr, _ = probe.step(plan[-1])
            if te or tr:
                break
        ctrl.reset(env)

    def act(obs: np.ndarray, n: int) -> np.ndarray:
        return ctrl.act(obs) if with_controller else plan[min(n, len(plan) - 1)]

    return _timed(env, steps, act, on_reset)


def _exo(steps: int) -> float:
    env = gym.make("musclewalk/ExoWalk2D-v0", max_episode_steps=10**9)
    rng = np.random.default_rng(0)
    shape = env.action_space.shape
    return _timed(env, steps, lambda obs, n: rng.uniform(-0.2, 0.2, shape).astype(np.float32))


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
