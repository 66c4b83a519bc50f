"""Convert reference walking kinematics to the gait14dof22musc model's coordinates and sign convention.

The target model (OpenSim gait14dof22musc) has 17 coordinates, :data:`GAIT14DOF22MUSC_COORDINATES`, and uses
the gait2392 sign convention: **knee flexion is negative** (``knee_angle_*`` range -120..10 deg). Hip
flexion +, hip adduction +, hip internal rotation + and ankle dorsiflexion + have the same sign in the
gait2392 and Rajagopal 2016 families, so only the knee may need flipping.

:func:`to_gait14dof22musc` keeps ``time`` and the 17 coordinates (in that order), drops all other columns
(``subtalar_angle_*``, ``mtp_angle_*``, ``knee_angle_*_beta``, ``lumbar_bending``, ``lumbar_rotation``,
arm columns), negates ``knee_angle_r/l`` if the source uses the knee-flexion-positive convention, and for
treadmill data adds the belt speed to the forward pelvis translation, ``pelvis_tx += belt_speed * time``
(``time`` as in the file), so the converted reference walks forward over ground at about the belt speed.

Command line (run from the repository root)::

    python -m musclewalk.motion.convert            # regenerate imitation_data/*_gait14dof22musc.mot
    python -m musclewalk.motion.convert --check    # exit 1 if the committed files are out of date
    python -m musclewalk.motion.convert IN.mot OUT.mot [--knee-flexion-positive] [--belt-speed 1.13]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from musclewalk.motion.data import GAIT14DOF22MUSC_COORDINATES, imitation_data_dir
from musclewalk.motion.mot import MotionTable, read_mot, to_degrees, write_mot

__all__ = [
    "DEFAULT_CONVERSIONS",
    "GAIT14DOF22MUSC_COORDINATES",
    "KNEE_RANGE_DEG",
    "Conversion",
    "convert_defaults",
    "convert_file",
    "imitation_data_dir",
    "main",
    "to_gait14dof22musc",
]


KNEE_RANGE_DEG: tuple[float, float] = (-120.0, 10.0)
"""gait14dof22musc ``knee_angle_r/l`` range (deg); flexion is negative."""

#: Tolerance (deg) beyond the knee range before a converted file is rejected as having the wrong knee sign.
_KNEE_SLACK_DEG = 5.0

_WRITE_PRECISION = 8  # digits after the point in the converted files (same as the OpenSim sources)


def to_gait14dof22musc(
    table: MotionTable,
    knee_flexion_positive: bool,
    *,
    belt_speed: float = 0.0,
    name: str | None = None,
) -> MotionTable:
    """Convert a gait2392/Rajagopal-family motion to the gait14dof22musc coordinates and sign convention.

    Args:
        table: source motion (degrees or radians); must contain all of :data:`GAIT14DOF22MUSC_COORDINATES`.
        knee_flexion_positive: True if the source uses the Rajagopal 2016 / LaiArnold convention (knee
            flexion positive); the knee columns are then negated. False for gait2392-convention sources.
        belt_speed: treadmill belt speed (m/s, >= 0). ``pelvis_tx += belt_speed * time`` (``time`` as in
            the file, s) turns treadmill-fixed pelvis translation into over-ground progression. 0 for
            over-ground data.
        name: name of the returned table (default: the source's).

    Returns:
        Table with columns ``("time", *GAIT14DOF22MUSC_COORDINATES)``, in degrees (``inDegrees=yes``),
        knee flexion negative.

    Raises:
        KeyError: a required coordinate is missing.
        ValueError: the converted knee angles leave the model's range -120..10 deg by more than 5 deg
            (most likely a wrong ``knee_flexion_positive``), or ``belt_speed`` is negative / not finite.
    """
    if not np.isfinite(belt_speed) or belt_speed < 0:
        raise ValueError(f"belt_speed must be a finite speed >= 0 m/s, got {belt_speed!r}")
    missing = [c for c in GAIT14DOF22MUSC_COORDINATES if c not in table.columns]
    if missing:
        raise KeyError(f"motion {table.name!r} lacks coordinates {missing}")
    src = to_degrees(table.select(GAIT14DOF22MUSC_COORDINATES))
    data = src.data.copy()
    if knee_flexion_positive:
        for c in ("knee_angle_r", "knee_angle_l"):
            data[:, src.index(c)] *= -1.0
    data[:, src.index("pelvis_tx")] += belt_speed * data[:, 0]
    lo, hi = KNEE_RANGE_DEG
    for c in ("knee_angle_r", "knee_angle_l"):
        k = data[:, src.index(c)]
        if k.min() < lo - _KNEE_SLACK_DEG or k.max() > hi + _KNEE_SLACK_DEG:
            raise ValueError(
                f"converted {c} spans {k.min():.1f}..{k.max():.1f} deg, outside the model range "
                f"{lo}..{hi} deg; "
                f"is knee_flexion_positive={knee_flexion_positive} right for {table.name!r}?"
            )
    return MotionTable(
        src.name if name is None else name,
        src.columns,
        data,
        in_degrees=True,
        header={"version": "1"},
        comments=(
            "Units are S.I. units (second, meters, Newtons, ...)",
            "Angles are in degrees.",
        ),
    )


#: ``--from`` of ``musclewalk motion convert``: the OpenSim gait2392 / Rajagopal 2016 / LaiArnold families, whose
#: coordinate names are gait14dof22musc's (only the knee's sign may differ).
OPENSIM_FAMILY = "opensim"


def detect_knee_flexion_positive(table: MotionTable) -> bool:
    """Whether a walking motion's knee angles are flexion-positive (Rajagopal 2016, LaiArnold) or
    flexion-negative (gait2392, gait14dof22musc), from their range: walking flexes the knee by 50-70 deg.

    Raises:
        KeyError: no ``knee_angle_r`` / ``knee_angle_l`` column.
        ValueError: the range is ambiguous (the knee both flexes and extends by more than 20 deg): give the
            convention explicitly.
    """
    deg = to_degrees(table)
    knees = [c for c in ("knee_angle_r", "knee_angle_l") if c in deg.columns]
    if not knees:
        raise KeyError(f"motion {table.name!r} has no knee_angle_r / knee_angle_l column to detect the knee sign")
    k = np.concatenate([deg.data[:, deg.index(c)] for c in knees])
    lo, hi = float(np.min(k)), float(np.max(k))
    if hi > 20.0 and lo > -20.0:
        return True
    if lo < -20.0 and hi < 20.0:
        return False
    raise ValueError(f"motion {table.name!r}: knee angles span {lo:.1f}..{hi:.1f} deg, so their sign convention "
                     "cannot be told; pass --knee-flexion-positive yes or no")


def remap(table: MotionTable, mapping: dict[str, str], *, fill_missing: bool = False) -> MotionTable:
    """Rename source columns to gait14dof22musc coordinates (``mapping``: target name -> source column; the
    others keep their names) and, with ``fill_missing``, add the coordinates the source lacks as zeros (a
    planar model's frontal-plane coordinates, say).

    Raises:
        KeyError: a mapped source column is not in the table.
    """
    bad = {k: v for k, v in mapping.items() if v not in table.columns}
    if bad:
        raise KeyError(f"motion {table.name!r}: mapped source columns {sorted(bad.values())} are not in the file "
                       f"(columns: {', '.join(table.columns[1:])})")
    if unknown := sorted(set(mapping) - set(GAIT14DOF22MUSC_COORDINATES)):
        raise KeyError(f"mapping targets {unknown} are not gait14dof22musc coordinates "
                       f"({', '.join(GAIT14DOF22MUSC_COORDINATES)})")
    source_of = {c: mapping.get(c, c) for c in GAIT14DOF22MUSC_COORDINATES}
    cols, data = ["time"], [table.data[:, 0]]
    for c, src in source_of.items():
        if src in table.columns:
            cols.append(c)
            data.append(table.data[:, table.index(src)])
        elif fill_missing:
            cols.append(c)
            data.append(np.zeros(table.data.shape[0]))
    return MotionTable(table.name, tuple(cols), np.stack(data, axis=1), in_degrees=table.in_degrees,
                       header=dict(table.header), comments=tuple(table.comments))


def convert_opensim(table: MotionTable, *, mapping: dict[str, str] | None = None,
                    knee_flexion_positive: bool | None = None, belt_speed: float = 0.0,
                    fill_missing: bool = False, name: str | None = None) -> MotionTable:
    """Another OpenSim model's walking motion in gait14dof22musc's coordinates (``musclewalk motion convert
    IN.mot --from opensim|MAPPING.json``): :func:`remap`, the knee convention detected
    (:func:`detect_knee_flexion_positive`) unless given, then :func:`to_gait14dof22musc`."""
    t = remap(table, mapping or {}, fill_missing=fill_missing)
    kfp = detect_knee_flexion_positive(t) if knee_flexion_positive is None else knee_flexion_positive
    return to_gait14dof22musc(t, kfp, belt_speed=belt_speed, name=name)


def read_mapping(spec: str) -> dict[str, str]:
    """``--from``: :data:`OPENSIM_FAMILY` (no renaming) or a JSON file of ``{"gait14dof22musc coordinate":
    "source column"}``.

    Raises:
        ValueError: neither; or a file that is not a JSON object of strings (named).
    """
    if spec == OPENSIM_FAMILY:
        return {}
    from musclewalk.configs import read_json_object

    if not Path(spec).is_file():
        raise ValueError(f"--from {spec!r}: neither {OPENSIM_FAMILY!r} nor a JSON mapping file")
    raw = read_json_object(spec)
    bad = {k: v for k, v in raw.items() if not isinstance(v, str)}
    if bad:
        raise ValueError(f"{spec}: a mapping is target coordinate -> source column name (strings); got {bad}")
    return dict(raw)


@dataclass(frozen=True)
class Conversion:
    """One committed conversion: ``imitation_data/raw/<source>`` -> ``imitation_data/<target>``."""

    source: str
    target: str
    knee_flexion_positive: bool
    belt_speed: float
    description: str


DEFAULT_CONVERSIONS: tuple[Conversion, ...] = (
    Conversion(
        "subject_walk_armless_coordinates.mot",
        "subject_walk_armless_gait14dof22musc.mot",
        knee_flexion_positive=True,
        belt_speed=0.0,
        description="Rajagopal 2016 subject, overground 1.26 m/s; knee sign flipped",
    ),
    Conversion(
        "subject01_walk1_ik.mot",
        "subject01_walk1_gait14dof22musc.mot",
        knee_flexion_positive=False,
        belt_speed=1.13,
        description="OpenSim subject01, treadmill 1.13 m/s; pelvis_tx += 1.13 m/s * time",
    ),
)


def convert_file(
    source: str | os.PathLike[str],
    target: str | os.PathLike[str],
    *,
    knee_flexion_positive: bool,
    belt_speed: float = 0.0,
    name: str | None = None,
) -> MotionTable:
    """Read ``source``, convert with :func:`to_gait14dof22musc`, write ``target`` (atomically); return it."""
    converted = to_gait14dof22musc(
        read_mot(source), knee_flexion_positive, belt_speed=belt_speed, name=name
    )
    write_mot(target, converted, precision=_WRITE_PRECISION)
    return converted


def _name_for(conv: Conversion) -> str:
    return Path(conv.target).stem


def convert_defaults(data_dir: str | os.PathLike[str] | None = None, *, check: bool = False) -> list[Path]:
    """Regenerate the converted files of :data:`DEFAULT_CONVERSIONS` in ``data_dir`` (from ``data_dir/raw``).

    With ``check=True`` nothing is written; returns the targets that are missing or differ from what the
    conversion produces now (empty list: up to date). Otherwise returns the written targets.
    """
    d = Path(data_dir) if data_dir is not None else imitation_data_dir()
    out: list[Path] = []
    for conv in DEFAULT_CONVERSIONS:
        target = d / conv.target
        if check:
            with tempfile.TemporaryDirectory() as tmp:
                fresh = Path(tmp) / conv.target
                convert_file(d / "raw" / conv.source, fresh, knee_flexion_positive=conv.knee_flexion_positive,
                             belt_speed=conv.belt_speed, name=_name_for(conv))
                if not target.is_file() or target.read_bytes() != fresh.read_bytes():
                    out.append(target)
        else:
            convert_file(d / "raw" / conv.source, target, knee_flexion_positive=conv.knee_flexion_positive,
                         belt_speed=conv.belt_speed, name=_name_for(conv))
            out.append(target)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m musclewalk.motion.convert",
        description="Convert OpenSim motions to gait14dof22musc coordinates (knee flexion negative).",
    )
    parser.add_argument("source", nargs="?", help="input .mot (omit to regenerate the imitation_data files)")
    parser.add_argument("target", nargs="?", help="output .mot")
    parser.add_argument("--knee-flexion-positive", action="store_true",
                        help="source uses the Rajagopal convention (knee flexion positive): flip the knee")
    parser.add_argument("--belt-speed", type=float, default=0.0,
                        help="treadmill belt speed in m/s added to pelvis_tx as belt_speed * time")
    parser.add_argument("--data-dir", type=Path, default=None, help="imitation_data folder (default: repo's)")
    parser.add_argument("--check", action="store_true", help="only verify the committed converted files")
    args = parser.parse_args(argv)

    if args.source is None:
        if args.target is not None:
            parser.error("give both SOURCE and TARGET, or neither")
        paths = convert_defaults(args.data_dir, check=args.check)
        if args.check:
            for p in paths:
                print(f"out of date: {p}", file=sys.stderr)
            return 1 if paths else 0
        for p in paths:
            print(f"wrote {p}")
        return 0
    if args.target is None:
        parser.error("TARGET is required with SOURCE")
    if args.check:
        parser.error("--check only applies to the default conversions")
    table = convert_file(args.source, args.target, knee_flexion_positive=args.knee_flexion_positive,
                         belt_speed=args.belt_speed)
    print(f"wrote {args.target} ({table.n_rows} rows, {len(table.columns)} columns)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
