"""Reconstruction error of the encoders, as reported in the study (Table 4.1: test MSE mean +/- std).

All errors are in z-scored units: each observation dimension is divided by its training standard deviation
before the squared error is taken, so dimensions with different physical units (rad, m/s, N, ...) weigh alike
and an error of 1.0 per dimension is as bad as predicting the training mean.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from musclewalk.encoders.base import Encoder


def per_sample_mse(x: np.ndarray, x_hat: np.ndarray) -> np.ndarray:
    """Mean over dimensions of the squared error of each sample.

    Args:
        x: (n, I) z-scored observations.
        x_hat: (n, I) their reconstructions, z-scored.

    Returns:
        (n,) float64, z-scored units squared.
    """
    x = np.asarray(x)
    x_hat = np.asarray(x_hat)
    if x.shape != x_hat.shape or x.ndim != 2:
        raise ValueError(f"need two (n, I) arrays of the same shape, got {x.shape} and {x_hat.shape}")
    d = x.astype(np.float64) - x_hat.astype(np.float64)
    return np.mean(d * d, axis=1)


@dataclass(frozen=True)
class ReconstructionStats:
    """Mean and (population, ddof=0) standard deviation over samples of the per-sample MSE, and the count."""

    mean: float
    std: float
    n: int

    @classmethod
    def from_errors(cls, errors: np.ndarray) -> ReconstructionStats:
        """Summarise (n,) per-sample errors (see :func:`per_sample_mse`)."""
        e = np.asarray(errors, dtype=np.float64)
        if e.ndim != 1 or len(e) == 0:
            raise ValueError(f"need a non-empty 1-D array of per-sample errors, got shape {e.shape}")
        return cls(mean=float(e.mean()), std=float(e.std()), n=int(len(e)))

    def as_dict(self) -> dict[str, float]:
        """``{"mse_mean": ..., "mse_std": ..., "n": ...}`` for artifact.json."""
        return {"mse_mean": self.mean, "mse_std": self.std, "n": self.n}

    def __str__(self) -> str:
        return f"{self.mean:.4g} ± {self.std:.4g} (n={self.n})"


def reconstruction_stats(encoder: Encoder, X: np.ndarray) -> ReconstructionStats:
    """Per-sample reconstruction MSE of raw observations ``X`` (n, I) through ``encoder``, z-scored units."""
    return ReconstructionStats.from_errors(encoder.reconstruction_errors(X))
