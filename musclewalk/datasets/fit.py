"""``see fit``: pre-process a dataset, fit an encoder on its training split and store the artifact with the
test reconstruction error and the pre-processing record.

The artifact is the encoders package's (:meth:`musclewalk.encoders.Encoder.save`); this module adds to its
``metrics``: ``"test"`` (reconstruction MSE mean / std / n on the held-out test episodes, z-scored units, from
:meth:`Encoder.evaluate`) and ``"preprocessing"`` (:attr:`Preprocessed.record` plus the dataset's path, env id
and row count).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from musclewalk.configs import check_field_types, read_json_object, reject_unknown_keys
from musclewalk.datasets.collect import Dataset, load_dataset
from musclewalk.datasets.preprocess import PreprocessConfig, Preprocessed, preprocess


def encoder_config_fields(kind: str) -> set[str]:
    """Field names of the config dataclass of encoder ``kind``."""
    from musclewalk.encoders import encoder_class

    return {f.name for f in dataclasses.fields(encoder_class(kind).config_class)}


def read_fit_config(path: str | os.PathLike[str], kind: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split a flat JSON config file into (encoder config fields of ``kind``, :class:`PreprocessConfig` fields).

    A missing file, bad JSON, a non-object, unknown keys or a value of the wrong type are errors naming the
    file (the values' ranges are checked once the command-line options are merged in).
    """
    from musclewalk.encoders import encoder_class

    p = Path(path)
    raw = read_json_object(p)
    enc_names = encoder_config_fields(kind)
    pre_names = {f.name for f in dataclasses.fields(PreprocessConfig)}
    reject_unknown_keys(raw, enc_names | pre_names, f"--kind {kind} encoder or pre-processing", str(p))
    enc, pre = {k: v for k, v in raw.items() if k in enc_names}, {k: v for k, v in raw.items() if k in pre_names}
    for cls, values in ((encoder_class(kind).config_class, enc), (PreprocessConfig, pre)):
        try:
            check_field_types(cls, values)
            cls(**values)
        except TypeError as exc:  # e.g. a string where a number belongs, met by a range check
            raise ValueError(f"{p}: a field has a value of the wrong type for {cls.__name__}: {exc}") from exc
        except ValueError:
            pass  # out of range on its own; judged with the command-line options merged in
    return enc, pre


def prepare(dataset: Dataset, pre: PreprocessConfig) -> Preprocessed:
    """Pre-process a loaded dataset; the record also names the dataset."""
    pp = preprocess(dataset.observations, dataset.episode, dataset.step, pre, dataset.layout)
    pp.record["dataset"] = {"path": str(dataset.path.resolve()), "env_id": dataset.env_id, "rows": len(dataset),
                            "policy": dataset.meta.get("policy", {}).get("kind")}
    return pp


def fit_encoder(kind: str, data: str | os.PathLike[str], out: str | os.PathLike[str],
                encoder_config: Mapping[str, Any] | None = None, pre: PreprocessConfig | None = None,
                progress: bool = True) -> Any:
    """Fit an encoder of ``kind`` on dataset ``data`` and save the artifact at ``out``.

    Args:
        kind: "ae", "vae" or "pca".
        data: dataset directory (:func:`musclewalk.datasets.collect.collect`).
        out: artifact directory (written atomically).
        encoder_config: fields of the kind's config dataclass (missing ones take the defaults).
        pre: pre-processing settings (default :class:`PreprocessConfig`).
        progress: tqdm bar over epochs (neural kinds).

    Returns:
        the fitted :class:`~musclewalk.encoders.Encoder`; ``metrics["test"]`` holds the test MSE.
    """
    from musclewalk.encoders import make_encoder

    pre = pre or PreprocessConfig()
    ds = load_dataset(data)
    pp = prepare(ds, pre)
    enc = make_encoder(kind, dict(encoder_config or {}), layout=ds.layout, env_id=ds.env_id)
    callback = None
    bar = None
    epochs = int(getattr(enc.config, "epochs", 0))
    if progress and epochs > 0:
        from tqdm.auto import tqdm

        bar = tqdm(total=epochs, unit="epoch", desc=f"see fit {kind}")

        def callback(epoch: int, logs: dict[str, float]) -> None:
            bar.update(1)
            bar.set_postfix({k: f"{v:.4g}" for k, v in logs.items()})

    try:
        enc.fit(pp.train.X, pp.val.X if len(pp.val.X) else None, callback=callback)
    finally:
        if bar is not None:
            bar.close()
    enc.evaluate(pp.test.X, "test")
    enc.metrics["preprocessing"] = pp.record
    enc.save(out)
    return enc
