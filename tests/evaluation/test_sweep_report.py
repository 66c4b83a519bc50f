"""The sweep report: per-variant spread over seeds and the study's gains over PPO, on hand-made evaluations."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from musclewalk.evaluation.sweep_report import REPORT_JSON, REPORT_MD, spread, write_report

# (job, variant, seed, duration s, reward, RMSE deg, walking episodes)
RUNS = [("ppo_s0", "ppo", 0, 2.0, 100.0, 170.0, 0), ("ppo_s1", "ppo", 1, 4.0, 300.0, 150.0, 1),
        ("ae_s0", "ae", 0, 6.0, 250.0, 140.0, 2), ("ae_s1", "ae", 1, 8.0, 250.0, 120.0, 4)]


def _sweep(tmp_path: Path) -> Path:
    d = tmp_path / "sweep"
    jobs = [{"name": n, "variant": v, "seed": s, "state": "done"} for n, v, s, *_ in RUNS]
    jobs.append({"name": "vae_s0", "variant": "vae", "seed": 0, "state": "failed", "error": "boom"})
    d.mkdir()
    (d / "sweep.json").write_text(json.dumps({"kind": "musclewalk.sweep", "jobs": jobs}))
    for n, _, _, dur, rew, rmse, walk in RUNS:
        (d / n / "eval_final").mkdir(parents=True)
        (d / n / "eval_final" / "evaluation.json").write_text(json.dumps(
            {"mean_episode_duration_s": dur, "mean_cumulative_reward": rew, "cumulative_rmse_deg": rmse,
             "walking_10s": walk}))
    return d


def test_spread_is_population_sd_and_skips_nan() -> None:
    assert spread([2.0, 4.0]) == {"mean": 3.0, "sd": 1.0, "min": 2.0, "max": 4.0, "n": 2}
    assert spread([1.0, float("nan")])["n"] == 1 and spread([])["n"] == 0


def test_report_spreads_over_seeds_and_gains_over_ppo(tmp_path: Path) -> None:
    d = _sweep(tmp_path)
    md = write_report(d, episodes=1)  # every run has its evaluation: nothing is evaluated again
    s = json.loads((d / REPORT_JSON).read_text())
    v = s["variants"]
    assert set(v) == {"ppo", "ae"}  # the failed job is left out
    assert v["ppo"]["mean_episode_duration"] == {"mean": 3.0, "sd": 1.0, "min": 2.0, "max": 4.0, "n": 2, "unit": "s"}
    assert v["ae"]["cumulative_rmse"]["mean"] == 130.0 and v["ae"]["seeds"] == [0, 1]
    # the study's "+131 %": 100 (7 / 3 - 1) = +133 % duration, 100 (250 / 200 - 1) = +25 % reward
    assert v["ae"]["mean_episode_duration_over_ppo_pct"]["ours"] == pytest.approx(400.0 / 3.0)
    assert v["ae"]["mean_episode_duration_over_ppo_pct"]["study"] == 131.0
    assert v["ae"]["mean_cumulative_reward_over_ppo_pct"] == {"ours": pytest.approx(25.0), "study": 23.0}
    assert v["ppo"]["mean_episode_duration_over_ppo_pct"]["ours"] == 0.0
    assert v["ae"]["study_cumulative_rmse_deg"] == 159.9797
    text = md.read_text()
    assert md.name == REPORT_MD and "| ppo | 0, 1 | 3.00 ± 1.00 (2.00-4.00) |" in text
    assert "| ae | +133 % | +131 % | +25 % | +23 % |" in text


def test_report_takes_its_ppo_baseline_from_another_sweep_with_the_same_settings(tmp_path: Path) -> None:
    base = _sweep(tmp_path)  # its report: ppo duration mean 3.0, reward mean 200.0
    write_report(base, episodes=1)
    config = {"preset": "study", "total_timesteps": 5000000}
    record = json.loads((base / "sweep.json").read_text())
    (base / "sweep.json").write_text(json.dumps({**record, "base_config": config}))
    d = tmp_path / "vae_only"
    d.mkdir()
    (d / "sweep.json").write_text(json.dumps({"kind": "musclewalk.sweep", "base_config": config, "jobs": [
        {"name": "vae_s0", "variant": "vae", "seed": 0, "state": "done"}]}))
    (d / "vae_s0" / "eval_final").mkdir(parents=True)
    (d / "vae_s0" / "eval_final" / "evaluation.json").write_text(json.dumps(
        {"mean_episode_duration_s": 1.5, "mean_cumulative_reward": 260.0, "cumulative_rmse_deg": 99.0,
         "walking_10s": 0}))
    md = write_report(d, episodes=1, baseline=base).read_text()
    v = json.loads((d / REPORT_JSON).read_text())["variants"]
    assert list(v) == ["ppo", "vae"] and v["ppo"]["from"] == str(base)
    # 100 (1.5 / 3 - 1) = -50 % duration (study +102 %), 100 (260 / 200 - 1) = +30 % reward (study +9 %)
    assert v["vae"]["mean_episode_duration_over_ppo_pct"] == {"ours": pytest.approx(-50.0), "study": 102.0}
    assert v["vae"]["mean_cumulative_reward_over_ppo_pct"] == {"ours": pytest.approx(30.0), "study": 9.0}
    assert f"| ppo (from `{base}`) | 0, 1 | 3.00 ± 1.00 (2.00-4.00) |" in md and "| vae | -50 % | +102 % |" in md
    with pytest.raises(ValueError, match="has its own PPO variant"):
        write_report(base, episodes=1, baseline=base)
    (d / "sweep.json").write_text(json.dumps({"kind": "musclewalk.sweep", "base_config": {**config, "preset": "walk"},
                                              "jobs": []}))
    with pytest.raises(ValueError, match=r"sweep.json: base config field 'preset' is 'study', this sweep has 'walk'"):
        write_report(d, episodes=1, baseline=base)


@pytest.mark.slow
def test_act_sweep_command_trains_evaluates_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from musclewalk.cli import main

    tiny = ["--env", "musclewalk/Walk2D-v1", "--n-envs", "1", "--n-steps", "32", "--batch-size", "32", "--n-epochs",
            "1", "--total-timesteps", "32", "--max-episode-steps", "30", "--pi-layers", "16", "--vf-layers", "16",
            "--checkpoint-freq", "1000000"]
    out = tmp_path / "sw"
    assert main(["act", "sweep", "--out", str(out), *tiny, "--seed", "3", "--encoders", "none", "--seeds", "0"]) != 0
    assert "sets --seed per job" in capsys.readouterr().err and not out.exists()
    assert main(["act", "sweep", "--out", str(out), *tiny, "--encoders", "none", "--seeds", "0",
                 "--baseline-sweep", str(tmp_path)]) != 0
    assert "drop 'none' from --encoders" in capsys.readouterr().err and not out.exists()
    assert main(["act", "sweep", "--out", str(out), *tiny, "--encoders", "none", "--seeds", "0", "1",
                 "--episodes", "1"]) == 0
    s = json.loads((out / REPORT_JSON).read_text())
    assert s["variants"]["ppo"]["seeds"] == [0, 1] and s["episodes_per_run"] == 1
    for n in ("ppo_s0", "ppo_s1"):
        ev = json.loads((out / n / "eval_final" / "evaluation.json").read_text())
        assert ev["episodes"] == 1 and 0 < ev["mean_episode_duration_s"] <= 0.3 + 1e-9
    assert json.loads((out / "ppo_s1" / "config.json").read_text())["seed"] == 1
