"""Write ``gait_analysis.ipynb`` (outputs stripped): ``.venv/bin/python notebooks/build_gait_analysis.py``."""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

CELLS = [
    new_markdown_cell("""# Gait analysis of an evaluated policy

This notebook reads the output of `musclewalk act evaluate RUN` (`evaluation.json` and the rollouts in
`rollouts/episode_NNN.npz`) and looks at the gait: how the joint angles follow the reference gait cycle, where the
feet strike the ground, and what the muscles do over the cycle.

Set the evaluation folder in the next cell, or through the environment variable `MUSCLEWALK_EVALUATION`
(a run folder evaluated in place, or the `--out` folder of `act evaluate`)."""),
    new_code_cell("""# Parameters
import os

EVALUATION = os.environ.get("MUSCLEWALK_EVALUATION", "../runs/ppo")
EPISODE = int(os.environ.get("MUSCLEWALK_EPISODE", "0"))  # which recorded episode to look at in detail""",
                  metadata={"tags": ["parameters"]}),
    new_code_cell("""import warnings

import matplotlib.pyplot as plt
import numpy as np

from musclewalk.envs.walk import load_reference
from musclewalk.evaluation.compare import GAIT_PANELS, N_PHASE, fiber_axis, rollout_cycles, two_cycle_span
from musclewalk.evaluation.evaluate import load_evaluation, load_rollouts
from musclewalk.motion.gait_metrics import TABLE_MUSCLES, heel_strikes_from_grf, segment_span

%matplotlib inline
warnings.filterwarnings("ignore", "Mean of empty slice")  # phases a partial cycle does not reach

ev = load_evaluation(EVALUATION)
rollouts = load_rollouts(ev)
r = rollouts[min(EPISODE, len(rollouts) - 1)]
reference = load_reference(str(ev["env_kwargs"].get("reference", "overground")))
print(f"{ev['label']}: {ev['episodes']} episode(s) of {ev['env_id']}")
print(f"mean episode duration {ev['mean_episode_duration_s']:.2f} s, "
      f"mean cumulative reward {ev['mean_cumulative_reward']:.2f}, "
      f"cumulative RMSE {ev['cumulative_rmse_deg']:.1f} deg")"""),
    new_markdown_cell("""## Tracking error

The per-DoF RMSE compares every free coordinate with the reference mean cycle sampled on the environment's
phase clock (`phase0 + t / cycle_duration`), over every frame of an episode. Rotational coordinates are in
degrees; the pelvis translations in metres (forward and lateral as displacements from the start). The
**cumulative RMSE** of the study's Table 4.2 is taken here as the *sum* of the rotational per-DoF RMSEs
(the study reports VAE 148.8, AE 160.0 and PPO 171.9 deg)."""),
    new_code_cell("""fig, ax = plt.subplots(figsize=(9, 3.5))
names = list(ev["rmse_per_dof"])
values = [ev["rmse_per_dof"][c] for c in names]
colors = ["C0" if ev["rmse_units"][c] == "deg" else "C7" for c in names]
ax.bar(names, values, color=colors)
ax.set_ylabel("RMSE (deg; grey bars: m)")
ax.tick_params(axis="x", rotation=70)
ax.set_title(f"{ev['label']}: per-DoF RMSE, sum over rotational DoF {ev['cumulative_rmse_deg']:.1f} deg")
plt.show()"""),
    new_markdown_cell("""## Foot contacts and heel strikes

A heel strike is the vertical ground reaction force of a foot rising through a threshold
(`grf_threshold_N` in the evaluation, 50 N by default: about 7 % of body weight). Gait cycles run from one
heel strike to the next of the same foot. An agent that does not walk yet has fewer than two strikes per foot;
its curves below are then cut on the reference's phase clock instead, and say so."""),
    new_code_cell("""fig, ax = plt.subplots(figsize=(9, 3))
for side, color in (("r", "C3"), ("l", "C0")):
    ax.plot(r.time, r.vertical_grf(side), color=color, label=f"foot {side}")
    for t in heel_strikes_from_grf(r.time, r.vertical_grf(side), ev["grf_threshold_N"]):
        ax.axvline(t, color=color, ls=":")
ax.axhline(ev["grf_threshold_N"], color="k", lw=0.8, label="threshold")
ax.set_xlabel("time (s)")
ax.set_ylabel("vertical GRF (N)")
ax.legend()
plt.show()
print("heel strikes per episode, right:", ev["heel_strikes_r"], "left:", ev["heel_strikes_l"])"""),
    new_markdown_cell("""## Gait curves

Hip flexion, hip adduction, knee and ankle angles over the gait cycle (0 % = heel strike), the mean over the
cycles of all episodes, against the reference and a ±10 deg band (the study's Figures 4.3 and 4.4). OpenSim sign
conventions: knee flexion is negative, ankle dorsiflexion positive. The reference is right-referenced; a left
cycle (from a left heel strike) is compared with its mirror image, the right-leg curve."""),
    new_code_cell("""phase = np.linspace(0, 100, N_PHASE)
fig, axes = plt.subplots(2, 4, figsize=(15, 6.5), layout="constrained")
for row, side in enumerate("rl"):
    for ax, (coord, title) in zip(axes[row], GAIT_PANELS):
        ref = np.rad2deg(reference.sample(np.linspace(0, 1, N_PHASE))[0][:, reference.index(f"{coord}_r")])
        ax.fill_between(phase, ref - 10, ref + 10, color="0.85")
        ax.plot(phase, ref, "k", label="reference")
        cycles, mode = rollout_cycles(rollouts, f"{coord}_{side}", side, ev["grf_threshold_N"])
        for c in cycles:
            ax.plot(phase, c, color="C1", alpha=0.3, lw=0.8)
        if cycles.size:
            ax.plot(phase, np.nanmean(cycles, axis=0), color="C1", label=f"{ev['label']} ({mode})")
        ax.set_title(f"{title} ({side})")
        ax.set_xlabel("gait cycle (%)")
axes[0, 0].set_ylabel("deg")
axes[1, 0].set_ylabel("deg")
axes[0, 0].legend(fontsize=7)
plt.show()"""),
    new_markdown_cell("""## Muscle forces

The four muscles of the study's Tables 4.3 and 4.4: biceps femoris short head (knee flexor), vasti (knee
extensors), soleus (ankle plantar flexor) and tibialis anterior (dorsiflexor), over two gait cycles of one
episode (Figures 7.1 and 7.2). In human walking the vasti load at the start of stance, soleus peaks in late stance
(push-off), tibialis anterior acts at heel strike and in swing, and bifemsh in late swing. The tables give the
mean over time of right + left."""),
    new_code_cell("""start, end, mode = two_cycle_span(r, "r", ev["grf_threshold_N"])
x = fiber_axis(r, start, end, mode)
fig, axes = plt.subplots(2, 4, figsize=(15, 6), layout="constrained")
for j, m in enumerate(TABLE_MUSCLES):
    for side, style in (("r", "-"), ("l", "--")):
        axes[0, j].plot(x, segment_span(r.time, r.muscle("fiber_force", f"{m}_{side}"), start, end, x.size),
                        style, label=f"{m}_{side}")
        axes[1, j].plot(x, segment_span(r.time, r.muscle("activation", f"{m}_{side}"), start, end, x.size), style)
    axes[0, j].set_title(m)
    axes[0, j].legend(fontsize=7)
    axes[1, j].set_xlabel("gait cycle (%)" if mode == "heel strikes" else "time / reference cycle (%)")
axes[0, 0].set_ylabel("fibre force (N)")
axes[1, 0].set_ylabel("activation")
fig.suptitle(f"{ev['label']}, episode {EPISODE}: two gait cycles ({mode})")
plt.show()
for m in TABLE_MUSCLES:
    act, force = ev["activation_sum"][m], ev["fiber_force_sum_N"][m]
    print(f"{m:8s} activation r+l {act:.3f}   fibre force r+l {force:8.1f} N")"""),
    new_markdown_cell("""## Reading the results

- Curves inside the grey band track the reference within 10 deg; the study's agents stay mostly inside it for the
  hip and knee and drift at the ankle.
- Short episodes (the agent falls: see the episode durations) give few or no complete cycles, so the cycle means
  are noisy or cut on the reference clock; compare runs with `musclewalk compare RUN... --out DIR`.
- Fibre forces are the Hill-type model's fibre tension (tendon force / cos pennation), in N."""),
]


def write_notebook(cells: list, path: Path) -> Path:  # type: ignore[type-arg]
    """Write ``cells`` as a stripped, validated notebook with stable cell ids to ``path``."""
    nb = new_notebook(cells=cells, metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"}})
    for i, c in enumerate(nb.cells):
        c["id"] = f"cell-{i:02d}"
    nbformat.validate(nb)
    nbformat.write(nb, str(path))
    return path


def build(path: Path) -> Path:
    return write_notebook(CELLS, path)


if __name__ == "__main__":
    print(build(Path(__file__).with_name("gait_analysis.ipynb")))
