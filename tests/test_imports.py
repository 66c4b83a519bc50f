"""The package's import structure (benchmarks/check_imports.py): no import circles, no new up-arrows."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "check_imports.py"

#: Up-arrows (lower floor -> higher floor) still in the package, as (importing module, imported module). There are
#: none left: any up-arrow fails the test (the checker exits 1).
KNOWN_UP_ARROWS: set[tuple[str, str]] = set()


def _run(*args: str) -> tuple[int, dict]:
    out = subprocess.run([sys.executable, str(SCRIPT), "--json", *args], capture_output=True, text=True,
                         timeout=120, check=False)
    assert out.returncode in (0, 1), out.stderr
    return out.returncode, json.loads(out.stdout)


def test_no_import_circles_and_no_new_up_arrows():
    rc, found = _run()
    assert found["modules"] > 50
    assert found["circles"] == [], "import circles among module-level imports"
    arrows = {(a["source"], a["target"]) for a in found["up_arrows"]}
    assert arrows <= KNOWN_UP_ARROWS, f"new up-arrows: {sorted(arrows - KNOWN_UP_ARROWS)}"
    assert rc == (1 if arrows else 0)


def test_the_moves_stay_moved():
    """What was untangled stays so: encoders no longer loop through the registry or the datasets, and nothing
    below training imports it for ``make_env``."""
    _, found = _run()
    for circle in found["deferred_circles"]:
        assert not any(m.startswith("musclewalk.encoders.") for m in circle), circle
    for circle in found["package_circles"]:
        assert "musclewalk.encoders" not in circle and "musclewalk.datasets" not in circle, circle
    assert not (ROOT / "musclewalk" / "encoders" / "report.py").exists()
    below_training = ("model", "motion", "envs", "control", "encoders", "datasets", "exo")
    for path in sorted(p for part in below_training for p in (ROOT / "musclewalk" / part).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([node.module or ""] if isinstance(node, ast.ImportFrom) else
                     [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            # a run folder is read through musclewalk.envs.run_folder, envs are built by musclewalk.envs.make
            assert not [n for n in names if n.startswith("musclewalk.training")], f"{path}:{node.lineno}"
    assert not [c for c in found["deferred_circles"] if "musclewalk.training.run" in c]
    # the exo evaluation is an evaluation; exo's commands are handed training's and evaluation's by the CLI
    assert not [a for a in found["up_arrows"] if a["source"].startswith("musclewalk.exo.")]
    assert not (ROOT / "musclewalk" / "exo" / "evaluate.py").exists()
    # the gait metrics, the rollout recording and the animation writing sit below control/, which uses them
    assert not [a for a in found["up_arrows"] if a["source"].startswith("musclewalk.control.")]


def test_moved_names_stay_importable_from_their_old_paths():
    """evaluation.metrics / rollout / render re-export what moved to motion.gait_metrics, envs.rollout and
    model.render: the very same objects."""
    import musclewalk.envs.rollout as new_rollout
    import musclewalk.evaluation.metrics as old_metrics
    import musclewalk.evaluation.render as old_render
    import musclewalk.evaluation.rollout as old_rollout
    import musclewalk.model.render as new_render
    import musclewalk.motion.gait_metrics as new_metrics

    public = [n for n in vars(new_metrics) if not n.startswith("_") and n not in ("annotations", "Sequence", "np",
                                                                                   "ArrayLike", "NDArray")]
    assert {"heel_strikes_from_grf", "segment_cycles", "TABLE_MUSCLES", "nanmean"} <= set(public)
    for name in public:
        assert getattr(old_metrics, name) is getattr(new_metrics, name), name
    for name in ("Rollout", "record_episode", "make_run_env", "REWARD_TERMS", "VERTICAL", "Policy"):
        assert getattr(old_rollout, name) is getattr(new_rollout, name), name
    assert old_render.write_animation is new_render.write_animation
    assert old_render._first_frame is new_render.render_frame


def _package(root: Path, files: dict[str, str]) -> Path:
    pkg = root / "musclewalk"
    for rel, text in {"__init__.py": "", **files}.items():
        p = pkg / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return pkg


@pytest.mark.parametrize(("files", "circles", "arrows"), [
    ({"model/__init__.py": "", "model/a.py": "import os\n", "envs/__init__.py": "",
      "envs/b.py": "from musclewalk.model import a\nfrom . import c\n", "envs/c.py": "def f():\n    import json\n"},
     [], []),
    ({"envs/__init__.py": "", "envs/a.py": "from musclewalk.envs.b import x\n",
      "envs/b.py": "from .a import y\nx = 1\n"},
     [["musclewalk.envs.a", "musclewalk.envs.b"]], []),
    ({"model/__init__.py": "", "model/a.py": "def f():\n    from musclewalk.training import t\n",
      "training/__init__.py": "", "training/t.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
      "    from musclewalk.cli import main\n"},
     [], [("musclewalk.model.a", "musclewalk.training.t", True)]),
], ids=["clean", "circle", "deferred-up-arrow"])
def test_the_checker_itself(tmp_path, files, circles, arrows):
    rc, found = _run("--root", str(_package(tmp_path, files)))
    assert found["circles"] == circles
    assert [(a["source"], a["target"], a["deferred"]) for a in found["up_arrows"]] == arrows
    assert rc == (1 if circles or arrows else 0)
