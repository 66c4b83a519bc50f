"""Reference walking motion for imitation: the recording, its gait cycles and a periodic mean cycle.

Units: rotational coordinates in rad (velocities rad/s), translations in m (m/s), time in s. Knee flexion
is negative (gait14dof22musc / gait2392 convention) unless ``knee_flexion_positive=True`` is given.

How a :class:`ReferenceMotion` is built from a recording (:meth:`ReferenceMotion.from_table`):

1. **Velocities of the recording** (``velocities``): second-order central differences of the positions
   (:func:`numpy.gradient`, ``edge_order=2``: second-order one-sided differences at the two ends). No
   smoothing is applied; the IK sources are already low-pass filtered.
2. **Heel-strike events** (:func:`detect_heel_strikes`): a knee-extension proxy. For each swing-phase
   peak of knee flexion above 40 deg (peaks at least 0.5 s apart), the event is the minimum of knee flexion
   in the 0.35 s that follow, refined to sub-frame time by a parabola through the three samples around
   it. A minimum on the recording's last sample is dropped (the knee may still be extending); a recording
   that starts past a swing peak uses its first sample as that peak. On the
   OpenSim subject01 data this proxy fires 30-40 ms (about 3 % of the cycle) before the force-plate heel
   strike (see imitation_data/README.md), so phase 0 is about 3 % before initial contact.
3. **Cycles** (:class:`GaitCycle`): consecutive right events bound a right cycle; with ``mirror_left``
   (default) consecutive left events bound a left cycle, which is mirrored into a right-referenced cycle
   (``_r`` <-> ``_l`` columns swapped, ``pelvis_list``, ``pelvis_rotation``, ``pelvis_tz``,
   ``lumbar_bending`` and ``lumbar_rotation`` negated). Cycles whose duration is more than 25 % from the
   median are discarded.
4. **Mean cycle**: each cycle is sampled at ``n_phase + 1`` phases ``k / n_phase`` (k = 0..n_phase) from a
   C2 cubic spline through the recording (times ``start + phase * duration``). Per cycle and coordinate the
   end-to-start mismatch ``d = y(1) - y(0)`` (drift) is removed linearly, ``y -= d * (phase - 0.5)``, which
   makes the cycle periodic without moving its mean. The forward progression coordinate ``pelvis_tx`` is
   instead stored relative to the cycle start: ``x(phase) - x(0)``, split into the stride length
   ``L = x(1) - x(0)`` and a periodic residual ``x - x(0) - L * phase``. With ``center_heading`` (default)
   the per-cycle mean of ``pelvis_rotation`` (heading) and ``pelvis_tz`` (lateral offset) is removed.
   The cycles are averaged phase by phase; ``cycle_duration`` is the mean cycle duration and
   ``forward_speed`` the mean stride length divided by it.
5. **Sampling** (:meth:`ReferenceMotion.sample`): a periodic cubic spline in phase (C2 everywhere,
   including across the wrap) through the mean cycle. Velocities are the spline's phase derivative divided
   by ``cycle_duration``, so they are exactly consistent with the sampled positions. For ``pelvis_tx``,
   ``sample`` returns the residual plus ``L * phase`` and velocity ``residual' / T + forward_speed``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline
from scipy.signal import find_peaks

from musclewalk.motion.data import DEFAULT_OVERGROUND_FILE, DEFAULT_TREADMILL_FILE, imitation_data_dir
from musclewalk.motion.mot import MotionTable, read_mot, to_radians

__all__ = [
    "DEFAULT_OVERGROUND_FILE",
    "DEFAULT_TREADMILL_FILE",
    "MIRROR_NEGATED",
    "GaitCycle",
    "ReferenceMotion",
    "detect_heel_strikes",
    "load_default",
    "load_treadmill",
    "mirror_coordinates",
]

MIRROR_NEGATED: frozenset[str] = frozenset(
    {"pelvis_list", "pelvis_rotation", "pelvis_tz", "lumbar_bending", "lumbar_rotation"}
)
"""Coordinates that change sign under a left-right (sagittal-plane) mirror."""

_PROGRESSION = "pelvis_tx"
_CENTERED = ("pelvis_rotation", "pelvis_tz")

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class GaitCycle:
    """One heel-strike to heel-strike cycle of the recording.

    Attributes:
        side: ``"r"`` for a right cycle, ``"l"`` for a left cycle (mirrored into the mean cycle).
        start: heel-strike time (s) that opens the cycle.
        end: the same foot's next heel-strike time (s).
        stride_length: forward (``pelvis_tx``) displacement over the cycle (m); 0 if there is no pelvis_tx.
        from_step: the cycle was built from one step (``start`` to the other foot's strike at the midpoint
            ``(start + end) / 2``) and that step mirrored, for a recording without a complete cycle; ``end``
            then lies beyond the recording.
    """

    side: Literal["r", "l"]
    start: float
    end: float
    stride_length: float
    from_step: bool = False

    @property
    def duration(self) -> float:
        """Cycle duration (s)."""
        return self.end - self.start


def detect_heel_strikes(
    time: ArrayLike,
    knee_flexion: ArrayLike,
    *,
    peak_threshold: float = float(np.deg2rad(40.0)),
    window: float = 0.35,
    min_peak_separation: float = 0.5,
) -> FloatArray:
    """Heel-strike times from the knee-extension proxy.

    For every swing peak of ``knee_flexion`` above ``peak_threshold`` (peaks at least
    ``min_peak_separation`` apart), the event is the minimum of ``knee_flexion`` within ``window`` seconds
    after the peak, refined to sub-frame time by parabolic interpolation of the three samples around it
    (when that minimum is a strict local minimum). A minimum on the recording's last sample is dropped.
    If the recording starts in swing after the flexion peak (first sample above ``peak_threshold`` and
    falling), the first sample stands in for the peak, and its event is kept only if the window minimum
    is a strict local minimum before the window's end (so the unseen true peak cannot have moved it).

    Args:
        time: shape ``(n,)``, s, strictly increasing.
        knee_flexion: shape ``(n,)``, knee flexion, **positive in flexion** (rad, or any unit matching
            ``peak_threshold``).
        peak_threshold: minimum swing flexion peak (default 40 deg in rad).
        window: search window after each peak (s).
        min_peak_separation: minimum time between two swing peaks (s).

    Returns:
        Event times (s), shape ``(n_events,)``, increasing.
    """
    t = np.asarray(time, dtype=np.float64)
    f = np.asarray(knee_flexion, dtype=np.float64)
    if t.ndim != 1 or f.shape != t.shape:
        raise ValueError(f"time and knee_flexion must be 1-D of equal length, got {t.shape} and {f.shape}")
    n = t.size
    if n < 3:
        return np.empty(0)
    dt = float(np.median(np.diff(t)))
    distance = max(1, int(round(min_peak_separation / dt)))
    peaks = [int(p) for p in find_peaks(f, height=peak_threshold, distance=distance)[0]]
    # A recording that starts in swing, past its flexion peak: treat sample 0 as the peak (see below).
    edge = f[0] > peak_threshold and f[1] < f[0] and (not peaks or t[peaks[0]] - t[0] >= min_peak_separation)
    if edge:
        peaks.insert(0, 0)
    events: list[float] = []
    for p in peaks:
        stop = int(np.searchsorted(t, t[p] + window, side="right"))
        if stop <= p + 1:
            continue
        m = p + 1 + int(np.argmin(f[p + 1:stop]))
        if m >= n - 1:
            continue
        if edge and p == 0 and not (m < stop - 1 and f[m] < f[m + 1]):
            continue  # the true peak lies before the recording: accept only a clear extension minimum
        te = float(t[m])
        a, b, c = f[m - 1], f[m], f[m + 1]
        curvature = a - 2.0 * b + c
        if curvature > 0 and b <= a and b <= c:
            delta = float(np.clip(0.5 * (a - c) / curvature, -0.5, 0.5))
            te += delta * 0.5 * float(t[m + 1] - t[m - 1])
        if not events or te > events[-1]:
            events.append(te)
    return np.asarray(events, dtype=np.float64)


def _partner(name: str) -> str | None:
    if name.endswith("_r"):
        return name[:-2] + "_l"
    if name.endswith("_l"):
        return name[:-2] + "_r"
    return None


def mirror_coordinates(coordinate_names: Sequence[str], positions: ArrayLike) -> FloatArray:
    """Left-right mirror: swap ``*_r`` and ``*_l`` columns and negate :data:`MIRROR_NEGATED` columns.

    Args:
        coordinate_names: length ``n_coords``; every ``*_r`` / ``*_l`` name needs its partner.
        positions: shape ``(..., n_coords)`` (any unit; velocities mirror the same way).

    Returns:
        Mirrored array, same shape.
    """
    names = list(coordinate_names)
    q = np.asarray(positions, dtype=np.float64)
    if q.shape[-1] != len(names):
        raise ValueError(f"positions have {q.shape[-1]} columns, expected {len(names)}")
    index = {c: i for i, c in enumerate(names)}
    perm = []
    for c in names:
        partner = _partner(c)
        if partner is None:
            perm.append(index[c])
        elif partner in index:
            perm.append(index[partner])
        else:
            raise ValueError(f"cannot mirror: {c!r} has no partner {partner!r}")
    out = q[..., perm].copy()
    sign = np.array([-1.0 if c in MIRROR_NEGATED else 1.0 for c in names])
    return out * sign


def _readonly(a: ArrayLike, shape: tuple[int, ...] | None = None, what: str = "array") -> FloatArray:
    arr = np.array(a, dtype=np.float64, copy=True)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{what} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite")
    arr.setflags(write=False)
    return arr


def _mirrored_steps(strikes: dict[str, FloatArray], advance: Callable[[float, float], float]) -> list[GaitCycle]:
    """One step each: a strike of one foot, then the other's (0.25..1.0 s later), mirrored into a full cycle."""
    out: list[GaitCycle] = []
    pairs: tuple[tuple[Literal["r", "l"], Literal["r", "l"]], ...] = (("r", "l"), ("l", "r"))
    for side, other in pairs:
        for a in strikes[side]:
            later = strikes[other][strikes[other] > a]
            if later.size and 0.25 <= later[0] - a <= 1.0:
                b = float(later[0])
                out.append(GaitCycle(side, float(a), float(a + 2 * (b - a)), 2 * advance(a, b), from_step=True))
    return out


