"""Atomic file and folder writes: a reader (or a resumed run) never sees a partial file.

Every writer builds its output under a hidden temporary name next to the destination (``.<name>.<random>.tmp``
for a file, ``.<name>.tmp-<random>`` for a folder), gives it the permissions a plain ``open``/``mkdir`` would,
and renames it into place with :func:`os.replace`. A writer killed with -9 leaves at most such a hidden
temporary, which the next write of the same destination removes.

- :func:`atomic_path`: a temporary file name, for writers that want a path (``np.savez``, a renderer).
- :func:`atomic_write`: a temporary binary file object, fsynced before the rename; :func:`atomic_write_bytes`,
  :func:`atomic_write_text` and :func:`atomic_write_json` on top of it.
- :func:`atomic_write_dir`: a whole folder, built by a callback in a temporary sibling folder.
"""

from __future__ import annotations

import contextlib
import dataclasses
import glob
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, BinaryIO


def default_mode(path: str | os.PathLike[str], directory: bool = False) -> None:
    """Give ``path`` the permissions a plain ``open``/``mkdir`` would (0o666 / 0o777 less the umask):
    ``tempfile.mkstemp``/``mkdtemp`` create 0o600 / 0o700, which would leave artifacts unreadable to others."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, (0o777 if directory else 0o666) & ~mask)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = ".tmp", mode: int | None = None) -> Iterator[Path]:
    """Yield a temporary file name in ``path``'s folder (hidden, ending in ``suffix``) for a writer that wants
    a file name; on success it gets permissions ``mode`` (None: a plain ``open``'s) and is renamed onto
    ``path``, on error it is removed. A reader (or a resumed run) never sees a partial file, and a crash leaves
    at most a hidden temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{glob.escape(path.name)}.*{suffix}"):  # left by a writer killed with -9
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        if mode is None:
            default_mode(tmp)
        else:
            os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> Path:
    """Call ``write(f)`` on a temporary file next to ``path``, fsync it and rename it onto ``path``
    (:func:`atomic_path`)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        write(f)
        f.flush()
        os.fsync(f.fileno())
    return Path(path)


def remove_temp_files(folder: str | os.PathLike[str], suffix: str = ".tmp") -> list[Path]:
    """Delete the hidden temporary files (``.<name>.<random><suffix>``) that writers of :func:`atomic_path`
    killed mid-write left in ``folder``; returns them. (Each writer also removes its own stale ones.)"""
    d = Path(folder)
    gone = list(d.glob(f".*{suffix}")) if d.is_dir() else []
    for p in gone:
        p.unlink(missing_ok=True)
    return gone


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """:func:`atomic_write` of ``data``."""
    return atomic_write(path, lambda f: f.write(data))


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """:func:`atomic_write` of ``text``, UTF-8 encoded."""
    return atomic_write_bytes(path, text.encode())


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """:func:`atomic_write_text` of ``obj`` as indented JSON with a final newline; dataclasses, paths and arrays
    (anything with ``tolist()``) are written as dicts, strings and lists."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=_json_default) + "\n")


def _json_default(o: Any) -> Any:
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return dataclasses.asdict(o)
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "tolist"):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _recover_interrupted_dir(path: Path) -> None:
    """Clean up after an :func:`atomic_write_dir` of ``path`` killed with -9: its hidden ``.<name>.tmp-*``
    folders are removed, and an old folder moved aside (``.<name>.old-*/artifact``) is put back if ``path``
    is missing (killed between the two renames), else removed."""
    if not path.parent.is_dir():
        return
    name = glob.escape(path.name)
    for tmp in path.parent.glob(f".{name}.tmp-*"):
        shutil.rmtree(tmp, ignore_errors=True)
    for old in path.parent.glob(f".{name}.old-*"):
        if not path.exists() and (old / "artifact").is_dir():
            os.replace(old / "artifact", path)
        shutil.rmtree(old, ignore_errors=True)


def _fsync_tree(folder: Path) -> None:
    for f in sorted(folder.rglob("*")):
        if f.is_file() and not f.is_symlink():
            with open(f, "rb") as fh:
                os.fsync(fh.fileno())


def atomic_write_dir(path: str | os.PathLike[str], write: Callable[[Path], object], *,
                     replaceable: Callable[[Path], bool] | None = None, what: str = "a replaceable folder") -> Path:
    """Create directory ``path`` by calling ``write(tmp)`` on a hidden sibling folder, then renaming it into place.

    An existing ``path`` is replaced only if it is an empty folder or ``replaceable(path)`` is true (e.g. it holds
    the marker file of the same kind of artifact); anything else is a FileExistsError naming ``what`` the writer
    replaces. It is moved aside first and deleted after the new one is in place. If anything fails or is
    interrupted, the temporary folder is removed and ``path`` is left as it was (or, in the instant between the
    two renames, the old folder survives as ``.<name>.old-*`` next to it, and the next write puts it back).
    The files ``write`` creates are fsynced and the folder gets plain permissions before the rename.
    """
    path = Path(path)
    _recover_interrupted_dir(path)
    if path.exists():
        if not path.is_dir() or (any(path.iterdir()) and not (replaceable is not None and replaceable(path))):
            raise FileExistsError(f"{path} exists and is not {what}; refusing to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
    try:
        write(tmp)
        default_mode(tmp, directory=True)
        _fsync_tree(tmp)
        if path.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.parent))
            os.replace(path, old / "artifact")
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path
