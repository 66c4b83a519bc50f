"""Write ``exo_assistance.ipynb`` (outputs stripped): ``.venv/bin/python notebooks/build_exo_assistance.py``."""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

CELLS = [
    new_markdown_cell("""# Exoskeleton assistance for an impaired wearer

This notebook reads the output of `musclewalk exo evaluate RUN --wearer PROFILE` (`exo_evaluation.json`): the
same deterministic episodes for a healthy wearer without the device, the impaired wearer without it, and the
impaired wearer with the trained exoskeleton. It compares survival, speed, symmetry, how close the gait is to
the healthy one, what the wearer still does itself (effort and a metabolic estimate), and what the device does
(torque profiles over the gait cycle, mechanical power).

Set the evaluation folder in the next cell, or through the environment variable `MUSCLEWALK_EXO_EVALUATION`
(the `--out` folder of `exo evaluate`; default `RUN/exo_eval_PROFILE`)."""),
    new_code_cell("""# Parameters
import os

EVALUATION = os.environ.get("MUSCLEWALK_EXO_EVALUATION", "../runs/exo2d/exo_eval_stroke_r")""",
                  metadata={"tags": ["parameters"]}),
    new_code_cell("""import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from musclewalk.exo.evaluate import CONDITIONS, CYCLE_JOINTS, N_PHASE, evaluation_markdown

%matplotlib inline

rep = json.loads((Path(EVALUATION) / "exo_evaluation.json").read_text())
print(f"{rep['run_dir']}: device {rep['device']}, wearer {rep['wearer']}, impairment {rep['impairment']}")
print(f"{rep['episodes']} episodes of {rep['seconds']} s per condition")
display(Markdown(evaluation_markdown(rep)))"""),
    new_markdown_cell("""## Outcomes per condition

Each bar is the mean over episodes; the dots are the episodes. The step symmetry index is
`2 |T_r - T_l| / (T_r + T_l)` of the step times (0: symmetric); the effort ratio is the wearer's sum of squared
activations over the healthy wearer's (assistance as needed keeps it at or above 0.6)."""),
    new_code_cell("""keys = [("speed_m_s", "speed (m/s)"), ("step_symmetry_index", "step symmetry index"),
        ("cumulative_rmse_deg", "cumulative RMSE vs human (deg)"), ("wearer_effort_ratio", "effort / healthy"),
        ("metabolic_power_W_per_kg", "metabolic power (W/kg)"), ("duration_s", "episode (s)")]
colours = {"healthy_unassisted": "0.3", "impaired_unassisted": "tab:red", "impaired_assisted": "tab:blue"}
fig, axes = plt.subplots(1, len(keys), figsize=(18, 3.2), constrained_layout=True)
for ax, (k, label) in zip(axes, keys):
    for x, cond in enumerate(CONDITIONS):
        vals = np.array([e.get(k, np.nan) for e in rep["conditions"][cond]["episode_list"]], dtype=float)
        ax.bar(x, np.nanmean(vals) if np.isfinite(vals).any() else 0.0, color=colours[cond], alpha=0.6)
        ax.plot(np.full(vals.shape, x), vals, "k.", ms=4)
    ax.set_xticks(range(len(CONDITIONS)), [c.replace("_", "\\n") for c in CONDITIONS], fontsize=7)
    ax.set_title(label, fontsize=9)
plt.show()"""),
    new_markdown_cell("""## Gait cycles and the device's torque profiles

Mean cycles from heel strike of each side (deg), and the exo torque the policy applies over the cycle (N m;
positive: hip flexion, knee extension, ankle dorsiflexion)."""),
    new_code_cell("""x = np.linspace(0, 100, N_PHASE)
fig, axes = plt.subplots(2, 4, figsize=(16, 6.5), constrained_layout=True)
for row, side in enumerate("rl"):
    for col, j in enumerate(CYCLE_JOINTS):
        ax = axes[row, col]
        for cond in CONDITIONS:
            cyc = rep["conditions"][cond]["mean_cycles"].get(f"{j}_{side}")
            if cyc is not None:
                ax.plot(x, cyc, color=colours[cond], label=cond.replace("_", " "))
        ax.set_title(f"{j}_{side}")
    ax = axes[row, 3]
    for name, cyc in rep["conditions"]["impaired_assisted"]["mean_cycles"].items():
        if name.startswith("exo_") and name.endswith(f"_{side}"):
            ax.plot(x, cyc, label=name[4:])
    ax.set_title(f"exo torque ({side})")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
axes[0, 0].legend(fontsize=7)
for ax in axes[1]:
    ax.set_xlabel("% gait cycle")
plt.show()"""),
    new_code_cell("""assisted = rep["conditions"]["impaired_assisted"]["summary"]
print("exo peak |torque| (N m):", {k: round(v, 1) for k, v in assisted.get("exo_peak_torque_N_m", {}).items()})
print(f"exo mechanical power: +{assisted['exo_positive_power_W']:.1f} W / {assisted['exo_negative_power_W']:.1f} W")
for cond in CONDITIONS:
    s = rep["conditions"][cond]["summary"]
    print(f"{cond:20s} metabolic {s['metabolic_power_W_per_kg']:.2f} W/kg, "
          f"cost of transport {s['cost_of_transport_J_per_kg_m']:.2f} J/(kg m)")"""),
    new_markdown_cell("""## Reading the results

- The impaired wearer's own controller does not know it is weak: unassisted it slows down, limps (a step symmetry
  index well above 0.1) or falls, depending on the start.
- The participation term of the reward pays the wearer's effort up to its healthy level, so a policy that took
  the walking over would lose reward; the torque term charges every N m. Their weights (`participation_weight`,
  `torque_weight` in `--env-kwargs`) set the trade-off.
- The metabolic estimate is Umberger (2003) with Uchida (2016)'s changes, computed from the wearer's fibre
  states with its *unimpaired* muscle masses; the excitation is taken as the activation."""),
]


def build(path: Path) -> Path:
    nb = new_notebook(cells=CELLS, metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"}})
    for i, c in enumerate(nb.cells):
        c["id"] = f"cell-{i:02d}"
    nbformat.validate(nb)
    nbformat.write(nb, str(path))
    return path


if __name__ == "__main__":
    print(build(Path(__file__).with_name("exo_assistance.ipynb")))
