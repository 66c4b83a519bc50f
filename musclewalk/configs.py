"""Typed config dataclasses on the command line and on disk.

One dataclass per job is the single source of its defaults and of its CLI help (cleanrl style):
:func:`add_dataclass_arguments` exposes every field as ``--field-name``; :func:`dataclass_from_namespace`
builds the instance back; :func:`save_config` writes the resolved config next to an artifact.

Reading files back is checked at the boundary: :func:`read_json_object` and :func:`read_npz_arrays` turn a
missing, truncated or malformed file into a FileNotFoundError / ValueError naming the file and what was expected.

The atomic writers (:func:`atomic_write_json` and the rest) live in :mod:`musclewalk.atomic_io`; they are
re-exported here for compatibility.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import types
import typing
import zipfile
import zlib
from pathlib import Path
from typing import Any, TypeVar

from musclewalk.atomic_io import (  # noqa: F401  (re-exported for compatibility; their home is atomic_io)
    atomic_path,
    atomic_write,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    default_mode,
)

T = TypeVar("T")


def _field_type(cls: type, f: dataclasses.Field[Any]) -> Any:
    hints = typing.get_type_hints(cls)
    return hints.get(f.name, str)


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _parse_none(conv: Any) -> Any:
    def parse(text: str) -> Any:
        return None if text.lower() in ("none", "null", "") else conv(text)

    parse.__name__ = getattr(conv, "__name__", "value")
    return parse


def add_dataclass_arguments(parser: argparse.ArgumentParser, cls: type, *, skip: tuple[str, ...] = (),
                            prefix: str = "") -> None:
    """Add ``--{prefix}{field-name}`` for every field of dataclass ``cls`` (defaults and help from it).

    Booleans become ``--x`` / ``--no-x``; tuples take several values; ``X | None`` accepts ``none``.
    Defaults are stored as ``argparse.SUPPRESS`` so that only the options given on the command line reach
    :func:`dataclass_from_namespace` (and can override a config file).
    """
    for f in dataclasses.fields(cls):
        if f.name in skip or not f.init:
            continue
        tp, optional = _unwrap_optional(_field_type(cls, f))
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)  # type: ignore[misc]
        flag = f"--{prefix}{f.name.replace('_', '-')}"
        help_ = f.metadata.get("help", "")
        help_ = f"{help_} (default: {default})" if help_ else f"(default: {default})"
        dest = f"{prefix}{f.name}".replace("-", "_")
        if tp is bool:
            parser.add_argument(flag, dest=dest, action=argparse.BooleanOptionalAction, default=argparse.SUPPRESS,
                                help=help_)
        elif typing.get_origin(tp) is tuple:
            args = typing.get_args(tp)
            conv = args[0] if args else str
            parser.add_argument(flag, dest=dest, nargs="*", type=conv, default=argparse.SUPPRESS, help=help_)
        else:
            conv = tp if tp in (int, float, str) else str
            parser.add_argument(flag, dest=dest, type=_parse_none(conv) if optional else conv,
                                default=argparse.SUPPRESS, help=help_)


def dataclass_from_namespace(cls: type[T], ns: argparse.Namespace, base: T | None = None, prefix: str = "") -> T:
    """Instance of ``cls`` from ``base`` (or the defaults) updated with the fields given in ``ns``."""
    values = dataclasses.asdict(base) if base is not None else {}  # type: ignore[call-overload]
    given = vars(ns)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        key = f"{prefix}{f.name}"
        if key in given:
            v = given[key]
            values[f.name] = tuple(v) if isinstance(v, list) else v
    return cls(**values)


def check_finite_nonnegative(obj: object, names: tuple[str, ...]) -> None:
    """Raise ``ValueError`` naming the first field of ``names`` on ``obj`` that is not a finite number >= 0
    (a config's weights and scales)."""
    import math

    for f in names:
        v = getattr(obj, f)
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{f} must be finite and >= 0, got {v!r}")


def read_json_object(path: str | os.PathLike[str], what: str = "config file") -> dict[str, Any]:
    """A JSON file's top-level object (``what`` names the kind of file in the messages).

    Raises:
        FileNotFoundError: ``path`` does not exist (or is a directory).
        ValueError: it cannot be read, is not UTF-8 text, not valid JSON (a truncated file included) or its top
            level is not an object; the message names the file and what was expected.
    """
    path = Path(path)
    if path.is_dir():
        raise FileNotFoundError(f"{what} {path} is a directory, expected a JSON file")
    if not path.is_file():
        raise FileNotFoundError(f"{what} {path} does not exist")
    try:
        raw = json.loads(path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what}: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a JSON text file (expected UTF-8 JSON): {exc}") from exc
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from exc
    except RecursionError as exc:
        raise ValueError(f"{path}: not valid JSON: nested too deeply") from exc
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: the {what} must hold a JSON object ({{...}}), got a JSON {type(raw).__name__}")
    return raw


#: What reading a damaged .npz (or an arbitrary file taken for one) raises inside numpy and zipfile.
_NPZ_ERRORS: tuple[type[BaseException], ...] = (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile,
                                                 zlib.error)


def read_npz_arrays(path: str | os.PathLike[str], names: tuple[str, ...], expected: str) -> dict[str, Any]:
    """The arrays ``names`` of the ``.npz`` file at ``path``, read in full, without unpickling anything.

    Raises:
        FileNotFoundError: ``path`` is missing.
        ValueError: it is truncated or not an .npz, a member is corrupt, or one of ``names`` is missing; the
            message names the file and ``expected`` (a description of the file's content).
    """
    import numpy as np

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing (expected {expected})")
    try:
        obj = np.load(path, allow_pickle=False)
    except _NPZ_ERRORS as exc:
        raise ValueError(f"{path}: not a readable .npz file (expected {expected}): {exc}") from exc
    if not isinstance(obj, np.lib.npyio.NpzFile):
        raise ValueError(f"{path}: holds a single array, not an .npz archive (expected {expected})")
    with obj as f:
        missing = [k for k in names if k not in f.files]
        if missing:
            raise ValueError(f"{path}: array(s) {missing} missing (it has {sorted(f.files)}; expected {expected})")
        try:
            return {k: np.asarray(f[k]) for k in names}
        except _NPZ_ERRORS as exc:
            raise ValueError(f"{path}: array data is corrupt or truncated (expected {expected}): {exc}") from exc


def load_config(cls: type[T], path: str | os.PathLike[str]) -> T:
    """Read a JSON config for dataclass ``cls``; unknown keys are an error naming them and the file."""
    path = Path(path)
    raw = read_json_object(path)
    names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(raw) - names)
    if unknown:
        raise ValueError(f"{path}: unknown field(s) {unknown} for {cls.__name__}; valid: {sorted(names)}")
    hints = typing.get_type_hints(cls)
    for k, v in list(raw.items()):
        if isinstance(v, list) and typing.get_origin(_unwrap_optional(hints.get(k))[0]) is tuple:
            raw[k] = tuple(v)
    try:
        return cls(**raw)
    except TypeError as exc:  # a value of the wrong type, met by a check in __post_init__
        raise ValueError(f"{path}: a field has a value of the wrong type for {cls.__name__}: {exc}") from exc
    except ValueError as exc:  # a value out of range: say which file it came from
        raise ValueError(f"{path}: {exc}") from exc


def save_config(config: Any, path: str | os.PathLike[str]) -> Path:
    """Write the resolved config (a dataclass) as JSON, atomically."""
    return atomic_write_json(path, dataclasses.asdict(config))
