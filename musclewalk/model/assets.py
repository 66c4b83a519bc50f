"""Locations of the committed model files and a loader for them."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco

#: ``assets/musculoskeletal`` in the source tree (override with ``MUSCLEWALK_ASSETS``).
ASSETS_DIR = Path(os.environ.get("MUSCLEWALK_ASSETS", Path(__file__).resolve().parents[2] / "assets"))
MUSCULOSKELETAL_DIR = ASSETS_DIR / "musculoskeletal"
SOURCE_DIR = MUSCULOSKELETAL_DIR / "source"
#: OpenSim 4.6 passive drop of gait14dof22musc from its default pose (used by the demo and the tests)
PASSIVE_DROP_CSV = MUSCULOSKELETAL_DIR / "opensim_reference" / "gait14dof22musc_passive_drop.csv"

#: model name -> (committed MJCF, OpenSim source it is built from)
MODELS: dict[str, tuple[Path, Path]] = {
    "gait14dof22musc": (MUSCULOSKELETAL_DIR / "gait14dof22musc.xml",
                        SOURCE_DIR / "gait14dof22musc_20170320.osim"),
    "gait14dof22musc_planar": (MUSCULOSKELETAL_DIR / "gait14dof22musc_planar.xml",
                               SOURCE_DIR / "gait14dof22musc_planar_20170320.osim"),
}


def model_path(name: str = "gait14dof22musc") -> Path:
    """Path of a committed MJCF model by name (see :data:`MODELS`)."""
    if name not in MODELS:
        raise KeyError(f"unknown model {name!r}; known: {sorted(MODELS)}")
    path = MODELS[name][0]
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing; rebuild it with `musclewalk model build`")
    return path


def resolve_model(name_or_path: str | Path = "gait14dof22musc") -> Path:
    """The MJCF file of a committed model name, or ``name_or_path`` itself when it is an ``.xml`` path."""
    p = Path(name_or_path)
    return p if p.suffix == ".xml" else model_path(str(name_or_path))


def _existing(path: Path) -> Path:
    if not path.is_file():
        raise FileNotFoundError(f"MJCF model {path} {'is a folder' if path.is_dir() else 'does not exist'}")
    return path


def load_model(name_or_path: str | Path = "gait14dof22musc") -> mujoco.MjModel:
    """Load a committed model by name, or any MJCF file by path (a file MuJoCo cannot read or compile is a
    ValueError naming it)."""
    path = _existing(resolve_model(name_or_path))
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ValueError(f"{path}: not a loadable MJCF model: {exc}") from exc


def load_spec(name_or_path: str | Path = "gait14dof22musc") -> mujoco.MjSpec:
    """The editable spec of a committed model by name, or of any MJCF file by path (a file MuJoCo cannot parse is
    a ValueError naming it)."""
    path = _existing(resolve_model(name_or_path))
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise ValueError(f"{path}: not a readable MJCF model: {exc}") from exc
