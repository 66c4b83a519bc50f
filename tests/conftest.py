import os

# Offscreen rendering on a headless machine; must be set before mujoco is first imported.
if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")
