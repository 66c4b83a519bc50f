"""Offscreen rendering: a model's state to PNG (``musclewalk model render``), an env's frame with the GL errors
named (:func:`render_frame`), and frames to a GIF or MP4 (:func:`write_animation`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from musclewalk.atomic_io import atomic_path


class RenderingUnavailable(RuntimeError):
    """No OpenGL backend could be started."""


def rendering_unavailable(exc: BaseException) -> RenderingUnavailable:
    """The error for a failed GL start (``exc``: what the backend raised), saying what to install and set."""
    backend = os.environ.get("MUJOCO_GL", "(unset: glfw, needs a display)")
    return RenderingUnavailable(
        f"cannot start an OpenGL context with MUJOCO_GL={backend}: {exc}. On a machine without a "
        "display install libosmesa6 (or an EGL driver) and set MUJOCO_GL=osmesa (or egl).")


def open_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """``mujoco.Renderer(model, height, width)``, or :class:`RenderingUnavailable` when no GL context starts."""
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # the GL backends raise a variety of errors
        raise rendering_unavailable(exc) from exc


def render_png(model: mujoco.MjModel, data: mujoco.MjData, out: str | Path, camera: str = "side",
               width: int = 640, height: int = 480, source: str | Path | None = None, bones: bool = True) -> Path:
    """Render ``data``'s state from ``camera`` and write a PNG atomically. Needs ``MUJOCO_GL=egl`` or
    ``osmesa`` on a machine without a display (Debian's libosmesa6 gives software rendering).

    With ``source`` (the MJCF ``model`` was compiled from) the frame is drawn by
    :class:`musclewalk.model.visuals.BodyRenderer`: bone meshes (``bones``), muscles coloured by activation and
    the extra camera ``"follow"``; ``model`` and ``data`` are only read. Without it, ``model`` as it is.

    Raises:
        RenderingUnavailable: no OpenGL context could be started.
    """
    if source is not None:
        from musclewalk.model.visuals import BodyRenderer

        body = BodyRenderer(source, width=width, height=height, bones=bones, multisamples=4)
        try:
            pixels = body.render(model, data, camera=camera)
        finally:
            body.close()
    else:
        renderer = open_renderer(model, height, width)
        try:
            renderer.update_scene(data, camera=camera)
            pixels = renderer.render()
        finally:
            renderer.close()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    with atomic_path(out, ".png") as tmp:
        plt.imsave(tmp, pixels)
    return out


def render_frame(env: Any) -> np.ndarray:
    """``env.render()`` of an env made with ``render_mode="rgb_array"``, as an array ``(H, W, 3)`` uint8.

    Raises:
        RenderingUnavailable: no OpenGL context could be started (what the GL backend raised, with what to
            install and set), or the env returned no frame (its ``render_mode`` is not ``"rgb_array"``).
    """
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
            writer = animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]  # stubs say int; ffmpeg takes a rate
            with writer.saving(fig, tmp, dpi=100):
                for f in frames:
                    im.set_data(f)
                    writer.grab_frame()
            plt.close(fig)
    return out
