import os

# Offscreen rendering on a headless machine; must be set before mujoco is first imported.
if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warnings (the physics blow-ups the stability tests provoke on purpose) as Python log records
    instead of lines appended to ``MUJOCO_LOG.TXT`` in the working directory (the repository)."""
    import logging

    logging.getLogger("mujoco").warning(message)


def pytest_configure(config: object) -> None:
    import mujoco

    mujoco.set_mju_user_warning(_mujoco_warning)