def _candidate_cycles(table: MotionTable, t: FloatArray, q: FloatArray, names: tuple[str, ...], *, knee_sign: float,
                      sides: Sequence[Literal["r", "l"]], threshold: float, window: float, one_step: bool,
                      mirror_left: bool, advance: Callable[[float, float], float]) -> list[GaitCycle]:
    """Every heel-strike-to-heel-strike cycle of ``sides`` (from the knee's flexion peaks), or, with
    ``one_step`` and none found, the mirrored single steps (:func:`_mirrored_steps`)."""
    candidates: list[GaitCycle] = []
    strikes: dict[str, FloatArray] = {}
    for side in ("r", "l") if one_step and mirror_left else sides:
        knee = f"knee_angle_{side}"
        if knee not in names:
            raise ValueError(f"{table.name!r} has no {knee!r} column for gait-event detection")
        events = detect_heel_strikes(t, knee_sign * q[:, names.index(knee)], peak_threshold=threshold,
                                     window=window)
        strikes[side] = events
        if side in sides:
            candidates.extend(GaitCycle(side, float(a), float(b), advance(a, b))
                              for a, b in zip(events[:-1], events[1:], strict=True))
    if not candidates and one_step and mirror_left:
        candidates = _mirrored_steps(strikes, advance)
    if not candidates:
        raise ValueError(
            f"no complete gait cycle in {table.name!r} ({t[0]:.2f}-{t[-1]:.2f} s): "
            "need two heel-strike events of the same foot"
            + (" (or, for one mirrored step, a strike of each foot)" if one_step and mirror_left else "")
        )
    return candidates


