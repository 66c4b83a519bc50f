import csv
import io

import numpy as np
import pytest

from musclewalk.encoders.report import (
    STUDY_TABLE_4_1,
    ReconstructionRow,
    density_image,
    plot_latent_densities,
    reconstruction_row,
    table_csv,
    table_markdown,
)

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


def test_artifact_metrics_required(tmp_path, artifacts):
    with pytest.raises(ValueError, match="field 'metrics.test'"):
        reconstruction_row(artifacts["pca"])
    with pytest.raises(FileNotFoundError, match="artifact.json is missing"):
        reconstruction_row(tmp_path)


def test_density_image_normalised_and_degenerate_fallback(tmp_path):
    Z = np.random.default_rng(0).normal(size=(500, 2))
    img = density_image(Z, (-4, 4, -4, 4), 64)
    cell = (8 / 63) ** 2
    assert img.shape == (64, 64) and img.sum() * cell == pytest.approx(1.0, abs=0.05)
    flat = np.c_[np.linspace(-1, 1, 50), np.zeros(50)]  # singular covariance: histogram fallback
    assert np.isfinite(density_image(flat, (-2, 2, -1, 1), 32)).all()
    p = plot_latent_densities({"ae": Z, "vae": 0.5 * Z}, tmp_path / "f.png")
    assert p.read_bytes()[:4] == b"\x89PNG" and not list(tmp_path.glob(".*"))
