import json

from musclewalk.cli import main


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
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| walks the whole episode" in printed and "impaired assisted" in printed
    rep = json.loads((out / "exo_evaluation.json").read_text())
    assert rep["impairment"] == "stroke_l" and rep["device"] == "ankle"
    assert set(rep["conditions"]) == {"healthy_unassisted", "impaired_unassisted", "impaired_assisted"}
    for cond, c in rep["conditions"].items():
        ep = c["episode_list"][0]
        assert ep["steps"] == 30 and ep["duration_s"] == 0.3
        assert ep["wearer_effort"] > 0 and ep["wearer_effort_ratio"] == ep["wearer_effort"] / 3.0
    peaks = rep["conditions"]["impaired_assisted"]["episode_list"][0]["exo_peak_torque_N_m"]
    assert set(peaks) == {"ankle_angle_r", "ankle_angle_l"} and all(0 <= v <= 50.0 for v in peaks.values())
    assert "exo_peak_torque_N_m" not in rep["conditions"]["impaired_unassisted"]["episode_list"][0]
    assert (out / "exo_cycles.png").stat().st_size > 1000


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
