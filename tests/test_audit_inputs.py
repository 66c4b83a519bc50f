"""Nothing bad gets through: every malformed or mismatched input of ``benchmarks/audit_inputs.py`` (JSON configs,
exoskeleton configs, impairment profiles, reflex parameter files, dataset shards, encoder artifacts, torch weights,
pickles, model zips, run folders, .mot/.sto, ASF/AMC, .osim, MJCF) is refused with a message naming the file or
field and what was expected (CLEAR), or, for a model option musclewalk builds as something else, warned about by
name (WARNED); never a traceback, a vague error or a silent acceptance.

The valid tiny artifacts the cases corrupt (a run folder, one on a frozen encoder, AE and PCA artifacts, a
dataset, a CMA-ES run, an evaluation) are made once per session by the real tools (about 15 s); the cases take
about 20 s together.
"""

from __future__ import annotations

import pytest

from benchmarks.audit_inputs import CASES, Case, Workspace, expected_outcome, run_case


@pytest.fixture(scope="session")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Workspace:
    return Workspace(tmp_path_factory.mktemp("audit_inputs"))


def test_the_audit_covers_every_kind_of_input() -> None:
    families = {c.family for c in CASES}
    assert len(CASES) >= 100 and len({c.name for c in CASES}) == len(CASES)
    assert {"act-train-config", "see-collect-config", "see-fit-config", "control-optimize-config", "exo-config",
            "impairment", "reflex-params", "dataset", "encoder-npz", "torch-weights", "pickle", "model-zip",
            "run-folder", "mot", "asf-amc", "osim", "mjcf"} <= families


@pytest.mark.parametrize("case", [pytest.param(c, id=c.name, marks=[pytest.mark.slow] if c.slow else [])
                                  for c in CASES])
def test_input_is_refused_clearly(case: Case, workspace: Workspace) -> None:
    r = run_case(case, workspace)
    assert r.outcome == expected_outcome(case), f"{r.name}: {r.outcome}: {r.message}"
