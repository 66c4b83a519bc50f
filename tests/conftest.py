import os

# Offscreen rendering on a headless machine; must be set before mujoco is first imported.
if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warnings (the physics blow-ups the stability tests provoke on purpose) as Python log records
    instead of lines appended to ``MUJOCO_LOG.TXT`` in the working directory (the repository)."""
    import logging

    logging.getLogger("mujoco").warning(message)


def pytest_addoption(parser) -> None:  # type: ignore[no-untyped-def]
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run the tests marked slow (CI runs them: MUSCLEWALK_SLOW=1)")


def pytest_configure(config) -> None:  # type: ignore[no-untyped-def]
    import mujoco

    mujoco.set_mju_user_warning(_mujoco_warning)
    config.addinivalue_line("markers", "slow: a long test (training, long rollouts); skipped unless --runslow or "
                                       "MUSCLEWALK_SLOW=1 (CI sets it)")


def _run_slow(config) -> bool:  # type: ignore[no-untyped-def]
    return bool(config.getoption("--runslow") or os.environ.get("MUSCLEWALK_SLOW", "") not in ("", "0"))


def pytest_collection_modifyitems(config, items) -> None:  # type: ignore[no-untyped-def]
    if _run_slow(config):
        return
    import pytest

    skip = pytest.mark.skip(reason="slow: run with --runslow or MUSCLEWALK_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
