"""Undercomplete autoencoder (torch), trained on mean squared reconstruction error in z-scored units.

Architecture: see :mod:`musclewalk.encoders.config` (``layer_widths`` and how widths map to ``nn.Linear``).
Training: AdamW, minibatches drawn by a seeded permutation each epoch; weight init, shuffling and any sampling
noise are seeded from ``config.seed`` inside a forked RNG (the caller's global torch RNG is left untouched),
with ``torch.use_deterministic_algorithms(True, warn_only=True)`` switched on for the duration of ``fit``.
On the CPU two fits with the same seed, data and thread count give identical weights.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from musclewalk.encoders.base import Encoder, EpochCallback
from musclewalk.encoders.config import AEConfig, VAEConfig, layer_widths
from musclewalk.encoders.nets import mlp

logger = logging.getLogger(__name__)

_EVAL_CHUNK = 8192


class TorchEncoder(Encoder):
    """Shared training loop of the neural encoders; subclasses define the networks and the loss."""

    config: AEConfig | VAEConfig
    weights_file = "weights.pt"
    weights_format = "a torch state_dict of the encoder and decoder written by torch.save"

    def __init__(self, config: Any = None, **kwargs: Any) -> None:
        super().__init__(config, **kwargs)
        self.model: nn.ModuleDict | None = None

    # -- subclass hooks ---------------------------------------------------------------------------------

    def _build(self, input_dim: int) -> nn.ModuleDict:
        """Fresh, randomly initialised networks (uses the global torch RNG)."""
        raise NotImplementedError

    def _loss(self, model: nn.ModuleDict, x: torch.Tensor, *, sample: bool) -> tuple[torch.Tensor, dict[str, Any]]:
        """(batch-mean loss, extra batch-mean terms) for z-scored ``x`` (b, I); ``sample`` False = deterministic."""
        raise NotImplementedError

    # -- training ---------------------------------------------------------------------------------------

    def _fit_normalised(self, Xn: np.ndarray, Xn_val: np.ndarray | None, callback: EpochCallback | None) -> None:
        cfg = self.config
        device = torch.device(cfg.device)
        fork_devices = [device.index or 0] if device.type == "cuda" else []
        prev_det = torch.are_deterministic_algorithms_enabled()
        prev_warn = torch.is_deterministic_algorithms_warn_only_enabled()
        with torch.random.fork_rng(devices=fork_devices):
            torch.manual_seed(cfg.seed)
            torch.use_deterministic_algorithms(True, warn_only=True)
            try:
                model = self._build(Xn.shape[1]).to(device)
                self._train(model, Xn, Xn_val, device, callback)
            finally:
                torch.use_deterministic_algorithms(prev_det, warn_only=prev_warn)
        self.model = model.to("cpu").eval()

    def _train(
        self,
        model: nn.ModuleDict,
        Xn: np.ndarray,
        Xn_val: np.ndarray | None,
        device: torch.device,
        callback: EpochCallback | None,
    ) -> None:
        cfg = self.config
        opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        gen = torch.Generator().manual_seed(cfg.seed)
        X = torch.from_numpy(Xn).to(device)
        Xv = None if Xn_val is None else torch.from_numpy(Xn_val).to(device)
        n, bs = len(X), cfg.batch_size
        history: dict[str, list[float]] = {}
        self.history = history
        best: tuple[float, int, dict[str, torch.Tensor]] | None = None
        for epoch in range(cfg.epochs):
            model.train()
            perm = torch.randperm(n, generator=gen).to(device)
            sums: dict[str, torch.Tensor] = {}
            for s in range(0, n, bs):
                xb = X[perm[s : s + bs]]
                loss, parts = self._loss(model, xb, sample=True)
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                for k, v in {"loss": loss, **parts}.items():
                    sums[k] = sums.get(k, 0.0) + v.detach() * len(xb)
            logs = {f"train_{k}": float(v) / n for k, v in sums.items()}
            if Xv is not None:
                logs.update({f"val_{k}": v for k, v in self._evaluate_loss(model, Xv).items()})
            if not math.isfinite(logs["train_loss"]):
                raise FloatingPointError(f"{self.kind} training diverged at epoch {epoch} (loss {logs['train_loss']})")
            for k, v in logs.items():
                history.setdefault(k, []).append(v)
            if Xv is not None and cfg.restore_best and (best is None or logs["val_loss"] < best[0]):
                best = (logs["val_loss"], epoch, {k: v.detach().clone() for k, v in model.state_dict().items()})
            logger.info(
                "%s epoch %d/%d %s", self.kind, epoch + 1, cfg.epochs, " ".join(f"{k}={v:.5g}" for k, v in logs.items())
            )
            if callback is not None and callback(epoch, logs):
                logger.info("%s training stopped by callback after epoch %d", self.kind, epoch + 1)
                break
        if best is not None:
            model.load_state_dict(best[2])
            history["best_epoch"] = [float(best[1])]
            logger.info("%s: restored the weights of epoch %d (lowest validation loss)", self.kind, best[1] + 1)

    def _evaluate_loss(self, model: nn.ModuleDict, X: torch.Tensor) -> dict[str, float]:
        model.eval()
        sums: dict[str, float] = {}
        with torch.no_grad():
            for s in range(0, len(X), _EVAL_CHUNK):
                xb = X[s : s + _EVAL_CHUNK]
                loss, parts = self._loss(model, xb, sample=False)
                for k, v in {"loss": loss, **parts}.items():
                    sums[k] = sums.get(k, 0.0) + float(v) * len(xb)
        return {k: v / len(X) for k, v in sums.items()}

    # -- weights ----------------------------------------------------------------------------------------

    def _require_model(self) -> nn.ModuleDict:
        if self.model is None:
            raise RuntimeError(f"{type(self).__name__} is not fitted; call fit() or load()")
        return self.model

    def _recon_net(self) -> nn.Module:
        return self._require_model()["decoder"]

    def _save_weights(self, directory: Path) -> None:
        torch.save(self._require_model().state_dict(), directory / self.weights_file)

    def _load_weights(self, directory: Path) -> None:
        with torch.random.fork_rng(devices=[]):
            model = self._build(self.input_dim)
        state = torch.load(directory / self.weights_file, map_location="cpu", weights_only=True)
        if not isinstance(state, dict):
            raise ValueError(f"it holds a {type(state).__name__}, not a state_dict")
        model.load_state_dict(state)  # strict: a missing, extra or differently shaped tensor is an error
        bad = [k for k, v in model.state_dict().items() if v.is_floating_point() and not torch.isfinite(v).all()]
        if bad:
            raise ValueError(f"tensor(s) {bad} hold non-finite values")
        self.model = model.eval()


class AEEncoder(TorchEncoder):
    """Undercomplete autoencoder; loss = mean over batch and dims of ``(x - x̂)^2`` (z-scored units).

    ``model["encoder"]``: z-scored (n, I) -> code (n, Z); ``model["decoder"]``: code -> z-scored (n, I).
    """

    kind = "ae"
    config_class = AEConfig

    def _build(self, input_dim: int) -> nn.ModuleDict:
        cfg = self.config
        widths = layer_widths(input_dim, cfg.latent_dim, cfg.n_layers)
        return nn.ModuleDict(
            {
                "encoder": mlp([input_dim, *widths], cfg.activation),
                "decoder": mlp([*reversed(widths), input_dim], cfg.activation),
            }
        )

    def _loss(self, model: nn.ModuleDict, x: torch.Tensor, *, sample: bool) -> tuple[torch.Tensor, dict[str, Any]]:
        x_hat = model["decoder"](model["encoder"](x))
        return nn.functional.mse_loss(x_hat, x), {}

    def _code_net(self) -> nn.Module:
        return self._require_model()["encoder"]
