"""``musclewalk act render``: a GIF (or MP4) of one deterministic episode of a trained policy.

Needs an OpenGL backend (``MUJOCO_GL=egl`` or ``osmesa`` without a display); otherwise
:class:`musclewalk.model.render.RenderingUnavailable` is raised with what to install.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from musclewalk.atomic_io import atomic_path
from musclewalk.model.render import RenderingUnavailable, rendering_unavailable


def _first_frame(env: Any) -> np.ndarray:
    try:
        frame = env.render()
    except RenderingUnavailable:
        raise
    except Exception as exc:  # the GL backends raise a variety of errors
        raise rendering_unavailable(exc) from exc
    if frame is None:
        raise RenderingUnavailable("the environment returned no frame (render_mode must be 'rgb_array')")
    return np.asarray(frame)


def write_animation(frames: list[np.ndarray], path: str | os.PathLike[str], fps: float) -> Path:
    """Write ``frames`` (each ``(H, W, 3)`` uint8) as a GIF (pillow) or MP4 (matplotlib's ffmpeg writer),
    atomically. Raises ``ValueError`` for another suffix or an MP4 without ffmpeg."""
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"--out must end in .gif or .mp4, got {out.name!r}")
    if not frames:
        raise ValueError("no frames to write")
    with atomic_path(out, suffix) as tmp:
        if suffix == ".gif":
            from PIL import Image

            # fast-octree palettes: 4x faster than Pillow's default median cut and half the file size
            images = [Image.fromarray(np.asarray(f, dtype=np.uint8)).quantize(256, method=Image.Quantize.FASTOCTREE)
                      for f in frames]
            images[0].save(tmp, save_all=True, append_images=images[1:], duration=max(int(round(1000 / fps)), 20),
                           loop=0)
        else:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            from matplotlib import animation

            if not animation.writers.is_available("ffmpeg"):
                raise ValueError("writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
            h, w = frames[0].shape[:2]
            fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
            ax = fig.add_axes((0, 0, 1, 1))
            ax.axis("off")
            im = ax.imshow(frames[0])
            writer = animation.FFMpegWriter(fps=fps)
            with writer.saving(fig, tmp, dpi=100):
                for f in frames:
                    im.set_data(f)
                    writer.grab_frame()
            plt.close(fig)
    return out


def render_run(run_dir: str | os.PathLike[str], out: str | os.PathLike[str], *, checkpoint: str | None = None,
               seed: int = 0, max_steps: int | None = None, every: int = 4) -> Path:
    """Render one deterministic episode of ``run_dir``'s policy (reset seed ``seed``), keeping every ``every``-th
    control step (``every`` 4 at control_dt 0.01 s: 25 frames per s of simulated time, real-time playback)."""
    from musclewalk.envs.run_folder import load_run
    from musclewalk.evaluation.rollout import make_run_env, record_episode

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
            frames.append(_first_frame(e).copy())
        count[0] += 1

    try:
        env.reset(seed=seed)
        _first_frame(env)  # fail early, before running the episode, if there is no GL backend
        record_episode(env, run.predict, seed=seed, max_steps=max_steps, on_frame=grab)
        fps = 1.0 / (float(env.unwrapped.dt) * every)
    finally:
        env.close()
    return write_animation(frames, out, fps)
