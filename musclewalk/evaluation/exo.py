"""``musclewalk exo evaluate RUN --wearer PROFILE``: healthy unassisted vs impaired unassisted vs impaired assisted.

Three conditions, each over the same ``episodes`` deterministic episodes (reset seeds ``seed + i``; ``seconds``
long, default 20 s), starting from the reference gait at the phases ``phases`` (default evenly spaced over the
cycle, ``i / episodes``: 0, 0.2, 0.4, 0.6, 0.8 for 5; ``random_phases=True``: a random phase per seed, as in
training):

- ``healthy_unassisted``: the wearer's controller on the unimpaired model, no device;
- ``impaired_unassisted``: the same controller with the impairment ``PROFILE``, no device;
- ``impaired_assisted``: the run's ExoWalk env with that impairment and its device, the trained policy setting
  the torques (deterministic: its mean action).

Per episode: survival (``duration_s``, ``walks``: the whole episode at 1.2 +/- 0.2 m/s), speed, the cumulative
RMSE against the human reference (``cumulative_rmse_deg``, as ``act evaluate``), stance fraction per side and
step symmetry index (:mod:`musclewalk.motion.gait_metrics`), the wearer's effort (mean sum of squared
activations per step) and its ratio to the healthy wearer's, a metabolic estimate (Umberger 2003 with Uchida
2016's changes, :func:`metabolic_figures`: mean power, W/kg of the wearer's own mass, and cost of transport), and
for the device: peak |torque| per joint
(N m), positive and negative mechanical work per second (W). Per condition: the mean gait cycle of hip, knee and
ankle angles (deg, both sides, from heel strike) and, assisted, of the exo torques (N m); ``cycle_rmse_to_healthy_deg``
is the sum over those 6 angles of the RMSE between the condition's mean cycle and the healthy wearer's.

Writes ``OUT/exo_evaluation.json``, ``OUT/exo_evaluation.md``, ``OUT/exo_cycles.png`` (gait cycles and exo
torque profiles) and every episode's rollout as ``OUT/rollouts/<condition>_<i>.npz`` and ``.mot`` (the
coordinates in degrees, to load in OpenSim), atomically; ``OUT`` defaults to ``RUN/exo_eval_<PROFILE>``.

(Formerly ``musclewalk.exo.evaluate``.)
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from musclewalk.atomic_io import atomic_write_json, atomic_write_text
from musclewalk.envs.rollout import Rollout, record_episode
from musclewalk.evaluation.evaluate import episode_metrics, portable_path
from musclewalk.motion.gait_metrics import heel_strikes_from_grf, nanmean, segment_cycles

if TYPE_CHECKING:
    from musclewalk.exo.env import ExoWalkEnv

FloatArray = NDArray[np.float64]

CONDITIONS = ("healthy_unassisted", "impaired_unassisted", "impaired_assisted")
#: The angles of the gait-cycle comparison (each side).
CYCLE_JOINTS = ("hip_flexion", "knee_angle", "ankle_angle")
N_PHASE = 101
SPEED_BAND_M_S = (1.0, 1.4)
EVALUATION_JSON, EVALUATION_MD, CYCLES_PNG = "exo_evaluation.json", "exo_evaluation.md", "exo_cycles.png"
#: Every episode's rollout, ``<condition>_<i>.npz`` (radians) and ``.mot`` (degrees, for the OpenSim GUI).
ROLLOUT_DIR = "rollouts"


class _FixedPhase(gym.Wrapper):
    """Resets at the reference phase :attr:`phase` (None: the env's own choice)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.phase: float | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        opts = dict(options or {})
        if self.phase is not None:
            opts.setdefault("phase", self.phase)
        return self.env.reset(seed=seed, options=opts)


class _WearerDriven(gym.Wrapper):
    """A walking env whose actions come from the wearer's own controller, restarted at every reset."""

    def __init__(self, env: gym.Env, controller: Any) -> None:
        super().__init__(env)
        self.controller = controller

    def reset(self, **kwargs: Any) -> Any:
        out = self.env.reset(**kwargs)
        self.controller.reset(self.env, None)
        return out


def _frames(exo: bool) -> tuple[Callable[[Any], None], dict[str, list[FloatArray]]]:
    """An ``on_frame`` recorder of the wearer's 296-dim observation (float64) and, with ``exo``, the applied exo
    torques (N m) and the driven coordinates' speeds (rad/s)."""
    store: dict[str, list[FloatArray]] = {"obs": [], "torque": [], "speed": []}

    def on_frame(e: Any) -> None:
        u = e.unwrapped
        store["obs"].append(np.array(u.physics.observation(), dtype=np.float64))
        if exo:
            store["torque"].append(np.array(u.torque, dtype=np.float64))
            store["speed"].append(u.joint_speeds())

    return on_frame, store


def metabolic_figures(obs: FloatArray, physics: Any, muscle_mass_kg: FloatArray, body_mass_kg: float,
                      distance_m: float, dt: float) -> dict[str, float]:
    """Umberger (2003) / Uchida (2016) metabolic estimate of one episode (:mod:`musclewalk.evaluation.metabolics`)
    from the wearer's observations ``obs`` (shape ``(T, 296)``; frames 1.. are the steps), with the excitation
    taken as the activation, each muscle's mass that of the *unimpaired* anatomy ``muscle_mass_kg`` (shape
    ``(22,)``, kg: weakness is modelled as less force, not less muscle) and the basal rate of ``body_mass_kg``:
    mean whole-body power (W), per kg (W/kg) and the cost of transport (J/(kg m), NaN if it did not move on)."""
    from musclewalk.evaluation.metabolics import cost_of_transport, metabolic_power, rates_from_observations

    thelen = getattr(physics.stepper, "thelen", None)
    rates = rates_from_observations(obs[1:], physics.layout, physics.muscle_parameters, thelen=thelen,
                                    muscle_mass_kg=muscle_mass_kg)
    power = metabolic_power(rates, body_mass_kg)
    cot = (cost_of_transport(power, dt, distance_m, body_mass_kg) if distance_m > 0.1 else float("nan"))
    return {"metabolic_power_W": float(power.mean()), "metabolic_power_W_per_kg": float(power.mean() / body_mass_kg),
            "cost_of_transport_J_per_kg_m": cot}


def _cycles(r: Rollout, series: dict[str, FloatArray], threshold: float = 50.0) -> dict[str, FloatArray]:
    """Mean gait cycle (shape ``(N_PHASE,)``) of each series (shape ``(T,)``), keyed ``<name>``; a name ending in
    ``_r`` / ``_l`` is cut at that side's heel strikes. Series with fewer than 2 strikes are left out."""
    strikes = {s: heel_strikes_from_grf(r.time, r.vertical_grf(s), threshold) for s in "rl"}
    out = {}
    for name, v in series.items():
        st = strikes[name[-1]]
        c = segment_cycles(r.time, v, st, N_PHASE)
        if len(c):
            out[name] = c
    return out


def _angles(r: Rollout) -> dict[str, FloatArray]:
    return {f"{j}_{s}": np.rad2deg(r.coordinate(f"{j}_{s}")) for j in CYCLE_JOINTS for s in "rl"}


def _mean_cycles(per_episode: Sequence[dict[str, FloatArray]]) -> dict[str, FloatArray]:
    keys = sorted({k for d in per_episode for k in d})
    return {k: np.concatenate([d[k] for d in per_episode if k in d]).mean(axis=0) for k in keys}


def cycle_rmse_sum(cycles: dict[str, FloatArray], healthy: dict[str, FloatArray]) -> float:
    """Sum over the angles both have of the RMSE (deg) between two mean gait cycles (shapes ``(N_PHASE,)``);
    NaN if they share none."""
    common = [k for k in healthy if k in cycles]
    if not common:
        return float("nan")
    return float(sum(np.sqrt(np.mean((cycles[k] - healthy[k]) ** 2)) for k in common))


def exo_episode_metrics(r: Rollout, healthy_effort: float, torque: FloatArray | None, speed: FloatArray | None,
                        coordinates: Sequence[str], dt: float, seconds: float) -> dict[str, Any]:
    """:func:`~musclewalk.evaluation.evaluate.episode_metrics` plus the module docstring's exo and effort figures.
    ``torque`` / ``speed``: shape ``(T, n)`` (N m, rad/s; frame ``k`` holds what acted over step ``k``), or
    None unassisted."""
    m = episode_metrics(r)
    m["walks"] = bool(not r.terminated and not r.sim_unstable and r.duration >= seconds - 1e-9
                      and SPEED_BAND_M_S[0] <= m["speed_m_s"] <= SPEED_BAND_M_S[1])
    a = r.activation[1:] if r.n_steps >= 1 else r.activation
    effort = float(np.mean(np.sum(a * a, axis=1)))
    m["wearer_effort"] = effort
    m["wearer_effort_ratio"] = effort / healthy_effort
    if torque is not None and speed is not None and len(torque) > 1:
        tq, sp = torque[1:], speed[1:]
        p = tq * sp
        m["exo_peak_torque_N_m"] = dict(zip(coordinates, np.max(np.abs(tq), axis=0).tolist()))
        m["exo_positive_power_W"] = float(np.sum(np.where(p > 0, p, 0.0)) * dt / r.duration)
        m["exo_negative_power_W"] = float(np.sum(np.where(p < 0, p, 0.0)) * dt / r.duration)
    return m


def _summary(eps: Sequence[dict[str, Any]]) -> dict[str, Any]:
    keys = ("duration_s", "speed_m_s", "cumulative_rmse_deg", "stance_fraction_r", "stance_fraction_l",
            "step_symmetry_index", "wearer_effort", "wearer_effort_ratio", "metabolic_power_W",
            "metabolic_power_W_per_kg", "cost_of_transport_J_per_kg_m", "exo_positive_power_W",
            "exo_negative_power_W")
    out: dict[str, Any] = {"episodes": len(eps), "walks": int(sum(e["walks"] for e in eps)),
                           "fell": int(sum(bool(e["terminated"]) for e in eps))}
    for k in keys:
        out[k] = nanmean([e.get(k, float("nan")) for e in eps])
    peaks = [e["exo_peak_torque_N_m"] for e in eps if "exo_peak_torque_N_m" in e]
    if peaks:
        out["exo_peak_torque_N_m"] = {c: float(max(p[c] for p in peaks)) for c in peaks[0]}
    return out


def exo_evaluate(run_dir: str | os.PathLike[str], wearer: str | None = None, *, episodes: int = 5,
                 seconds: float = 20.0, out: str | os.PathLike[str] | None = None, seed: int = 0,
                 checkpoint: str | None = None, phases: Sequence[float] | None = None,
                 random_phases: bool = False) -> Path:
    """Evaluate an ``exo train`` run (module docstring) with impairment ``wearer`` (default: the run's own);
    returns the path of ``exo_evaluation.json``."""
    from musclewalk.envs.make import make_env
    from musclewalk.envs.run_folder import load_run
    from musclewalk.envs.walk import WalkEnv
    from musclewalk.exo.wearer import make_wearer
    from musclewalk.model.devices import load_device
    from musclewalk.model.impairments import load_impairment

    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    if not seconds > 0:
        raise ValueError(f"--seconds must be > 0, got {seconds}")
    if phases is not None and random_phases:
        raise ValueError("give either phases or random_phases, not both")
    if phases is not None and len(phases) != episodes:
        raise ValueError(f"--phases has {len(phases)} values for {episodes} episodes")
    starts: list[float | None] = ([None] * episodes if random_phases else
                                  [float(p) % 1.0 for p in phases] if phases is not None else
                                  [i / episodes for i in range(episodes)])
    import musclewalk.envs as envs
    from musclewalk.exo.env import ExoConfig

    run = load_run(run_dir, checkpoint)
    if run.env_id not in envs.EXO_ENV_IDS:
        raise ValueError(f"{run_dir} was not trained on an ExoWalk env ({run.env_id})")
    exo_cfg = ExoConfig.from_kwargs(**{**envs.EXO_ENV_IDS[run.env_id], **run.env_kwargs})
    dt = exo_cfg.walk.control_dt
    steps = int(round(seconds / dt))
    profile = (None if wearer == "healthy" else wearer) if wearer is not None else exo_cfg.walk.impairment
    if profile is not None:
        load_impairment(profile)  # a bad name fails before any rollout
    healthy_cfg = dataclasses.replace(exo_cfg.walk, impairment=None, device=None)
    impaired_cfg = dataclasses.replace(exo_cfg.walk, impairment=profile, device=None)
    out_dir = (Path(out) if out is not None else
               Path(run_dir) / f"exo_eval_{Path(profile).stem if profile is not None else 'healthy'}")
    (out_dir / ROLLOUT_DIR).mkdir(parents=True, exist_ok=True)

    from musclewalk.evaluation.metabolics import muscle_mass

    healthy_walk = WalkEnv(healthy_cfg)  # the healthy condition's env, and the wearer's own anatomy
    hp = healthy_walk.physics.muscle_parameters
    healthy_mass = muscle_mass(hp.max_isometric_force, hp.optimal_fiber_length)
    human_mass = float(healthy_walk.physics.model.body_subtreemass[0])
    results: dict[str, Any] = {}
    cycles: dict[str, dict[str, FloatArray]] = {}
    healthy_effort = None
    for cond in CONDITIONS:
        if cond == "impaired_assisted":
            fixed = _FixedPhase(make_env(run.env_id, {**run.env_kwargs, "impairment": profile},
                                         max_episode_steps=steps))
            env: gym.Env = fixed
            policy = run.predict
            healthy_effort = float(cast("ExoWalkEnv", env.unwrapped).healthy_effort)
        else:
            walk = healthy_walk if cond == "healthy_unassisted" else WalkEnv(impaired_cfg)
            fixed = _FixedPhase(gym.wrappers.TimeLimit(walk, steps))
            env = _WearerDriven(fixed, make_wearer(exo_cfg.wearer))
            policy = env.controller.act
        eps, cyc = [], []
        try:
            for i in range(episodes):
                fixed.phase = starts[i]
                assisted = cond == "impaired_assisted"
                on_frame, store = _frames(assisted)
                r = record_episode(env, policy, seed=seed + i, on_frame=on_frame)
                stem = f"{cond}_{i:03d}"
                r.save_npz(out_dir / ROLLOUT_DIR / f"{stem}.npz")
                r.write_mot(out_dir / ROLLOUT_DIR / f"{stem}.mot", name=f"{Path(run_dir).name} {stem}")
                tq = np.asarray(store["torque"]) if assisted else None
                sp = np.asarray(store["speed"]) if assisted else None
                tx = r.coordinate_names.index("pelvis_tx")
                u: Any = env.unwrapped  # a WalkEnv or an ExoWalkEnv
                metabolic = metabolic_figures(np.asarray(store["obs"]), u.physics, healthy_mass,
                                              human_mass, float(r.coordinates[-1, tx] - r.coordinates[0, tx]), dt)
                series = _angles(r)
                if tq is not None:
                    coords = u.device.coordinates
                    series.update({f"exo_{c}": tq[:, k] for k, c in enumerate(coords)})
                eps.append((r, tq, sp, metabolic))
                cyc.append(_cycles(r, series))
        finally:
            env.close()
        results[cond] = eps
        cycles[cond] = _mean_cycles(cyc)
    assert healthy_effort is not None
    coords_all = load_device(exo_cfg.device).coordinates
    report: dict[str, Any] = {
        "run_dir": portable_path(run_dir), "model_path": portable_path(run.model_path), "env_id": run.env_id,
        "env_kwargs": run.env_kwargs, "device": exo_cfg.device, "wearer": exo_cfg.wearer, "impairment": profile,
        "impairment_description": load_impairment(profile).description if profile else "healthy",
        "seconds": seconds, "episodes": episodes, "seed": seed, "start_phases": starts,
        "wearer_mass_kg": human_mass,
        "healthy_effort": healthy_effort,
        "speed_band_m_s": list(SPEED_BAND_M_S), "conditions": {},
    }
    for cond in CONDITIONS:
        ep_metrics = [{**exo_episode_metrics(r, healthy_effort, tq, sp, coords_all, dt, seconds), **met}
                      for r, tq, sp, met in results[cond]]
        report["conditions"][cond] = {
            "summary": {**_summary(ep_metrics), "cycle_rmse_to_healthy_deg":
                        cycle_rmse_sum(cycles[cond], cycles["healthy_unassisted"])},
            "episode_list": ep_metrics,
            "mean_cycles": {k: v.tolist() for k, v in cycles[cond].items()},
        }
    path = atomic_write_json(out_dir / EVALUATION_JSON, report)
    atomic_write_text(out_dir / EVALUATION_MD, evaluation_markdown(report))
    plot_cycles(report, out_dir / CYCLES_PNG)
    return path


def _f(x: Any, nd: int = 2) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{nd}f}"


