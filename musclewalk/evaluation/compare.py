"""``musclewalk compare``: the study's tables and figures across evaluated runs.

Writes into ``--out``::

    compare.md                  the tables side by side with the study's figures, and the figures
    compare.csv                 the same numbers, long format: table, metric, unit, run, label, value, study
    learning_curves.png         episode length and reward against environment steps (Figure 4.2)
    gait_cycles_r.png           hip flexion, hip adduction, knee, ankle over the right gait cycle (Figure 4.3)
    gait_cycles_l.png           the same for the left leg (Figure 4.4)
    fiber_forces_<label>.png    bifemsh, vasti, soleus, tib_ant fibre forces over two gait cycles (Figures 7.1, 7.2)

Gait cycles are segmented at heel strikes found from the vertical ground reaction force
(:func:`musclewalk.motion.gait_metrics.heel_strikes_from_grf`). A run whose rollouts have fewer than 2 strikes
of a foot has no complete cycle; it is then cut on the reference's phase clock instead (cycle ``k`` from phase
``k`` to ``k + 1``), and the report says so.
"""

from __future__ import annotations

import csv
import io
import json
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from musclewalk.atomic_io import atomic_write_bytes, atomic_write_text
from musclewalk.envs.rollout import Rollout
from musclewalk.envs.run_folder import CONFIG_FILE, MONITOR_FILE
from musclewalk.evaluation.evaluate import EVALUATION_FILE, evaluate_run, load_evaluation, load_rollouts
from musclewalk.motion.gait_metrics import (
    REFERENCE_STANCE_FRACTION,
    TABLE_MUSCLES,
    heel_strikes_from_grf,
    segment_cycles,
    segment_span,
)

FloatArray = NDArray[np.float64]

# The study's figures, by label, as issue 13 quotes them from the thesis; a label the study lacks prints "n/a".
#: Table 4.2: cumulative RMSE (deg) over the 14 DoF.
STUDY_CUMULATIVE_RMSE_DEG: dict[str, float] = {"VAE": 148.8280, "AE": 159.9797, "PPO": 171.9396}
#: Table 4.3: summed right + left activation, by muscle.
STUDY_ACTIVATION_SUM: dict[str, dict[str, float]] = {
    "AE": {"bifemsh": 0.99, "vasti": 0.69, "soleus": 0.34, "tib_ant": 1.21},
    "VAE": {"bifemsh": 0.84, "vasti": 0.45, "soleus": 0.43, "tib_ant": 1.3}}
#: Table 4.4: summed right + left fibre force (N), by muscle.
STUDY_FIBER_FORCE_SUM_N: dict[str, dict[str, float]] = {
    "AE": {"bifemsh": 688.68, "vasti": 382.27, "soleus": 147.71, "tib_ant": 665.79},
    "VAE": {"bifemsh": 585.92, "vasti": 219.13, "soleus": 173.05, "tib_ant": 717.08}}
#: The study's claims over PPO+IL (%): mean episode duration and mean cumulative reward.
STUDY_GAIN_OVER_PPO_PCT: dict[str, dict[str, float]] = {
    "mean_episode_duration": {"AE": 131.0, "VAE": 102.0, "PPO": 0.0},
    "mean_cumulative_reward": {"AE": 23.0, "VAE": 9.0, "PPO": 0.0}}

#: The gait-cycle panels of Figures 4.3 / 4.4: (coordinate without side, title).
GAIT_PANELS: tuple[tuple[str, str], ...] = (("hip_flexion", "hip flexion"), ("hip_adduction", "hip adduction"),
                                            ("knee_angle", "knee angle"), ("ankle_angle", "ankle angle"))
BAND_DEG = 10.0
N_PHASE = 101


@dataclass
class RunResult:
    """An evaluated run: its evaluation dict, rollouts and display label."""

    evaluation: dict[str, Any]
    rollouts: list[Rollout]
    label: str
    run_dir: Path
    extra: dict[str, Any] = field(default_factory=dict)