def _cycle_samples(c: GaitCycle, spline: CubicSpline, names: tuple[str, ...], n_phase: int, j_tx: int | None,
                   centered: Sequence[int]) -> FloatArray:
    """One cycle resampled at ``n_phase + 1`` phases, right-side convention, drift spread linearly, ``pelvis_tx``
    as the residual from the steady advance; returns the first ``n_phase`` samples ``(n_phase, n_coords)``."""
    grid = np.arange(n_phase + 1) / n_phase
    if c.from_step:  # the step, then its mirror advanced by the step length
        half = n_phase // 2
        step = spline(c.start + np.arange(half + 1) / half * (c.duration / 2))
        # spread the step's own asymmetry linearly over it, so that it ends where its mirror starts
        # (continuous at mid-cycle, periodic at the wrap); not the progression
        gap = mirror_coordinates(names, step[0]) - step[-1]
        if j_tx is not None:
            gap[j_tx] = 0.0
        step = step + np.outer(np.arange(half + 1) / half, gap)
        second = mirror_coordinates(names, step[1:])
        if j_tx is not None:
            second[:, j_tx] += step[-1, j_tx] - step[0, j_tx]
        y = np.concatenate([step, second])
    else:
        y = spline(c.start + grid * c.duration)
    if c.side == "l":
        y = mirror_coordinates(names, y)
    drift = y[-1] - y[0]
    if j_tx is not None:
        y[:, j_tx] -= y[0, j_tx]
        drift[j_tx] = 0.0
        y[:, j_tx] -= c.stride_length * grid  # residual, 0 at both ends
    y -= np.outer(grid - 0.5, drift)
    if centered:
        y[:, centered] -= y[:-1, centered].mean(axis=0)
    return np.asarray(y[:-1])


