"""Variational autoencoder (torch): Gaussian posterior q(z|x) = N(mu(x), diag exp(logvar(x))), prior N(0, I).

Loss per sample (minimised; the negative ELBO up to a constant), averaged over the minibatch:

    recon + beta * KL(q(z|x) || N(0, I))
    recon = 0.5 * sum_d (x_d - x̂_d)^2      (recon_reduction="sum": unit-variance Gaussian decoder, z-scored units)
          = mean_d (x_d - x̂_d)^2            (recon_reduction="mean")
    KL    = 0.5 * sum_j (exp(logvar_j) + mu_j^2 - 1 - logvar_j)

Training decodes ``z = mu + exp(logvar / 2) * eps``, ``eps ~ N(0, I)`` (reparameterisation). At inference the
code is the posterior mean ``mu`` (``encode``), and validation losses/metrics also decode ``mu``.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import torch
from torch import nn

from musclewalk.encoders.ae import TorchEncoder
from musclewalk.encoders.base import as_observations
from musclewalk.encoders.config import VAEConfig, layer_widths
from musclewalk.encoders.nets import mlp


def kl_to_standard_normal(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, diag exp(logvar)) || N(0, I)) per sample: (n, Z), (n, Z) -> (n,) nats."""
    return 0.5 * torch.sum(torch.exp(logvar) + mu * mu - 1.0 - logvar, dim=-1)


def vae_loss(
    x: torch.Tensor,
    x_hat: torch.Tensor,
    mu: torch.Tensor,
    logvar: torch.Tensor,
    beta: float = 1.0,
    recon_reduction: str = "sum",
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(loss, recon, kl), each the batch mean of the per-sample terms in the module docstring.

    Args:
        x, x_hat: (n, I) z-scored data and reconstruction.
        mu, logvar: (n, Z) posterior mean and log-variance.
    """
    sq = (x_hat - x) ** 2
    if recon_reduction == "sum":
        recon = 0.5 * sq.sum(dim=-1)
    elif recon_reduction == "mean":
        recon = sq.mean(dim=-1)
    else:
        raise ValueError(f"recon_reduction must be 'sum' or 'mean', got {recon_reduction!r}")
    kl = kl_to_standard_normal(mu, logvar)
    return (recon + beta * kl).mean(), recon.mean(), kl.mean()


class GaussianEncoder(nn.Module):
    """z-scored (n, I) -> (mu (n, Z), logvar (n, Z)): an activated MLP trunk and two linear heads."""

    def __init__(self, trunk: nn.Sequential, width: int, latent_dim: int) -> None:
        super().__init__()
        self.trunk = trunk
        self.mu = nn.Linear(width, latent_dim)
        self.logvar = nn.Linear(width, latent_dim)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.trunk(x)
        return self.mu(h), self.logvar(h)


class VAEEncoder(TorchEncoder):
    """Variational autoencoder; ``encode`` returns the posterior mean, ``encode_distribution`` (mu, logvar)."""

    kind = "vae"
    config_class = VAEConfig
    config: VAEConfig

    def _build(self, input_dim: int) -> nn.ModuleDict:
        cfg = self.config
        widths = layer_widths(input_dim, cfg.latent_dim, cfg.n_layers)
        trunk = mlp([input_dim, *widths[:-1]], cfg.activation, activate_last=True)
        return nn.ModuleDict(
            {
                "encoder": GaussianEncoder(trunk, widths[-2], cfg.latent_dim),
                "decoder": mlp([*reversed(widths), input_dim], cfg.activation),
            }
        )

    def _loss(self, model: nn.ModuleDict, x: torch.Tensor, *, sample: bool) -> tuple[torch.Tensor, dict[str, Any]]:
        mu, logvar = model["encoder"](x)
        z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu) if sample else mu
        x_hat = model["decoder"](z)
        loss, recon, kl = vae_loss(x, x_hat, mu, logvar, self.config.beta, self.config.recon_reduction)
        return loss, {"recon": recon, "kl": kl, "mse": nn.functional.mse_loss(x_hat, x)}

    def _code_net(self) -> nn.Module:
        enc = cast(GaussianEncoder, self._require_model()["encoder"])
        return nn.Sequential(*enc.trunk, enc.mu)

    def encode_distribution(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior of raw observations (n, I): (mu (n, Z), logvar (n, Z)) float32."""
        enc = self._require_model()["encoder"]
        Xn = torch.from_numpy(self.normalise(as_observations(X, "X", self.input_dim)))
        with torch.inference_mode():
            mu, logvar = enc(Xn)
        return mu.numpy(), logvar.numpy()
