"""Encoder kinds by name: construct with :func:`make_encoder`, load any artifact with :func:`load_encoder`."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from musclewalk.encoders.ae import AEEncoder
from musclewalk.encoders.base import Encoder, LayoutLike
from musclewalk.encoders.config import EncoderConfig, config_from_dict
from musclewalk.encoders.pca import PCAEncoder
from musclewalk.encoders.vae import VAEEncoder

ENCODER_KINDS: dict[str, type[Encoder]] = {"ae": AEEncoder, "vae": VAEEncoder, "pca": PCAEncoder}


def encoder_class(kind: str) -> type[Encoder]:
    """The encoder class of ``kind`` ("ae", "vae" or "pca")."""
    try:
        return ENCODER_KINDS[kind]
    except KeyError:
        raise ValueError(f"unknown encoder kind {kind!r}; known: {sorted(ENCODER_KINDS)}") from None


def make_encoder(
    kind: str,
    config: EncoderConfig | Mapping[str, Any] | None = None,
    *,
    layout: LayoutLike | None = None,
    env_id: str | None = None,
) -> Encoder:
    """An unfitted encoder of ``kind``; ``config`` is the kind's config dataclass, a dict of its fields
    (missing fields take the defaults) or None (all defaults)."""
    cls = encoder_class(kind)
    if isinstance(config, Mapping):
        config = config_from_dict(cls.config_class, dict(config))
    return cls(config, layout=layout, env_id=env_id)


def load_encoder(
    directory: str | os.PathLike[str],
    expected_layout: LayoutLike | None = None,
    expected_input_dim: int | None = None,
) -> Encoder:
    """Load an artifact of any kind (dispatching on artifact.json's ``kind``); see :meth:`Encoder.load`."""
    return Encoder.load(directory, expected_layout=expected_layout, expected_input_dim=expected_input_dim)
