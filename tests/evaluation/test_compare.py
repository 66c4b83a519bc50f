"""``musclewalk compare`` on two tiny runs."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from musclewalk.cli import main
from musclewalk.evaluation.compare import moving_average, read_monitor


@pytest.mark.slow
def test_compare_two_runs(tiny_run: Path, tiny_run_ae: Path, tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    assert main(["compare", str(tiny_run), str(tiny_run_ae), "--out", str(out), "--episodes", "1"]) == 0
    md = (out / "compare.md").read_text()
    for png in ("learning_curves.png", "gait_cycles_r.png", "gait_cycles_l.png", "fiber_forces_PPO.png",
                "fiber_forces_AE.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert f"({png})" in md
    assert "| PPO | study PPO | AE | study AE |" in md
    assert "171.94" in md and "159.98" in md  # the study's Table 4.2 (issue 13: 171.9396, 159.9797)
    assert "fewer than 2 heel strikes" in md  # 0.4 s episodes: at most one cycle, the report says so
    rows = list(csv.DictReader((out / "compare.csv").open()))
    labels = {r["label"] for r in rows}
    assert labels == {"PPO", "AE"}
    cum = [r for r in rows if r["metric"] == "cumulative_rmse" and r["label"] == "AE"]
    assert len(cum) == 1 and float(cum[0]["study"]) == 159.9797 and float(cum[0]["value"]) > 0
    assert {r["table"] for r in rows} == {"episodes", "4.2", "4.3", "4.4", "gait"}
    # Tables 4.3 / 4.4 carry the study's AE figures (issue 13's transcription), PPO has none
    got = {(r["metric"], r["label"]): r["study"] for r in rows}
    assert float(got[("activation_soleus_r+l", "AE")]) == 0.34 and got[("activation_soleus_r+l", "PPO")] == ""
    assert float(got[("fiber_force_tib_ant_r+l", "AE")]) == 665.79
    # the study's "+131 %" form: each run's mean episode duration against the PPO run's
    val = {(r["metric"], r["label"]): float(r["value"]) for r in rows if r["value"] != ""}
    dur = {lb: val[("mean_episode_duration", lb)] for lb in ("PPO", "AE")}
    assert val[("mean_episode_duration_over_ppo", "PPO")] == 0.0
    assert val[("mean_episode_duration_over_ppo", "AE")] == pytest.approx(100 * (dur["AE"] / dur["PPO"] - 1))
    assert float(got[("mean_episode_duration_over_ppo", "AE")]) == 131.0


def test_gain_pct_is_the_studys_percent_form() -> None:
    from musclewalk.evaluation.compare import gain_pct

    assert gain_pct(2.31, 1.0) == pytest.approx(131.0) and gain_pct(1.0, 1.0) == 0.0
    assert gain_pct(0.5, 2.0) == pytest.approx(-75.0) and np.isnan(gain_pct(1.0, 0.0))


def test_read_monitor_merges_workers(tmp_path: Path) -> None:
    d = tmp_path / "monitor"
    d.mkdir()
    (d / "0.monitor.csv").write_text('#{"t_start": 0}\nr,l,t\n1.0,10,0.5\n2.0,20,2.0\n')
    (d / "1.monitor.csv").write_text('#{"t_start": 0}\nr,l,t\n3.0,5,1.0\n')
    steps, length, reward = read_monitor(d)
    np.testing.assert_array_equal(steps, [10, 15, 35])
    np.testing.assert_array_equal(reward, [1.0, 3.0, 2.0])
    np.testing.assert_allclose(moving_average(np.array([1.0, 2.0, 3.0, 4.0]), 2), [1.0, 1.5, 2.5, 3.5])
    assert read_monitor(tmp_path / "absent")[0].size == 0


def test_read_monitor_joins_a_resumed_session_once(tmp_path: Path) -> None:
    """A run killed after step 35 and resumed from its checkpoint at step 25: the killed session's episodes that
    ended after step 25 were run again and count once; the resumed session's relative times (which restart at
    0) do not put its episodes before the first session's; workers are merged by absolute time."""
    d = tmp_path / "monitor"
    d.mkdir()
    # session 1 (t_start 1000 and 1001): worker 0 ends episodes at 1000.5 (10 steps) and 1003 (20); worker 1 at
    # 1002 (15 steps): merged 10, 25, 45 cumulative steps; the last one (past the checkpoint at 25) is dropped
    (d / "0.monitor.csv").write_text('#{"t_start": 1000}\nr,l,t\n1.0,10,0.5\n2.0,20,3.0\n')
    (d / "1.monitor.csv").write_text('#{"t_start": 1001}\nr,l,t\n3.0,15,1.0\n')
    # session 2, resumed at step 25 (t_start 5000): 8 and 12 steps -> 33, 45
    (d / "resume25_0.monitor.csv").write_text('#{"t_start": 5000}\nr,l,t\n4.0,8,0.2\n')
    (d / "resume25_1.monitor.csv").write_text('#{"t_start": 5000}\nr,l,t\n5.0,12,0.1\n')
    (d / "notes.csv").write_text("r,l,t\n9,9,9\n")                          # not a Monitor file: ignored
    steps, length, reward = read_monitor(d)
    np.testing.assert_array_equal(steps, [10, 25, 37, 45])
    np.testing.assert_array_equal(length, [10, 15, 12, 8])
    np.testing.assert_array_equal(reward, [1.0, 3.0, 5.0, 4.0])