def _trial_cycles(table: MotionTable, *, knee_flexion_positive: bool, mirror_left: bool, center_heading: bool,
                  n_phase: int, peak_threshold_deg: float, window: float, one_step: bool
                  ) -> tuple[tuple[str, ...], FloatArray, FloatArray, FloatArray, float, tuple[GaitCycle, ...],
                             list[FloatArray], int | None]:
    """One recording's cycles and their samples (steps 1-4 of the module docstring, before averaging): the
    coordinate names, time ``(n,)``, positions and velocities ``(n, n_coords)``, sample rate (Hz), the kept
    cycles, one ``(n_phase, n_coords)`` array per cycle, and the index of ``pelvis_tx`` (None without it)."""
    rad = to_radians(table)
    names = rad.coordinate_names
    t = np.array(rad.time)
    q = np.array(rad.data[:, 1:])
    qd = np.gradient(q, t, axis=0, edge_order=2)
    sample_rate = 1.0 / float(np.median(np.diff(t)))
    spline = CubicSpline(t, q, axis=0)
    j_tx = names.index(_PROGRESSION) if _PROGRESSION in names else None
    centered = [names.index(c) for c in _CENTERED if c in names] if center_heading else []

    def advance(a: float, b: float) -> float:
        if j_tx is None:
            return 0.0
        x = spline(np.array([a, b]))[:, j_tx]
        return float(x[1] - x[0])

    sides: list[Literal["r", "l"]] = ["r", "l"] if mirror_left else ["r"]
    candidates = _candidate_cycles(table, t, q, names, knee_sign=1.0 if knee_flexion_positive else -1.0, sides=sides,
                                   threshold=float(np.deg2rad(peak_threshold_deg)), window=window, one_step=one_step,
                                   mirror_left=mirror_left, advance=advance)
    median = float(np.median([c.duration for c in candidates]))
    cycles = tuple(sorted((c for c in candidates if abs(c.duration - median) <= 0.25 * median),
                          key=lambda c: c.start))
    samples = [_cycle_samples(c, spline, names, n_phase, j_tx, centered) for c in cycles]
    return names, t, q, qd, sample_rate, cycles, samples, j_tx


