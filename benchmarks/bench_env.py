"""Throughput of the walking environments against raw physics, on one core, under random excitations.

Prints, per registered id:

- ``env.step`` (the ``gymnasium.make`` env with its wrappers) with uniform random actions in [0, 1], in steps/s
  and simulated s per wall s. Resets after a fall are timed apart (``reset`` column) and left out of the step
  figure; ``with resets`` includes them, as a training run sees them.
- raw physics over the same simulated time (same model, same control rate, random excitations), measured in
  the same run, and the overhead ratio ``env / raw`` (target <= 1.3). Raw physics is the env's own stepping
  without the env: ``ThelenStepper.step`` for v2's physics, ``HillStepper.step`` for v1's, ``mj_step`` for the MJCF
  as built (v0).
- a 2-worker ``SubprocVecEnv`` and a 2-worker ``DummyVecEnv`` (total env steps/s, simulated s per wall s).

    python benchmarks/bench_env.py [--steps 20000] [--ids musclewalk/Walk3D-v1]
        [--env-kwargs '{}' '{"physics_timestep": 0.0025}'] [--repeats 1]

``--env-kwargs`` gives one or more variants (JSON objects of env kwargs), each measured on every id in the same
run, ``--repeats`` times in turn (so a busy machine slows them alike); the raw physics is the variant's own model
(``musclewalk.envs.walk.wearer_spec`` of the env's config: its physics' edits, torsional friction, timestep).
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import musclewalk.envs  # noqa: E402,F401  (registers the ids)
from musclewalk.envs import ENV_IDS  # noqa: E402
from musclewalk.envs.physics import instrument  # noqa: E402
from musclewalk.envs.walk import wearer_spec  # noqa: E402
from musclewalk.model.stepping import make_stepper  # noqa: E402


def env_throughput(env_id: str, steps: int, env_kwargs: dict[str, object] | None = None) -> dict[str, float]:
    env = gym.make(env_id, **(env_kwargs or {}))
    u = env.unwrapped
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(0.0, 1.0, (steps, env.action_space.shape[0])).astype(np.float32)
    step_wall = reset_wall = 0.0
    resets = 0
    for a in actions[:200]:  # warm-up
        if any(env.step(a)[2:4]):
            env.reset()
    for a in actions:
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        t1 = time.perf_counter()
        step_wall += t1 - t0
        if term or trunc:
            env.reset()
            reset_wall += time.perf_counter() - t1
            resets += 1
    sim = steps * u.dt
    # raw physics: the same model (with the env's sensors) and stepping, the same simulated time
    m = instrument(wearer_spec(u.config)).compile()
    d = mujoco.MjData(m)
    d.qpos[:] = u.physics.data.qpos
    stepper = make_stepper(u.physics.scheme, m, d)
    if stepper is not None:
        stepper.forward()
    else:
        mujoco.mj_forward(m, d)
    t0 = time.perf_counter()
    for a in actions:
        d.ctrl[:] = a
        if stepper is not None:
            stepper.step(u.n_substeps)
        else:
            mujoco.mj_step(m, d, u.n_substeps)
    raw_wall = time.perf_counter() - t0
    env.close()
    return {"env_steps_per_s": steps / step_wall, "env_sim_per_wall": sim / step_wall,
            "with_resets_sim_per_wall": sim / (step_wall + reset_wall), "resets": resets,
            "reset_ms": 1e3 * reset_wall / max(resets, 1), "raw_sim_per_wall": sim / raw_wall,
            "ratio": step_wall / raw_wall}


def vec_throughput(env_id: str, steps: int, kind: str, n_envs: int = 2) -> float:
    """Total env steps per wall s of an SB3 VecEnv with ``n_envs`` workers (auto-reset included)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = SubprocVecEnv if kind == "subproc" else DummyVecEnv
    venv = make_vec_env(env_id, n_envs=n_envs, seed=0, vec_env_cls=cls)
    venv.reset()
    rng = np.random.default_rng(1)
    actions = rng.uniform(0.0, 1.0, (steps // n_envs, n_envs, venv.action_space.shape[0])).astype(np.float32)
    for a in actions[:50]:
        venv.step(a)
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    wall = time.perf_counter() - t0
    venv.close()
    return len(actions) * n_envs / wall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=20000, help="env steps per measurement")
    p.add_argument("--ids", nargs="*", default=sorted(ENV_IDS, reverse=True))
    p.add_argument("--no-vec", action="store_true", help="skip the VecEnv measurements")
    p.add_argument("--env-kwargs", type=json.loads, nargs="+", default=[{}], help="variants: JSON env kwargs")
    p.add_argument("--repeats", type=int, default=1, help="measurements of each (id, variant), in turn")
    a = p.parse_args()
    print(f"mujoco {mujoco.__version__}, {os.cpu_count()} cores, {a.steps} steps per figure\n")
    print("| env | env.step steps/s | env.step sim s/wall s | with resets | reset (ms) | raw physics sim s/wall s "
          "| env / raw time |")
    print("|---|---|---|---|---|---|---|")
    for _ in range(a.repeats):
        for env_id in a.ids:
            for kw in a.env_kwargs:
                r = env_throughput(env_id, a.steps, kw)
                label = env_id + (f" {json.dumps(kw)}" if kw else "")
                print(f"| {label} | {r['env_steps_per_s']:.0f} | {r['env_sim_per_wall']:.1f} | "
                      f"{r['with_resets_sim_per_wall']:.1f} ({r['resets']} resets) | {r['reset_ms']:.2f} | "
                      f"{r['raw_sim_per_wall']:.1f} | {r['ratio']:.2f}x |", flush=True)
    if a.no_vec:
        return
    print("\n| env | VecEnv (2 workers) | steps/s | sim s/wall s |")
    print("|---|---|---|---|")
    for env_id in a.ids:
        dt = gym.make(env_id).unwrapped.dt
        for kind in ("subproc", "dummy"):
            sps = vec_throughput(env_id, a.steps, kind)
            print(f"| {env_id} | {kind} | {sps:.0f} | {sps * dt:.1f} |")


if __name__ == "__main__":
    main()
