"""Why a 3-D reflex walker falls: its falls from random starts, and what changes them (issue 12).

From ``--starts`` random reference phases (``numpy.random.default_rng(--seed)``, 10 s each) of a 3-D parameter
file (default the shipped ``reflex_3d_1.25_v3_draft2.json``), prints:

- the walks, and for each fall its time and the largest pelvis yaw and list excursions before it (deg);
- the walks with the foot spheres' torsional friction at 0.016 m (Walk3D-v3's), 0.03 and 0.06 m;
- the walks when the reset's reference pelvis yaw and yaw rate are zeroed (the model's hips cannot rotate, so
  the reference's pelvis rotation turns the whole body);
- the walks with the frontal-plane assistance of the curriculum (``frontal_assist``) at 0.03 and 0.1;
- with ``--assist-components``: the walks with one component of that assistance alone at 0.03 (the list spring,
  the yaw spring, the lateral damper, the hip adduction springs; the others' gains set to 0 in this process), and
  the yaw spring alone at 0.3.

    python benchmarks/probe_3d_falls.py [--params FILE] [--starts 16] [--seed 7] [--assist-components]
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from musclewalk.control.params import ReflexParams
from musclewalk.control.reflex import ReflexController
from musclewalk.envs import assist


@contextlib.contextmanager
def assist_only(keep: tuple[str, ...]) -> Iterator[None]:
    """Zero every frontal-assistance gain but those of ``keep`` (coordinates) while the block runs."""
    saved = dict(assist.FRONTAL_ASSIST_GAINS)
    try:
        for c in saved:
            if c not in keep:
                assist.FRONTAL_ASSIST_GAINS[c] = (0.0, 0.0)
        yield
    finally:
        assist.FRONTAL_ASSIST_GAINS.update(saved)


def episode(p: ReflexParams, phase: float, seconds: float, env_kwargs: dict[str, Any],
            zero_yaw: bool = False) -> tuple[bool, float, float, float]:
    """(fell, duration s, largest |yaw - yaw0| deg, largest |list| deg) of one episode."""
    c = ReflexController(p, env_kwargs=env_kwargs)
    env = c.make_env(int(round(seconds / 0.01)))
    u = env.unwrapped
    if zero_yaw:  # the reset samples the reference once, at the start phase: zero its pelvis yaw and yaw rate
        ref = u.reference
        k = list(ref.coordinate_names).index("pelvis_rotation")
        sample = ref.sample

        def no_yaw(ph: Any, cumulative: bool = False) -> tuple[np.ndarray, np.ndarray]:
            pos, vel = sample(ph, cumulative=cumulative)
            if np.ndim(ph) == 0:
                pos, vel = pos.copy(), vel.copy()
                pos[k] = vel[k] = 0.0
            return pos, vel

        object.__setattr__(ref, "sample", no_yaw)  # a frozen dataclass: this probe's env only
    obs, _ = env.reset(seed=0, options={"phase": phase})
    c.reset(env)
    lay = u.observation_layout
    iy, il = lay.index("joint_pos", "pelvis_rotation"), lay.index("joint_pos", "pelvis_list")
    yaw0, yaw_max, list_max, steps, fell = float(obs[iy]), 0.0, 0.0, 0, False
    while steps < int(round(seconds / 0.01)):
        obs, _, term, trunc, _ = env.step(c.act(obs))
        steps += 1
        yaw_max = max(yaw_max, abs(float(obs[iy]) - yaw0))
        list_max = max(list_max, abs(float(obs[il])))
        if term or trunc:
            fell = bool(term)
            break
    env.close()
    return fell, steps * 0.01, float(np.degrees(yaw_max)), float(np.degrees(list_max))


def probe_parser(doc: str | None) -> argparse.ArgumentParser:
    """The 3-D probes' common options: the parameter file and the random starts (``--starts`` phases drawn by
    ``numpy.random.default_rng(--seed)``, ``--seconds`` each)."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", default="assets/controllers/reflex_3d_1.25_v3_draft2.json")
    ap.add_argument("--starts", type=int, default=16)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--seconds", type=float, default=10.0)
    return ap


def start_phases(a: argparse.Namespace) -> list[float]:
    """The random start phases of :func:`probe_parser`'s options."""
    return [float(x) for x in np.random.default_rng(a.seed).uniform(0.0, 1.0, a.starts)]


def main() -> None:
    ap = probe_parser(__doc__)
    ap.add_argument("--assist-components", action="store_true", help="also each assistance component alone")
    a = ap.parse_args()
    p = ReflexParams.load(a.params)
    phases = start_phases(a)
    base = dict(p.env_kwargs)
    runs = [episode(p, ph, a.seconds, base) for ph in phases]
    falls = [(ph, r) for ph, r in zip(phases, runs) if r[0]]
    print(f"{a.params}: {len(runs) - len(falls)} of {len(runs)} starts walk {a.seconds:g} s")
    for ph, (_, t, yaw, lst) in falls:
        print(f"  phase {ph:.3f}: falls at {t:.2f} s; largest yaw excursion {yaw:.0f} deg, list {lst:.0f} deg")
    big = sum(1 for _, r in falls if r[2] > 45.0)
    print(f"  falls with the yaw past 45 deg: {big} of {len(falls)}")
    variants: list[tuple[str, dict[str, Any], bool]] = [
        (f"foot_torsional_friction {tf}", {**base, "foot_torsional_friction": tf}, False) for tf in (0.016, 0.03, 0.06)]
    variants.append(("reference pelvis yaw and yaw rate zeroed at the reset", base, True))
    variants += [(f"frontal_assist {fa}", {**base, "frontal_assist": fa}, False) for fa in (0.03, 0.1)]
    for label, kw, zero in variants:
        walks = sum(not episode(p, ph, a.seconds, kw, zero)[0] for ph in phases)
        print(f"{label}: {walks} of {len(phases)} walk")
    if not a.assist_components:
        return
    parts = [(("pelvis_list",), 0.03), (("pelvis_rotation",), 0.03), (("pelvis_tz",), 0.03),
             (("hip_adduction_r", "hip_adduction_l"), 0.03), (("pelvis_rotation",), 0.3)]
    for keep, fa in parts:
        with assist_only(keep):
            walks = sum(not episode(p, ph, a.seconds, {**base, "frontal_assist": fa})[0] for ph in phases)
        print(f"frontal_assist {fa}, {' + '.join(keep)} alone: {walks} of {len(phases)} walk")


if __name__ == "__main__":
    main()
