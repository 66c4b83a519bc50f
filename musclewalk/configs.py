"""Typed config dataclasses on the command line and on disk.

One dataclass per job is the single source of its defaults and of its CLI help (cleanrl style):
:func:`add_dataclass_arguments` exposes every field as ``--field-name``; :func:`dataclass_from_namespace`
builds the instance back; :func:`save_config` writes the resolved config next to an artifact.

Reading files back is checked at the boundary: :func:`read_json_object` and :func:`read_npz_arrays` turn a
missing, truncated or malformed file into a FileNotFoundError / ValueError naming the file and what was expected,
and :func:`dataclass_from_dict` (on :func:`reject_unknown_keys`) is the one way a dict (JSON, keyword arguments)
becomes a config dataclass: an unknown key is an error naming the source and the keys, a JSON list a tuple.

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
from collections.abc import Iterable, Mapping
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
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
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


def is_cycle_fraction(v: Any) -> bool:
    """``v`` is a gait-cycle phase: a finite number in [0, 1) (``WalkConfig.init_phase``, ``CollectConfig``'s)."""
    import math

    return isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v < 1.0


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


def require_same_settings(path: str | os.PathLike[str], old: Mapping[str, Any], new: Mapping[str, Any], *,
                          field: str, existing: str, this: str) -> None:
    """A resume must agree with what it continues: raise ValueError naming the first key of ``new`` that ``old``
    (the settings recorded at ``path``) holds with another value, ``"PATH: FIELD 'k' is OLD in EXISTING, THIS has
    NEW; use the same settings to resume, or another --out"``. Keys ``old`` lacks are accepted."""
    for k, v in new.items():
        if k in old and old[k] != v:
            raise ValueError(f"{path}: {field} {k!r} is {old[k]!r} in {existing}, {this} has {v!r}; "
                             f"use the same settings to resume, or another --out")


def reject_unknown_keys(raw: Mapping[str, Any], valid: Iterable[str], what: str, source: str | None = None, *,
                        error: type[Exception] = ValueError, hint: str = "") -> None:
    """Raise ``error`` if ``raw`` has a key outside ``valid``: ``"SOURCE: unknown WHAT field(s) [...]; valid:
    [...]"`` (``source`` left out when None, ``hint`` appended), for a dict that is split across several
    dataclasses; one dataclass: :func:`dataclass_from_dict`."""
    names = set(valid)
    unknown = sorted(set(raw) - names)
    if unknown:
        prefix = f"{source}: " if source else ""
        raise error(f"{prefix}unknown {what} field(s) {unknown}; valid: {sorted(names)}{hint}")


def _type_mismatch(tp: Any, v: Any) -> str | None:
    """What a value of annotation ``tp`` must be when ``v`` is not one (``"an integer"``), else None. Checked:
    bool, int, float (an int is one), str, ``X | None``, ``tuple[X, ...]`` (a list or tuple) and dict / Mapping
    (string keys); any other annotation passes."""
    import numbers

    tp, optional = _unwrap_optional(tp)
    if v is None:
        return None if optional else _type_mismatch(tp, _NOT_A_VALUE)
    origin = typing.get_origin(tp)
    if tp is bool:
        return None if isinstance(v, bool) else "true or false"
    if tp is int:
        return "an integer" if isinstance(v, bool) or not isinstance(v, numbers.Integral) else None
    if tp is float:
        return "a number" if isinstance(v, bool) or not isinstance(v, numbers.Real) else None
    if tp is str:
        return None if isinstance(v, str) else "a string"
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(v, (list, tuple)):
            return "a list"
        if len(args) == 2 and args[1] is Ellipsis:
            bad = next((m for m in (_type_mismatch(args[0], x) for x in v) if m is not None), None)
            return None if bad is None else f"a list of which every entry is {bad}"
        return None
    if tp in (dict, Mapping) or origin in (dict, Mapping):
        if not isinstance(v, Mapping) or not all(isinstance(k, str) for k in v):
            return "a JSON object"
    return None


#: A value no annotation accepts (what :func:`_type_mismatch` describes a type with).
_NOT_A_VALUE = object()


def check_field_types(cls: type, values: Mapping[str, Any]) -> None:
    """Raise ``TypeError("NAME must be ..., got VALUE")`` for the first of ``values`` (init fields of dataclass
    ``cls``, as JSON gives them) whose value does not have the field's annotated type (:func:`_type_mismatch`):
    a string where a number belongs, ``"no"`` for a boolean."""
    hints = typing.get_type_hints(cls)
    for k, v in values.items():
        if k in hints:
            want = _type_mismatch(hints[k], v)
            if want is not None:
                raise TypeError(f"{k} must be {want}, got {v!r}")


def dataclass_from_dict(cls: type[T], raw: Mapping[str, Any], source: str | None = None, *,
                        error: type[Exception] = ValueError, hint: str = "") -> T:
    """``cls(**raw)`` for the dataclass ``cls``, from a JSON object or keyword arguments.

    A key that is not an init field of ``cls`` is ``error`` (ValueError; TypeError where the dict is keyword
    arguments) naming ``source``, the unknown keys and the valid fields (:func:`reject_unknown_keys`). A list given
    for a tuple field (``tuple[...]``, optional or not) becomes a tuple: JSON has no tuples. With a ``source`` (a
    file), every value is first checked against its field's annotated type (:func:`check_field_types`), and that
    TypeError, or a TypeError or ValueError raised by ``cls`` itself (its ``__post_init__`` checks), becomes a
    ValueError naming it; without, they pass through unchanged.
    """
    names = [f.name for f in dataclasses.fields(cls) if f.init]  # type: ignore[arg-type]
    reject_unknown_keys(raw, names, cls.__name__, source, error=error, hint=hint)
    hints = typing.get_type_hints(cls)
    values = {k: tuple(v) if isinstance(v, list) and typing.get_origin(_unwrap_optional(hints.get(k))[0]) is tuple
              else v for k, v in raw.items()}
    if source is None:
        return cls(**values)
    try:
        check_field_types(cls, values)
        return cls(**values)
    except TypeError as exc:  # a value of the wrong type, met by a check in __post_init__
        raise ValueError(f"{source}: a field has a value of the wrong type for {cls.__name__}: {exc}") from exc
    except ValueError as exc:  # a value out of range: say where it came from
        raise ValueError(f"{source}: {exc}") from exc


def load_config(cls: type[T], path: str | os.PathLike[str]) -> T:
    """Read a JSON config for dataclass ``cls`` (:func:`dataclass_from_dict`): unknown keys, and values of the
    wrong type or out of range, are errors naming the file."""
    return dataclass_from_dict(cls, read_json_object(path), str(path))


def save_config(config: Any, path: str | os.PathLike[str]) -> Path:
    """Write the resolved config (a dataclass) as JSON, atomically."""
    return atomic_write_json(path, dataclasses.asdict(config))


def json_object_arg(text: str) -> dict[str, Any]:
    """An argparse ``type`` for options that take a JSON object on the command line (``--env-kwargs``)."""
    try:
        v = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON: {exc}") from exc
    if not isinstance(v, dict):
        raise argparse.ArgumentTypeError("must be a JSON object, e.g. '{\"init\": \"reference\"}'")
    return v