# -- pure helpers --------------------------------------------------------------------------------------------
def _monitor_rows(path: Path) -> list[tuple[float, float, float]]:
    """``(absolute end time, length, reward)`` of each episode of one Monitor CSV (its header's ``t_start`` plus
    the row's relative ``t``; a missing or unreadable header counts as 0, an unreadable row is skipped)."""
    text = path.read_text().splitlines()
    t_start = 0.0
    if text and text[0].startswith("#"):
        try:
            t_start = float(json.loads(text[0][1:]).get("t_start", 0.0))
        except (ValueError, AttributeError, TypeError):
            t_start = 0.0
    rows = []
    for rec in csv.DictReader([ln for ln in text if ln and not ln.startswith("#")]):
        try:
            rows.append((t_start + float(rec["t"]), float(rec["l"]), float(rec["r"])))
        except (KeyError, TypeError, ValueError):
            continue
    return rows


def read_monitor(monitor_dir: str | os.PathLike[str]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Episodes of a run's SB3 Monitor CSVs: the workers of each session merged in wall-clock order (each file's
    ``t_start`` + ``t``), the sessions joined as the run's timeline.

    A resumed session (``resume<S>_*.monitor.csv``) went on from the checkpoint at step S, so the episodes an
    earlier session ran past step S (between that checkpoint and its kill) are dropped: they were run again,
    and the curve counts them once, as an uninterrupted run would. A session's steps are counted from its
    start (0, or S). Files of other names are ignored.

    Returns:
        ``(steps, length, reward)``, each ``(n_episodes,)``: cumulative environment steps at each episode's end
        (all workers together), episode length (steps) and episode reward. Empty arrays if there are none.
    """
    d = Path(monitor_dir)
    sessions: dict[int, list[tuple[float, float, float]]] = {}
    for path in sorted(d.glob("*.monitor.csv")) if d.is_dir() else []:
        m = MONITOR_FILE.match(path.name)
        if m is not None:
            sessions.setdefault(int(m.group(1) or 0), []).extend(_monitor_rows(path))
    steps: list[float] = []
    length: list[float] = []
    reward: list[float] = []
    for start in sorted(sessions):
        keep = int(np.searchsorted(np.asarray(steps), start, side="right"))  # episodes ended by step S
        del steps[keep:], length[keep:], reward[keep:]
        rows = sorted(sessions[start])
        ls = np.asarray([r[1] for r in rows])
        steps.extend((start + np.cumsum(ls)).tolist())
        length.extend(ls.tolist())
        reward.extend(r[2] for r in rows)
    as_array = lambda v: np.asarray(v, dtype=np.float64)  # noqa: E731
    return as_array(steps), as_array(length), as_array(reward)


def moving_average(x: FloatArray, window: int) -> FloatArray:
    """Trailing moving average (shorter at the start), same shape ``(n,)``."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    k = np.arange(1, x.size + 1)
    lo = np.maximum(k - window, 0)
    return (c[k] - c[lo]) / (k - lo)


def rollout_cycles(rollouts: Sequence[Rollout], coordinate: str, side: str,
                   threshold: float = 50.0) -> tuple[FloatArray, str]:
    """Gait cycles of ``coordinate`` (a full name, e.g. ``knee_angle_r``) across rollouts, in **degrees**.

    Cycles run between consecutive heel strikes of foot ``side`` (``"r"`` / ``"l"``). If no rollout has 2
    strikes, cycles are cut on the reference phase clock (phase ``k`` to ``k + 1``; left cycles shifted by half a
    cycle). Returns ``((n_cycles, N_PHASE), mode)`` with mode ``"heel strikes"``, ``"reference clock"`` or
    ``"partial"`` (episodes shorter than one cycle: the values at their phase within the cycle, NaN elsewhere).
    """
    out = []
    for r in rollouts:
        strikes = heel_strikes_from_grf(r.time, r.vertical_grf(side), threshold)
        if strikes.size >= 2:
            out.append(segment_cycles(r.time, np.rad2deg(r.coordinate(coordinate)), strikes, N_PHASE))
    if out:
        return np.concatenate(out), "heel strikes"
    offset = 0.0 if side == "r" else 0.5
    for r in rollouts:
        ph = r.phase - offset
        ks = np.arange(np.ceil(ph[0]), np.floor(ph[-1]) + 1)
        if ks.size >= 2:
            strikes = np.interp(ks, ph, r.time)
            out.append(segment_cycles(r.time, np.rad2deg(r.coordinate(coordinate)), strikes, N_PHASE))
    if out:
        return np.concatenate(out), "reference clock"
    partial = []
    for r in rollouts:  # shorter than one cycle: the values at their phase within the cycle, NaN elsewhere
        ph = r.phase - offset
        frac = ph - np.floor(ph[0])
        grid = np.linspace(0.0, 1.0, N_PHASE)
        y = np.interp(grid, frac, np.rad2deg(r.coordinate(coordinate)), left=np.nan, right=np.nan)
        partial.append(y)
    return np.asarray(partial), "partial"