def _phases(starts: Sequence[float | None]) -> str:
    return "random" if any(p is None for p in starts) else ", ".join(f"{p:.2f}" for p in starts)


def condition_labels(report: dict[str, Any]) -> list[str]:
    """Column titles of the three conditions; a healthy evaluation (no impairment) says so."""
    if report.get("impairment") is None:
        return ["healthy unassisted", "healthy unassisted (no impairment)", "healthy assisted"]
    return [c.replace("_", " ") for c in CONDITIONS]


def evaluation_markdown(report: dict[str, Any]) -> str:
    """The three conditions side by side (Markdown)."""
    c = report["conditions"]
    rows = [("walks the whole episode at 1.2 ± 0.2 m/s", "walks", lambda v: f"{v} / {report['episodes']}"),
            ("fell", "fell", lambda v: f"{v} / {report['episodes']}"),
            ("episode (s)", "duration_s", _f), ("speed (m/s)", "speed_m_s", _f),
            ("cumulative RMSE vs the human reference (deg)", "cumulative_rmse_deg", lambda v: _f(v, 1)),
            ("gait-cycle RMSE vs the healthy wearer (deg, 6 angles)", "cycle_rmse_to_healthy_deg",
             lambda v: _f(v, 1)),
            ("stance fraction r", "stance_fraction_r", _f), ("stance fraction l", "stance_fraction_l", _f),
            ("step symmetry index", "step_symmetry_index", _f),
            ("wearer effort (sum a^2 per step)", "wearer_effort", _f),
            ("wearer effort / healthy", "wearer_effort_ratio", _f),
            ("metabolic power, Umberger (W/kg)", "metabolic_power_W_per_kg", _f),
            ("metabolic cost of transport (J/(kg m))", "cost_of_transport_J_per_kg_m", _f),
            ("exo positive power (W)", "exo_positive_power_W", lambda v: _f(v, 1)),
            ("exo negative power (W)", "exo_negative_power_W", lambda v: _f(v, 1))]
    lines = [f"# Exoskeleton evaluation: {report['run_dir']}", "",
             f"Device `{report['device']}`, wearer `{report['wearer']}`, impairment `{report['impairment']}` "
             f"({report['impairment_description']}); {report['episodes']} deterministic episodes of "
             f"{report['seconds']:.0f} s (reset seeds {report['seed']}.."
             f"{report['seed'] + report['episodes'] - 1}, start phases {_phases(report['start_phases'])}); "
             f"healthy effort {report['healthy_effort']:.3f}. Means over episodes (RMSE and stance over the time "
             "walked).", "", "| | " + " | ".join(condition_labels(report)) + " |",
             "|---|" + "---|" * len(CONDITIONS)]
    for label, key, fmt in rows:
        lines.append(f"| {label} | " + " | ".join(fmt(c[k]["summary"].get(key, float("nan"))) for k in CONDITIONS)
                     + " |")
    peaks = c["impaired_assisted"]["summary"].get("exo_peak_torque_N_m", {})
    if peaks:
        lines += ["", "Exo peak |torque| (N m): " + ", ".join(f"{k} {v:.1f}" for k, v in peaks.items())]
    return "\n".join(lines) + "\n"


