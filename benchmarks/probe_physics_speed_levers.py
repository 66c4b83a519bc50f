"""The two physics changes that would make Walk3D faster, measured (issue 11's speed target: env.step >= 150
simulated s per wall s), and whether the shipped 3-D walker still walks under each.

Each variant is the current 3-D env (``musclewalk/Walk3D-v3``, Thelen physics) with its MJCF spec edited in this
process only (no committed model changes):

- ``as shipped``: the model as committed (0.005 s physics step, two per 0.01 s control step).
- ``one 0.01 s step``: ``timestep`` 0.01 (one physics step per control step). The coordinate couplings' direct
  solref (-40000, -250) is unstable at that step (``k h^2 < 4 - 2 b h`` fails), so they get (-10000, -100); the
  contacts' time constant 0.01 s is raised to 2 h = 0.02 s by MuJoCo's ``refsafe``.
- ``no path movers``: the 10 path-point coordinates (``*-P*_retract`` / ``*-P*_angle``, coupled to the knees and
  hips by equality constraints) removed, their path points fixed where the coupled coordinate is 0
  (nv 24 -> 14, no equality rows). The knee path correction (:mod:`musclewalk.model.paths`) re-measures itself
  against this model, so the knee muscles keep OpenSim's lengths and knee moment arms; psoas loses its moving
  point's correction.

The second lever is now shipped as physics v4 (``musclewalk/Walk3D-v4``, ``physics="thelen_v4"``), with the
path correction's moment in OpenSim's sign and iliopsoas corrected too. This probe keeps v2's stepper (its sign
error), whose correction is small only while the movers carry most of each path; without them it is up to 25 mm
of moment arm applied the wrong way, which is why draft3 falls here within 2 s while it walks 4 of 5 perturbed
starts on Walk3D-v4.

For each: ``env.step`` throughput under uniform random excitations (simulated s per wall s, one core, resets
left out) and the walker (default ``reflex_3d_1.25_v3_draft3.json``) on ``control evaluate``'s perturbed
protocol (phase 0.4, reset noise 0.01, reset seeds 0..N-1, 20 s).

    python benchmarks/probe_physics_speed_levers.py [--steps 4000] [--seeds 5] [--params FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from collections.abc import Callable, Iterator
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import musclewalk.envs  # noqa: E402,F401  (registers the ids)
import musclewalk.envs.walk as walk_module  # noqa: E402
from musclewalk.control.gait import evaluate_params  # noqa: E402
from musclewalk.model.assets import ASSETS_DIR  # noqa: E402

ENV_ID = "musclewalk/Walk3D-v3"


def one_step(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    spec.option.timestep = 0.01
    for e in spec.equalities:
        e.solref = [-10000.0, -100.0]
    return spec


def no_movers(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    for e in list(spec.equalities):
        spec.delete(e)
    for j in list(spec.joints):
        if "-P" in j.name:
            spec.delete(j)
    for k in list(spec.keys):
        spec.delete(k)
    return spec


VARIANTS: dict[str, Callable[[mujoco.MjSpec], mujoco.MjSpec] | None] = {
    "as shipped": None, "one 0.01 s step": one_step, "no path movers": no_movers}


@contextlib.contextmanager
def edited(edit: Callable[[mujoco.MjSpec], mujoco.MjSpec] | None) -> Iterator[None]:
    """The walking env builds its model from ``edit(load_spec(...))`` inside the block."""
    orig = walk_module.load_spec
    if edit is not None:
        walk_module.load_spec = lambda name="gait14dof22musc": edit(orig(name))  # type: ignore[assignment]
    try:
        yield
    finally:
        walk_module.load_spec = orig


def throughput(steps: int) -> tuple[float, int]:
    env = gym.make(ENV_ID, init="reference")
    u: Any = env.unwrapped
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(0.0, 1.0, (steps, 22)).astype(np.float32)
    wall = 0.0
    for a in acts:
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        wall += time.perf_counter() - t0
        if term or trunc:
            env.reset()
    nv = int(u.physics.model.nv)
    env.close()
    return steps * float(u.dt) / wall, nv


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--params", default=str(ASSETS_DIR / "controllers" / "reflex_3d_1.25_v3_draft3.json"))
    a = ap.parse_args()
    print(f"| variant | nv | env.step (sim s / wall s) | vs shipped | walks 20 s (seeds 0-{a.seeds - 1}) | "
          "fall times (s) | speed on the walks (m/s) | drift on the walks (m) |")
    print("|---|---|---|---|---|---|---|---|")
    base = None
    for name, edit in VARIANTS.items():
        with edited(edit):
            sps, nv = throughput(a.steps)
            res = evaluate_params(a.params, seconds=20.0, phases=(0.4,), reset_noise=0.01,
                                  reset_seeds=range(a.seeds))
        base = base or sps
        eps = res["episodes"]
        walks = [e for e in eps if not e["fell"]]
        falls = ", ".join(f"{e['duration']:.1f}" for e in eps if e["fell"]) or "-"
        sp = ", ".join(f"{e['speed']:.2f}" for e in walks) or "-"
        dr = ", ".join(f"{e['lateral_drift']:.2f}" for e in walks) or "-"
        print(f"| {name} | {nv} | {sps:.1f} | {sps / base:.2f}x | {len(walks)} / {len(eps)} | {falls} | {sp} | {dr} |")


if __name__ == "__main__":
    main()
