"""``act render``: a GIF where a GL backend exists, a clean skip where none does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from musclewalk.evaluation.render import render_run
from musclewalk.model.render import RenderingUnavailable, write_animation


def test_render_gif(tiny_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "episode.gif"
    try:
        render_run(tiny_run, out, max_steps=12, every=4)
    except RenderingUnavailable as exc:
        pytest.skip(f"no OpenGL backend: {exc}")
    from PIL import Image

    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 4  # frames 0, 4, 8, 12 of 13
        assert im.size == (640, 480)


def test_bad_suffix_and_frames(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=".gif or .mp4"):
        write_animation([np.zeros((4, 4, 3), np.uint8)], tmp_path / "x.avi", 25)
    path = write_animation([np.zeros((4, 4, 3), np.uint8), np.full((4, 4, 3), 255, np.uint8)], tmp_path / "x.gif", 25)
    assert path.read_bytes()[:3] == b"GIF"


def test_no_gl_backend_is_a_clear_error(tiny_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    from musclewalk.cli import main
    from musclewalk.envs.walk import WalkEnv

    def no_gl(self: WalkEnv) -> None:
        raise RuntimeError("an OpenGL platform library has not been loaded")

    monkeypatch.setattr(WalkEnv, "render", no_gl)
    with pytest.raises(RenderingUnavailable, match="MUJOCO_GL"):
        render_run(tiny_run, tmp_path / "x.gif", max_steps=2)
    assert main(["act", "render", str(tiny_run), "--out", str(tmp_path / "x.gif"), "--max-steps", "2"]) == 2
    assert "libosmesa6" in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists()
