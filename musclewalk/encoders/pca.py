"""PCA encoder: scikit-learn ``PCA`` on z-scored observations, behind the common :class:`Encoder` interface.

Codes are ``(x_z - mean_) @ components_.T`` (divided by ``sqrt(explained_variance_)`` when whitening), exactly
scikit-learn's ``transform`` of the z-scored data; decoding is its ``inverse_transform``. Both are exposed as
fixed linear torch modules, so PCA codes go through the same frozen pipeline as the neural encoders.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import joblib
import numpy as np
import torch
from sklearn.decomposition import PCA
from torch import nn

from musclewalk.encoders.base import Encoder, EpochCallback
from musclewalk.encoders.config import PCAConfig
from musclewalk.encoders.nets import FrozenLinear


class PCAEncoder(Encoder):
    """Linear encoder: the first ``latent_dim`` principal components of the z-scored training data."""

    kind = "pca"
    config_class = PCAConfig
    config: PCAConfig
    weights_file = "pca.joblib"
    weights_format = "a fitted scikit-learn PCA written by joblib.dump"

    def __init__(self, config: PCAConfig | None = None, **kwargs: Any) -> None:
        super().__init__(config, **kwargs)
        self.pca: PCA | None = None

    def _fit_normalised(self, Xn: np.ndarray, Xn_val: np.ndarray | None, callback: EpochCallback | None) -> None:
        cfg = self.config
        if len(Xn) < cfg.latent_dim:
            raise ValueError(f"PCA with {cfg.latent_dim} components needs at least as many samples, got {len(Xn)}")
        pca = PCA(n_components=cfg.latent_dim, whiten=cfg.whiten, svd_solver=cfg.svd_solver, random_state=cfg.seed)
        pca.fit(Xn.astype(np.float64))
        self.pca = pca
        self.history = {}
        self.metrics["explained_variance_ratio"] = [float(v) for v in pca.explained_variance_ratio_]

    def _require_pca(self) -> PCA:
        if self.pca is None:
            raise RuntimeError("PCAEncoder is not fitted; call fit() or load()")
        return self.pca

    def _scale(self) -> np.ndarray:
        pca = self._require_pca()
        return np.sqrt(pca.explained_variance_) if self.config.whiten else np.ones(pca.n_components_)

    def _code_net(self) -> nn.Module:
        pca = self._require_pca()
        w = pca.components_ / self._scale()[:, None]  # (Z, I)
        return FrozenLinear(torch.from_numpy(w), torch.from_numpy(-w @ pca.mean_))

    def _recon_net(self) -> nn.Module:
        pca = self._require_pca()
        w = (pca.components_ * self._scale()[:, None]).T  # (I, Z)
        return FrozenLinear(torch.from_numpy(np.ascontiguousarray(w)), torch.from_numpy(pca.mean_))

    def _save_weights(self, directory: Path) -> None:
        joblib.dump(self._require_pca(), directory / self.weights_file)

    def _load_weights(self, directory: Path) -> None:
        pca = joblib.load(directory / self.weights_file)
        if not isinstance(pca, PCA):
            raise ValueError(f"it holds a {type(pca).__name__}, not a scikit-learn PCA")
        z, i = self.latent_dim, self.input_dim
        shapes = {"components_": (z, i), "mean_": (i,), "explained_variance_": (z,)}
        for name, shape in shapes.items():
            a = getattr(pca, name, None)
            if not isinstance(a, np.ndarray) or a.shape != shape:
                got = "missing" if not isinstance(a, np.ndarray) else f"shape {a.shape}"
                raise ValueError(f"PCA.{name} is {got}, expected shape {shape} (artifact.json: input_dim {i}, "
                                 f"latent_dim {z})")
            if not np.isfinite(a).all():
                raise ValueError(f"PCA.{name} holds non-finite values")
        self.pca = pca
