"""Why walking feet sink more than 10 mm at the 0.005 s physics step, and what a smaller step costs (issue 11:
penetration during walking within 10 mm; ``env.step`` of Walk3D >= 150 simulated s per wall s).

The cause (``--trace``): a foot standing on one toe sphere in late stance is pushed back to the surface by the
soft contact (MuJoCo's reference acceleration restores the depth to 0). When the sphere starts a physics step at
or just above the ground, MuJoCo makes no contact for that step: the whole stance leg is free for 5 ms while its
muscles pull, the ankle turns at ~20 rad/s and the toe is driven 12-17 mm into the ground before the next step's
contact stops it. Softer or stiffer contact parameters do not remove it (the step is contact-free whatever they
are); a shorter step does, since the free motion grows with h^2.

Variants, each the v4 env (``musclewalk/Walk3D-v4``, ``Walk2D-v4``) with:

- ``0.005 s``: as registered (two physics steps per 0.01-s control step);
- ``0.0025 s``: ``physics_timestep=0.0025`` (four), the env option;
- ``adaptive``: 0.005 s, but a physics step is taken as two halves whenever a foot sphere starts it out of contact
  and less than ``--eps`` (default 0.5 mm) above the ground (a prototype subclass of ``ThelenStepper`` here, not a
  shipped physics).

For each: the deepest foot-sphere penetration (mm, ``-dist`` of MuJoCo's contacts after each control step) and
the falls of the shipped v4 walkers (2-D: ``reflex_2d_1.25_v4.json`` from phase 0, 10 s; 3-D:
``reflex_3d_1.25_v4_draft.json`` from phase 0.4, reset noise 0.01, reset seeds 0..N-1, 20 s), the share of
physics steps split, and ``env.step`` throughput under uniform random excitations (simulated s per wall s, one core,
resets left out; ``bench_env.env_throughput``; the variants measured in turn, ``--repeats`` times, median).

    python benchmarks/probe_contact_substeps.py [--seeds 5] [--steps 4000] [--repeats 3] [--eps 0.0005] [--trace]
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from bench_env import env_throughput  # noqa: E402  (this folder: bench_env's env.step timing, 200 warm-up steps)

import musclewalk.envs  # noqa: E402,F401  (registers the ids)
import musclewalk.envs.physics as envphysics  # noqa: E402
from musclewalk.control.gait import load_controller  # noqa: E402
from musclewalk.model import muscle_kernels as K  # noqa: E402
from musclewalk.model.stepping import ThelenStepper  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
WALKER_2D = REPO / "assets" / "controllers" / "reflex_2d_1.25_v4.json"
WALKER_3D = REPO / "assets" / "controllers" / "reflex_3d_1.25_v4_draft.json"


class HalvingStepper(ThelenStepper):
    """v4's stepper that splits a physics step in two halves when a foot sphere starts it out of contact but within
    ``eps`` (m) of the ground (the ground plane y = 0; spheres: the colliding sphere geoms)."""

    eps = 0.0005
    steps = 0
    halves = 0

    def _setup(self) -> None:
        m = self.model
        self._h = float(m.opt.timestep)
        self._sph = np.array([g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
                              and m.geom_contype[g]], dtype=np.intp)
        self._rad = m.geom_size[self._sph, 0].copy()
        self._full = self._targs
        self._half = self._targs[:3] + (self._h / 2,) + self._targs[4:]

    def _use(self, half: bool) -> None:
        self._targs = self._half if half else self._full
        self.model.opt.timestep = self._h / 2 if half else self._h

    def step(self, n: int = 1) -> None:
        if not hasattr(self, "_sph"):
            self._setup()
        m, d = self.model, self.data
        for k in range(n):
            z = d.geom_xpos[self._sph, 1] - self._rad
            half = bool(np.any((z >= 0.0) & (z < self.eps)))
            HalvingStepper.steps += 1
            HalvingStepper.halves += half
            self._use(half)
            if k == 0:
                self._run(K.COMPENSATE_NONE if self._prepared else K.COMPENSATE_CURRENT)
            else:
                self._run(K.COMPENSATE_CURRENT)
            mujoco.mj_step2(m, d)
            if half:
                mujoco.mj_step1(m, d)
                self._run(K.COMPENSATE_CURRENT)
                mujoco.mj_step2(m, d)
            if k < n - 1:
                mujoco.mj_step1(m, d)
        mujoco.mj_step1(m, d)
        self._use(False)
        self._prepared = False


@contextmanager
def variant(name: str) -> Iterator[dict[str, object]]:
    """Env kwargs of a variant, with the halving stepper patched in for ``adaptive``."""
    if name != "adaptive":
        yield {"physics_timestep": 0.0025} if name == "0.0025 s" else {}
        return
    orig = envphysics.make_stepper

    def make(physics: str, model: mujoco.MjModel, data: mujoco.MjData) -> object:
        return HalvingStepper(model, data, version=4) if physics == "thelen_v4" else orig(physics, model, data)

    envphysics.make_stepper = make  # type: ignore[assignment]
    try:
        yield {}
    finally:
        envphysics.make_stepper = orig


def walk(params: Path, kw: dict[str, object], seconds: float, phase: float, seed: int, noise: float,
         trace: bool = False) -> tuple[float, float]:
    """(deepest penetration mm, simulated s walked) of one episode; ``trace`` prints the deepest event's steps."""
    c = load_controller(params, reset_noise=noise)
    c.env_kwargs.update(kw)
    env = c.make_env(int(round(seconds / 0.01)))
    obs, _ = env.reset(seed=seed, options={"phase": phase})
    c.reset(env)
    d = env.unwrapped.physics.data
    depth, t, rows = [], 0.0, []
    for _ in range(int(round(seconds / 0.01))):
        obs, _, term, trunc, _ = env.step(c.act(obs))
        t += 0.01
        depth.append(max([0.0] + [-d.contact[i].dist for i in range(d.ncon)]))
        if trace:
            rows.append((t, 1e3 * depth[-1], d.ncon))
        if term or trunc:
            break
    env.close()
    if trace:
        k = int(np.argmax(depth))
        for r in rows[max(k - 4, 0):k + 3]:
            print(f"    t {r[0]:.2f} s: deepest {r[1]:.1f} mm, {r[2]} contacts")
    return 1e3 * max(depth), t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5, help="3-D perturbed starts (reset seeds 0..N-1)")
    ap.add_argument("--steps", type=int, default=4000, help="env steps per throughput figure")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--eps", type=float, default=0.0005, help="adaptive: split within this height (m)")
    ap.add_argument("--trace", action="store_true", help="print the steps around each walk's deepest event")
    a = ap.parse_args()
    HalvingStepper.eps = a.eps
    names = ("0.005 s", "0.0025 s", "adaptive")
    print("| variant | 2-D walker: deepest (mm) | 3-D walker: deepest (mm), falls | steps split |")
    print("|---|---|---|---|")
    for name in names:
        HalvingStepper.steps = HalvingStepper.halves = 0
        with variant(name) as kw:
            d2, t2 = walk(WALKER_2D, kw, 10.0, 0.0, 0, 0.0, a.trace)
            r3 = [walk(WALKER_3D, kw, 20.0, 0.4, s, 0.01, a.trace) for s in range(a.seeds)]
        falls = sum(t < 20.0 - 1e-9 for _, t in r3) + (t2 < 10.0 - 1e-9)
        split = f"{HalvingStepper.halves / HalvingStepper.steps:.1%}" if name == "adaptive" else "-"
        print(f"| {name} | {d2:.1f} | {max(d for d, _ in r3):.1f} (per start {', '.join(f'{d:.1f}' for d, _ in r3)}), "
              f"{falls} | {split} |", flush=True)
    rates: dict[tuple[str, str], list[float]] = {}
    for _ in range(a.repeats):
        for env_id in ("musclewalk/Walk3D-v4", "musclewalk/Walk2D-v4"):
            for name in names:
                with variant(name) as kw:
                    rates.setdefault((env_id, name), []).append(
                        env_throughput(env_id, a.steps, kw)["env_sim_per_wall"])
    print("\n| env | " + " | ".join(f"{n}: env.step sim s / wall s" for n in names) + " |")
    print("|---|" + "---|" * len(names))
    for env_id in ("musclewalk/Walk3D-v4", "musclewalk/Walk2D-v4"):
        base = float(np.median(rates[env_id, names[0]]))
        cells = [f"{np.median(rates[env_id, n]):.1f} ({np.median(rates[env_id, n]) / base:.2f}x; runs "
                 f"{', '.join(f'{r:.0f}' for r in rates[env_id, n])})" for n in names]
        print(f"| {env_id} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
