import numpy as np
import pytest

from musclewalk.datasets.preprocess import (
    ColumnStats,
    PreprocessConfig,
    choose_stride,
    every_kth_step,
    mean_autocorrelation,
    outlier_rows,
    preprocess,
    split_episodes,
)


def _episodes(n_ep=10, T=50, dim=4, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_ep * T, dim)).astype(np.float32)
    return X, np.repeat(np.arange(n_ep), T), np.tile(np.arange(T), n_ep)


def test_split_by_episode_is_disjoint_and_seeded():
    ep = np.repeat(np.arange(20), 7)
    s = split_episodes(ep, 0.2, 0.1, seed=3)
    assert (len(s["test"]), len(s["val"]), len(s["train"])) == (4, 2, 14)
    assert not set(s["test"]) & set(s["train"]) and not set(s["val"]) & set(s["train"])
    assert not set(s["test"]) & set(s["val"])
    assert sorted(np.concatenate(list(s.values())).tolist()) == list(range(20))
    assert all(np.array_equal(s[k], split_episodes(ep, 0.2, 0.1, seed=3)[k]) for k in s)
    X, e, st = _episodes()
    pp = preprocess(X, e, st, PreprocessConfig(stride=1, outlier_z=None))
    assert not set(pp.train.episode) & set(pp.test.episode) and not set(pp.val.episode) & set(pp.test.episode)


def test_outlier_rule_removes_injected_outlier_only():
    X, e, st = _episodes(n_ep=10, T=100)  # 1000 standard-normal rows: none beyond 6 sigma
    X[123, 2] = 40.0
    stats = ColumnStats.fit(X)
    # hand check: mean of column 2 shifts by ~0.04, its std grows to ~sqrt(1 + 1600/1000) = 1.6, z(40) ~ 25
    assert 1.4 < stats.scale[2] < 1.8
    assert np.flatnonzero(outlier_rows(X, stats, 6.0)).tolist() == [123]
    assert np.flatnonzero(outlier_rows(X, ColumnStats.fit(X, "mad"), 6.0)).tolist() == [123]
    cfg = PreprocessConfig(stride=1, test_fraction=0.2, val_fraction=0.0)
    pp = preprocess(X, e, st, cfg)
    assert pp.record["outliers"]["dropped"] == 1
    assert sum(len(pp[s].X) for s in ("train", "val", "test")) == 999
    assert not any(((pp[s].episode == 1) & (pp[s].step == 23)).any() for s in ("train", "val", "test"))


def test_constant_column_is_not_tested_and_nonfinite_rows_dropped():
    X, e, st = _episodes()
    X[:, 0] = 3.0
    X[7, 1] = np.nan
    pp = preprocess(X, e, st, PreprocessConfig(stride=1))
    assert pp.record["nonfinite"]["dropped"] == 1 and pp.record["outliers"]["dropped"] == 0
    assert pp.record["outliers"]["untested_columns"] == 1


def test_every_kth_step_hand_checked():
    step = np.array([0, 1, 2, 3, 4, 5, 6, 0, 1, 2, 3])
    assert np.flatnonzero(every_kth_step(step, 3)).tolist() == [0, 3, 6, 7, 10]
    with pytest.raises(ValueError):
        every_kth_step(step, 0)


def test_stride_from_autocorrelation_of_an_ar1_process():
    rng = np.random.default_rng(0)
    rho, T, n_ep = 0.8, 400, 5
    X = np.zeros((n_ep * T, 3))
    for i in range(n_ep):
        x = np.zeros(3)
        for t in range(T):
            x = rho * x + np.sqrt(1 - rho**2) * rng.normal(size=3)
            X[i * T + t] = x
    ep, st = np.repeat(np.arange(n_ep), T), np.tile(np.arange(T), n_ep)
    acf = mean_autocorrelation(X, ep, st, 10)
    assert acf[0] == pytest.approx(1.0) and acf[1] == pytest.approx(rho, abs=0.05)
    # rho^h <= 1/e first at h = 5 (0.8^4 = 0.41, 0.8^5 = 0.33)
    assert choose_stride(acf, float(np.exp(-1)), 25) == 5 and choose_stride(acf, 0.01, 7) == 7
    pp = preprocess(X.astype(np.float32), ep, st, PreprocessConfig(outlier_z=None))
    assert pp.record["stride"]["k"] == 5 and pp.record["stride"]["rule"].startswith("autocorrelation")
    assert (pp.train.step % 5 == 0).all()


def test_no_normalisation_in_the_dataset_step():
    X, e, st = _episodes()
    X = X * 10 + 100
    pp = preprocess(X, e, st, PreprocessConfig(stride=1))
    assert 95 < pp.train.X.mean() < 105  # raw units; the encoder z-scores
    assert "no double normalisation" in pp.record["normalisation"]
