"""The reflex controller's parameters: one named table with nominal values, scales, offsets and bounds.

Every parameter is a dimensionless *multiplier* ``x`` (nominal 1) of a physical value
``value = offset + scale * x`` (rad, rad/(m/s), or a gain in 1/rad, s/rad, 1 per unit of normalised force),
as in the Learn-to-Move adaptation of Song & Geyer 2015 (osim-rl's ``loco_reflex_song2019``; the scales
and offsets below are that code's nominal values). CMA-ES searches the multipliers, inside
:attr:`ParamSpec.bounds`.

- 2-D (planar model): the 37 sagittal parameters :data:`SAGITTAL`.
- 3-D: those plus the 8 frontal-plane ones :data:`FRONTAL` and the 2 steering ones :data:`STEERING` (47).
  The steering gains are the exception to "nominal 1": their nominal multiplier is 0 (no steering), so a
  3-D set without them walks as it did.

A parameter file (``musclewalk control optimize`` writes one, ``assets/controllers/`` ships some) is JSON::

    {"format": "musclewalk.reflex", "version": 2, "dimension": 2,
     "params": {"theta_tgt": 1.12, ...},          # every parameter of that dimension, multipliers
     "env_id": "musclewalk/Walk2D-v1", "env_kwargs": {"init": "reference", "init_activation": 0.1},
     "target_speed": 1.25, "provenance": {...}}   # optional: how it was found

Versions: 1 had 45 parameters in 3-D (no :data:`STEERING`); a version-1 3-D file still loads, with the
steering multipliers at their nominal 0, which is exactly the controller it was tuned with. Version 2 files
must list every parameter of their dimension.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from musclewalk.configs import atomic_write_json
from musclewalk.model.assets import ASSETS_DIR

FloatArray = NDArray[np.float64]

PARAMS_FORMAT = "musclewalk.reflex"
PARAMS_VERSION = 2
#: Parameter-file versions this code reads.
READABLE_VERSIONS = (1, 2)
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class ParamSpec:
    """One controller parameter: ``value = offset + scale * multiplier``.

    Attributes:
        name: osim-rl's key (``"HFL_3_PG"``: hip flexor, module 3, proportional gain).
        scale: physical value of multiplier 1 above the offset (units of ``unit``).
        offset: physical value at multiplier 0.
        unit: of the physical value.
        bounds: (low, high) of the multiplier that the optimiser keeps to.
        description: what it does.
    """

    name: str
    scale: float
    offset: float = 0.0
    unit: str = "1"
    bounds: tuple[float, float] = (0.0, 5.0)
    description: str = ""
    nominal: float = field(default=1.0)

    def value(self, multiplier: float) -> float:
        return self.offset + self.scale * multiplier


def _angle(name: str, scale_deg: float, offset_deg: float, desc: str, low: float = -1.0) -> ParamSpec:
    return ParamSpec(name, scale_deg * _DEG, offset_deg * _DEG, "rad", (low, 5.0), desc)


def _gain(name: str, scale: float, unit: str, desc: str) -> ParamSpec:
    return ParamSpec(name, scale, 0.0, unit, (0.0, 5.0), desc)


#: The 37 sagittal-plane parameters (2-D and 3-D), in osim-rl's order.
SAGITTAL: tuple[ParamSpec, ...] = (
    _angle("theta_tgt", 10, 0, "target trunk (pelvis) forward lean in stance balance (M3)", low=-2.0),
    _angle("c0", 20, 55, "leg-placement target angle alpha at zero speed"),
    ParamSpec("cv", 2 * _DEG, 0.0, "rad s/m", (0.0, 5.0), "leg-placement speed feedback: alpha_tgt -= cv * v"),
    _angle("alpha_delta", 5, 0, "swing: stop the leg (M4 hamstrings) at alpha < alpha_tgt + alpha_delta"),
    _angle("knee_sw_tgt", 20, 120, "swing: knee flexion phase ends at phi_knee < knee_sw_tgt"),
    _angle("knee_tgt", 15, 160, "late swing: target knee angle phi_knee"),
    _angle("knee_off_st", 10, 165, "stance: knee hyperextension guard angle (M2 VAS off, BFSH on)"),
    _angle("ankle_tgt", 20, 60, "target ankle angle phi_ankle of the tibialis anterior (M5)"),
    _gain("HFL_3_PG", 2.0, "1/rad", "hip flexor, stance trunk balance: proportional gain"),
    _gain("HFL_3_DG", 1.0, "s/rad", "hip flexor, stance trunk balance: derivative gain"),
    _gain("HFL_6_PG", 1.0, "1/rad", "hip flexor, swing leg placement: proportional gain"),
    _gain("HFL_6_DG", 0.5, "s/rad", "hip flexor, swing leg placement: derivative gain"),
    _gain("HFL_10_PG", 1.0, "1/rad", "hip flexor, late-swing hip hold: proportional gain"),
    _gain("GLU_3_PG", 2.0, "1/rad", "glutei, stance trunk balance: proportional gain"),
    _gain("GLU_3_DG", 0.5, "s/rad", "glutei, stance trunk balance: derivative gain"),
    _gain("GLU_6_PG", 1.0, "1/rad", "glutei, swing leg placement: proportional gain"),
    _gain("GLU_6_DG", 0.1, "s/rad", "glutei, swing leg placement: derivative gain"),
    _gain("GLU_10_PG", 0.5, "1/rad", "glutei, late-swing hip hold: proportional gain"),
    _gain("HAM_3_GLU", 1.0, "1", "hamstrings, stance balance: share of the glutei's M3 stimulation"),
    _gain("HAM_9_PG", 2.0, "1/rad", "hamstrings, swing leg stop (M4): proportional gain"),
    _gain("RF_1_FG", 0.3, "1", "rectus femoris, stance positive force feedback gain"),
    _gain("RF_8_DG_knee", 0.1, "s/rad", "rectus femoris, swing knee hold: knee velocity gain"),
    _gain("VAS_1_FG", 1.0, "1", "vasti, stance positive force feedback gain"),
    _gain("VAS_2_PG", 2.0, "1/rad", "vasti, stance knee hyperextension inhibition gain"),
    _gain("VAS_10_PG", 0.3, "1/rad", "vasti, late-swing knee extension to knee_tgt gain"),
    _gain("BFSH_2_PG", 2.0, "1/rad", "biceps femoris short head, stance knee hyperextension guard gain"),
    _gain("BFSH_7_DG_alpha", 0.5, "s/rad", "biceps femoris sh., swing knee flexion: leg-angle velocity gain"),
    _gain("BFSH_7_PG", 2.0, "1/rad", "biceps femoris sh., swing knee flexion: knee angle gain"),
    _gain("BFSH_8_DG", 1.0, "s/rad", "biceps femoris sh., swing knee hold: knee velocity factor"),
    _gain("BFSH_8_PG", 1.0, "1/rad", "biceps femoris sh., swing knee hold: leg angle factor"),
    _gain("BFSH_9_G_HAM", 2.0, "1", "biceps femoris sh., swing: share of the hamstrings' M4 stimulation"),
    _gain("BFSH_9_HAM0", 0.3, "1", "biceps femoris sh., swing: hamstrings stimulation threshold"),
    _gain("BFSH_10_PG", 2.0, "1/rad", "biceps femoris sh., late-swing knee hold to knee_tgt gain"),
    _gain("GAS_2_FG", 1.2, "1", "gastrocnemius, stance positive force feedback gain"),
    _gain("SOL_1_FG", 1.2, "1", "soleus, stance positive force feedback gain"),
    _gain("TA_5_PG", 2.0, "1/rad", "tibialis anterior, ankle angle feedback gain (M5)"),
    _gain("TA_5_G_SOL", 0.5, "1", "tibialis anterior, stance inhibition by the soleus' stimulation"),
)

#: The 8 frontal-plane parameters of the 3-D controller (hip abductors / adductors).
FRONTAL: tuple[ParamSpec, ...] = (
    _angle("c0_f", 20, 70, "frontal leg-placement target angle alpha_f at zero lateral speed"),
    ParamSpec("cv_f", 5 * _DEG, 0.0, "rad s/m", (0.0, 5.0), "frontal leg placement: lateral speed feedback"),
    _gain("HAB_3_PG", 2.0, "1/rad", "hip abductor, stance frontal trunk balance: proportional gain"),
    _gain("HAB_3_DG", 0.3, "s/rad", "hip abductor, stance frontal trunk balance: derivative gain"),
    _gain("HAB_6_PG", 2.0, "1/rad", "hip abductor, swing frontal leg placement gain"),
    _gain("HAD_3_PG", 2.0, "1/rad", "hip adductor, stance frontal trunk balance: proportional gain"),
    _gain("HAD_3_DG", 0.3, "s/rad", "hip adductor, stance frontal trunk balance: derivative gain"),
    _gain("HAD_6_PG", 2.0, "1/rad", "hip adductor, swing frontal leg placement gain"),
)

#: The 2 steering parameters of the 3-D controller (version 2): they correct the lateral drift that a heading
#: error builds up. The frontal leg placement answers the lateral speed ``v_left`` (heading frame); with
#: steering it answers ``v_left + ch_f (v_left_world - v_left) + cy_f y_left``, where ``v_left_world`` is the
#: pelvis speed to the left of the *world's* forward axis and ``y_left`` the controller's estimate of its
#: leftward displacement since the reset (integrated ``v_left_world``). Nominal multipliers are 0 (off).
STEERING: tuple[ParamSpec, ...] = (
    ParamSpec("ch_f", 1.0, 0.0, "1", (-1.0, 2.0),
              "steering: weight of the world-frame lateral speed in the frontal placement (0: heading frame)", 0.0),
    ParamSpec("cy_f", 1.0, 0.0, "1/s", (-2.0, 5.0),
              "steering: lateral-displacement feedback of the frontal placement (1/s)", 0.0),
)

assert len(SAGITTAL) == 37 and len(FRONTAL) == 8 and len(STEERING) == 2


def specs(dimension: int) -> tuple[ParamSpec, ...]:
    """The parameter table of the 2-D (37) or 3-D (47) controller."""
    if dimension == 2:
        return SAGITTAL
    if dimension == 3:
        return SAGITTAL + FRONTAL + STEERING
    raise ValueError(f"controller dimension must be 2 or 3, got {dimension!r}")


def names(dimension: int) -> tuple[str, ...]:
    return tuple(s.name for s in specs(dimension))


def nominal(dimension: int) -> FloatArray:
    """All-nominal multipliers (ones; the steering ones 0), shape ``(37,)`` or ``(47,)``."""
    return np.array([s.nominal for s in specs(dimension)], dtype=np.float64)


def bounds(dimension: int) -> tuple[FloatArray, FloatArray]:
    """(low, high) multiplier bounds, each of shape ``(n,)``."""
    sp = specs(dimension)
    return (np.array([s.bounds[0] for s in sp]), np.array([s.bounds[1] for s in sp]))


def physical(dimension: int, multipliers: Sequence[float] | FloatArray) -> dict[str, float]:
    """``{name: offset + scale * multiplier}``, SI units (rad, 1/rad, s/rad, ...)."""
    sp = specs(dimension)
    x = np.asarray(multipliers, dtype=np.float64)
    if x.shape != (len(sp),):
        raise ValueError(f"a {dimension}-D reflex controller has {len(sp)} parameters, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = [s.name for s, v in zip(sp, x) if not math.isfinite(v)]
        raise ValueError(f"reflex parameters must be finite; not finite: {bad}")
    return {s.name: s.value(float(v)) for s, v in zip(sp, x)}


@dataclass(frozen=True)
class ReflexParams:
    """A parameter set: dimension, multipliers in table order and where it is meant to run.

    Attributes:
        dimension: 2 or 3.
        multipliers: shape ``(37,)`` or ``(47,)``, table order (:func:`names`).
        env_id: the env it was tuned in (``musclewalk/Walk2D-v1``).
        env_kwargs: ``gymnasium.make`` keywords it was tuned with (``init``, ``init_activation``).
        target_speed: m/s it was tuned for (None: unknown).
        provenance: free JSON (command, seed, cost, ...).
    """

    dimension: int
    multipliers: FloatArray
    env_id: str = "musclewalk/Walk2D-v1"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    target_speed: float | None = None
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        x = np.asarray(self.multipliers, dtype=np.float64).copy()
        physical(self.dimension, x)  # checks dimension, shape and finiteness
        x.setflags(write=False)
        object.__setattr__(self, "multipliers", x)

    @property
    def values(self) -> dict[str, float]:
        """Physical values by name (SI)."""
        return physical(self.dimension, self.multipliers)

    def to_dict(self) -> dict[str, Any]:
        return {"format": PARAMS_FORMAT, "version": PARAMS_VERSION, "dimension": self.dimension,
                "params": dict(zip(names(self.dimension), (float(v) for v in self.multipliers))),
                "env_id": self.env_id, "env_kwargs": dict(self.env_kwargs), "target_speed": self.target_speed,
                "provenance": dict(self.provenance)}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the JSON parameter file atomically."""
        return atomic_write_json(path, self.to_dict())

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], source: str = "parameters") -> ReflexParams:
        """Parse a parameter file's object; every problem names ``source`` and the field."""
        if raw.get("format") != PARAMS_FORMAT:
            raise ValueError(f"{source}: field 'format' must be {PARAMS_FORMAT!r}, got {raw.get('format')!r}")
        version = raw.get("version", 1)
        if isinstance(version, bool) or version not in READABLE_VERSIONS:
            raise ValueError(f"{source}: field 'version' must be one of {READABLE_VERSIONS}, got {version!r} "
                             "(a newer musclewalk wrote it?)")
        dim = raw.get("dimension")
        if dim not in (2, 3):
            raise ValueError(f"{source}: field 'dimension' must be 2 or 3, got {dim!r}")
        params = raw.get("params")
        if not isinstance(params, Mapping):
            raise ValueError(f"{source}: field 'params' must be an object of name: multiplier")
        want = names(dim)
        if version == 1 and dim == 3:  # version 1 had no steering: it ran with the gains off
            params = {**{sp.name: sp.nominal for sp in STEERING}, **params}
        missing = [n for n in want if n not in params]
        unknown = sorted(set(params) - set(want))
        if missing or unknown:
            raise ValueError(f"{source}: field 'params' of a {dim}-D controller: missing {missing}, unknown {unknown}")
        values = []
        for n in want:
            v = params[n]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{source}: params.{n} must be a finite number, got {v!r}")
            values.append(float(v))
        env_kwargs = raw.get("env_kwargs") or {}
        if not isinstance(env_kwargs, Mapping):
            raise ValueError(f"{source}: field 'env_kwargs' must be an object, got {env_kwargs!r}")
        speed = raw.get("target_speed")
        if speed is not None and (isinstance(speed, bool) or not isinstance(speed, (int, float))):
            raise ValueError(f"{source}: field 'target_speed' must be a number or null, got {speed!r}")
        provenance = raw.get("provenance") or {}
        if not isinstance(provenance, Mapping):
            raise ValueError(f"{source}: field 'provenance' must be an object or null, got {provenance!r}")
        env_id = raw.get("env_id", default_env_id(int(dim)))
        check_env(env_id, dict(env_kwargs), int(dim), source)
        return cls(int(dim), np.array(values), env_id, dict(env_kwargs), None if speed is None else float(speed),
                   dict(provenance))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ReflexParams:
        """Read a parameter file (errors name the file and field)."""
        from musclewalk.configs import read_json_object

        return cls.from_dict(read_json_object(path), str(path))

    @classmethod
    def nominal(cls, dimension: int, **kw: Any) -> ReflexParams:
        kw.setdefault("env_id", default_env_id(dimension))
        return cls(dimension, nominal(dimension), **kw)