def two_cycle_span(r: Rollout, side: str = "r", threshold: float = 50.0) -> tuple[float, float, str]:
    """``(start, end, mode)`` of two gait cycles of ``r`` (s): from the first to the third heel strike of
    ``side``, else ``[0, 2 * cycle_duration]`` clipped to the episode (mode ``"reference clock"``)."""
    s = heel_strikes_from_grf(r.time, r.vertical_grf(side), threshold)
    if s.size >= 3:
        return float(s[0]), float(s[2]), "heel strikes"
    return 0.0, float(min(r.duration, 2.0 * r.cycle_duration)), "reference clock"


def fiber_axis(r: Rollout, start: float, end: float, mode: str) -> FloatArray:
    """The x axis (%) of a :func:`two_cycle_span`: 0..200 % of two heel-strike cycles, or on the reference clock
    ``100 * t / cycle_duration`` (shorter than 200 % when the episode is); ``(2 * N_PHASE - 1,)``."""
    n = 2 * N_PHASE - 1
    if mode == "heel strikes":
        return np.linspace(0.0, 200.0, n)
    return np.linspace(100.0 * start / r.cycle_duration, 100.0 * end / r.cycle_duration, n)


# -- loading ---------------------------------------------------------------------------------------------------
def resolve_run(path: str | os.PathLike[str], out: Path, episodes: int, max_steps: int | None) -> RunResult:
    """An evaluation folder, or a run folder (evaluated now into ``out/evaluations/<name>`` if it has no
    ``evaluation.json``)."""
    p = Path(path)
    if (p / EVALUATION_FILE).is_file():
        ev = load_evaluation(p)
    elif (p / CONFIG_FILE).is_file():
        ev = load_evaluation(evaluate_run(p, episodes, out=out / "evaluations" / p.name, max_steps=max_steps))
    else:
        raise FileNotFoundError(f"{p} holds neither {EVALUATION_FILE} nor a run's {CONFIG_FILE}")
    run_dir = Path(ev.get("run_dir", p))
    return RunResult(ev, load_rollouts(ev), str(ev.get("label", "PPO")), run_dir if run_dir.is_dir() else p)


def unique_labels(results: Sequence[RunResult]) -> None:
    """Make labels unique by appending the run folder's name where two runs share a label."""
    counts: dict[str, int] = {}
    for r in results:
        counts[r.label] = counts.get(r.label, 0) + 1
    for r in results:
        if counts[r.label] > 1:
            r.extra["kind"] = r.label
            r.label = f"{r.label} ({r.run_dir.name})"


