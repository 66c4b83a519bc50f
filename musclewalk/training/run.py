"""A training run folder read back by training: its config as the :class:`~musclewalk.training.config.TrainConfig`.

The run folder contract itself -- its file names, its config read back as typed data (:func:`read_run_config`),
its encoder copy, the checks of its model and VecNormalize files, and the policy loaded to act in its
environment (:func:`load_run`) -- lives in :mod:`musclewalk.envs.run_folder`, below every consumer of a run (data
collection and the exoskeleton's wearer included); it is re-exported here for compatibility. ``make_env`` and
``ExcitationAction`` are re-exported too, their home is :mod:`musclewalk.envs.make`.
"""

from __future__ import annotations

import os
from pathlib import Path

from musclewalk.envs.make import ExcitationAction, make_env  # noqa: F401  (re-exported for compatibility)
from musclewalk.envs.run_folder import (  # noqa: F401  (re-exported for compatibility; their home is run_folder)
    CHECKPOINT_DIR,
    CONFIG_FILE,
    ENCODER_DIR,
    MODEL_FILE,
    MONITOR_DIR,
    TENSORBOARD_DIR,
    VECNORMALIZE_FILE,
    VERSIONS_FILE,
    LoadedRun,
    RunConfig,
    RunEncoder,
    check_model_file,
    checkpoints,
    config_uses_vecnormalize,
    load_run,
    load_vecnormalize,
    model_file,
    read_config,
    read_run_config,
    read_vecnormalize,
    run_encoder,
    vecnormalize_for,
)
from musclewalk.training.config import TrainConfig


def read_train_config(run_dir: str | os.PathLike[str]) -> TrainConfig:
    """``RUN/config.json`` as the :class:`TrainConfig` the trainer wrote (:func:`read_config`, then
    :meth:`TrainConfig.from_dict`): a missing or malformed file, an unknown or ill-typed field is an error naming
    the file (and the field)."""
    return TrainConfig.from_dict(read_config(run_dir), source=str(Path(run_dir) / CONFIG_FILE))
