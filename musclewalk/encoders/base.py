"""The one interface of the phase-1 encoders: z-scoring, batch encode/decode, and the saved artifact.

Shapes: ``I`` = observation size (296 for Walk3D), ``Z`` = code size (``latent_dim``), ``n`` = batch size.

Normalisation. ``fit`` computes per-dimension z-score statistics of the training set (mean and population std,
in the observation's own units) and stores them with the encoder. Every method taking observations takes RAW
observations and z-scores them internally. Dimensions whose training std is below ``config.std_floor`` (1e-6)
are constant for the data at hand: their std is replaced by 1, so they are only centred -- a floor of 1e-6
itself would turn float noise in such a column into huge inputs at test time.

Decoding. ``decode`` / ``reconstruct`` return z-scored reconstructions by default (``raw=False``), the units the
study reports reconstruction MSE in; ``raw=True`` maps them back to observation units.

Artifact. ``save(dir)`` writes a directory, atomically (built in a hidden temporary sibling, then renamed into
place, so an interrupted save or training run never leaves a half-written artifact at ``dir``)::

    dir/artifact.json        kind, config, layout, env_id, input_dim, latent_dim, versions, metrics, history
    dir/normalisation.npz    mean (I,), std (I,) float32, raw units; floor; constant (I,) bool
    dir/weights.pt | pca.joblib

Loading. ``load_encoder(dir, expected_layout=..., expected_input_dim=...)`` (:mod:`musclewalk.encoders.registry`,
which knows the kinds and dispatches on artifact.json's ``kind``; :meth:`Encoder.from_artifact` is the part
common to all kinds) raises :class:`EncoderMismatchError` when the artifact was fitted on another observation
layout or size. Layout blocks are compared on name, start, stop and units, and on per-element ``labels`` when
both layouts carry them (the env's ``ObservationLayout`` does; the comparison is
:func:`musclewalk.envs.layout.check_compatible`). Every file is checked where it is read: a missing one is a
FileNotFoundError, a truncated, garbled or inconsistent one (bad JSON, a field of the wrong type, arrays of the
wrong shape, weights that do not fit the recorded config) a ValueError; both name the file and what was expected
(:func:`read_artifact_meta`, :meth:`Standardiser.load`).
"""

from __future__ import annotations

import abc
import datetime as _dt
import json
import logging
import os
import warnings
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar, cast

import numpy as np
import torch
from torch import nn

from musclewalk.atomic_io import atomic_write_dir
from musclewalk.configs import read_json_object, read_npz_arrays
from musclewalk.encoders.config import EncoderConfig, config_from_dict, config_to_dict
from musclewalk.encoders.metrics import ReconstructionStats, per_sample_mse
from musclewalk.encoders.nets import Standardise, freeze
from musclewalk.envs.layout import (
    LayoutDicts,
    LayoutLike,
    LayoutMismatchError,
    canonical_layout,
    check_compatible,
    layout_size,
)

logger = logging.getLogger(__name__)

ARTIFACT_FILE = "artifact.json"
NORMALISATION_FILE = "normalisation.npz"
ARTIFACT_FORMAT = 1
_CHUNK = 65536

EpochCallback = Callable[[int, dict[str, float]], "bool | None"]
"""``callback(epoch, logs)`` after each epoch (0-based); returning True stops training early."""

E = TypeVar("E", bound="Encoder")


class EncoderMismatchError(LayoutMismatchError):
    """An encoder artifact does not match the observations it is asked to encode (layout or size)."""


# ------------------------------------------------------------------------------------------ normalisation


