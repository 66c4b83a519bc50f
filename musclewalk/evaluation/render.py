"""``musclewalk act render``: a GIF (or MP4) of one deterministic episode of a trained policy.

Needs an OpenGL backend (``MUJOCO_GL=egl`` or ``osmesa`` without a display); otherwise
:class:`musclewalk.model.render.RenderingUnavailable` is raised with what to install. Grabbing an env's frame
(:func:`musclewalk.model.render.render_frame`) and writing the animation
(:func:`musclewalk.model.render.write_animation`) live in :mod:`musclewalk.model.render`; ``write_animation`` and
``_first_frame`` are re-exported here for compatibility.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from musclewalk.model.render import render_frame, write_animation  # noqa: F401  (write_animation re-exported)

#: The former private name of :func:`musclewalk.model.render.render_frame`, kept for compatibility.
_first_frame = render_frame


def render_run(run_dir: str | os.PathLike[str], out: str | os.PathLike[str], *, checkpoint: str | None = None,
               seed: int = 0, max_steps: int | None = None, every: int = 4) -> Path:
    """Render one deterministic episode of ``run_dir``'s policy (reset seed ``seed``), keeping every ``every``-th
    control step (``every`` 4 at control_dt 0.01 s: 25 frames per s of simulated time, real-time playback)."""
    from musclewalk.envs.rollout import make_run_env, record_episode
    from musclewalk.envs.run_folder import load_run

    if every < 1:
        raise ValueError(f"--every must be >= 1, got {every}")
    suffix = Path(out).suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"--out must end in .gif or .mp4, got {Path(out).name!r}")
    run = load_run(run_dir, checkpoint)
    env = make_run_env(run, render_mode="rgb_array")
    frames: list[np.ndarray] = []
    count = [0]

    def grab(e: Any) -> None:
        if count[0] % every == 0:
            frames.append(render_frame(e).copy())
        count[0] += 1

    try:
        env.reset(seed=seed)
        render_frame(env)  # fail early, before running the episode, if there is no GL backend
        record_episode(env, run.predict, seed=seed, max_steps=max_steps, on_frame=grab)
        fps = 1.0 / (float(env.unwrapped.dt) * every)
    finally:
        env.close()
    return write_animation(frames, out, fps)
