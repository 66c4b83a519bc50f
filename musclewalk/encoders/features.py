"""Phase 2 plumbing: a frozen phase-1 encoder as a stable-baselines3 features extractor.

    PPO("MlpPolicy", env, policy_kwargs=dict(features_extractor_class=FrozenEncoderExtractor,
                                             features_extractor_kwargs=dict(encoder_dir="runs/ae66")))

The extractor loads the artifact at ``encoder_dir`` when the policy is built -- also when a saved PPO model is
loaded, so the directory must still exist then (the extractor's weights are part of the policy state_dict and are
restored from the zip afterwards). Observations (batch, I) in raw units -> codes (batch, Z), ``features_dim = Z``.

Isolation: the network is z-scoring followed by the code network with every ``nn.Linear`` replaced by a
``FrozenLinear`` whose parameters have ``requires_grad=False``, locked in eval mode. No gradient reaches it, an
optimiser step leaves it unchanged (its ``.grad`` stays None), and SB3's ``ortho_init`` -- which re-initialises
every ``nn.Linear`` inside the features extractor -- cannot overwrite the trained weights.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from musclewalk.encoders.base import EncoderMismatchError
from musclewalk.encoders.registry import load_encoder
from musclewalk.envs.layout import LayoutLike


class FrozenEncoderExtractor(BaseFeaturesExtractor):
    """SB3 features extractor applying a loaded, frozen encoder to flat Box observations.

    Args:
        observation_space: 1-D ``Box`` of size ``I + passthrough`` (``I``: the encoder's input size).
        encoder_dir: path of an encoder artifact (see :meth:`Encoder.save`); kept as a string so policy kwargs
            stay trivially picklable.
        expected_layout: optional observation layout (list of blocks) the artifact must have been fitted on.
        passthrough: trailing observation entries joined to the code unencoded (e.g. 2 for the env's ``phase``
            block, ``WalkConfig.phase_observation``): features are ``(code, obs[:, I:])``, of size
            ``Z + passthrough``.
    """

    def __init__(
        self,
        observation_space: gym.Space[Any],
        encoder_dir: str | os.PathLike[str],
        expected_layout: LayoutLike | None = None,
        passthrough: int = 0,
    ) -> None:
        if not isinstance(observation_space, gym.spaces.Box) or len(observation_space.shape) != 1:
            raise EncoderMismatchError(
                f"FrozenEncoderExtractor needs a 1-D Box observation space, got {observation_space}"
            )
        if passthrough < 0 or passthrough >= observation_space.shape[0]:
            raise EncoderMismatchError(f"passthrough must be in [0, {observation_space.shape[0]}), got {passthrough}")
        n_in = observation_space.shape[0] - passthrough
        enc = load_encoder(encoder_dir, expected_layout=expected_layout, expected_input_dim=n_in)
        super().__init__(observation_space, features_dim=enc.latent_dim + passthrough)
        self.n_in = n_in
        self.passthrough = passthrough
        self.encoder_dir = str(encoder_dir)
        self.kind = enc.kind
        self.env_id = enc.env_id
        self.encoder = enc.torch_module()
        # A TorchScript copy frozen for inference (torch.jit.optimize_for_inference): about a third cheaper per
        # call on the CPU, which keeps encoding under 10 % of an env.step. Built at the first forward, so from
        # the weights a loaded policy restores; kept out of the module tree (the state_dict stays the eager one).
        self.__dict__["_fast"] = None
        self.register_load_state_dict_post_hook(lambda module, keys: module.__dict__.__setitem__("_fast", None))

    def _fast_encoder(self) -> Any:
        fast = self.__dict__["_fast"]
        if fast is None:
            fast = self.__dict__["_fast"] = inference_module(self.encoder)
        return fast

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """(batch, I + passthrough) raw observations -> (batch, Z + passthrough) features: the codes, then the
        passthrough entries as they are. The encoder is frozen; gradients w.r.t. the observations still flow
        (through the eager module) when the input asks for them."""
        x = observations.float()
        if self.passthrough:
            return torch.cat([self._encode(x[:, :self.n_in]), x[:, self.n_in:]], dim=1)
        return self._encode(x)

    def _encode(self, x: torch.Tensor) -> torch.Tensor:
        if x.device.type != "cpu" or x.requires_grad:
            return self.encoder(x)
        with torch.no_grad():
            return self._fast_encoder()(x)


def inference_module(module: torch.nn.Module) -> Any:
    """``module`` compiled for CPU inference (TorchScript, ``torch.jit.optimize_for_inference``), or ``module``
    itself where scripting fails (it is an optimisation only). Call it under ``torch.no_grad()``."""
    try:
        with torch.no_grad():
            return torch.jit.optimize_for_inference(torch.jit.script(module.eval()))
    except Exception:
        return module


def frozen_encoder_policy_kwargs(encoder_dir: str | os.PathLike[str], passthrough: int = 0,
                                 **extra: Any) -> dict[str, Any]:
    """``policy_kwargs`` for an SB3 policy using :class:`FrozenEncoderExtractor` on ``encoder_dir`` (with
    ``passthrough`` trailing entries joined to the code); ``extra`` entries (e.g. ``net_arch``) are merged in."""
    fx: dict[str, Any] = {"encoder_dir": str(encoder_dir)}
    if passthrough:
        fx["passthrough"] = int(passthrough)
    return {
        "features_extractor_class": FrozenEncoderExtractor,
        "features_extractor_kwargs": fx,
        **extra,
    }
