import json

import pytest

from musclewalk.cli import main


@pytest.mark.slow
def test_exo_train_then_evaluate_tiny(tmp_path, capsys):
    run = tmp_path / "exo"
    args = ["exo", "train", "--out", str(run), "--n-envs", "2", "--n-steps", "64", "--batch-size", "64",
            "--n-epochs", "1", "--total-timesteps", "128", "--no-progress-bar", "--env-kwargs",
            '{"device": "ankle", "healthy_effort": 3.0}']
    assert main(args) == 0
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["preset"] == "exo" and cfg["env_id"] == "musclewalk/ExoWalk2D-v0" and cfg["log_std_init"] == -1.5
    assert cfg["env_kwargs"] == {"init": "reference", "phase_observation": True, "device": "ankle",
                                 "healthy_effort": 3.0}
    capsys.readouterr()
    out = tmp_path / "eval"
    assert main(["exo", "evaluate", str(run), "--wearer", "stroke_l", "--episodes", "1", "--seconds", "0.3",
                 "--phases", "0.25", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| walks the whole episode" in printed and "impaired assisted" in printed
    rep = json.loads((out / "exo_evaluation.json").read_text())
    assert rep["impairment"] == "stroke_l" and rep["device"] == "ankle" and rep["start_phases"] == [0.25]
    assert set(rep["conditions"]) == {"healthy_unassisted", "impaired_unassisted", "impaired_assisted"}
    for c in rep["conditions"].values():
        ep = c["episode_list"][0]
        assert ep["steps"] == 30 and ep["duration_s"] == 0.3
        assert ep["wearer_effort"] > 0 and ep["wearer_effort_ratio"] == ep["wearer_effort"] / 3.0
        # Umberger: above the 1.2 W/kg basal rate, below a sprint's
        assert 1.2 < ep["metabolic_power_W_per_kg"] < 30.0
    peaks = rep["conditions"]["impaired_assisted"]["episode_list"][0]["exo_peak_torque_N_m"]
    assert set(peaks) == {"ankle_angle_r", "ankle_angle_l"} and all(0 <= v <= 50.0 for v in peaks.values())
    assert "exo_peak_torque_N_m" not in rep["conditions"]["impaired_unassisted"]["episode_list"][0]
    assert (out / "exo_cycles.png").stat().st_size > 1000
    from musclewalk.envs.rollout import Rollout
    from musclewalk.motion.mot import read_mot

    r = Rollout.load_npz(out / "rollouts" / "impaired_assisted_000.npz")
    assert r.n_steps == 30 and r.phase[0] == 0.25
    assert read_mot(out / "rollouts" / "healthy_unassisted_000.mot").in_degrees


@pytest.mark.slow
def test_exo_evaluate_refuses_a_walking_run(tmp_path, capsys):
    run = tmp_path / "walk"
    assert main(["act", "train", "--env", "musclewalk/Walk2D-v2", "--out", str(run), "--n-envs", "1", "--n-steps",
                 "32", "--batch-size", "32", "--n-epochs", "1", "--total-timesteps", "32", "--no-progress-bar"]) == 0
    capsys.readouterr()
    assert main(["exo", "evaluate", str(run), "--episodes", "1"]) == 2
    assert "not trained on an ExoWalk env" in capsys.readouterr().err


def test_model_info_device_and_impairment(capsys):
    assert main(["model", "info", "--model", "gait14dof22musc_planar", "--device", "hip", "--impairment",
                 "stroke_r"]) == 0
    out = capsys.readouterr().out
    assert "hip_flexion_r" in out and "60.0" in out and "exo_cuff_pelvis 2.50 kg" in out
    assert "soleus_r       max isometric force x 0.40" in out
    assert "+ 3.500 kg" in out
    assert main(["model", "info", "--device", "knee"]) == 2
    assert "unknown device 'knee'" in capsys.readouterr().err


@pytest.mark.slow
def test_exo_notebook_executes(tmp_path, monkeypatch):
    import os
    from pathlib import Path

    import nbformat
    from nbclient import NotebookClient

    from musclewalk.evaluation.exo import exo_evaluate

    run = tmp_path / "exo"
    assert main(["exo", "train", "--out", str(run), "--n-envs", "1", "--n-steps", "32", "--batch-size", "32",
                 "--n-epochs", "1", "--total-timesteps", "32", "--no-progress-bar", "--env-kwargs",
                 '{"device": "hip", "healthy_effort": 3.0}']) == 0
    out = tmp_path / "ev"
    exo_evaluate(run, "stroke_r", episodes=2, seconds=0.5, out=out)
    path = Path(__file__).resolve().parents[2] / "notebooks" / "exo_assistance.ipynb"
    nb = nbformat.read(str(path), as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not c.outputs and c.execution_count is None for c in code)  # committed stripped
    monkeypatch.setenv("MUSCLEWALK_EXO_EVALUATION", str(out))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute(env=dict(os.environ))
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 2
    assert "metabolic" in "".join(o.get("text", "") for o in outputs)


@pytest.mark.slow
def test_exo_train_through_a_frozen_encoder(tmp_path):
    """The encoder sees the wearer's 296 entries; the phase and the 3 x 2 device entries are joined to its code."""
    import numpy as np

    from musclewalk.encoders import make_encoder
    from musclewalk.encoders.features import FrozenEncoderExtractor
    from musclewalk.training.config import TrainConfig
    from musclewalk.training.train import train

    rng = np.random.default_rng(0)
    x = (rng.normal(size=(200, 296)) * rng.uniform(0.1, 10.0, 296)).astype(np.float32)
    enc = make_encoder("pca", {"latent_dim": 8}).fit(x, x[:50]).save(tmp_path / "pca8")
    cfg = TrainConfig.from_preset("exo", encoder=str(enc), n_envs=1, n_steps=32, batch_size=32, n_epochs=1,
                                  total_timesteps=32, progress_bar=False,
                                  env_kwargs={"device": "ankle", "healthy_effort": 3.0})
    res = train(cfg, tmp_path / "run")
    from musclewalk.training.run import load_run

    fx = load_run(res.run_dir).model.policy.features_extractor
    assert isinstance(fx, FrozenEncoderExtractor) and fx.passthrough == 2 + 6 and fx.features_dim == 8 + 8
