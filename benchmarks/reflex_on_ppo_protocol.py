"""A reflex parameter file measured with ``act evaluate``'s protocol, so a walker and the agents cloned from it
are compared on the same numbers (issue 13).

Episodes start from ``reset(seed=s)`` for s = 0..N-1 (``init="reference"``: a random reference phase per seed),
run to the env's 1000-step (10 s) limit or a fall, and are measured by
:func:`musclewalk.evaluation.evaluate.episode_metrics`: cumulative RMSE (deg, 11 rotational DoF in 3-D, 6 in 2-D,
against the reference on the env's clock), speed, stance fraction and step symmetry per episode. Prints one row
per episode and the means.

    python benchmarks/reflex_on_ppo_protocol.py assets/controllers/reflex_2d_1.25_v2_clock.json [--episodes 10]
    python benchmarks/reflex_on_ppo_protocol.py assets/controllers/reflex_3d_1.25_v3_draft3.json --episodes 5 \
        --env-kwargs '{"init_phase": 0.4, "reset_noise_scale": 0.01}'   # the 3-D runs' perturbed protocol

``--env-kwargs`` (JSON) are added to the file's env keywords, as ``act train --env-kwargs`` adds them to a run's.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from musclewalk.configs import json_object_arg
from musclewalk.control.params import ReflexParams, controller_file
from musclewalk.control.reflex import ReflexController
from musclewalk.envs.rollout import record_episode
from musclewalk.evaluation.evaluate import episode_metrics


def evaluate(path: str, episodes: int, env_kwargs: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Per-episode metrics of the reflex walker ``path`` on seeds 0..episodes-1, in its env with ``env_kwargs``
    over the file's own."""
    params = ReflexParams.load(controller_file(path))
    ctrl = ReflexController(params, env_kwargs={**params.env_kwargs, "init": "reference", **(env_kwargs or {})})
    env = ctrl.make_env(1000)
    rows = []
    for seed in range(episodes):
        ctrl.reset(env)  # binds and clears the state machine; it starts at the first act (as control.gait.record)
        rows.append(episode_metrics(record_episode(env, ctrl.act, seed=seed)))
    env.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("params")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--env-kwargs", type=json_object_arg, default={}, help="JSON env keywords over the file's")
    a = ap.parse_args()
    rows = evaluate(a.params, a.episodes, a.env_kwargs)
    extra = f", env kwargs {json.dumps(a.env_kwargs)}" if a.env_kwargs else ""
    print(f"{a.params}: act evaluate's protocol, seeds 0-{a.episodes - 1}{extra}")
    print("| seed | steps | speed (m/s) | cumulative RMSE (deg) | stance r / l | step symmetry index |")
    print("|---|---|---|---|---|---|")
    for s, m in enumerate(rows):
        print(f"| {s} | {m['steps']} | {m['speed_m_s']:.2f} | {m['cumulative_rmse_deg']:.1f} | "
              f"{m['stance_fraction_r']:.2f} / {m['stance_fraction_l']:.2f} | {m['step_symmetry_index']:.3f} |")
    walks = sum(bool(m["walks_10s"]) for m in rows)
    sym = sum(m["step_symmetry_index"] < 0.1 for m in rows)
    print(f"walks 10 s at 1.2 +- 0.2 m/s: {walks} / {len(rows)}; mean cumulative RMSE "
          f"{np.mean([m['cumulative_rmse_deg'] for m in rows]):.1f} deg; symmetry index < 0.1 in {sym} / {len(rows)}")


if __name__ == "__main__":
    main()
