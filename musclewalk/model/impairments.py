"""Named impairment profiles of the wearer's muscles, applied to a model's spec before it is compiled.

An :class:`Impairment` scales muscles' maximum isometric force (weakness) and their activation and
deactivation time constants (slowed activation). It edits everything a built gait14dof22musc model keeps of
those parameters, so every physics choice sees them:

- the OpenSim parameters musclewalk stores per muscle (``opensim_muscle_NAME``: ``max_isometric_force``;
  ``opensim_thelen_NAME``: ``activation_time_constant``, ``deactivation_time_constant``), read by the
  Thelen2003 physics of the v2 envs;
- the MuJoCo muscle actuator's force (``gainprm[2]``, ``biasprm[2]``) and time constants (``dynprm[0:2]``),
  read by the v0 and v1 physics.

The profiles (:data:`IMPAIRMENTS`; ``gym.make(id, impairment=NAME)``, ``musclewalk model info --impairment``):

- ``stroke_r`` / ``stroke_l``: unilateral weakness of the ankle muscles, as after a stroke (hemiparesis):
  soleus, gastrocnemius and tibialis anterior on one side at 40 % of their maximum isometric force (within the
  30-50 % reported for the paretic ankle; e.g. Nadeau et al. 1999 give about 40 % of the non-paretic
  plantarflexor moment).
- ``elderly``: bilateral weakness of older adults: every muscle at 75 % and the plantarflexors (soleus,
  gastrocnemius) at 60 % (plantarflexor strength falls most with age; Franz 2016).
- ``slow_activation``: activation and deactivation time constants doubled on every muscle (slowed activation,
  as in older adults or after neurological injury).

A user's own profile is a JSON file (``impairment="path/to/profile.json"``) with the fields of
:class:`Impairment`: ``{"name": ..., "description": ..., "strength": {"soleus_r": 0.4, ...},
"activation_time_scale": 1.0}``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco

from musclewalk.configs import dataclass_from_dict, read_json_object, reject_unknown_keys
from musclewalk.model.build import (
    MUSCLE_PARAMETERS,
    MUSCLE_PARAMETERS_PREFIX,
    THELEN_PARAMETERS,
    THELEN_PARAMETERS_PREFIX,
)

_F0 = MUSCLE_PARAMETERS.index("max_isometric_force")
_TAU = (THELEN_PARAMETERS.index("activation_time_constant"), THELEN_PARAMETERS.index("deactivation_time_constant"))


@dataclass(frozen=True)
class Impairment:
    """A wearer's impairment: per-muscle strength factors and an activation slowing.

    Attributes:
        name: the profile's name.
        description: what it models, with its source.
        strength: muscle name (``soleus_r``) -> factor on its maximum isometric force, in (0, 1.5]
            (muscles not listed keep theirs).
        activation_time_scale: factor (> 0) on every muscle's activation and deactivation time constants
            (1: unchanged; 2: twice as slow).
    """

    name: str
    description: str = ""
    strength: Mapping[str, float] = field(default_factory=dict)
    activation_time_scale: float = 1.0

    def __post_init__(self) -> None:
        for m, f in self.strength.items():
            if not (isinstance(f, (int, float)) and math.isfinite(f) and 0.0 < f <= 1.5):
                raise ValueError(f"impairment {self.name!r}: strength of {m!r} must be in (0, 1.5], got {f!r}")
        s = self.activation_time_scale
        if not (isinstance(s, (int, float)) and math.isfinite(s) and s > 0):
            raise ValueError(f"impairment {self.name!r}: activation_time_scale must be > 0, got {s!r}")
        object.__setattr__(self, "strength", dict(self.strength))

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "strength": dict(self.strength),
                "activation_time_scale": self.activation_time_scale}

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], source: str = "impairment") -> Impairment:
        """Build from a JSON object (:func:`musclewalk.configs.dataclass_from_dict`), naming ``source`` and the
        field on a bad one; ``name`` defaults to the stem of ``source``."""
        if not isinstance(raw, Mapping):
            raise ValueError(f"{source}: an impairment must be a JSON object, got {type(raw).__name__}")
        reject_unknown_keys(raw, (f.name for f in dataclasses.fields(cls)), "impairment", source)
        strength = raw.get("strength", {})
        if not isinstance(strength, Mapping):
            raise ValueError(f"{source}: 'strength' must map muscle names to factors, got {strength!r}")
        return dataclass_from_dict(cls, {**raw, "name": raw.get("name", Path(source).stem),
                                         "description": raw.get("description", ""),
                                         "strength": {str(k): v for k, v in strength.items()}}, source)


def _side(muscles: tuple[str, ...], side: str, factor: float) -> dict[str, float]:
    return {f"{m}_{side}": factor for m in muscles}


_ANKLE = ("soleus", "gastroc", "tib_ant")
_ALL = ("abd", "add", "hamstrings", "bifemsh", "glut_max", "iliopsoas", "rect_fem", "vasti", "gastroc", "soleus",
        "tib_ant")

#: The named profiles (module docstring).
IMPAIRMENTS: dict[str, Impairment] = {
    "stroke_r": Impairment("stroke_r", "unilateral (right) ankle weakness after a stroke: soleus, gastrocnemius "
                           "and tibialis anterior at 40 % of max isometric force", _side(_ANKLE, "r", 0.4)),
    "stroke_l": Impairment("stroke_l", "unilateral (left) ankle weakness after a stroke: soleus, gastrocnemius "
                           "and tibialis anterior at 40 % of max isometric force", _side(_ANKLE, "l", 0.4)),
    "elderly": Impairment("elderly", "bilateral weakness of older adults: every muscle at 75 %, soleus and "
                          "gastrocnemius at 60 % of max isometric force",
                          {**_side(_ALL, "r", 0.75), **_side(_ALL, "l", 0.75),
                           **_side(("soleus", "gastroc"), "r", 0.6), **_side(("soleus", "gastroc"), "l", 0.6)}),
    "slow_activation": Impairment("slow_activation", "activation and deactivation time constants doubled on "
                                  "every muscle", activation_time_scale=2.0),
}


def load_impairment(name_or_path: str | os.PathLike[str]) -> Impairment:
    """A registered profile by name, or a JSON file of :class:`Impairment` fields.

    Raises:
        ValueError: neither a profile name nor a readable profile file (the message lists the names).
    """
    key = str(name_or_path)
    if key in IMPAIRMENTS:
        return IMPAIRMENTS[key]
    path = Path(key)
    if not path.is_file():
        raise ValueError(f"impairment {key!r} is neither a profile ({', '.join(IMPAIRMENTS)}) nor a JSON file")
    return Impairment.from_dict(read_json_object(path, "impairment profile"), str(path))


def apply_impairment(spec: mujoco.MjSpec, impairment: Impairment) -> mujoco.MjSpec:
    """Scale the muscles of ``spec`` (a musclewalk-built gait14dof22musc model, before compiling) by
    ``impairment``, in place; returns ``spec``.

    Raises:
        ValueError: a muscle of the profile is not an actuator of the model, or the model lacks musclewalk's
            stored OpenSim parameters.
    """
    actuators = {a.name: a for a in spec.actuators}
    numerics = {n.name: n for n in spec.numerics}
    unknown = sorted(m for m in impairment.strength if m not in actuators)
    if unknown:
        raise ValueError(f"impairment {impairment.name!r}: {unknown} are not muscles of the model "
                         f"(muscles: {', '.join(actuators)})")
    for m, factor in impairment.strength.items():
        key = MUSCLE_PARAMETERS_PREFIX + m
        if key not in numerics:
            raise ValueError(f"impairment {impairment.name!r}: the model has no numeric {key!r} (build it with "
                             "`musclewalk model build`)")
        data = list(numerics[key].data)
        data[_F0] *= factor
        numerics[key].data = data
        a = actuators[m]
        a.gainprm[2] *= factor
        a.biasprm[2] *= factor
    s = impairment.activation_time_scale
    if s != 1.0:
        for m, a in actuators.items():
            if a.gaintype != mujoco.mjtGain.mjGAIN_MUSCLE:
                continue
            a.dynprm[0] *= s
            a.dynprm[1] *= s
            key = THELEN_PARAMETERS_PREFIX + m
            if key in numerics:
                data = list(numerics[key].data)
                for k in _TAU:
                    data[k] *= s
                numerics[key].data = data
    return spec
