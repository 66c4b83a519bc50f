"""``notebooks/gait_analysis.ipynb`` runs on a tiny evaluation and is committed without outputs."""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
import pytest

from musclewalk.evaluation.evaluate import evaluate_run

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "gait_analysis.ipynb"


def test_notebook_is_stripped() -> None:
    nb = nbformat.read(str(NOTEBOOK), as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)
    assert "parameters" in code[0].metadata.get("tags", [])


@pytest.mark.slow
def test_notebook_executes(tiny_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from nbclient import NotebookClient

    ev_dir = tmp_path / "ev"
    evaluate_run(tiny_run, 2, out=ev_dir)
    monkeypatch.setenv("MUSCLEWALK_EVALUATION", str(ev_dir))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(str(NOTEBOOK), as_version=4)
    client = NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute(env=dict(os.environ))
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 4
    text = "".join(o.get("text", "") for o in outputs)
    assert "PPO" in text and "cumulative RMSE" in text