@dataclass(frozen=True, eq=False)
class ReferenceMotion:
    """A reference recording plus its periodic mean gait cycle.

    Attributes:
        name: a label (the motion file's name).
        coordinate_names: length ``n_coords`` (for the default data, the 17 gait14dof22musc coordinates).
        time: shape ``(n_frames,)``, s.
        positions: shape ``(n_frames, n_coords)``, the recording, rad / m.
        velocities: shape ``(n_frames, n_coords)``, rad/s / m/s, central differences of ``positions``.
        sample_rate: nominal sampling rate (Hz), 1 / median frame interval.
        cycles: the gait cycles used for the mean cycle.
        cycle_positions: shape ``(n_phase, n_coords)``, the mean cycle at phases ``cycle_phase``, rad / m.
            ``pelvis_tx`` is relative to the cycle start (0 at phase 0, about ``stride_length * phase``).
        cycle_positions_std: shape ``(n_phase, n_coords)``, between-cycle standard deviation (ddof 0).
        cycle_duration: mean cycle duration T (s).
        forward_speed: mean forward (``pelvis_tx``) speed over the cycle (m/s).
    """

    name: str
    coordinate_names: tuple[str, ...]
    time: FloatArray
    positions: FloatArray
    velocities: FloatArray
    sample_rate: float
    cycles: tuple[GaitCycle, ...]
    cycle_positions: FloatArray
    cycle_positions_std: FloatArray
    cycle_duration: float
    forward_speed: float

    def __post_init__(self) -> None:
        names = tuple(self.coordinate_names)
        n = len(names)
        if len(set(names)) != n:
            raise ValueError("coordinate_names must be unique")
        time = _readonly(self.time, what="time")
        if time.ndim != 1 or time.size < 2 or not np.all(np.diff(time) > 0):
            raise ValueError("time must be 1-D, strictly increasing, with at least 2 frames")
        frames = (time.size, n)
        cyc = np.asarray(self.cycle_positions)
        if cyc.ndim != 2 or cyc.shape[1] != n or cyc.shape[0] < 4:
            raise ValueError(f"cycle_positions must have shape (n_phase >= 4, {n}), got {cyc.shape}")
        if not (np.isfinite(self.cycle_duration) and self.cycle_duration > 0):
            raise ValueError(f"cycle_duration must be > 0 s, got {self.cycle_duration!r}")
        if not np.isfinite(self.forward_speed):
            raise ValueError("forward_speed must be finite")
        if not (np.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise ValueError("sample_rate must be > 0 Hz")
        set_ = object.__setattr__
        set_(self, "coordinate_names", names)
        set_(self, "time", time)
        set_(self, "positions", _readonly(self.positions, frames, "positions"))
        set_(self, "velocities", _readonly(self.velocities, frames, "velocities"))
        set_(self, "cycle_positions", _readonly(cyc, what="cycle_positions"))
        std = _readonly(self.cycle_positions_std, cyc.shape, "cycle_positions_std")
        set_(self, "cycle_positions_std", std)
        set_(self, "cycles", tuple(self.cycles))
        set_(self, "sample_rate", float(self.sample_rate))
        set_(self, "cycle_duration", float(self.cycle_duration))
        set_(self, "forward_speed", float(self.forward_speed))
        # Periodic spline in phase through the mean cycle (pelvis_tx: its drift-free residual).
        n_phase = cyc.shape[0]
        grid = np.arange(n_phase + 1) / n_phase
        values = np.vstack([cyc, cyc[:1]])
        j = self._progression_index
        if j is not None:
            residual = cyc[:, j] - self.stride_length * grid[:-1]
            values[:, j] = np.append(residual, residual[0])
        set_(self, "_spline", CubicSpline(grid, values, axis=0, bc_type="periodic"))

    # ----------------------------------------------------------------------------------------------
    @property
    def n_coords(self) -> int:
        return len(self.coordinate_names)

    @property
    def n_phase(self) -> int:
        """Number of stored mean-cycle samples."""
        return int(self.cycle_positions.shape[0])

    @property
    def cycle_phase(self) -> FloatArray:
        """Phases of ``cycle_positions``: ``k / n_phase`` for k = 0..n_phase-1, shape ``(n_phase,)``."""
        return np.arange(self.n_phase) / self.n_phase

    @property
    def cycle_velocities(self) -> FloatArray:
        """Mean-cycle velocities at ``cycle_phase``, shape ``(n_phase, n_coords)``, rad/s / m/s."""
        return self.sample(self.cycle_phase)[1]

    @property
    def stride_length(self) -> float:
        """Forward distance per cycle (m): ``forward_speed * cycle_duration``."""
        return self.forward_speed * self.cycle_duration

    @property
    def duration(self) -> float:
        """Length of the recording (s)."""
        return float(self.time[-1] - self.time[0])

    @property
    def _progression_index(self) -> int | None:
        names = self.coordinate_names
        return names.index(_PROGRESSION) if _PROGRESSION in names else None

    def index(self, coordinate: str) -> int:
        """Column of ``coordinate`` in the position / velocity arrays."""
        try:
            return self.coordinate_names.index(coordinate)
        except ValueError:
            raise KeyError(f"no coordinate {coordinate!r} in reference {self.name!r}") from None

    # ----------------------------------------------------------------------------------------------
    def sample(self, phase: ArrayLike, *, cumulative: bool = False) -> tuple[FloatArray, FloatArray]:
        """Mean-cycle positions and velocities at ``phase``.

        Args:
            phase: any shape ``S``; gait phase in cycles, 0 = right heel strike (proxy). Values are wrapped
                into [0, 1), so ``sample(0.0) == sample(1.0)``.
            cumulative: if True, ``phase`` counts cycles since the start (e.g. ``t / cycle_duration``) and
                ``pelvis_tx`` keeps growing by ``stride_length`` per cycle, so every coordinate is continuous
                in ``phase``. If False (default), ``pelvis_tx`` is relative to the current cycle's start and
                drops by ``stride_length`` at the wrap; all other coordinates are periodic.

        Returns:
            ``(positions, velocities)``, each of shape ``S + (n_coords,)``; rad / m and rad/s / m/s. The
            velocities are the exact time derivatives of the returned positions (phase rate
            ``1 / cycle_duration``) and are periodic for every coordinate.
        """
        phi = np.asarray(phase, dtype=np.float64)
        if not np.all(np.isfinite(phi)):
            raise ValueError("phase must be finite")
        turns = np.floor(phi)
        frac = phi - turns
        frac = np.where(frac >= 1.0, 0.0, frac)  # guards -tiny -> 1.0 round-off
        spline: CubicSpline = self._spline  # type: ignore[attr-defined]
        pos = np.asarray(spline(frac), dtype=np.float64)
        vel = np.asarray(spline(frac, 1), dtype=np.float64) / self.cycle_duration
        j = self._progression_index
        if j is not None:
            pos[..., j] += self.stride_length * (phi if cumulative else frac)
            vel[..., j] += self.forward_speed
        return pos, vel

    def sample_at_time(self, t: ArrayLike, *, phase_offset: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """``sample(phase_offset + t / cycle_duration, cumulative=True)``: track the mean cycle over time.

        Args:
            t: any shape ``S``, s since the episode start (may exceed the recording's length).
            phase_offset: phase at ``t = 0``.

        Returns:
            ``(positions, velocities)``, each ``S + (n_coords,)``; ``pelvis_tx`` grows at ``forward_speed``.
        """
        tt = np.asarray(t, dtype=np.float64)
        return self.sample(phase_offset + tt / self.cycle_duration, cumulative=True)

    # ----------------------------------------------------------------------------------------------
    @classmethod
    def from_table(cls, table: MotionTable, **kwargs: Any) -> ReferenceMotion:
        """Build a reference from one motion table (degrees or radians; all non-time columns are coordinates):
        :meth:`from_tables` of ``[table]``, keyword arguments as there.

        A recording with no complete gait cycle (two heel strikes of the same foot) but one step (a heel strike
        followed by the other foot's) still gives a reference with ``one_step`` (default): the cycle is that
        step followed by its left-right mirror (:func:`mirror_coordinates`; a symmetric gait assumed), its
        duration twice the step time and its stride twice the step length; the step's own asymmetry (its end
        against the mirror of its start) is spread linearly over it, so the cycle is continuous at mid-cycle.
        ``cycles`` then holds cycles with ``from_step=True``.
        """
        return cls.from_tables([table], **kwargs)

    @classmethod
    def from_tables(
        cls,
        tables: Sequence[MotionTable],
        *,
        knee_flexion_positive: bool = False,
        mirror_left: bool = True,
        center_heading: bool = True,
        n_phase: int = 100,
        peak_threshold_deg: float = 40.0,
        window: float = 0.35,
        name: str | None = None,
        one_step: bool = True,
    ) -> ReferenceMotion:
        """A reference from several trials of the same walk: every trial's cycles (each kept or dropped by its
        own duration median; one mirrored step for a trial without a cycle, see :meth:`from_table`) averaged
        together. The trials must have the same coordinates. ``time``, ``positions`` and ``velocities`` are
        the first trial's; each cycle's ``start`` / ``end`` are times of its own trial.

        Args:
            tables: the recordings; each needs ``knee_angle_r`` (and ``knee_angle_l`` with ``mirror_left``).
            knee_flexion_positive: the tables' knee sign convention (False: gait14dof22musc, flexion < 0).
            mirror_left: also use left cycles, mirrored into right-referenced cycles.
            center_heading: remove each cycle's mean ``pelvis_rotation`` and ``pelvis_tz``.
            n_phase: mean-cycle samples per cycle (>= 4).
            peak_threshold_deg: minimum swing knee-flexion peak for the event detector (deg).
            window: event search window after each swing peak (s).
            name: label (default: the first table's name).
            one_step: build the cycle from one mirrored step when a trial has no complete cycle
                (:meth:`from_table`).

        Raises:
            ValueError: no trial, trials with different coordinates, a trial without a complete gait cycle (nor,
                with ``one_step``, a step), or one that cannot be mirrored.
        """
        if not tables:
            raise ValueError("from_tables needs at least one motion table")
        if n_phase < 4 or (one_step and n_phase % 2):
            raise ValueError(f"n_phase must be >= 4 (and even with one_step), got {n_phase}")
        trials = [_trial_cycles(tb, knee_flexion_positive=knee_flexion_positive, mirror_left=mirror_left,
                                center_heading=center_heading, n_phase=n_phase,
                                peak_threshold_deg=peak_threshold_deg, window=window, one_step=one_step)
                  for tb in tables]
        names, t, q, qd, sample_rate, _, _, j_tx = trials[0]
        for tb, tr in zip(tables[1:], trials[1:]):
            if tr[0] != names:
                raise ValueError(f"trial {tb.name!r} has other coordinates than {tables[0].name!r}: "
                                 f"{sorted(set(tr[0]) ^ set(names))}")
        cycles = tuple(c for tr in trials for c in tr[5])
        samples = [y for tr in trials for y in tr[6]]
        grid = np.arange(n_phase + 1) / n_phase
        table = tables[0]
        stack = np.stack(samples)  # (n_cycles, n_phase, n_coords)
        mean = stack.mean(axis=0)
        std = stack.std(axis=0)
        duration = float(np.mean([c.duration for c in cycles]))
        stride = float(np.mean([c.stride_length for c in cycles]))
        speed = stride / duration
        if j_tx is not None:
            mean[:, j_tx] += stride * grid[:-1]
        return cls(
            name=table.name if name is None else name,
            coordinate_names=names,
            time=t,
            positions=q,
            velocities=qd,
            sample_rate=sample_rate,
            cycles=cycles,
            cycle_positions=mean,
            cycle_positions_std=std,
            cycle_duration=duration,
            forward_speed=speed,
        )

    @classmethod
    def from_mot(cls, path: str | os.PathLike[str], **kwargs: object) -> ReferenceMotion:
        """:meth:`from_table` on :func:`~musclewalk.motion.mot.read_mot` ``(path)``; kwargs as there."""
        return cls.from_table(read_mot(path), **kwargs)


def load_default(data_dir: str | os.PathLike[str] | None = None) -> ReferenceMotion:
    """The overground reference (Rajagopal 2016 subject, about 1.26 m/s, gait14dof22musc convention)."""
    d = Path(data_dir) if data_dir is not None else imitation_data_dir()
    return ReferenceMotion.from_mot(d / DEFAULT_OVERGROUND_FILE)


def load_treadmill(data_dir: str | os.PathLike[str] | None = None) -> ReferenceMotion:
    """The treadmill reference (OpenSim subject01, 1.13 m/s belt speed added to pelvis_tx)."""
    d = Path(data_dir) if data_dir is not None else imitation_data_dir()
    return ReferenceMotion.from_mot(d / DEFAULT_TREADMILL_FILE)