#: Line colours of the conditions in the figures.
COLOURS = {"healthy_unassisted": "0.2", "impaired_unassisted": "tab:red", "impaired_assisted": "tab:blue"}


def cycles_figure(report: dict[str, Any]) -> Any:
    """A matplotlib figure of the three conditions' mean gait cycles (hip, knee, ankle; right row, left row) and
    the exo torque profiles (last column), from an ``exo_evaluation.json`` dict."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(16, 7), constrained_layout=True)
    x = np.linspace(0, 100, N_PHASE)
    for row, side in enumerate("rl"):
        for col, j in enumerate(CYCLE_JOINTS):
            ax = axes[row, col]
            for cond in CONDITIONS:
                cyc = report["conditions"][cond]["mean_cycles"].get(f"{j}_{side}")
                if cyc is not None:
                    ax.plot(x, cyc, color=COLOURS[cond], label=cond.replace("_", " "))
            ax.set_title(f"{j}_{side}")
            ax.set_xlabel("% gait cycle (from heel strike)")
            ax.set_ylabel("deg")
        ax = axes[row, 3]
        for name, cyc in report["conditions"]["impaired_assisted"]["mean_cycles"].items():
            if name.startswith("exo_") and name.endswith(f"_{side}"):
                ax.plot(x, cyc, label=name[4:])
        ax.set_title(f"exo torque, {'right' if side == 'r' else 'left'} (assisted)")
        ax.set_xlabel("% gait cycle")
        ax.set_ylabel("N m")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=7)
    return fig


def plot_cycles(report: dict[str, Any], path: Path) -> Path:
    """:func:`cycles_figure` written to ``path`` (PNG, atomically)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from musclewalk.atomic_io import atomic_write_bytes

    fig = cycles_figure(report)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
