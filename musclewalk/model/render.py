"""Offscreen rendering of a model to PNG (``musclewalk model render``)."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco


class RenderingUnavailable(RuntimeError):
    """No OpenGL backend could be started."""


def render_png(model: mujoco.MjModel, data: mujoco.MjData, out: str | Path, camera: str = "side",
               width: int = 640, height: int = 480) -> Path:
    """Render ``data``'s state from ``camera`` and write a PNG atomically. Needs ``MUJOCO_GL=egl`` or
    ``osmesa`` on a machine without a display (Debian's libosmesa6 gives software rendering)."""
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # the GL backends raise a variety of errors
        backend = os.environ.get("MUJOCO_GL", "(unset: glfw, needs a display)")
        raise RenderingUnavailable(
            f"cannot start an OpenGL context with MUJOCO_GL={backend}: {exc}. On a machine without a "
            "display install libosmesa6 (or an EGL driver) and set MUJOCO_GL=osmesa (or egl).") from exc
    try:
        renderer.update_scene(data, camera=camera)
        pixels = renderer.render()
    finally:
        renderer.close()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp.png")
    plt.imsave(tmp, pixels)
    tmp.replace(out)
    return out