# -- figures ---------------------------------------------------------------------------------------------------
def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def plot_learning_curves(results: Sequence[RunResult], path: Path, window: int = 20) -> dict[str, int]:
    """Figure 4.2: episode length and reward against steps; returns episodes found per label."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    found = {}
    for r in results:
        steps, length, reward = read_monitor(r.run_dir / "monitor")
        found[r.label] = int(steps.size)
        if steps.size:
            marker = "o" if steps.size < 30 else None  # a handful of episodes would be invisible as a line
            axes[0].plot(steps, moving_average(length, window), marker=marker, label=r.label)
            axes[1].plot(steps, moving_average(reward, window), marker=marker, label=r.label)
    for ax, name in zip(axes, ("episode length (steps)", "episode reward")):
        ax.set_xlabel("environment steps")
        ax.set_ylabel(f"{name}, moving average of {window}")
        ax.grid(alpha=0.3)
        if any(found.values()):
            ax.legend()
        else:
            ax.text(0.5, 0.5, "no Monitor logs", ha="center", transform=ax.transAxes)
    fig.suptitle("Learning curves")
    save_figure(fig, path)
    return found


def reference_cycle_deg(results: Sequence[RunResult], coordinate: str) -> FloatArray | None:
    """The reference of the first run over one right-referenced cycle, ``(N_PHASE,)`` deg (None if unknown)."""
    from musclewalk.envs.walk import load_reference

    for r in results:
        try:
            ref = load_reference(str(r.evaluation.get("env_kwargs", {}).get("reference", "overground")))
        except (FileNotFoundError, ValueError):
            continue
        pos, _ = ref.sample(np.linspace(0.0, 1.0, N_PHASE))
        return np.rad2deg(pos[:, ref.index(coordinate)])
    return None


def plot_gait_cycles(results: Sequence[RunResult], side: str, path: Path) -> dict[str, tuple[str, int]]:
    """Figures 4.3 (``side="r"``) / 4.4 (``"l"``): mean rollout cycle per run over the reference +/- 10 deg band.
    Returns ``{label: (mode, n_cycles)}``."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), layout="constrained")
    phase = np.linspace(0.0, 100.0, N_PHASE)
    modes: dict[str, tuple[str, int]] = {}
    for ax, (coord, title) in zip(axes.ravel(), GAIT_PANELS):
        # the reference is right-referenced; a left cycle (from a left heel strike) mirrors onto the right one
        ref = reference_cycle_deg(results, f"{coord}_r")
        if ref is not None:
            ax.fill_between(phase, ref - BAND_DEG, ref + BAND_DEG, color="0.85", label=f"reference ± {BAND_DEG:g}°")
            ax.plot(phase, ref, color="k", lw=1.5, label="reference")
        for r in results:
            cycles, mode = rollout_cycles(r.rollouts, f"{coord}_{side}", side)
            modes[r.label] = (mode, int(cycles.shape[0]) if mode != "partial" else 0)
            if cycles.size:
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN phases of a partial cycle
                    mean = np.nanmean(cycles, axis=0)
                style = "-" if mode == "heel strikes" else "--"
                ax.plot(phase, mean, style, label=f"{r.label} ({mode})")
        ax.set_title(f"{title} ({side})")
        ax.set_xlabel("gait cycle (%)")
        ax.set_ylabel("deg")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Gait cycles, {'right' if side == 'r' else 'left'} leg")
    save_figure(fig, path)
    return modes


def plot_fiber_forces(result: RunResult, path: Path) -> str:
    """Figures 7.1 / 7.2: fibre forces of :data:`TABLE_MUSCLES` (right and left) over two gait cycles of the
    first rollout; returns the segmentation mode."""
    plt = _plt()
    r = result.rollouts[0]
    start, end, mode = two_cycle_span(r)
    x = fiber_axis(r, start, end, mode)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), layout="constrained")
    for ax, m in zip(axes.ravel(), TABLE_MUSCLES):
        for side, style in (("r", "-"), ("l", "--")):
            y = segment_span(r.time, r.muscle("fiber_force", f"{m}_{side}"), start, end, x.size)
            ax.plot(x, y, style, label=f"{m}_{side}")
        ax.set_title(m)
        ax.set_xlabel("gait cycle (%)" if mode == "heel strikes" else "time / reference cycle (%)")
        ax.set_ylabel("fibre force (N)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{result.label}: fibre forces over two gait cycles ({mode})")
    save_figure(fig, path)
    return mode


# -- tables ----------------------------------------------------------------------------------------------------
def gain_pct(value: float, base: float) -> float:
    """``100 (value / base - 1)``: the study's "+131 %" form; NaN where ``base`` is 0."""
    return 100.0 * (value / base - 1.0) if base != 0 else float("nan")


