"""Pre-processing of an observation dataset before fitting an encoder, as in the study; every step is
configurable (:class:`PreprocessConfig`) and recorded (:attr:`Preprocessed.record`, stored in the encoder's
``metrics["preprocessing"]`` by ``see fit``).

Steps, in order (all row filters act on whole samples; rows keep their ``episode`` and ``step`` indices):

1. **Non-finite rows** (``drop_nonfinite``): rows with any NaN or infinite value are dropped.
2. **Split by episode** (never by step): the episodes are shuffled with ``default_rng(split_seed)``; the first
   ``round(test_fraction * n_episodes)`` (at least 1) are the test split, the next
   ``round(val_fraction * n_episodes)`` the validation split, the rest training. All statistics below come from
   the training split only.
3. **Outliers** (``outlier_z``, None disables; ``outlier_stats``): per column ``z = |x - center| / scale`` with
   the training split's statistics, and a row is dropped, in every split, when any tested column has ``z`` above
   ``outlier_z`` (6). ``outlier_stats="std"`` (default): mean and population std. ``"mad"``: the robust median
   and ``1.4826 * MAD`` (falling back to ``1.2533 * mean |x - median|`` where the MAD is 0); it is offered but
   not the default because many observation columns are multi-modal -- a foot's ground reaction force is 0 in
   swing and ~1 body weight in stance, muscle forces and activations jump between near-rest and large values --
   so the MAD measures only the larger mode and the rule drops almost every sample (about 98% of a random- or
   reference-policy dataset; the std rule drops 5-7%, mostly impacts and falls). Columns constant on the
   training split are not tested.
4. **Weakly correlated samples** (``stride``): keep the rows whose step index is a multiple of ``k``.
   ``stride = k >= 1`` fixes ``k``; ``stride = 0`` (default) picks ``k`` from the autocorrelation: the smallest
   lag at which the mean over the non-constant columns of the within-episode autocorrelation of the training
   split (z-scored with its pooled mean and std) falls to ``acf_threshold`` (1/e) or below, capped at
   ``stride_max``. The record says which rule gave ``k`` and holds the autocorrelation curve.
5. **Z-score normalisation** is NOT done here: the arrays stay in raw env units and the encoders z-score
   internally with the mean / std of the training split they are fitted on, stored in the artifact's
   ``normalisation.npz``; doing it here as well would normalise twice (the record says so).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

MAD_TO_STD = 1.482602218505602  # 1 / Phi^-1(3/4)
MEANABS_TO_STD = 1.2533141373155003  # sqrt(pi / 2)
SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class PreprocessConfig:
    """Pre-processing settings (module docstring gives the rules); the single source of their defaults."""

    test_fraction: float = field(default=0.2, metadata={"help": "fraction of episodes held out for testing"})
    val_fraction: float = field(default=0.1, metadata={"help": "fraction of episodes for validation (0: none)"})
    split_seed: int = field(default=0, metadata={"help": "seed of the episode shuffle of the split"})
    drop_nonfinite: bool = field(default=True, metadata={"help": "drop rows with NaN or infinite values"})
    outlier_z: float | None = field(default=6.0, metadata={
        "help": "drop rows with any |z| (train-split statistics) above this; none: keep all"})
    outlier_stats: str = field(default="std", metadata={
        "help": "outlier statistics: 'std' (mean, std) or 'mad' (median, 1.4826 MAD)"})
    stride: int = field(default=0, metadata={
        "help": "keep every k-th step of each episode; 0: k from the autocorrelation"})
    stride_max: int = field(default=25, metadata={"help": "largest k the autocorrelation rule may pick"})
    acf_threshold: float = field(default=float(1 / math.e), metadata={
        "help": "autocorrelation rule: smallest lag with mean autocorrelation <= this"})

    def __post_init__(self) -> None:
        if not (0 < self.test_fraction < 1 and 0 <= self.val_fraction < 1 and
                self.test_fraction + self.val_fraction < 1):
            raise ValueError(f"need 0 < test_fraction, 0 <= val_fraction, sum < 1; got {self.test_fraction}, "
                             f"{self.val_fraction}")
        if self.outlier_z is not None and not self.outlier_z > 0:
            raise ValueError(f"outlier_z must be > 0 or None, got {self.outlier_z}")
        if self.outlier_stats not in ("std", "mad"):
            raise ValueError(f"outlier_stats must be 'std' or 'mad', got {self.outlier_stats!r}")
        if self.stride < 0 or self.stride_max < 1:
            raise ValueError(f"need stride >= 0 and stride_max >= 1, got {self.stride} and {self.stride_max}")
        if not -1 <= self.acf_threshold < 1:
            raise ValueError(f"acf_threshold must be in [-1, 1), got {self.acf_threshold}")


def split_episodes(episodes: NDArray[np.integer], test_fraction: float, val_fraction: float, seed: int
                   ) -> dict[str, NDArray[np.int64]]:
    """Assign whole episodes to train / val / test.

    Args:
        episodes: ``(n,)`` episode index of each row (any order, repeats).

    Returns:
        ``{"train", "val", "test"}`` -> sorted unique episode indices; disjoint, together all episodes.
    """
    ids = np.unique(np.asarray(episodes, dtype=np.int64))
    n = len(ids)
    n_test = max(1, int(round(test_fraction * n)))
    n_val = int(round(val_fraction * n))
    if n_test + n_val >= n:
        raise ValueError(f"{n} episodes are too few for {n_test} test and {n_val} validation episodes plus training")
    perm = np.random.default_rng(seed).permutation(ids)
    return {"test": np.sort(perm[:n_test]), "val": np.sort(perm[n_test:n_test + n_val]),
            "train": np.sort(perm[n_test + n_val:])}


def finite_rows(X: NDArray[np.floating]) -> NDArray[np.bool_]:
    """``(n,)`` True where every value of the row of ``X`` ``(n, I)`` is finite."""
    return np.isfinite(X).all(axis=1)


@dataclass(frozen=True)
class ColumnStats:
    """Per-column location and scale, raw units: ``center`` ``(I,)``, ``scale`` ``(I,)``, ``tested`` ``(I,)``
    bool (False for columns constant on the data; their scale is set to 1)."""

    center: NDArray[np.float64]
    scale: NDArray[np.float64]
    tested: NDArray[np.bool_]

    @classmethod
    def fit(cls, X: NDArray[np.floating], method: str = "std") -> ColumnStats:
        """Statistics of ``X`` ``(n, I)``: ``"std"``: mean and population std; ``"mad"``: median and
        ``1.4826 * MAD``, falling back to ``1.2533 * mean |x - median|`` where the MAD is 0."""
        x = np.asarray(X, dtype=np.float64)
        if method == "std":
            center, scale = x.mean(axis=0), x.std(axis=0)
        elif method == "mad":
            center = np.median(x, axis=0)
            dev = np.abs(x - center)
            scale = MAD_TO_STD * np.median(dev, axis=0)
            scale = np.where(scale > 0, scale, MEANABS_TO_STD * dev.mean(axis=0))
        else:
            raise ValueError(f"outlier statistics must be 'std' or 'mad', got {method!r}")
        tested = scale > 1e-12 * np.maximum(1.0, np.abs(center))
        return cls(center, np.where(tested, scale, 1.0), tested)

    def z(self, X: NDArray[np.floating]) -> NDArray[np.float64]:
        """``|x - center| / scale``, shape ``(n, I)``; 0 in untested columns."""
        z = np.abs(np.asarray(X, dtype=np.float64) - self.center) / self.scale
        z[:, ~self.tested] = 0.0
        return z


def outlier_rows(X: NDArray[np.floating], stats: ColumnStats, threshold: float) -> NDArray[np.bool_]:
    """``(n,)`` True for rows of ``X`` ``(n, I)`` with a |z| above ``threshold`` in any tested column."""
    return cast(NDArray[np.bool_], (stats.z(X) > threshold).any(axis=1))


def every_kth_step(step: NDArray[np.integer], k: int) -> NDArray[np.bool_]:
    """``(n,)`` True for rows whose step index is a multiple of ``k`` (steps 0, k, 2k, ... of each episode)."""
    if k < 1:
        raise ValueError(f"stride must be >= 1, got {k}")
    return np.asarray(step) % k == 0


def mean_autocorrelation(X: NDArray[np.floating], episode: NDArray[np.integer], step: NDArray[np.integer],
                         max_lag: int) -> NDArray[np.float64]:
    """Mean over non-constant columns of the pooled within-episode autocorrelation, lags ``0..max_lag``.

    ``r(h) = mean over pairs (row, row') of the same episode with step' = step + h of z * z'`` per column, ``z``
    the column z-scored with the pooled mean / std of ``X`` ``(n, I)``; then averaged over columns. Pairs that
    straddle removed rows are simply absent. Returns ``(max_lag + 1,)``; ``r(0) = 1``; NaN where no pair exists.
    """
    x = np.asarray(X, dtype=np.float64)
    sd = x.std(axis=0)
    keep = sd > 1e-12 * np.maximum(1.0, np.abs(x.mean(axis=0)))
    z = (x[:, keep] - x[:, keep].mean(axis=0)) / sd[keep]
    ep = np.asarray(episode, dtype=np.int64)
    st = np.asarray(step, dtype=np.int64)
    order = np.lexsort((st, ep))
    z, ep, st = z[order], ep[order], st[order]
    key = ep * (int(st.max()) + max_lag + 2) + st  # unique, increasing key per row
    out = np.full(max_lag + 1, np.nan)
    for h in range(max_lag + 1):
        j = np.searchsorted(key, key + h)
        ok = j < len(key)
        ok[ok] = key[j[ok]] == key[ok] + h
        if ok.any():
            out[h] = float(np.mean(np.mean(z[ok] * z[j[ok]], axis=0)))
    return out


def choose_stride(acf: NDArray[np.float64], threshold: float, stride_max: int) -> int:
    """Smallest lag ``h >= 1`` with ``acf[h] <= threshold``, else ``stride_max`` (at most ``stride_max``)."""
    below = [h for h in range(1, len(acf)) if np.isfinite(acf[h]) and acf[h] <= threshold]
    return min(below[0], stride_max) if below else stride_max


@dataclass(frozen=True)
class Split:
    """One split: ``X`` ``(n, I)`` float32 raw units, ``episode`` and ``step`` ``(n,)`` int64."""

    X: NDArray[np.float32]
    episode: NDArray[np.int64]
    step: NDArray[np.int64]


@dataclass(frozen=True)
class Preprocessed:
    """The splits and the JSON-ready record of what was done."""

    train: Split
    val: Split
    test: Split
    record: dict[str, Any]

    def __getitem__(self, name: str) -> Split:
        return {"train": self.train, "val": self.val, "test": self.test}[name]


def preprocess(X: NDArray[np.floating], episode: NDArray[np.integer], step: NDArray[np.integer],
               cfg: PreprocessConfig, layout: Any = None) -> Preprocessed:
    """Run the pre-processing steps of the module docstring.

    Args:
        X: ``(n, I)`` raw observations. episode, step: ``(n,)`` their episode and step indices.
        cfg: the settings.
        layout: optional ``ObservationLayout``; names the columns that caused outlier drops in the record.

    Returns:
        :class:`Preprocessed`; ``record`` has the config, the split's episodes, row counts after each step,
        the outlier statistics' summary and the stride with its rule.
    """
    X = np.asarray(X, dtype=np.float32)
    episode = np.asarray(episode, dtype=np.int64)
    step = np.asarray(step, dtype=np.int64)
    if X.ndim != 2 or episode.shape != (len(X),) or step.shape != (len(X),):
        raise ValueError(f"need X (n, I) with episode and step (n,), got {X.shape}, {episode.shape}, {step.shape}")
    rec: dict[str, Any] = {"config": asdict(cfg), "rows_in": int(len(X)), "order": [
        "drop non-finite rows", "split by episode", "drop outliers", "every k-th step"]}
    keep = np.ones(len(X), dtype=bool)
    if cfg.drop_nonfinite:
        keep &= finite_rows(X)
    rec["nonfinite"] = {"enabled": cfg.drop_nonfinite, "dropped": int((~keep).sum())}
    if not cfg.drop_nonfinite and not np.isfinite(X).all():
        raise ValueError("observations contain NaN or infinite values and drop_nonfinite is off")
    eps = split_episodes(episode[keep], cfg.test_fraction, cfg.val_fraction, cfg.split_seed)
    member = {s: np.isin(episode, eps[s]) for s in SPLITS}
    rec["split"] = {"by": "episode", "seed": cfg.split_seed, **{f"{s}_episodes": eps[s].tolist() for s in SPLITS}}
    train_rows = keep & member["train"]
    if cfg.outlier_z is not None:
        stats = ColumnStats.fit(X[train_rows], cfg.outlier_stats)
        z = stats.z(X)
        out = (z > cfg.outlier_z).any(axis=1) & keep
        cols = np.flatnonzero((z[out] > cfg.outlier_z).any(axis=0)) if out.any() else np.zeros(0, dtype=np.intp)
        labels = list(layout.labels) if layout is not None else [str(c) for c in range(X.shape[1])]
        counts = (z[out] > cfg.outlier_z).sum(axis=0)
        worst = sorted(cols.tolist(), key=lambda c: -counts[c])[:10]
        how = "mean, std" if cfg.outlier_stats == "std" else "median, 1.4826 MAD or 1.2533 mean|dev|"
        rec["outliers"] = {"rule": f"any |z| > {cfg.outlier_z} ({how} of the train split)", "dropped": int(out.sum()),
                           **{f"dropped_{s}": int((out & member[s]).sum()) for s in SPLITS},
                           "untested_columns": int((~stats.tested).sum()),
                           "top_columns": {labels[c]: int(counts[c]) for c in worst}}
        keep &= ~out
    else:
        rec["outliers"] = {"rule": "disabled", "dropped": 0}
    train_rows = keep & member["train"]
    if cfg.stride == 0:
        acf = mean_autocorrelation(X[train_rows], episode[train_rows], step[train_rows], cfg.stride_max)
        k = choose_stride(acf, cfg.acf_threshold, cfg.stride_max)
        rec["stride"] = {"k": k, "rule": f"autocorrelation: smallest lag with mean acf <= {cfg.acf_threshold:.4g} "
                                         f"(capped at {cfg.stride_max})",
                         "capped": bool(not (np.nan_to_num(acf[1:], nan=1.0) <= cfg.acf_threshold).any()),
                         "acf": [None if not np.isfinite(a) else round(float(a), 5) for a in acf]}
    else:
        k = cfg.stride
        rec["stride"] = {"k": k, "rule": "fixed"}
    keep &= every_kth_step(step, k)
    rec["normalisation"] = ("none here: arrays stay in raw units; the encoder z-scores with the train split's "
                            "mean/std and stores them in its normalisation.npz (no double normalisation)")
    parts = {}
    for s in SPLITS:
        r = keep & member[s]
        parts[s] = Split(X[r], np.asarray(episode[r], dtype=np.int64), np.asarray(step[r], dtype=np.int64))
    rec["rows_out"] = {s: int(len(parts[s].X)) for s in SPLITS}
    if len(parts["train"].X) == 0 or len(parts["test"].X) == 0:
        raise ValueError(f"pre-processing left no training or test rows ({rec['rows_out']}); "
                         f"collect more data or relax outlier_z / stride")
    return Preprocessed(parts["train"], parts["val"], parts["test"], rec)
