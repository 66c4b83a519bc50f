"""Run a reflex parameter file and measure its gait (``musclewalk control run`` / ``control evaluate``).

Episodes start from the reference gait at a chosen phase (``init='reference'``, ``reset(options={"phase": p})``),
optionally perturbed (``reset_noise``: the env's ``reset_noise_scale``, U(-s, s) rad and rad/s on each free
rotational coordinate and its speed, drawn by the reset seed).
Gait metrics of one episode (:func:`gait_metrics`; heel strikes are the vertical GRF crossing 50 N upwards,
:func:`musclewalk.motion.gait_metrics.heel_strikes_from_grf`):

- ``speed``: forward pelvis displacement / duration (m/s); ``lateral_drift``: largest sideways pelvis
  excursion from the start (m, 3-D).
- ``stride_time_{r,l}`` (s) and ``stride_length_{r,l}`` (m, pelvis displacement) between strikes of one foot;
- ``stance_fraction_{r,l}``: share of the complete cycles the foot is loaded (human: about 0.60);
- ``symmetry_index``: step-time symmetry ``2 |T_r - T_l| / (T_r + T_l)``;
- ``knee_swing_peak_{r,l}``: mean over cycles of the peak knee flexion (deg; it is reached in swing);
- ``heel_strike_first_{r,l}``: share of strikes at which the foot is pitched toes-up (the calcaneus' Euler
  angle about z > 0, i.e. the heel lands first), and ``foot_pitch_at_strike_{r,l}`` (deg, mean);
- ``trunk_lean``: mean and peak |forward pitch of the torso| (deg; torso body Euler angle about z);
- gait cycles of hip flexion, knee angle and ankle angle per foot (0..100 % between its strikes) and their
  RMSE (deg) against the reference's mean cycle (the reference is right-referenced; left cycles compare with
  the right-leg reference, as in ``musclewalk compare``);
- ``clock_cumulative_rmse``: what ``act evaluate`` reads for a policy that moves like this, and what a clone of
  the controller inherits: the sum over the free rotational coordinates of the RMSE (deg) against the reference
  on the env's phase clock, over the first :data:`CLOCK_SECONDS` s (``act evaluate``'s episode). It counts the
  gait's shape, and its phase drift against the reference (a cadence off the reference's, a start that lags);
- ``aligned_cumulative_rmse``: the same sum for the gait's mean right cycle (heel strike to heel strike,
  time-normalised) against the reference's mean cycle, at the phase offset within +-0.1 cycle that minimises it
  (``aligned_phase_offset``; the reference's phase 0 is its knee-extension event, about 3 % before contact).
  It is what the clock figure would read if this gait were locked to the reference's clock: its shape alone.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from musclewalk.configs import atomic_write_bytes, atomic_write_json, atomic_write_text
from musclewalk.control import optimize
from musclewalk.control.optimize import env_id_for
from musclewalk.control.params import ReflexParams
from musclewalk.control.reflex import ReflexController
from musclewalk.envs.rollout import Rollout, record_episode, tracking_rmse_per_dof
from musclewalk.model.render import render_frame, write_animation
from musclewalk.motion.gait_metrics import (
    TRANSLATIONS,
    cumulative_rmse_deg,
    heel_strikes_from_grf,
    knee_swing_peak,
    mean_stride_time,
    nanmean,
    rmse,
    segment_cycles,
    stance_fraction,
    step_symmetry_index,
)

FloatArray = NDArray[np.float64]
#: The episode (s) over which ``clock_cumulative_rmse`` is read: ``act evaluate``'s 10-s episodes.
CLOCK_SECONDS = 10.0
#: Phase offsets (cycles) tried by :func:`aligned_cumulative_rmse`.
ALIGN_OFFSETS = np.round(np.arange(-0.1, 0.1 + 1e-9, 0.005), 3)
N_PHASE = 101
JOINTS: tuple[tuple[str, str], ...] = (("hip_flexion", "hip flexion"), ("knee_angle", "knee angle"),
                                      ("ankle_angle", "ankle angle"))
assert tuple(j for j, _ in JOINTS) == optimize.GAIT_JOINTS  # reference_cycles is the optimiser's
#: What the issue asks of a shipped walk (checked in ``evaluation.md``).
TARGETS: dict[str, tuple[float, float]] = {
    "speed": (1.15, 1.35), "stance_fraction": (0.55, 0.65), "symmetry_index": (0.0, 0.1),
    "knee_swing_peak": (45.0, 70.0), "heel_strike_first": (1.0, 1.0), "trunk_lean_mean": (0.0, 10.0),
    "lateral_drift": (0.0, 0.3),
}


class _PhaseStart(gym.Wrapper):
    """Resets at a fixed reference phase."""

    def __init__(self, env: gym.Env, phase: float) -> None:
        super().__init__(env)
        self.phase = float(phase)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        return self.env.reset(seed=seed, options={"phase": self.phase, **(options or {})})


def load_controller(params: str | os.PathLike[str] | ReflexParams, env: str | None = None,
                    init_activation: float | None = None, reset_noise: float = 0.0) -> ReflexController:
    """The controller of a parameter file (or :class:`ReflexParams`) on ``env`` (default: the file's ``env_id``),
    starting from the reference gait (``init='reference'``, then the file's ``env_kwargs``), with
    ``init_activation`` overriding the file's activation at reset and ``reset_noise`` > 0 (rad, rad/s) setting
    the env's ``reset_noise_scale``."""
    p = params if isinstance(params, ReflexParams) else ReflexParams.load(params)
    kw = {"init": "reference", **p.env_kwargs}
    if init_activation is not None:
        kw["init_activation"] = float(init_activation)
    if not (math.isfinite(reset_noise) and 0.0 <= reset_noise <= 0.5):
        raise ValueError(f"reset noise must be in [0, 0.5] (rad, rad/s), got {reset_noise!r}")
    if reset_noise > 0:
        kw["reset_noise_scale"] = float(reset_noise)
    return ReflexController(p, env_id_for(env) if env else p.env_id, kw)


def record(ctrl: ReflexController, seconds: float, phase: float, gif_frames: list[Any] | None = None,
           seed: int = 0) -> tuple[Rollout, dict[str, FloatArray]]:
    """One episode of ``ctrl`` from the reference at ``phase`` (env reset seed ``seed``): the :class:`Rollout`
    and extra per-frame series ``{"foot_pitch_r", "foot_pitch_l", "torso_pitch"}`` (rad, shape ``(T,)``)."""
    steps = int(round(seconds / 0.01))
    env = _PhaseStart(ctrl.make_env(steps), phase)
    if gif_frames is not None:
        env.unwrapped.render_mode = "rgb_array"
    u: Any = env.unwrapped  # the walking env behind the wrappers
    L = u.observation_layout
    ir, il, it = (L.index("body_pos_rot", f"{b}.z") for b in ("calcn_r", "calcn_l", "torso"))
    extra: dict[str, list[float]] = {"foot_pitch_r": [], "foot_pitch_l": [], "torso_pitch": []}

    def on_frame(e: Any) -> None:
        o = u.physics.observation()
        extra["foot_pitch_r"].append(float(o[ir]))
        extra["foot_pitch_l"].append(float(o[il]))
        extra["torso_pitch"].append(float(o[it]))
        if gif_frames is not None and len(extra["torso_pitch"]) % 4 == 1:  # 25 frames per s
            gif_frames.append(render_frame(u) if not gif_frames else u.render())

    ctrl.reset(env)
    try:
        r = record_episode(env, ctrl.act, seed=int(seed), on_frame=on_frame)
    finally:
        env.close()
    return r, {k: np.asarray(v) for k, v in extra.items()}


def aligned_cumulative_rmse(r: Rollout, strikes_r: FloatArray, reference: Any,
                            offsets: FloatArray = ALIGN_OFFSETS) -> tuple[float, float]:
    """The shape of a gait against the reference, phase drift removed.

    Args:
        r: the episode; its free rotational coordinates (``r.free_coordinates`` but the translations) are scored.
        strikes_r: right heel-strike times (s), shape ``(n,)``; cycles between consecutive strikes.
        reference: a :class:`~musclewalk.motion.reference.ReferenceMotion` (rad), right-referenced.
        offsets: phase offsets (cycles) of the reference tried.

    Returns:
        ``(sum over coordinates of the RMSE in deg between the mean right cycle and the reference's mean cycle
        sampled at phases linspace(0, 1, N_PHASE) + offset, at the offset minimising that sum; the offset)``;
        ``(nan, nan)`` with fewer than 2 strikes.
    """
    coords = [c for c in r.free_coordinates if c not in TRANSLATIONS]
    if len(strikes_r) < 2:
        return float("nan"), float("nan")
    q = np.stack([r.coordinate(c) for c in coords], axis=1)
    mean_cycle = np.mean(segment_cycles(r.time, q, strikes_r, N_PHASE), axis=0)  # (N_PHASE, n_coords) rad
    cols = [reference.index(c) for c in coords]
    u = np.linspace(0.0, 1.0, N_PHASE)
    best = (math.inf, math.nan)
    for off in offsets:
        ref = reference.sample(u + float(off))[0][:, cols]
        total = float(np.sum(np.rad2deg(np.sqrt(np.mean((mean_cycle - ref) ** 2, axis=0)))))
        if total < best[0]:
            best = (total, float(off))
    return best


def clock_cumulative_rmse(r: Rollout, seconds: float = CLOCK_SECONDS) -> float:
    """``act evaluate``'s cumulative RMSE (deg, :func:`~musclewalk.motion.gait_metrics.cumulative_rmse_deg`) of the
    episode's first ``seconds`` s against the reference on the env's phase clock."""
    return cumulative_rmse_deg(tracking_rmse_per_dof(r, seconds))


def reference_motion(ctrl: ReflexController) -> Any:
    """The controller's env's reference (a :class:`~musclewalk.motion.reference.ReferenceMotion`, rad; the
    optimiser's per-process cache, :func:`musclewalk.control.optimize.reference_motion`)."""
    return optimize.reference_motion(str(ctrl.env_kwargs.get("reference", "overground")))


def reference_cycles(ctrl: ReflexController) -> dict[str, FloatArray]:
    """The reference mean cycle of each joint of :data:`JOINTS` (right leg), deg, shape ``(N_PHASE,)``: the
    optimiser's gait-term reference (:func:`musclewalk.control.optimize.reference_cycles`; read-only, cached)."""
    return optimize.reference_cycles(str(ctrl.env_kwargs.get("reference", "overground")))


def gait_metrics(r: Rollout, extra: dict[str, FloatArray], ref: dict[str, FloatArray],
                 threshold: float = 50.0, reference: Any = None) -> tuple[dict[str, Any], dict[str, FloatArray]]:
    """Metrics of one episode (module docstring) and its gait cycles ``{"knee_angle_r": (n, N_PHASE) deg}``;
    ``ref``: :func:`reference_cycles`; ``reference``: the :class:`~musclewalk.motion.reference.ReferenceMotion` for
    ``aligned_cumulative_rmse`` (NaN without it)."""
    t = r.time
    x, z = r.coordinate("pelvis_tx"), r.coordinate("pelvis_tz")
    m: dict[str, Any] = {"duration": r.duration, "fell": bool(r.terminated or r.sim_unstable),
                         "speed": float((x[-1] - x[0]) / r.duration) if r.duration > 0 else 0.0,
                         "lateral_drift": float(np.max(np.abs(z - z[0])))}
    strikes = {s: heel_strikes_from_grf(t, r.vertical_grf(s), threshold) for s in "rl"}
    cycles: dict[str, FloatArray] = {}
    for s in "rl":
        st = strikes[s]
        m[f"strikes_{s}"] = int(st.size)
        m[f"stride_time_{s}"] = mean_stride_time(st)
        xs = np.interp(st, t, x)
        m[f"stride_length_{s}"] = float(np.mean(np.diff(xs))) if st.size >= 2 else float("nan")
        m[f"stance_fraction_{s}"] = stance_fraction(t, r.vertical_grf(s), st, threshold)
        pitch = np.interp(st, t, extra[f"foot_pitch_{s}"]) if st.size else np.zeros(0)
        m[f"heel_strike_first_{s}"] = float(np.mean(pitch > 0)) if st.size else float("nan")
        m[f"foot_pitch_at_strike_{s}"] = float(np.rad2deg(np.mean(pitch))) if st.size else float("nan")
        for j, _ in JOINTS:
            c = segment_cycles(t, np.rad2deg(r.coordinate(f"{j}_{s}")), st, N_PHASE)
            cycles[f"{j}_{s}"] = c
            m[f"rmse_{j}_{s}"] = float(np.mean([rmse(ci, ref[j]) for ci in c])) if len(c) else float("nan")
        m[f"knee_swing_peak_{s}"] = knee_swing_peak(t, np.rad2deg(r.coordinate(f"knee_angle_{s}")), st, N_PHASE)
    m["symmetry_index"] = step_symmetry_index(strikes["r"], strikes["l"])
    m["clock_cumulative_rmse"] = clock_cumulative_rmse(r)
    m["aligned_cumulative_rmse"], m["aligned_phase_offset"] = (
        aligned_cumulative_rmse(r, strikes["r"], reference) if reference is not None else (math.nan, math.nan))
    lean = np.rad2deg(np.abs(extra["torso_pitch"][1:]))
    m["trunk_lean_mean"] = float(np.mean(lean)) if lean.size else float("nan")
    m["trunk_lean_peak"] = float(np.max(lean)) if lean.size else float("nan")
    return m, cycles


def summarise(episodes: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Means over episodes (NaN-aware), both feet pooled where a metric is per foot, and the target checks."""
    keys = [k for k in episodes[0] if isinstance(episodes[0][k], (int, float)) and not isinstance(episodes[0][k], bool)]
    out: dict[str, Any] = {"episodes": len(episodes), "falls": int(sum(e["fell"] for e in episodes))}
    for k in keys:
        out[k] = nanmean([e[k] for e in episodes])
    for k in ("stance_fraction", "knee_swing_peak", "heel_strike_first", "stride_time", "stride_length"):
        out[k] = nanmean([e[f"{k}_{s}"] for e in episodes for s in "rl"])
    checks = {}
    for k, (lo, hi) in TARGETS.items():
        if k in ("stance_fraction", "knee_swing_peak", "heel_strike_first"):
            vals = [e[f"{k}_{s}"] for e in episodes for s in "rl"]
        else:
            vals = [e[k] for e in episodes]
        checks[k] = bool(all(math.isfinite(v) and lo - 1e-9 <= v <= hi + 1e-9 for v in vals))
    checks["no_fall"] = out["falls"] == 0
    out["targets_met"] = checks
    return out


def plot_cycles(cycles: Sequence[dict[str, FloatArray]], ref: dict[str, FloatArray], path: Path,
                title: str) -> Path:
    """Gait cycles (mean +- sd over all episodes' cycles, per foot) next to the reference, one panel per joint."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ph = np.linspace(0, 100, N_PHASE)
    fig, axes = plt.subplots(1, len(JOINTS), figsize=(13, 3.8), layout="constrained")
    for ax, (j, label) in zip(axes, JOINTS):
        ax.plot(ph, ref[j], "k", lw=2, label="human reference")
        for s, col in (("r", "tab:blue"), ("l", "tab:orange")):
            c = [cy[f"{j}_{s}"] for cy in cycles if len(cy[f"{j}_{s}"])]
            if not c:
                continue
            allc = np.concatenate(c)
            mu, sd = allc.mean(axis=0), allc.std(axis=0)
            ax.plot(ph, mu, color=col, label=f"reflex, {'right' if s == 'r' else 'left'} ({len(allc)} cycles)")
            ax.fill_between(ph, mu - sd, mu + sd, color=col, alpha=0.2)
        ax.set(title=label, xlabel="gait cycle from heel strike (%)", ylabel="deg")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _default_seconds(ctrl: ReflexController) -> float:
    return 30.0 if ctrl.params.dimension == 2 else 20.0


def run_controller(params: str | os.PathLike[str] | ReflexParams, *, seconds: float | None = None,
                   phase: float = 0.0, env: str | None = None, mot: str | None = None, gif: str | None = None,
                   init_activation: float | None = None) -> Rollout:
    """One episode; optionally the ``.mot`` (OpenSim, degrees) and a GIF (25 fps; needs a GL backend)."""
    ctrl = load_controller(params, env, init_activation)
    frames: list[Any] | None = [] if gif else None
    r, _ = record(ctrl, seconds or _default_seconds(ctrl), phase, frames)
    if mot:
        r.write_mot(mot, name="reflex controller")
    if gif and frames:
        write_animation(frames, gif, fps=25.0)
    return r


def random_phases(n: int, seed: int = 0) -> tuple[float, ...]:
    """``n`` start phases drawn uniformly from [0, 1) by ``numpy.random.default_rng(seed)`` (``control evaluate
    --random-starts N --seed S``): starts between the ones a controller was tuned on, reproducibly."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"random starts must be an integer >= 1, got {n!r}")
    return tuple(float(p) for p in np.random.default_rng(seed).uniform(0.0, 1.0, n))


def evaluate_params(params: str | os.PathLike[str] | ReflexParams, *, seconds: float | None = None,
                    phases: Sequence[float] = (0.0, 0.2, 0.4, 0.6, 0.8), env: str | None = None,
                    out: str | os.PathLike[str] | None = None, init_activation: float | None = None,
                    reset_noise: float = 0.0, reset_seeds: Sequence[int] = (0,)) -> dict[str, Any]:
    """Gait metrics over one episode per start: each phase of ``phases`` with each env reset seed of
    ``reset_seeds`` (with ``reset_noise`` > 0 each seed perturbs the start differently: small perturbations of
    one start); with ``out``: evaluation.json / .md, gait_cycles.png and each episode's ``.mot``."""
    seeds = [int(s) for s in reset_seeds]
    if not seeds:
        raise ValueError("control evaluate needs at least one reset seed (--perturbed N >= 1)")
    if len(seeds) > 1 and reset_noise <= 0:
        raise ValueError("several reset seeds (--perturbed N > 1) without reset noise repeat one episode: it needs "
                         "--reset-noise S > 0")
    ctrl = load_controller(params, env, init_activation, reset_noise)
    secs = seconds or _default_seconds(ctrl)
    ref, reference = reference_cycles(ctrl), reference_motion(ctrl)
    episodes, cycles = [], []
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
    k = 0
    for ph in phases:
        for seed in seeds:
            r, extra = record(ctrl, secs, ph, seed=seed)
            m, c = gait_metrics(r, extra, ref, reference=reference)
            m["phase"] = float(ph)
            m["reset_seed"] = seed
            episodes.append(m)
            cycles.append(c)
            if out:
                tag = f"_seed_{seed}" if len(seeds) > 1 else ""
                r.write_mot(Path(out) / f"episode_{k}_phase_{ph:.2f}{tag}.mot", name=f"reflex, phase {ph:.2f}{tag}")
            k += 1
    ev = {"params": str(params) if not isinstance(params, ReflexParams) else "(in memory)", "env_id": ctrl.env_id,
          "env_kwargs": ctrl.env_kwargs, "seconds": secs, "phases": list(map(float, phases)),
          "reset_noise": float(reset_noise), "reset_seeds": seeds,
          "summary": summarise(episodes), "episodes": episodes}
    if out:
        o = Path(out)
        atomic_write_json(o / "evaluation.json", ev)
        atomic_write_text(o / "evaluation.md", evaluation_markdown(ev))
        plot_cycles(cycles, ref, o / "gait_cycles.png", f"{ctrl.env_id}: reflex controller, {len(phases)} starts")
    return ev


def _f(v: Any, nd: int = 2) -> str:
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{nd}f}"


def evaluation_markdown(ev: dict[str, Any]) -> str:
    s = ev["summary"]
    noise = ev.get("reset_noise", 0.0)
    perturbed = (f", each perturbed at the reset (reset noise {noise:g} rad, rad/s; reset seeds "
                 f"{', '.join(map(str, ev.get('reset_seeds', [0])))})" if noise > 0 else "")
    lines = [f"# Reflex controller: {ev['params']}", "", f"{ev['env_id']}, {ev['seconds']:g} s episodes from reference "
             f"phases {', '.join(f'{p:g}' for p in ev['phases'])}{perturbed}; env kwargs `{ev['env_kwargs']}`.", "",
             "| # | phase | duration (s) | fell | speed (m/s) | stance r / l | SI | knee peak r / l (deg) | "
             "heel first r / l | trunk lean mean / peak (deg) | lateral drift (m) | knee RMSE r (deg) | "
             f"cumulative RMSE on the clock, first {CLOCK_SECONDS:g} s / aligned (deg) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, e in enumerate(ev["episodes"]):
        seed = f" (seed {e['reset_seed']})" if noise > 0 else ""
        lines.append(f"| {k} | {e['phase']:.2f}{seed} | {e['duration']:.2f} | {e['fell']} | {_f(e['speed'])} | "
                     f"{_f(e['stance_fraction_r'])} / {_f(e['stance_fraction_l'])} | {_f(e['symmetry_index'], 3)} | "
                     f"{_f(e['knee_swing_peak_r'], 1)} / {_f(e['knee_swing_peak_l'], 1)} | "
                     f"{_f(e['heel_strike_first_r'])} / {_f(e['heel_strike_first_l'])} | "
                     f"{_f(e['trunk_lean_mean'], 1)} / {_f(e['trunk_lean_peak'], 1)} | {_f(e['lateral_drift'])} | "
                     f"{_f(e['rmse_knee_angle_r'], 1)} | {_f(e.get('clock_cumulative_rmse'), 1)} / "
                     f"{_f(e.get('aligned_cumulative_rmse'), 1)} |")
    lines += ["", "## Targets (issue 12)", "", "| metric | target | met on every start |", "|---|---|---|"]
    for key, (lo, hi) in TARGETS.items():
        lines.append(f"| {key} | {lo:g} .. {hi:g} | {s['targets_met'][key]} |")
    lines.append(f"| no fall | {ev['seconds']:g} s | {s['targets_met']['no_fall']} |")
    return "\n".join(lines) + "\n"