def table_rows(results: Sequence[RunResult]) -> list[dict[str, Any]]:
    """Long-format rows: table, metric, unit, run, label, value, study (study figure or None)."""
    rows: list[dict[str, Any]] = []

    def add(table: str, metric: str, unit: str, r: RunResult, value: Any, study: Any = None) -> None:
        rows.append({"table": table, "metric": metric, "unit": unit, "run": str(r.run_dir), "label": r.label,
                     "value": value, "study": study})

    base = next((r.evaluation for r in results if r.extra.get("kind", r.label) == "PPO"), None)
    for r in results:
        ev, kind = r.evaluation, r.extra.get("kind", r.label)
        add("episodes", "mean_episode_duration", "s", r, ev["mean_episode_duration_s"])
        add("episodes", "mean_cumulative_reward", "1", r, ev["mean_cumulative_reward"])
        if base is not None:  # the study's comparison: each variant against the (first) PPO+IL run
            for metric, key in (("mean_episode_duration", "mean_episode_duration_s"),
                                ("mean_cumulative_reward", "mean_cumulative_reward")):
                add("episodes", f"{metric}_over_ppo", "%", r, gain_pct(ev[key], base[key]),
                    STUDY_GAIN_OVER_PPO_PCT[metric].get(kind))
        add("4.2", "cumulative_rmse", "deg", r, ev["cumulative_rmse_deg"], STUDY_CUMULATIVE_RMSE_DEG.get(kind))
        for c, v in ev["rmse_per_dof"].items():
            add("4.2", f"rmse_{c}", ev["rmse_units"][c], r, v)
        add("gait", "stance_fraction_r", "1", r, ev.get("stance_fraction_r"), REFERENCE_STANCE_FRACTION)
        add("gait", "stance_fraction_l", "1", r, ev.get("stance_fraction_l"), REFERENCE_STANCE_FRACTION)
        add("gait", "step_symmetry_index", "1", r, ev.get("step_symmetry_index"), 0.0)
        for m in TABLE_MUSCLES:
            add("4.3", f"activation_{m}_r+l", "1", r, ev["activation_sum"][m],
                STUDY_ACTIVATION_SUM.get(kind, {}).get(m))
            add("4.4", f"fiber_force_{m}_r+l", "N", r, ev["fiber_force_sum_N"][m],
                STUDY_FIBER_FORCE_SUM_N.get(kind, {}).get(m))
    return rows


def _fmt(v: Any, nd: int = 2) -> str:
    if v is None:
        return "n/a"
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f"{x:.{nd}f}" if np.isfinite(x) else "n/a"


def _side_by_side(rows: list[dict[str, Any]], labels: Sequence[str], table: str, nd: int) -> list[str]:
    metrics = list(dict.fromkeys(r["metric"] for r in rows if r["table"] == table))
    head = "| metric | unit | " + " | ".join(f"{lb} | study {lb}" for lb in labels) + " |"
    out = [head, "|" + "---|" * (2 + 2 * len(labels))]
    for m in metrics:
        cells, unit = [], ""
        for lb in labels:
            hit = [r for r in rows if r["table"] == table and r["metric"] == m and r["label"] == lb]
            unit = hit[0]["unit"] if hit else unit
            cells += [_fmt(hit[0]["value"], nd) if hit else "n/a", _fmt(hit[0]["study"], nd) if hit else "n/a"]
        out.append(f"| {m} | {unit} | " + " | ".join(cells) + " |")
    return out


