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

#: Up-arrows (lower floor -> higher floor) still in the package, as (importing module, imported module). Each is
#: a known debt: remove its line when it is fixed; a new up-arrow fails the test.
KNOWN_UP_ARROWS = {
    # control/ (floor 2) scores and renders its gaits with evaluation's metrics and rollouts (floor 4)
    ("musclewalk.control.gait", "musclewalk.evaluation.metrics"),
    ("musclewalk.control.gait", "musclewalk.evaluation.rollout"),
    ("musclewalk.control.gait", "musclewalk.evaluation.render"),
    ("musclewalk.control.optimize", "musclewalk.evaluation.metrics"),
    # the compatibility re-export of the exo evaluation, which moved to evaluation/exo.py
    ("musclewalk.exo.evaluate", "musclewalk.evaluation.exo"),
}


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
    assert {a["source"] for a in found["up_arrows"] if a["source"].startswith("musclewalk.exo.")} <= {
        "musclewalk.exo.evaluate"}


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
