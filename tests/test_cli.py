import json
import os

import pytest

from musclewalk.cli import main
from musclewalk.model.assets import MODELS
from musclewalk.model.build.compare import mjcf_differences


@pytest.mark.slow
def test_model_build_writes_the_committed_file(tmp_path, capsys):
    out = tmp_path / "m.xml"
    assert main(["model", "build", "--osim", str(MODELS["gait14dof22musc_planar"][1]), "--out", str(out)]) == 0
    assert mjcf_differences(MODELS["gait14dof22musc_planar"][0].read_text(), out.read_text()) == []  # 1 % of F0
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


@pytest.mark.slow
def test_demo_end_to_end(tmp_path, capsys):
    args = ["demo", "--out", str(tmp_path), "--seconds", "1.0", "--episodes", "16", "--max-episode-steps", "100",
            "--ae-epochs", "2", "--latent-epochs", "2", "--ppo-timesteps", "512", "--n-envs", "2", "--n-steps",
            "128", "--eval-episodes", "1", "--walker-seconds", "0.4"]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["model"]["rebuilt_matches_committed"] is True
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
    assert "Stage 3: a model that walks" in report and summary["walker"]["duration_s"] == pytest.approx(0.4)
    assert (tmp_path / "walker.mot").read_text().splitlines()[0] == "reflex walker"
    # a second run resumes: the finished stages are skipped, the model is not retrained
    mtime = (tmp_path / "runs" / "ppo_ae" / "model.zip").stat().st_mtime
    walker_mtime = (tmp_path / "walker.json").stat().st_mtime
    assert main(args) == 0
    assert (tmp_path / "runs" / "ppo_ae" / "model.zip").stat().st_mtime == mtime
    assert (tmp_path / "walker.json").stat().st_mtime == walker_mtime


def _walker(tmp_path, seconds: float = 0.5) -> dict:
    from musclewalk.demo import DemoConfig, _walker_stage

    lines, summary = _walker_stage(DemoConfig(out=str(tmp_path), walker_seconds=seconds), tmp_path)
    assert summary == json.loads((tmp_path / "walker.json").read_text())
    assert any("walked" in line and "m/s" in line for line in lines)
    return summary


def test_demo_walker_stage(tmp_path):
    """Stage 3: the committed reflex walker walks, its .mot, metrics and (with a GL backend) GIF are written;
    a second run skips it."""
    w = _walker(tmp_path)
    assert w["env_id"] == "musclewalk/Walk2D-v2" and w["fell"] is False
    assert w["duration_s"] == pytest.approx(0.5) and 0.3 < w["distance_m"] < 1.0
    assert set(w["metrics"]) >= {"speed", "stance_fraction_r", "symmetry_index", "knee_swing_peak_r"}
    mot = (tmp_path / "walker.mot").read_text().splitlines()
    assert mot[0] == "reflex walker" and "pelvis_tx" in "".join(mot[:20])
    if w["gif"] is None:
        assert "MUJOCO_GL" in w["gif_skipped"]
        pytest.skip(f"no OpenGL backend, the GIF was skipped: {w['gif_skipped']}")
    from PIL import Image

    with Image.open(tmp_path / "walker.gif") as im:
        assert im.n_frames == w["gif"]["frames"] == 13 and im.size == (640, 480)  # steps 0, 4, ..., 48 of 50
    mtime = (tmp_path / "walker.json").stat().st_mtime
    assert _walker(tmp_path) == w and (tmp_path / "walker.json").stat().st_mtime == mtime


def test_demo_walker_stage_without_gl(tmp_path, monkeypatch):
    from musclewalk.envs.walk import WalkEnv

    def no_gl(self: WalkEnv) -> None:
        raise RuntimeError("an OpenGL platform library has not been loaded")

    monkeypatch.setattr(WalkEnv, "render", no_gl)
    w = _walker(tmp_path, 0.2)
    assert w["gif"] is None and "libosmesa6" in w["gif_skipped"] and not (tmp_path / "walker.gif").exists()
    assert (tmp_path / "walker.mot").is_file() and w["duration_s"] == pytest.approx(0.2)


def test_render_or_clear_message(tmp_path, capsys):
    code = main(["model", "render", "--out", str(tmp_path / "m.png")])
    if code == 0:
        assert (tmp_path / "m.png").stat().st_size > 10_000
    else:
        assert "MUJOCO_GL" in capsys.readouterr().err
        pytest.skip(f"no OpenGL backend here (MUJOCO_GL={os.environ.get('MUJOCO_GL')})")
