"""Throughput of reflex-controller tuning: episodes evaluated per minute on 1 and 2 worker processes.

Evaluates the same population (``--candidates`` multiplier vectors drawn around a parameter file, default the
nominal parameters, with step ``--sigma``) with ``musclewalk.control.optimize.Evaluator`` (the process pool
``control optimize`` uses), once per worker count, after one warm-up map (the pool's start-up is not timed).
Every episode runs the full ``--episode-s`` unless it falls, so the figure depends on the parameters: a
walking set (``--params assets/controllers/reflex_2d_1.25.json``) gives full-length episodes. Prints episodes
per minute, simulated seconds per wall second, and the ratio of 2 workers to 1 (2.0 = perfect scaling; a
busy machine gives less).

    python benchmarks/bench_control.py [--env Walk2D] [--params FILE] [--candidates 8] [--episode-s 5]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from musclewalk.control import params as P
from musclewalk.control.optimize import Evaluator, OptimizeConfig
from musclewalk.control.params import ReflexParams


def measure(cfg: OptimizeConfig, xs: np.ndarray) -> tuple[float, float]:
    """(episodes per minute, simulated s per wall s) of evaluating ``xs`` with ``cfg.workers`` workers."""
    with Evaluator(cfg) as ev:
        ev.map(xs[: max(cfg.workers, 1)])  # warm-up: spawn the workers, build their envs
        t0 = time.perf_counter()
        results = ev.map(xs)
        wall = time.perf_counter() - t0
    n = sum(len(r) for r in results)
    sim = sum(e.duration for r in results for e in r)
    return 60.0 * n / wall, sim / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="Walk2D")
    ap.add_argument("--params", default=None, help="parameter file the population is drawn around")
    ap.add_argument("--candidates", type=int, default=8)
    ap.add_argument("--episode-s", type=float, default=5.0)
    ap.add_argument("--sigma", type=float, default=0.02)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    base = OptimizeConfig(env=a.env, episode_s=a.episode_s, progress=False)
    x0 = P.extend(ReflexParams.load(a.params), base.dimension) if a.params else P.nominal(base.dimension)
    rng = np.random.default_rng(a.seed)
    xs = x0 + a.sigma * rng.standard_normal((a.candidates, x0.size))
    print(f"{base.env_id}, {a.candidates} candidates x {a.episode_s:g} s episodes around "
          f"{a.params or 'nominal parameters'}; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    rates = {}
    for w in (1, 2):
        cfg = OptimizeConfig(env=a.env, episode_s=a.episode_s, workers=w, progress=False)
        rates[w], sim = measure(cfg, xs)
        print(f"  {w} worker{'s' if w > 1 else ''}: {rates[w]:7.1f} episodes/min, {sim:6.1f} simulated s per wall s")
    print(f"  ratio 2 workers / 1: {rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    main()
