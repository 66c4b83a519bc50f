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
    # reading a trained run folder (training/run.py, floor 3): a trained policy as data collector or wearer
    ("musclewalk.datasets.policies", "musclewalk.training.run"),
    ("musclewalk.exo.wearer", "musclewalk.training.run"),
    ("musclewalk.exo.evaluate", "musclewalk.training.run"),
    # exo/evaluate.py is an evaluation (floor 4) and exo/commands.py a command (floor 5) living in exo/ (floor 2)
    ("musclewalk.exo.evaluate", "musclewalk.evaluation.evaluate"),
    ("musclewalk.exo.evaluate", "musclewalk.evaluation.metrics"),
    ("musclewalk.exo.evaluate", "musclewalk.evaluation.rollout"),
    ("musclewalk.exo.evaluate", "musclewalk.evaluation.metabolics"),
    ("musclewalk.exo.commands", "musclewalk.training.commands"),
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
            if isinstance(node, ast.ImportFrom) and node.module == "musclewalk.training.run":
                names = {a.name for a in node.names}
                assert not names & {"make_env", "ExcitationAction"}, f"{path}:{node.lineno} (use musclewalk.envs.make)"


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
