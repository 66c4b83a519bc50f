"""Offscreen rendering of a model to PNG (``musclewalk model render``)."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco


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

    from musclewalk.configs import atomic_path

    out = Path(out)
    with atomic_path(out, ".png") as tmp:
        plt.imsave(tmp, pixels)
    return out
