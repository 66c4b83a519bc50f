"""``see report`` (musclewalk.datasets.report): the reconstruction table and the 2-D latent density plot."""

import csv
import io

import numpy as np
import pytest

from musclewalk.datasets.report import (
    STUDY_TABLE_4_1,
    ReconstructionRow,
    _check_layouts,
    density_image,
    plot_latent_densities,
    reconstruction_row,
    table_csv,
    table_markdown,
)
from musclewalk.encoders import make_encoder

LAYOUT = [{"name": "q", "start": 0, "stop": 6, "units": "rad"}, {"name": "f", "start": 6, "stop": 12, "units": "N"}]

ROWS = [ReconstructionRow("ae66", "ae", 66, 0.01234, 0.005, 100, *STUDY_TABLE_4_1["ae"], "runs/ae66"),
        ReconstructionRow("pca66", "pca", 66, 0.02, 0.01, 100, *STUDY_TABLE_4_1["pca"], "runs/pca66")]


def test_study_figures():
    assert STUDY_TABLE_4_1 == {"ae": (0.0004, 0.0042), "vae": (0.0013, 0.0070), "pca": (0.0023, 0.0065)}


def test_tables_side_by_side():
    md = table_markdown(ROWS)
    assert "| AE | ae66 | 66 | 0.0123 ± 0.0050 | 100 | 0.0004 ± 0.0042 |" in md
    assert "| PCA | pca66 | 66 | 0.0200 ± 0.0100 | 100 | 0.0023 ± 0.0065 |" in md
    rows = list(csv.DictReader(io.StringIO(table_csv(ROWS))))
    assert rows[0]["method"] == "AE" and float(rows[0]["mse_mean"]) == 0.01234 and rows[1]["study_mse_std"] == "0.0065"


@pytest.fixture
def pca_artifact(tmp_path):
    """A saved 12 -> 3 PCA artifact on LAYOUT, without test metrics."""
    x = np.random.default_rng(0).normal(size=(60, 12)).astype(np.float32)
    return make_encoder("pca", {"latent_dim": 3}, layout=LAYOUT).fit(x).save(tmp_path / "pca")


def test_artifact_metrics_required(tmp_path, pca_artifact):
    with pytest.raises(ValueError, match="field 'metrics.test'"):
        reconstruction_row(pca_artifact)
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="artifact.json is missing"):
        reconstruction_row(tmp_path / "empty")


def test_row_of_an_evaluated_artifact(tmp_path):
    x = np.random.default_rng(0).normal(size=(60, 12)).astype(np.float32)
    enc = make_encoder("pca", {"latent_dim": 3}, layout=LAYOUT).fit(x)
    enc.evaluate(x[:20])
    row = reconstruction_row(enc.save(tmp_path / "pca3"))
    assert (row.name, row.kind, row.latent_dim, row.n_test) == ("pca3", "pca", 3, 20)
    assert (row.study_mean, row.study_std) == STUDY_TABLE_4_1["pca"]


def test_layouts_checked_against_the_dataset(tmp_path, pca_artifact):
    _check_layouts([str(pca_artifact)], LAYOUT, tmp_path / "dataset.json")  # the same layout: no error
    other = [dict(LAYOUT[0]), {**LAYOUT[1], "units": "N m"}]
    with pytest.raises(ValueError, match=r"artifact.json: field 'layout' does not match .*dataset.json: block 1"):
        _check_layouts([str(pca_artifact)], other, tmp_path / "dataset.json")


def test_density_image_normalised_and_degenerate_fallback(tmp_path):
    Z = np.random.default_rng(0).normal(size=(500, 2))
    img = density_image(Z, (-4, 4, -4, 4), 64)
    cell = (8 / 63) ** 2
    assert img.shape == (64, 64) and img.sum() * cell == pytest.approx(1.0, abs=0.05)
    flat = np.c_[np.linspace(-1, 1, 50), np.zeros(50)]  # singular covariance: histogram fallback
    assert np.isfinite(density_image(flat, (-2, 2, -1, 1), 32)).all()
    p = plot_latent_densities({"ae": Z, "vae": 0.5 * Z}, tmp_path / "f.png")
    assert p.read_bytes()[:4] == b"\x89PNG" and not list(tmp_path.glob(".*"))