@dataclass(frozen=True)
class Standardiser:
    """Per-dimension z-scoring ``(x - mean) / std``.

    Attributes:
        mean: (I,) float32, training mean, raw units.
        std: (I,) float32, training population std, raw units; 1.0 where ``constant``.
        floor: stds below this were declared constant.
        constant: (I,) bool, dimensions whose training std was below ``floor`` (only centred).
    """

    mean: np.ndarray
    std: np.ndarray
    floor: float
    constant: np.ndarray

    @classmethod
    def fit(cls, X: np.ndarray, floor: float) -> Standardiser:
        """Statistics of raw observations ``X`` (n, I), accumulated in float64."""
        mean = cast(np.ndarray, np.mean(X, axis=0, dtype=np.float64))  # X is 2-D: an array
        std = np.std(X, axis=0, dtype=np.float64)
        constant = std < floor
        std = np.where(constant, 1.0, std)
        return cls(mean.astype(np.float32), std.astype(np.float32), float(floor), constant)

    @property
    def size(self) -> int:
        return int(self.mean.shape[0])

    def apply(self, X: np.ndarray) -> np.ndarray:
        """Raw (n, I) -> z-scored (n, I) float32."""
        return ((np.asarray(X, dtype=np.float32) - self.mean) / self.std).astype(np.float32, copy=False)

    def invert(self, Xn: np.ndarray) -> np.ndarray:
        """Z-scored (n, I) -> raw units (n, I) float32."""
        return (np.asarray(Xn, dtype=np.float32) * self.std + self.mean).astype(np.float32, copy=False)

    def module(self) -> Standardise:
        """The same map as a torch module (buffers, no parameters)."""
        return Standardise(self.mean, self.std)

    def save(self, path: Path) -> None:
        np.savez(path, mean=self.mean, std=self.std, floor=np.float64(self.floor), constant=self.constant)

    @classmethod
    def load(cls, path: Path, size: int | None = None) -> Standardiser:
        """Read a file written by :meth:`save`; with ``size``, the arrays must have that length.

        Raises:
            FileNotFoundError: ``path`` is missing.
            ValueError: it is not such a file (truncated, not an .npz, arrays missing, of the wrong shape or
                dtype, non-finite, or a std <= 0); the message names the file and what was expected.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"encoder normalisation file {path} is missing")
        expected = f"an encoder normalisation .npz: {_NORMALISATION_EXPECTED}"
        arrays = read_npz_arrays(path, _NORMALISATION_ARRAYS, expected)
        mean, std, floor, constant = (arrays[k] for k in _NORMALISATION_ARRAYS)
        n = size if size is not None else (mean.shape[0] if mean.ndim == 1 else -1)
        for name, a in (("mean", mean), ("std", std), ("constant", constant)):
            if a.shape != (n,):
                want = f"({n},), the input_dim of artifact.json" if size is not None else "(I,)"
                raise ValueError(f"{path}: array {name!r} has shape {a.shape}, expected {want} ({expected})")
        if floor.shape != ():
            raise ValueError(f"{path}: array 'floor' has shape {floor.shape}, expected a scalar ({expected})")
        for name, a in (("mean", mean), ("std", std), ("floor", floor)):
            if a.dtype.kind not in "fiu":
                raise ValueError(f"{path}: array {name!r} has dtype {a.dtype}, expected numbers ({expected})")
            if not np.isfinite(a).all():
                raise ValueError(f"{path}: array {name!r} holds {int((~np.isfinite(a)).sum())} non-finite values")
        if constant.dtype.kind not in "biu":
            raise ValueError(f"{path}: array 'constant' has dtype {constant.dtype}, expected bool ({expected})")
        if not (std > 0).all() or not float(floor) > 0:
            raise ValueError(f"{path}: arrays 'std' and 'floor' must be > 0")
        return cls(mean.astype(np.float32), std.astype(np.float32), float(floor), constant.astype(bool))


_NORMALISATION_ARRAYS = ("mean", "std", "floor", "constant")
_NORMALISATION_EXPECTED = "mean (I,) and std (I,) float, floor scalar, constant (I,) bool"


# ------------------------------------------------------------------------------------------------ helpers


def as_observations(X: Any, name: str, n_cols: int | None = None) -> np.ndarray:
    """``X`` as a C-contiguous float32 (n, n_cols) array, or a ValueError naming ``name``."""
    arr = np.ascontiguousarray(X, dtype=np.float32)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D (n, dim) batch, got shape {arr.shape}")
    if n_cols is not None and arr.shape[1] != n_cols:
        raise EncoderMismatchError(f"{name} has {arr.shape[1]} columns, the encoder expects {n_cols}")
    return arr


def _run(net: nn.Module, arr: np.ndarray) -> np.ndarray:
    """Apply a CPU float32 module to an (n, d) float32 array in chunks, without autograd."""
    with torch.inference_mode():
        if len(arr) <= _CHUNK:
            return net(torch.from_numpy(arr)).numpy()
        return np.concatenate([net(torch.from_numpy(arr[s : s + _CHUNK])).numpy() for s in range(0, len(arr), _CHUNK)])


def _is_encoder_artifact(path: Path) -> bool:
    return (path / ARTIFACT_FILE).is_file()


def _package_version() -> str | None:
    import musclewalk

    return getattr(musclewalk, "__version__", None)


# ----------------------------------------------------------------------------------------------- artifact


def read_artifact_meta(directory: str | os.PathLike[str], kinds: Collection[str] | None = None) -> dict[str, Any]:
    """``artifact.json`` of the encoder artifact at ``directory``, checked field by field.

    It must be a JSON object of format :data:`ARTIFACT_FORMAT` with a ``kind`` (one of ``kinds``, e.g.
    :data:`musclewalk.encoders.registry.ENCODER_KINDS`; None: any non-empty string), a positive integer
    ``input_dim``, a ``config`` object, and, where present, an integer ``latent_dim``, a list ``layout`` and
    objects ``metrics``, ``history`` and ``files``.

    Raises:
        FileNotFoundError: ``directory`` or its artifact.json is missing.
        ValueError: artifact.json is truncated, not JSON, or a field is missing or of the wrong type; the message
            names the file and the field.
    """
    directory = Path(directory)
    path = directory / ARTIFACT_FILE
    if not path.is_file():
        where = "no such directory" if not directory.is_dir() else f"{path} is missing"
        raise FileNotFoundError(f"no encoder artifact at {directory}: {where}")
    meta = read_json_object(path, "encoder artifact file")
    if meta.get("format") != ARTIFACT_FORMAT:
        raise ValueError(f"{path}: unsupported artifact format {meta.get('format')!r}, expected {ARTIFACT_FORMAT}")
    kind = meta.get("kind")
    if kinds is not None and kind not in kinds:
        raise ValueError(f"{path}: field 'kind' is {kind!r}, expected one of {sorted(kinds)}")
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"{path}: field 'kind' is {kind!r}, expected an encoder kind (a string)")
    for key in ("input_dim", "latent_dim"):
        v = meta.get(key)
        if (key == "input_dim" or v is not None) and (not isinstance(v, int) or isinstance(v, bool) or v < 1):
            raise ValueError(f"{path}: field {key!r} is {v!r}, expected a positive integer")
    types_ = {"config": (dict, False), "layout": (list, True), "metrics": (dict, True), "history": (dict, True),
              "files": (dict, True), "env_id": (str, True)}
    for key, (tp, optional) in types_.items():
        v = meta.get(key)
        if not (isinstance(v, tp) or (optional and v is None)):
            raise ValueError(f"{path}: field {key!r} is {type(v).__name__ if v is not None else 'missing'}, "
                             f"expected a JSON {'object' if tp is dict else 'list' if tp is list else 'string'}")
    return meta


# ------------------------------------------------------------------------------------------------ encoder


class Encoder(abc.ABC):
    """Common interface of all phase-1 encoders (AE, VAE, PCA).

    Construct with a config (``None``: the kind's defaults), optionally the observation ``layout`` (list of
    blocks) and ``env_id`` they came from; both are recorded in the artifact and checked on load.

    Subclasses implement :meth:`_fit_normalised`, :meth:`_code_net`, :meth:`_recon_net`, :meth:`_save_weights`
    and :meth:`_load_weights`; everything else (z-scoring, batching, artifact, checks) lives here.
    """

    kind: ClassVar[str]
    config_class: ClassVar[type[EncoderConfig]]
    weights_file: ClassVar[str]
    #: What ``weights_file`` holds, for error messages.
    weights_format: ClassVar[str] = "the weights written by save()"

    def __init__(
        self,
        config: EncoderConfig | None = None,
        *,
        layout: LayoutLike | None = None,
        env_id: str | None = None,
    ) -> None:
        config = self.config_class() if config is None else config
        if type(config) is not self.config_class:
            raise TypeError(f"{type(self).__name__} needs a {self.config_class.__name__}, got {type(config).__name__}")
        self.config: EncoderConfig = config
        self.layout: LayoutDicts | None = None if layout is None else canonical_layout(layout)
        self.env_id = env_id
        self.standardiser: Standardiser | None = None
        self.history: dict[str, list[float]] = {}
        self.metrics: dict[str, Any] = {}
        self._input_dim: int | None = None
        self._pipeline: nn.Module | None = None
        self._decoder: nn.Module | None = None

    # -- sizes ------------------------------------------------------------------------------------------

    @property
    def latent_dim(self) -> int:
        """Code size Z."""
        return int(self.config.latent_dim)

    @property
    def input_dim(self) -> int:
        """Observation size I (known once fitted or loaded)."""
        if self._input_dim is None:
            raise RuntimeError(f"{type(self).__name__} is not fitted")
        return self._input_dim

    @property
    def is_fitted(self) -> bool:
        return self._input_dim is not None

    def _require_fitted(self) -> Standardiser:
        if self.standardiser is None or self._input_dim is None:
            raise RuntimeError(f"{type(self).__name__} is not fitted; call fit() or load()")
        return self.standardiser

    # -- subclass hooks ---------------------------------------------------------------------------------

    @abc.abstractmethod
    def _fit_normalised(self, Xn: np.ndarray, Xn_val: np.ndarray | None, callback: EpochCallback | None) -> None:
        """Fit on z-scored float32 data (n, I); set ``self.history``."""

    @abc.abstractmethod
    def _code_net(self) -> nn.Module:
        """Module mapping z-scored (n, I) to codes (n, Z)."""

    @abc.abstractmethod
    def _recon_net(self) -> nn.Module:
        """Module mapping codes (n, Z) to z-scored reconstructions (n, I)."""

    @abc.abstractmethod
    def _save_weights(self, directory: Path) -> None:
        """Write the fitted weights into ``directory / self.weights_file``."""

    @abc.abstractmethod
    def _load_weights(self, directory: Path) -> None:
        """Read the weights written by :meth:`_save_weights` (config and input_dim are already set)."""

    # -- fitting ----------------------------------------------------------------------------------------

    def fit(
        self: E, X_train: np.ndarray, X_val: np.ndarray | None = None, *, callback: EpochCallback | None = None
    ) -> E:
        """Fit z-score statistics and the encoder on raw observations.

        Args:
            X_train: (n, I) raw observations.
            X_val: optional (m, I) held-out observations: per-epoch validation loss and final metrics.
            callback: ``callback(epoch, logs) -> bool | None`` after every epoch (neural kinds); True stops.

        Returns:
            self. ``self.metrics["train"]`` (and ``["val"]``) hold reconstruction MSE mean/std, z-scored units.
        """
        X = as_observations(X_train, "X_train")
        n, dim = X.shape
        if self.layout is not None and layout_size(self.layout) != dim:
            raise EncoderMismatchError(
                f"layout describes {layout_size(self.layout)} dims but X_train has {dim} columns"
            )
        if self.latent_dim > dim:
            raise ValueError(f"latent_dim {self.latent_dim} exceeds the input size {dim} (encoders are undercomplete)")
        if not np.isfinite(X).all():
            raise ValueError("X_train contains NaN or infinite values")
        Xv = None
        if X_val is not None:
            Xv = as_observations(X_val, "X_val", dim)
            if not np.isfinite(Xv).all():
                raise ValueError("X_val contains NaN or infinite values")
        st = Standardiser.fit(X, self.config.std_floor)
        if st.constant.any():
            logger.info("%d of %d observation dims are constant in the training set", int(st.constant.sum()), dim)
        self.standardiser, self._input_dim = st, dim
        self._pipeline = self._decoder = None
        self.history, self.metrics = {}, {}
        Xn = st.apply(X)
        Xvn = None if Xv is None else st.apply(Xv)
        self._fit_normalised(Xn, Xvn, callback)
        self._pipeline = self._decoder = None
        self.metrics["train"] = ReconstructionStats.from_errors(self._errors_normalised(Xn)).as_dict()
        if Xvn is not None:
            self.metrics["val"] = ReconstructionStats.from_errors(self._errors_normalised(Xvn)).as_dict()
        return self

    # -- inference --------------------------------------------------------------------------------------

    def torch_module(self) -> nn.Module:
        """Frozen CPU float32 module raw (n, I) -> codes (n, Z): z-scoring then the code network.

        No parameter requires grad, it stays in eval mode, and it contains no ``nn.Linear`` (see
        :class:`~musclewalk.encoders.nets.FrozenLinear`). A new copy on every call.
        """
        st = self._require_fitted()
        return freeze(nn.Sequential(st.module(), self._code_net()))

    def _encoder_pipeline(self) -> nn.Module:
        if self._pipeline is None:
            self._pipeline = self.torch_module()
        return self._pipeline

    def _decoder_net(self) -> nn.Module:
        if self._decoder is None:
            self._require_fitted()
            self._decoder = freeze(self._recon_net())
        return self._decoder

    def normalise(self, X: np.ndarray) -> np.ndarray:
        """Raw (n, I) -> z-scored (n, I) float32."""
        return self._require_fitted().apply(as_observations(X, "X", self.input_dim))

    def denormalise(self, Xn: np.ndarray) -> np.ndarray:
        """Z-scored (n, I) -> raw (n, I) float32."""
        return self._require_fitted().invert(as_observations(Xn, "Xn", self.input_dim))

    def encode(self, X: np.ndarray) -> np.ndarray:
        """Codes of raw observations: (n, I) -> (n, Z) float32. VAE: the posterior mean."""
        self._require_fitted()
        return _run(self._encoder_pipeline(), as_observations(X, "X", self.input_dim))

    def decode(self, Z: np.ndarray, *, raw: bool = False) -> np.ndarray:
        """Reconstructions of codes: (n, Z) -> (n, I) float32, z-scored (default) or raw units (``raw=True``)."""
        st = self._require_fitted()
        Xn = _run(self._decoder_net(), as_observations(Z, "Z", self.latent_dim))
        return st.invert(Xn) if raw else Xn

    def reconstruct(self, X: np.ndarray, *, raw: bool = False) -> np.ndarray:
        """``decode(encode(X))``: raw (n, I) -> (n, I) float32, z-scored (default) or raw units."""
        return self.decode(self.encode(X), raw=raw)

    def _errors_normalised(self, Xn: np.ndarray) -> np.ndarray:
        code = _run(freeze(self._code_net()), Xn)
        return per_sample_mse(Xn, _run(self._decoder_net(), code))

    def reconstruction_errors(self, X: np.ndarray) -> np.ndarray:
        """Per-sample reconstruction MSE of raw observations (n, I) -> (n,) float64, z-scored units."""
        return per_sample_mse(self.normalise(X), self.reconstruct(X))

    def evaluate(self, X: np.ndarray, split: str = "test") -> ReconstructionStats:
        """Reconstruction MSE mean/std on raw ``X`` (n, I); recorded in ``metrics[split]`` (saved with the
        artifact by a later :meth:`save`)."""
        stats = ReconstructionStats.from_errors(self.reconstruction_errors(X))
        self.metrics[split] = stats.as_dict()
        return stats

    # -- artifact ---------------------------------------------------------------------------------------

    def artifact_metadata(self) -> dict[str, Any]:
        """The content of artifact.json."""
        import sklearn

        return {
            "format": ARTIFACT_FORMAT,
            "kind": self.kind,
            "config": config_to_dict(self.config),
            "layout": self.layout,
            "env_id": self.env_id,
            "input_dim": self.input_dim,
            "latent_dim": self.latent_dim,
            "package_version": _package_version(),
            "versions": {"torch": torch.__version__, "sklearn": sklearn.__version__, "numpy": np.__version__},
            "files": {"weights": self.weights_file, "normalisation": NORMALISATION_FILE},
            "metrics": self.metrics,
            "history": self.history,
            "saved_at": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        }

    def save(self, directory: str | os.PathLike[str]) -> Path:
        """Write the artifact directory atomically (see module docstring); returns its path."""
        st = self._require_fitted()
        meta = self.artifact_metadata()

        def write(tmp: Path) -> None:
            self._save_weights(tmp)
            st.save(tmp / NORMALISATION_FILE)
            (tmp / ARTIFACT_FILE).write_text(json.dumps(meta, indent=1) + "\n")

        return atomic_write_dir(Path(directory), write, replaceable=_is_encoder_artifact, what="an encoder artifact")

    @classmethod
    def from_artifact(
        cls: type[E],
        directory: str | os.PathLike[str],
        meta: Mapping[str, Any],
        expected_layout: LayoutLike | None = None,
        expected_input_dim: int | None = None,
    ) -> E:
        """An encoder of this class from the artifact at ``directory`` whose checked artifact.json is ``meta``
        (:func:`read_artifact_meta`; its ``kind`` must be this class's): the half of loading common to all kinds,
        the other half (reading artifact.json, choosing the class) being
        :func:`musclewalk.encoders.registry.load_encoder`'s, which most callers want instead.

        Raises :class:`EncoderMismatchError` if ``expected_layout`` (list of blocks) or ``expected_input_dim`` do
        not match what the encoder was fitted on, before any weights are read. A missing file is a
        FileNotFoundError, a damaged or inconsistent one (artifact.json, normalisation.npz or the weights; see
        :meth:`Standardiser.load`) a ValueError naming it.
        Note: PCA weights are a joblib pickle; load only artifacts you trust.
        """
        directory = Path(directory)
        meta_path = directory / ARTIFACT_FILE
        if meta.get("kind") != cls.kind:
            raise TypeError(f"{directory} holds a {meta.get('kind')!r} encoder, not {cls.kind!r}")
        try:
            layout = None if meta.get("layout") is None else canonical_layout(meta["layout"])
        except ValueError as exc:
            raise ValueError(f"{meta_path}: field 'layout' is not an observation layout: {exc}") from exc
        input_dim = int(meta["input_dim"])
        try:
            check_compatible(f"encoder at {directory}", layout, input_dim, expected_layout, expected_input_dim)
        except LayoutMismatchError as exc:
            raise EncoderMismatchError(str(exc)) from None
        try:
            config = config_from_dict(cls.config_class, meta["config"])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{meta_path}: field 'config' is not a valid {cls.config_class.__name__}: "
                             f"{exc}") from exc
        if meta.get("latent_dim") is not None and int(meta["latent_dim"]) != int(config.latent_dim):
            raise ValueError(f"{meta_path}: field 'latent_dim' is {meta['latent_dim']}, but field 'config' has "
                             f"latent_dim {config.latent_dim}")
        if layout is not None and layout_size(layout) != input_dim:
            raise ValueError(f"{meta_path}: field 'layout' covers {layout_size(layout)} dims, field 'input_dim' is "
                             f"{input_dim}")
        files = meta.get("files") or {}
        for key, name in (("weights", cls.weights_file), ("normalisation", NORMALISATION_FILE)):
            if files.get(key, name) != name:
                raise ValueError(f"{meta_path}: field 'files.{key}' is {files[key]!r}, a {meta['kind']!r} artifact "
                                 f"stores it in {name!r}")
        enc = cls(config, layout=layout, env_id=meta.get("env_id"))
        st = Standardiser.load(directory / NORMALISATION_FILE, size=input_dim)
        enc.standardiser, enc._input_dim = st, input_dim
        enc.history = meta.get("history") or {}
        enc.metrics = meta.get("metrics") or {}
        weights = directory / cls.weights_file
        if not weights.is_file():
            raise FileNotFoundError(f"encoder weights file {weights} is missing ({meta['kind']!r} artifact at "
                                    f"{directory})")
        try:
            enc._load_weights(directory)
        except Exception as exc:  # torch.load / joblib.load of a damaged file raise whatever their unpickler meets
            raise ValueError(f"{weights}: not a valid weights file of this {meta['kind']!r} artifact (expected "
                             f"{cls.weights_format} for a {input_dim} -> {enc.latent_dim} encoder): "
                             f"{type(exc).__name__}: {exc}") from exc
        return enc

    @classmethod
    def load(
        cls,
        directory: str | os.PathLike[str],
        expected_layout: LayoutLike | None = None,
        expected_input_dim: int | None = None,
    ) -> Encoder:
        """Deprecated: use :func:`musclewalk.encoders.load_encoder` (``kind=`` to require a kind).

        Kept as a thin alias: called on ``Encoder`` it returns whichever kind the artifact holds; on a subclass,
        the artifact must be of that kind (or of a subclass's), else a TypeError. The kinds it knows are the
        encoder classes defined (importing :mod:`musclewalk.encoders` defines them all), so this module does not
        depend on the registry.
        """
        warnings.warn("Encoder.load is deprecated; use musclewalk.encoders.load_encoder", DeprecationWarning,
                      stacklevel=2)
        directory = Path(directory)
        meta = read_artifact_meta(directory, _defined_kinds(Encoder))  # type: ignore[type-abstract]
        target = _defined_kinds(cls).get(meta["kind"])
        if target is None:
            raise TypeError(f"{directory} holds a {meta['kind']!r} encoder, not {cls.kind!r}")
        return target.from_artifact(directory, meta, expected_layout, expected_input_dim)

    def __repr__(self) -> str:
        size = f"{self._input_dim}->{self.latent_dim}" if self.is_fitted else f"?->{self.latent_dim}, unfitted"
        return f"{type(self).__name__}({size}, env_id={self.env_id!r})"


def _defined_kinds(cls: type[Encoder]) -> dict[str, type[Encoder]]:
    """``kind -> class`` of ``cls`` and its subclasses defined so far that are not abstract."""
    out: dict[str, type[Encoder]] = {}
    todo = [cls]
    while todo:
        c = todo.pop()
        if not getattr(c, "__abstractmethods__", None) and isinstance(getattr(c, "kind", None), str):
            out.setdefault(c.kind, c)
        todo.extend(c.__subclasses__())
    return out
