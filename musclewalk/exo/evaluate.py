"""Compatibility re-export: the exoskeleton evaluation (``musclewalk exo evaluate``) is an evaluation and lives in
:mod:`musclewalk.evaluation.exo`; import it from there. This shim is the one import of a higher floor left in
:mod:`musclewalk.exo`; remove it when nothing imports ``musclewalk.exo.evaluate`` any more."""

from musclewalk.evaluation.exo import (  # noqa: F401  (re-exported for compatibility)
    COLOURS,
    CONDITIONS,
    CYCLE_JOINTS,
    CYCLES_PNG,
    EVALUATION_JSON,
    EVALUATION_MD,
    N_PHASE,
    ROLLOUT_DIR,
    SPEED_BAND_M_S,
    condition_labels,
    cycle_rmse_sum,
    cycles_figure,
    evaluation_markdown,
    exo_episode_metrics,
    exo_evaluate,
    metabolic_figures,
    plot_cycles,
)
