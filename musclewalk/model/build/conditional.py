"""ConditionalPathPoint stage: how each conditional point is represented, and the fits that need a compiled
model (they compile the emitted spec and evaluate its kinematics; nothing is integrated in time).

A conditional point is part of OpenSim's path only while its coordinate lies in its range. Representations
(:func:`representation`):

* ``"retract"``: a moving site on a massless body with one coupled slide ``<point>_retract``. Where the
  condition holds it sits on the OpenSim point; where it does not it retracts onto the straight line between
  its neighbours, so it stops bending the path, as the dropped point does in OpenSim. :func:`fit_retractors`
  fits the slide's direction and its coupling polynomial at the default pose of the other coordinates, over
  :func:`working_range`.
* ``"always"``: a fixed site; ``"never"``: no site.

``conditional_points="auto"`` (the default) builds every point as a retractor first; :func:`score_representations`
then scores the three representations against OpenSim's switching path over :func:`scoring_range`, and
:func:`choose` takes the best for each point (where the straight line runs past the far neighbour, a fixed site
or none does better). Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.model.build.fitting import coupling_reference
from musclewalk.model.build.options import BuildError, BuildOptions
from musclewalk.model.build.rounding import sigv
from musclewalk.model.kinematics import apply_couplings
from musclewalk.model.osim import ConditionalPathPoint, Coordinate, Muscle, OsimModel

FloatArray = NDArray[np.float64]
#: the representations :func:`score_representations` compares, in its order
REPRESENTATIONS = ("retract", "always", "never")
#: samples of the working range a retractor is fitted on, and of the scoring range it is scored on
FIT_SAMPLES = 241
SCORE_SAMPLES = 261
#: OpenSim's path length may jump where a point switches: this much either side (rad) is left out of the score
SWITCH_MARGIN = math.radians(3.0)


class Retractor(NamedTuple):
    """A retracting conditional point and the names of its neighbours on the path."""

    point: ConditionalPathPoint
    prev: str
    next: str


def representation(p: ConditionalPathPoint, mode: str, decisions: Mapping[str, str],
                   coords: Mapping[str, Coordinate]) -> str:
    """How to represent ``p`` (``"retract"``, ``"always"`` or ``"never"``): ``decisions[p.name]`` where given,
    else by ``mode`` (``BuildOptions.conditional_points``; ``"auto"`` gives ``"retract"``, to be scored;
    ``"default_pose"`` a fixed site if the condition holds at the coordinate's default value, else none).

    Raises:
        BuildError: an unknown ``mode``.
    """
    if p.name in decisions:
        return decisions[p.name]
    if mode in ("always", "retract", "never"):
        return mode
    if mode == "auto":
        return "retract"  # the first pass builds every point as a retractor, then scores
    if mode != "default_pose":
        raise BuildError(f"conditional_points must be auto, retract, default_pose, always or never, "
                         f"got {mode!r}")
    c = coords[p.coordinate]
    return "always" if p.range[0] <= c.default_value <= p.range[1] else "never"


def working_range(osim: OsimModel, name: str) -> tuple[float, float]:
    """Where retractors are fitted (rad or m): the coordinate's range narrowed to its CoordinateLimitForce
    limits widened by the transition."""
    lo, hi = osim.coordinate(name).range
    for clf in osim.coordinate_limit_forces:
        if clf.coordinate == name:
            lo = max(lo, clf.lower_limit - clf.transition)
            hi = min(hi, clf.upper_limit + clf.transition)
    return lo, hi


def scoring_range(osim: OsimModel, options: BuildOptions, name: str) -> tuple[float, float]:
    """Where conditional-point representations are scored (rad): the configured range of motion
    (``options.range_of_motion_deg``) within the coordinate's range, else the :func:`working_range`."""
    lo, hi = osim.coordinate(name).range
    for prefix, dlo, dhi in options.range_of_motion_deg:
        if name.startswith(prefix):
            return max(lo, math.radians(dlo)), min(hi, math.radians(dhi))
    return working_range(osim, name)


# ----------------------------------------------------------------------------------------- retractor fit


def _pose(model: mujoco.MjModel, data: mujoco.MjData, coordinate: str, q: float) -> None:
    """Reset to qpos0, set ``coordinate`` to ``q``, satisfy the couplings (before any kinematics)."""
    mujoco.mj_resetData(model, data)
    data.qpos[int(model.joint(coordinate).qposadr[0])] = q
    apply_couplings(model, data)


def neighbour_rays(model: mujoco.MjModel, data: mujoco.MjData, r: Retractor,
                   qs: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
    """For each coordinate value in ``qs``: the neighbours' positions relative to the point at the OpenSim
    location (its slide at 0), in the point's body frame (m)."""
    p = r.point
    qadr = int(model.joint(f"{p.name}_retract").qposadr[0])
    rays = []
    for q in qs:
        _pose(model, data, p.coordinate, q)
        data.qpos[qadr] = 0.0  # the retractor at the OpenSim point itself
        mujoco.mj_fwdPosition(model, data)
        rot = data.xmat[model.body(p.name).id].reshape(3, 3)
        x = data.site(p.name).xpos.copy()
        a = rot.T @ (data.site(r.prev).xpos - x)
        b = rot.T @ (data.site(r.next).xpos - x)
        rays.append((a, b))
    return rays


def retraction_direction(rays: list[tuple[FloatArray, FloatArray]]) -> FloatArray:
    """The slide direction (unit, body frame): the principal direction of the displacements from the point
    onto the closest point of the segment between its neighbours, oriented along their mean."""
    disp = []
    for a, b in rays:
        u = float(np.clip(np.dot(-a, b - a) / np.dot(b - a, b - a), 0.0, 1.0))
        disp.append(a + u * (b - a))
    disp_arr = np.asarray(disp)
    n = np.linalg.svd(disp_arr, full_matrices=False)[2][0]
    if np.mean(disp_arr @ n) < 0:
        n = -n
    return n


def retraction(a: FloatArray, b: FloatArray, n: FloatArray) -> float:
    """The slide s (m) along ``n`` that brings ``s n`` closest to the segment from ``a`` to ``b`` (searched on
    201 points of the segment)."""
    best: tuple[float, float] | None = None
    for u in np.linspace(0.0, 1.0, 201):
        pt = a + u * (b - a)
        sv = float(np.dot(pt, n))
        dist = float(np.linalg.norm(pt - sv * n))
        if best is None or dist < best[0]:
            best = (dist, sv)
    assert best is not None
    return best[1]


def fit_retraction(qs: FloatArray, inactive: NDArray[np.bool_], target: FloatArray, q0: float,
                   degree: int) -> FloatArray:
    """The retraction polynomial ``s(q) = sum_k c_k (q - q0)^k`` (k = 0..degree, rounded), fitted to
    ``target`` (0 where the point is active) in weighted least squares (inactive samples weigh 0.3)."""
    w = np.where(inactive, 0.3, 1.0)
    dq = qs - q0
    basis = np.stack([dq**k for k in range(0, degree + 1)], axis=1)
    coef, *_ = np.linalg.lstsq(basis * w[:, None], target * w, rcond=None)
    return np.array(sigv(coef))


def fit_retractors(spec: mujoco.MjSpec, osim: OsimModel, options: BuildOptions,
                   retractors: list[Retractor]) -> None:
    """Fit each retractor's slide direction and coupling polynomial on the compiled ``spec`` and write them
    into it: the slide's axis, its coupling's polynomial and (the constant term) its body's position, so
    that the slide's reference (0) satisfies the coupling."""
    if not retractors:
        return
    model = spec.compile()
    data = mujoco.MjData(model)
    for r in retractors:
        p = r.point
        qs = np.linspace(*working_range(osim, p.coordinate), FIT_SAMPLES)
        inactive = (qs < p.range[0]) | (qs > p.range[1])
        rays = neighbour_rays(model, data, r, qs[inactive])
        n = retraction_direction(rays)
        target = np.zeros(len(qs))
        for k, (a, b) in zip(np.nonzero(inactive)[0], rays):
            target[k] = retraction(a, b, n)
        deg = options.coupling_degree
        coef = fit_retraction(qs, inactive, target, coupling_reference(osim.coordinate(p.coordinate)), deg)
        data_eq = np.zeros(mujoco.mjNEQDATA)
        data_eq[1 : deg + 1] = coef[1:]
        spec.equality(f"{p.name}_retract_coupling").data = sigv(data_eq)
        spec.body(p.name).pos = sigv(np.asarray(p.location) + coef[0] * n)
        spec.joint(f"{p.name}_retract").axis = sigv(n)


# ------------------------------------------------------------------------------------------------ scoring


def path_lengths(model: mujoco.MjModel, data: mujoco.MjData, p: ConditionalPathPoint, mus: Muscle,
                 qs: FloatArray) -> dict[str, FloatArray]:
    """The path length (m) of ``mus`` at each coordinate value in ``qs`` (other coordinates at qpos0): as
    OpenSim switches it (``"opensim"``), with the fitted retractor, with a fixed site, with no site."""
    lengths: dict[str, list[float]] = {"opensim": [], **{key: [] for key in REPRESENTATIONS}}
    for q in qs:
        _pose(model, data, p.coordinate, q)
        mujoco.mj_fwdPosition(model, data)
        fitted = data.site(p.name).xpos.copy()
        pb = model.body(p.body).id
        at_point = data.xpos[pb] + data.xmat[pb].reshape(3, 3) @ np.asarray(p.location)
        others = [data.site(q_.name).xpos.copy() if q_.name != p.name else None for q_ in mus.path]
        active = p.range[0] <= q <= p.range[1]
        for key, site in (("opensim", at_point if active else None), ("retract", fitted),
                          ("always", at_point), ("never", None)):
            pts = [site if o is None else o for o in others]
            present = [x for x in pts if x is not None]
            lengths[key].append(float(sum(np.linalg.norm(b - a) for a, b in zip(present, present[1:]))))
    return {key: np.asarray(v) for key, v in lengths.items()}


def representation_scores(lengths: Mapping[str, FloatArray], qs: FloatArray,
                          switch: tuple[float, float]) -> dict[str, float]:
    """Score of each representation (m; lower is better): mean absolute moment-arm error plus mean absolute
    length error against ``lengths["opensim"]``, leaving out :data:`SWITCH_MARGIN` either side of the
    ``switch`` values (rad). Mean errors: a short stretch that is off should not outweigh a good fit elsewhere."""
    ref = lengths["opensim"]
    ref_ma = -np.gradient(ref, qs)
    smooth = np.min(np.abs(qs[:, None] - np.asarray(switch)[None, :]), axis=1) > SWITCH_MARGIN
    scores = {}
    for key in REPRESENTATIONS:
        L = lengths[key]
        ma = -np.gradient(L, qs)
        scores[key] = float(np.mean(np.abs(ma - ref_ma)[smooth]) + np.mean(np.abs(L - ref)[smooth]))
    return scores


def score_representations(spec: mujoco.MjSpec, osim: OsimModel, options: BuildOptions,
                          retractors: list[Retractor]) -> dict[str, dict[str, float]]:
    """For each retractor of the emitted and fitted ``spec``: :func:`representation_scores` over
    :func:`scoring_range` (:data:`SCORE_SAMPLES` samples), the other coordinates at their defaults; the
    OpenSim path is evaluated on the same MuJoCo kinematics."""
    model = spec.compile()
    data = mujoco.MjData(model)
    out: dict[str, dict[str, float]] = {}
    for r in retractors:
        p = r.point
        mus = next(m for m in osim.muscles if any(q.name == p.name for q in m.path))
        qs = np.linspace(*scoring_range(osim, options, p.coordinate), SCORE_SAMPLES)
        out[p.name] = representation_scores(path_lengths(model, data, p, mus, qs), qs, p.range)
    return out


def choose(scores: Mapping[str, Mapping[str, float]]) -> dict[str, str]:
    """The best-scoring representation per point (scores compared to 1e-9 m; a tie goes to ``"retract"``,
    then to the first in :data:`REPRESENTATIONS`)."""
    return {name: min(s, key=lambda k: (round(s[k], 9), k != "retract")) for name, s in scores.items()}
