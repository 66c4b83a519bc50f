"""Typed configurations of the phase-1 encoders and the layer-width rule of the study.

One frozen dataclass per encoder kind. Defaults follow the study: a 66-dimensional code, 6 layers whose widths
shrink geometrically from the input size to the code size, ELU activations, AdamW with learning rate 1e-3,
750 epochs, and beta = 1 for the VAE.

Layer-width rule (:func:`layer_widths`): with input size ``I``, code size ``Z`` and ``N`` layers,

    n_i = Z * (I / Z) ** ((N - i) / (N - 1)),   i = 1 .. N,

rounded half-up to the nearest integer, so ``n_1 = I`` and ``n_N = Z`` exactly. For I = 296, Z = 66, N = 6 this
gives ``[296, 219, 162, 120, 89, 66]``.

How the widths become ``torch.nn.Linear`` modules (``widths = [n_1, ..., n_N]``):

* AE encoder: ``Linear(I, n_1), Linear(n_1, n_2), ..., Linear(n_{N-1}, n_N)`` -- N linear modules, the first
  one a full-width ``I -> I`` hidden layer; an activation follows every module except the last (the code is
  linear).
* decoder (AE and VAE): the mirror image, ``Linear(n_N, n_{N-1}), ..., Linear(n_2, n_1), Linear(n_1, I)`` -- N
  linear modules, activation after every module except the last (the reconstruction is linear, in z-scored
  units).
* VAE encoder: the AE encoder's first N-1 modules, each followed by the activation, then two heads
  ``Linear(n_{N-1}, Z)`` for the posterior mean and log-variance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any, Literal

from musclewalk.configs import dataclass_from_dict

Activation = Literal["elu", "relu"]
ReconReduction = Literal["sum", "mean"]
SvdSolver = Literal["auto", "full", "covariance_eigh", "arpack", "randomized"]

#: Standard deviations below this are treated as constant columns (see ``Standardiser`` in ``base``).
DEFAULT_STD_FLOOR = 1e-6


def layer_widths(input_dim: int, latent_dim: int, n_layers: int) -> list[int]:
    """Widths ``[n_1, ..., n_N]`` of the study's geometric encoder, ``n_1 = input_dim``, ``n_N = latent_dim``.

    ``n_i = Z * (I/Z) ** ((N - i) / (N - 1))`` rounded half-up (``floor(x + 0.5)``); the two ends are exact.

    >>> layer_widths(296, 66, 6)
    [296, 219, 162, 120, 89, 66]
    """
    if input_dim < 1 or latent_dim < 1:
        raise ValueError(f"input_dim and latent_dim must be positive, got {input_dim} and {latent_dim}")
    if n_layers < 2:
        raise ValueError(f"n_layers must be >= 2 (the rule needs distinct first and last layers), got {n_layers}")
    ratio = input_dim / latent_dim
    widths = [
        int(math.floor(latent_dim * ratio ** ((n_layers - i) / (n_layers - 1)) + 0.5)) for i in range(1, n_layers + 1)
    ]
    widths[0], widths[-1] = input_dim, latent_dim
    return widths


def _check_common(cfg: Any) -> None:
    if cfg.latent_dim < 1:
        raise ValueError(f"latent_dim must be >= 1, got {cfg.latent_dim}")
    if not cfg.std_floor > 0:
        raise ValueError(f"std_floor must be > 0, got {cfg.std_floor}")


@dataclass(frozen=True)
class _NetConfig:
    """Fields shared by the two neural encoders (see :class:`AEConfig`)."""

    latent_dim: int = 66
    n_layers: int = 6
    activation: Activation = "elu"
    lr: float = 1e-3
    weight_decay: float = 1e-2
    epochs: int = 750
    batch_size: int = 256
    seed: int = 0
    std_floor: float = DEFAULT_STD_FLOOR
    device: str = "cpu"
    restore_best: bool = True

    def __post_init__(self) -> None:
        _check_common(self)
        if self.n_layers < 2:
            raise ValueError(f"n_layers must be >= 2, got {self.n_layers}")
        if self.activation not in ("elu", "relu"):
            raise ValueError(f"activation must be 'elu' or 'relu', got {self.activation!r}")
        if not self.lr > 0 or self.weight_decay < 0:
            raise ValueError(f"need lr > 0 and weight_decay >= 0, got {self.lr} and {self.weight_decay}")
        if self.epochs < 0 or self.batch_size < 1:
            raise ValueError(f"need epochs >= 0 and batch_size >= 1, got {self.epochs} and {self.batch_size}")


@dataclass(frozen=True)
class AEConfig(_NetConfig):
    """Undercomplete autoencoder trained on mean squared error in z-scored units.

    Attributes:
        latent_dim: code size Z (66).
        n_layers: N, layers per encoder/decoder half (6); widths from :func:`layer_widths`.
        activation: ``"elu"`` (default: smooth, no dead units) or ``"relu"``.
        lr: AdamW learning rate (1e-3).
        weight_decay: AdamW decoupled weight decay (1e-2, torch's default).
        epochs: passes over the training set (750).
        batch_size: minibatch size (256); the last, smaller batch of an epoch is kept.
        seed: seeds weight init, shuffling and (VAE) reparameterisation noise.
        std_floor: columns whose training std is below this are only centred (std set to 1).
        device: torch device used for training; the fitted encoder always lives on the CPU.
        restore_best: with validation data, end with the weights of the epoch of lowest validation loss
            (early stopping without stopping; ``history["best_epoch"]``). The study's 750 epochs overfit the
            small datasets a 2-core machine collects: measured on 30k reference-policy observations, train MSE
            0.012 and test MSE 0.20 at the last epoch.
    """


@dataclass(frozen=True)
class VAEConfig(_NetConfig):
    """Variational autoencoder; same fields as :class:`AEConfig` plus the ELBO settings.

    Attributes:
        beta: weight of KL(q(z|x) || N(0, I)) in the loss (1.0: the plain ELBO).
        recon_reduction: ``"sum"`` (default): reconstruction term ``0.5 * sum_d (x_d - x̂_d)^2``, the negative
            Gaussian log-likelihood with unit variance in z-scored units (constant dropped), i.e. the true ELBO;
            ``"mean"``: ``mean_d (x_d - x̂_d)^2`` instead, which weights the KL term about I/2 times more.
    """

    beta: float = 1.0
    recon_reduction: ReconReduction = "sum"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.beta < 0:
            raise ValueError(f"beta must be >= 0, got {self.beta}")
        if self.recon_reduction not in ("sum", "mean"):
            raise ValueError(f"recon_reduction must be 'sum' or 'mean', got {self.recon_reduction!r}")


@dataclass(frozen=True)
class PCAConfig:
    """Principal component analysis of the z-scored observations (scikit-learn ``PCA``).

    Attributes:
        latent_dim: number of components (66).
        whiten: scale codes to unit variance (False: codes are projections, in z-scored units).
        svd_solver: scikit-learn solver; ``"covariance_eigh"`` (default) is exact, deterministic and needs only
            an I x I covariance, which suits many samples of few (296) dimensions.
        seed: ``random_state`` (used only by the randomized/arpack solvers).
        std_floor: as in :class:`AEConfig`.
    """

    latent_dim: int = 66
    whiten: bool = False
    svd_solver: SvdSolver = "covariance_eigh"
    seed: int = 0
    std_floor: float = DEFAULT_STD_FLOOR

    def __post_init__(self) -> None:
        _check_common(self)


EncoderConfig = AEConfig | VAEConfig | PCAConfig


def config_to_dict(cfg: EncoderConfig) -> dict[str, Any]:
    """JSON-ready dict of a config."""
    return asdict(cfg)


def config_from_dict(cls: type[EncoderConfig], data: Mapping[str, Any]) -> EncoderConfig:
    """Rebuild ``cls`` from :func:`config_to_dict` output; unknown keys are an error
    (:func:`musclewalk.configs.dataclass_from_dict`)."""
    return dataclass_from_dict(cls, data, hint=" (an artifact written by a newer musclewalk?)")
