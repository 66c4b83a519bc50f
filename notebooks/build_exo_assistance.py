"""Write ``exo_assistance.ipynb`` (outputs stripped): ``.venv/bin/python notebooks/build_exo_assistance.py``."""

from __future__ import annotations

from pathlib import Path

from nbformat.v4 import new_code_cell, new_markdown_cell

CELLS = [
    new_markdown_cell("""# Exoskeleton assistance for an impaired wearer

This notebook reads the output of `musclewalk exo evaluate RUN --wearer PROFILE` (`exo_evaluation.json`): the
same deterministic episodes for a healthy wearer without the device, the impaired wearer without it, and the
impaired wearer with the trained exoskeleton. It compares survival, speed, symmetry, how close the gait is to
the healthy one, what the wearer still does itself (effort and a metabolic estimate), and what the device does
(torque profiles over the gait cycle, mechanical power).

Set the evaluation folder in the next cell, or through the environment variable `MUSCLEWALK_EXO_EVALUATION`
(the `--out` folder of `exo evaluate`; default `RUN/exo_eval_PROFILE`). The default here is the committed headline
evaluation, `results/exo/exo2d_clock_s1_stroke_r`."""),
    new_code_cell("""# Parameters
import os

EVALUATION = os.environ.get("MUSCLEWALK_EXO_EVALUATION", "../results/exo/exo2d_clock_s1_stroke_r")""",
                  metadata={"tags": ["parameters"]}),
    new_code_cell("""import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from musclewalk.evaluation.exo import COLOURS, CONDITIONS, cycles_figure, evaluation_markdown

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
fig, axes = plt.subplots(1, len(keys), figsize=(18, 3.2), constrained_layout=True)
for ax, (k, label) in zip(axes, keys):
    for x, cond in enumerate(CONDITIONS):
        vals = np.array([e.get(k, np.nan) for e in rep["conditions"][cond]["episode_list"]], dtype=float)
        ax.bar(x, np.nanmean(vals) if np.isfinite(vals).any() else 0.0, color=COLOURS[cond], alpha=0.6)
        ax.plot(np.full(vals.shape, x), vals, "k.", ms=4)
    ax.set_xticks(range(len(CONDITIONS)), [c.replace("_", "\\n") for c in CONDITIONS], fontsize=7)
    ax.set_title(label, fontsize=9)
plt.show()"""),
    new_markdown_cell("""## Gait cycles and the device's torque profiles

Mean cycles from heel strike of each side (deg), and the exo torque the policy applies over the cycle (N m;
positive: hip flexion, knee extension, ankle dorsiflexion)."""),
    new_code_cell("""fig = cycles_figure(rep)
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


if __name__ == "__main__":
    from build_gait_analysis import write_notebook  # this folder is on the path of a script run from it

    print(write_notebook(CELLS, Path(__file__).with_name("exo_assistance.ipynb")))
