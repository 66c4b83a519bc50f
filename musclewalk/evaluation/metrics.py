"""Compatibility re-export: the pure gait metrics (tracking error, bilateral muscle sums, heel strikes, gait-cycle
segmentation, stance fraction, step symmetry) are functions of kinematics and ground-force time series and live in
:mod:`musclewalk.motion.gait_metrics` (definitions there); import them from there."""

from musclewalk.motion.gait_metrics import (  # noqa: F401  (re-exported for compatibility)
    DISPLACEMENTS,
    REFERENCE_STANCE_FRACTION,
    TABLE_MUSCLES,
    TRANSLATIONS,
    FloatArray,
    bilateral_sum,
    cumulative_rmse_deg,
    heel_strikes_from_grf,
    knee_swing_peak,
    mean_bilateral,
    mean_stride_time,
    nanmean,
    per_dof_rmse,
    rmse,
    segment_cycles,
    segment_span,
    stance_fraction,
    step_symmetry_index,
)
