import json
import os

import pytest

from musclewalk.cli import main
from musclewalk.model.assets import MODELS


def test_model_build_writes_the_committed_file(tmp_path, capsys):
    out = tmp_path / "m.xml"
    assert main(["model", "build", "--osim", str(MODELS["gait14dof22musc_planar"][1]), "--out", str(out)]) == 0
    assert out.read_text() == MODELS["gait14dof22musc_planar"][0].read_text()
    assert not list(tmp_path.glob(".*tmp"))


def test_model_build_bad_file_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.osim"
    bad.write_text("<OpenSimDocument Version='30000'><Model><BodySet>")
    assert main(["model", "build", "--osim", str(bad), "--out", str(tmp_path / "x.xml")]) == 2
    assert "bad.osim: malformed XML" in capsys.readouterr().err
    assert not (tmp_path / "x.xml").exists()


def test_model_info(capsys):
    assert main(["model", "info"]) == 0
    out = capsys.readouterr().out
    assert "coordinates: 17 (14 free)" in out and "lumbar_extension   locked" in out
    assert "vasti_r" in out and "muscles: 22" in out


def test_demo_end_to_end(tmp_path, capsys):
    args = ["demo", "--out", str(tmp_path), "--seconds", "1.0", "--episodes", "16", "--max-episode-steps", "100",
            "--ae-epochs", "2", "--latent-epochs", "2", "--ppo-timesteps", "512", "--n-envs", "2", "--n-steps",
            "128", "--eval-episodes", "1"]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["model"]["rebuilt_equals_committed"] is True
    assert summary["simulation"]["nan"] is False and summary["simulation"]["warnings"] == 0
    assert (tmp_path / "standing.mot").read_text().splitlines()[0] == "standing"
    assert "report written to" in capsys.readouterr().out
    # both phases ran and left their artifacts
    assert (tmp_path / "encoders" / "ae" / "artifact.json").is_file()
    assert (tmp_path / "runs" / "ppo_ae" / "model.zip").is_file()
    assert (tmp_path / "compare" / "compare.md").is_file()
    report = (tmp_path / "report.md").read_text()
    assert "Stage 1: learn to see" in report and "Table 4.1" in report and "cumulative RMSE" in report
    assert summary["phase2"]["mean_episode_duration_s"] > 0
    # a second run resumes: the finished stages are skipped, the model is not retrained
    mtime = (tmp_path / "runs" / "ppo_ae" / "model.zip").stat().st_mtime
    assert main(args) == 0
    assert (tmp_path / "runs" / "ppo_ae" / "model.zip").stat().st_mtime == mtime


def test_render_or_clear_message(tmp_path, capsys):
    code = main(["model", "render", "--out", str(tmp_path / "m.png")])
    if code == 0:
        assert (tmp_path / "m.png").stat().st_size > 10_000
    else:
        assert "MUJOCO_GL" in capsys.readouterr().err
        pytest.skip(f"no OpenGL backend here (MUJOCO_GL={os.environ.get('MUJOCO_GL')})")