def compare_runs(runs: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str], *, episodes: int = 1,
                 max_steps: int | None = None) -> Path:
    """Write the comparison report of ``runs`` (run or evaluation folders) into ``out``; returns ``compare.md``."""
    if not runs:
        raise ValueError("compare needs at least one RUN")
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    results = [resolve_run(p, out_dir, episodes, max_steps) for p in runs]
    unique_labels(results)
    labels = [r.label for r in results]
    rows = table_rows(results)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["table", "metric", "unit", "run", "label", "value", "study"])
    w.writeheader()
    w.writerows({**r, "study": "" if r["study"] is None else r["study"]} for r in rows)
    atomic_write_text(out_dir / "compare.csv", buf.getvalue())

    monitors = plot_learning_curves(results, out_dir / "learning_curves.png")
    modes = {s: plot_gait_cycles(results, s, out_dir / f"gait_cycles_{s}.png") for s in "rl"}
    fibre = {}
    for r in results:
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in r.label)
        fibre[r.label] = (f"fiber_forces_{safe}.png", plot_fiber_forces(r, out_dir / f"fiber_forces_{safe}.png"))

    md = ["# Comparison of runs", "", "| label | run | episodes | walking episodes (>= 2 heel strikes) |",
          "|---|---|---|---|"]
    md += [f"| {r.label} | `{r.run_dir}` | {r.evaluation['episodes']} | {r.evaluation['walking_episodes']} |"
           for r in results]
    md += ["", "## Episodes", "",
           "With a PPO (+IL, no encoder) run among them, `*_over_ppo` is each run's mean against the first one's "
           "(%; the study's claims: AE +131 % and VAE +102 % episode duration, +23 % and +9 % cumulative reward).",
           ""] + _side_by_side(rows, labels, "episodes", 2)
    md += ["", "## Table 4.2: tracking error against the reference", "",
           "Cumulative RMSE: the sum of the per-DoF RMSEs (deg) over the rotational free coordinates; the pelvis "
           "translations (m) are listed but not summed. Study figures: VAE 148.8, AE 160.0, PPO 171.9 deg.", ""]
    md += _side_by_side(rows, labels, "4.2", 2)
    md += ["", "## Table 4.3: summed right + left activation (mean over time)", ""]
    md += _side_by_side(rows, labels, "4.3", 3)
    md += ["", "## Table 4.4: summed right + left fibre force (mean over time, N)", ""]
    md += _side_by_side(rows, labels, "4.4", 1)
    md += ["", "The study reports Tables 4.3 and 4.4 for its AE and VAE agents only (n/a elsewhere)."]
    md += ["", "## Gait quality", "",
           "Stance fraction: share of each foot's complete gait cycles with vertical GRF above the threshold "
           f"(human walking: about {REFERENCE_STANCE_FRACTION:.0%}, in the 'study' column). Step symmetry index: "
           "2 |T_r - T_l| / (T_r + T_l) of the right and left step times (0 = symmetric; a dragged leg or a limp "
           "shows here). n/a: no complete gait cycle (fewer than 2 heel strikes).", ""]
    md += _side_by_side(rows, labels, "gait", 2)
    md += ["", "## Figures", "", "Learning curves (Figure 4.2): ![learning curves](learning_curves.png)", ""]
    missing = [lb for lb, n in monitors.items() if n == 0]
    if missing:
        md += [f"No Monitor episodes for: {', '.join(missing)}.", ""]
    md += ["Gait cycles, right (Figure 4.3): ![right](gait_cycles_r.png)", "",
           "Gait cycles, left (Figure 4.4): ![left](gait_cycles_l.png)", "",
           f"The grey band is the reference ± {BAND_DEG:g} deg (OpenSim sign conventions: knee flexion negative).", "",
           "| label | right cycles | left cycles |", "|---|---|---|"]
    for lb in labels:
        md.append(f"| {lb} | {_mode_text(*modes['r'][lb])} | {_mode_text(*modes['l'][lb])} |")
    if any(modes[s][lb][0] != "heel strikes" for s in "rl" for lb in labels):
        md += ["", "Where a run's rollouts have fewer than 2 heel strikes of a foot (the vertical ground reaction "
               "never rises through the threshold twice) there is no complete gait cycle: the agent does not walk "
               "yet, and its curves (dashed) are cut on the reference phase clock instead of foot contacts."]
    md += ["", "Fibre forces over two gait cycles (Figures 7.1, 7.2):", ""]
    for lb, (png, mode) in fibre.items():
        md.append(f"- {lb} ({mode}): ![{lb}]({png})")
    path = atomic_write_text(out_dir / "compare.md", "\n".join(md) + "\n")
    atomic_write_text(out_dir / "compare.json", json.dumps({"runs": [str(r.run_dir) for r in results],
                                                              "labels": labels}, indent=2) + "\n")
    return path


def _mode_text(mode: str, n: int) -> str:
    if mode == "heel strikes":
        return f"{n} cycle(s) from foot contacts"
    if mode == "reference clock":
        return f"fewer than 2 heel strikes: {n} cycle(s) on the reference clock"
    return "fewer than 2 heel strikes and shorter than a cycle: partial cycle on the reference clock"
