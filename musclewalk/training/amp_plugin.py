"""``TrainConfig.reward = "amp"``: :mod:`musclewalk.training.amp` wired into a run as a reward plugin.

``reward_kwargs`` holds :class:`~musclewalk.training.amp.AMPConfig` fields (e.g. ``{"style_weight": 0.7}``).
Every env gets :class:`AMPFeatures`; the VecEnv gets :class:`AMPRewardWrapper` (inside VecNormalize);
:class:`AMPCallback` updates the discriminator after each rollout; the AMP state is saved next to every model
file (``checkpoints/amp_<n>_steps.pt``, ``amp.pt``) before the model itself, and a resumed run reloads the one
saved with the model file it continues from (the replay buffer is not saved: it refills).
"""

from __future__ import annotations

from pathlib import Path

from musclewalk.envs.make import make_env
from musclewalk.training.config import TrainConfig
from musclewalk.training.vec import RewardPlugin


def reward_plugin(config: TrainConfig, run_dir: Path, resume_from: Path | None) -> RewardPlugin:
    """The AMP plugin of a run (see the module docstring)."""
    from musclewalk.training.amp import (
        AMP,
        AMPCallback,
        AMPConfig,
        AMPFeatures,
        AMPRewardWrapper,
        amp_checkpoint_for,
    )

    try:
        amp_cfg = AMPConfig.from_dict(config.reward_kwargs)  # a JSON list of hidden_sizes becomes a tuple
    except TypeError as exc:
        raise ValueError(f"reward_kwargs: {exc}") from exc
    saved = None if resume_from is None else amp_checkpoint_for(resume_from)
    if saved is not None and saved.is_file():
        amp = AMP.load(saved, amp_cfg, seed=config.seed)
    else:
        env = make_env(config.env_id, config.effective_env_kwargs(), action_transform=config.action_transform)
        try:
            amp = AMP.from_env(env, amp_cfg, seed=config.seed)
        finally:
            env.close()
    return RewardPlugin(env_wrapper=AMPFeatures, wrap_vec_env=lambda venv: AMPRewardWrapper(venv, amp),
                        callbacks=[AMPCallback(amp)], save=lambda model_path: amp.save(amp_checkpoint_for(model_path)))
