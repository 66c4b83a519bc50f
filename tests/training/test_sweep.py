"""``act sweep``'s grid: jobs, the process pool, and resuming a sweep."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest

from musclewalk.training.sweep import SWEEP_FILE, plan_sweep, run_sweep
from tests.training._helpers import tiny_config


def test_plan_names_variants_by_encoder_kind_and_seed(pca_dir: Path, tmp_path: Path) -> None:
    jobs = plan_sweep(tiny_config(seed=42), [None, str(pca_dir)], [0, 3])
    assert [j.name for j in jobs] == ["ppo_s0", "ppo_s3", "pca_s0", "pca_s3"]
    assert [(j.config.encoder, j.config.seed) for j in jobs] == [(None, 0), (None, 3), (str(pca_dir), 0),
                                                                  (str(pca_dir), 3)]
    assert all(j.config.n_steps == 32 for j in jobs)  # the base config is shared
    twin = tmp_path / "pca_b"
    shutil.copytree(pca_dir, twin)  # two encoders of one kind: told apart by their folders
    assert [j.variant for j in plan_sweep(tiny_config(), [str(pca_dir), str(twin)], [0])] == [
        f"pca_{pca_dir.name}", "pca_pca_b"]
    with pytest.raises(ValueError, match="twice"):
        plan_sweep(tiny_config(), [None, None], [0])
    with pytest.raises(ValueError, match="twice"):
        plan_sweep(tiny_config(), [None], [1, 1])
    with pytest.raises(ValueError, match="at least one"):
        plan_sweep(tiny_config(), [], [0])
    with pytest.raises(FileNotFoundError):
        plan_sweep(tiny_config(), [str(tmp_path / "absent")], [0])


@pytest.mark.slow
def test_sweep_runs_in_a_pool_skips_finished_runs_and_resumes_a_killed_one(pca_dir: Path, tmp_path: Path) -> None:
    base = tiny_config(total_timesteps=128, checkpoint_freq=64)
    jobs = plan_sweep(base, [None, str(pca_dir)], [0, 1])
    out = tmp_path / "sweep"
    seen: list[str] = []
    record = run_sweep(jobs, out, workers=2, on_job=lambda name, state: seen.append(name))
    assert sorted(seen) == ["pca_s0", "pca_s1", "ppo_s0", "ppo_s1"]
    assert [j["state"] for j in record["jobs"]] == ["done"] * 4
    assert {j["action"] for j in record["jobs"]} == {"trained"}
    for j in jobs:  # each run is what act train writes, with the job's seed and encoder
        cfg = json.loads((out / j.name / "config.json").read_text())
        assert cfg["seed"] == j.config.seed and (cfg["encoder"] is None) == (j.config.encoder is None)
        assert (out / j.name / "model.zip").is_file()
    on_disk = json.loads((out / SWEEP_FILE).read_text())
    assert on_disk["base_config"]["total_timesteps"] == 128 and "seed" not in on_disk["base_config"]

    # killed after its first checkpoint: no final model; the re-run continues it and skips the other three
    (out / "ppo_s1" / "model.zip").unlink()
    walls = {j["name"]: j["wall_s"] for j in record["jobs"]}
    record = run_sweep(jobs, out, workers=1)
    after = {j["name"]: j["wall_s"] for j in record["jobs"]}
    assert after["ppo_s0"] == walls["ppo_s0"] and after["ppo_s1"] > walls["ppo_s1"]  # skipped: kept; resumed: added
    actions = {j["name"]: j["action"] for j in record["jobs"]}
    assert actions == {"ppo_s0": "skipped (complete)", "ppo_s1": "resumed", "pca_s0": "skipped (complete)",
                       "pca_s1": "skipped (complete)"}
    assert (out / "ppo_s1" / "model.zip").is_file() and record["jobs"][1]["timesteps"] >= 128

    other = plan_sweep(dataclasses.replace(base, n_epochs=3), [None, str(pca_dir)], [0, 1])
    with pytest.raises(ValueError, match="'n_epochs' is 2"):
        run_sweep(other, out)
    with pytest.raises(ValueError, match="same --encoders and --seeds"):
        run_sweep(plan_sweep(base, [None], [0, 1]), out)