#: The packaged controller parameter files (a bare name given to :func:`controller_file`).
CONTROLLERS_DIR = ASSETS_DIR / "controllers"


def controller_file(name_or_path: str) -> Path:
    """A controller parameter file: a path, or a bare name of ``assets/controllers/`` (``.json`` optional).

    Raises:
        FileNotFoundError: neither exists.
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    for cand in (CONTROLLERS_DIR / name_or_path, CONTROLLERS_DIR / f"{name_or_path}.json"):
        if cand.is_file():
            return cand
    raise FileNotFoundError(f"controller {name_or_path!r}: no such file, and no {CONTROLLERS_DIR.name}/"
                            f"{name_or_path}.json among the packaged controllers")


def check_env(env_id: Any, env_kwargs: dict[str, Any], dimension: int, source: str) -> None:
    """Raise a ValueError naming ``source`` and the field unless ``env_id`` is a registered env whose model has the
    controller's ``dimension`` (a ``Walk2D`` env for 2-D parameters, ``Walk3D`` for 3-D) and ``env_kwargs`` its
    valid keyword arguments (:func:`musclewalk.envs.make.check_env_kwargs`)."""
    from musclewalk.envs.make import check_env_kwargs

    check_env_kwargs(env_id, env_kwargs, source)
    planar = "Walk2D" in env_id
    if planar != (dimension == 2) and ("Walk2D" in env_id or "Walk3D" in env_id):
        raise ValueError(f"{source}: field 'env_id' is {env_id!r}, a {2 if planar else 3}-D env, but field "
                         f"'dimension' is {dimension} (extend 2-D parameters to 3-D with "
                         "musclewalk.control.params.extend, or name the env of their dimension)")


def default_env_id(dimension: int) -> str:
    """The current env of a ``dimension``-D controller (:data:`musclewalk.envs.CURRENT_ENV_IDS`)."""
    from musclewalk.envs import CURRENT_ENV_IDS

    return CURRENT_ENV_IDS[{2: "Walk2D", 3: "Walk3D"}[dimension]]


def extend(params: ReflexParams, dimension: int) -> FloatArray:
    """Multipliers of ``params`` for a ``dimension``-D controller: a 2-D set gets nominal frontal (and steering)
    parameters for 3-D; a 3-D set keeps its sagittal ones for 2-D. Shape ``(37,)`` or ``(47,)``."""
    n2 = len(SAGITTAL)
    x = np.asarray(params.multipliers)
    if dimension == params.dimension:
        return x.copy()
    if dimension == 3:
        return np.concatenate([x, nominal(3)[n2:]])
    if dimension == 2:
        return x[:n2].copy()
    raise ValueError(f"controller dimension must be 2 or 3, got {dimension!r}")
