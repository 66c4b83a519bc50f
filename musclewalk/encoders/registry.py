"""Encoder kinds by name: construct with :func:`make_encoder`, load any artifact with :func:`load_encoder`.

This module is the one that knows every kind (:data:`ENCODER_KINDS`) and so the one that dispatches on an
artifact's ``kind``; :mod:`musclewalk.encoders.base` (imported by every kind) does not import it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from musclewalk.encoders.ae import AEEncoder
from musclewalk.encoders.base import Encoder, read_artifact_meta
from musclewalk.encoders.config import EncoderConfig, config_from_dict
from musclewalk.encoders.pca import PCAEncoder
from musclewalk.encoders.vae import VAEEncoder
from musclewalk.envs.layout import LayoutLike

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
    *,
    kind: str | None = None,
) -> Encoder:
    """Load an encoder artifact written by :meth:`Encoder.save`, of whichever kind its artifact.json names (or,
    with ``kind``, only of that kind: another is a TypeError).

    Raises :class:`~musclewalk.encoders.base.EncoderMismatchError` if ``expected_layout`` (list of blocks or an
    ``ObservationLayout``) or ``expected_input_dim`` do not match what the encoder was fitted on, before any
    weights are read. A missing file is a FileNotFoundError, a damaged or inconsistent one (artifact.json,
    normalisation.npz or the weights; see :func:`~musclewalk.encoders.base.read_artifact_meta`,
    :meth:`~musclewalk.encoders.base.Encoder.from_artifact`) a ValueError naming it.
    Note: PCA weights are a joblib pickle; load only artifacts you trust.
    """
    if kind is not None:
        encoder_class(kind)  # an unknown kind asked for is an error of its own
    directory = Path(directory)
    meta = read_artifact_meta(directory, ENCODER_KINDS)
    if kind is not None and meta["kind"] != kind:
        raise TypeError(f"{directory} holds a {meta['kind']!r} encoder, not {kind!r}")
    return encoder_class(meta["kind"]).from_artifact(directory, meta, expected_layout, expected_input_dim)
