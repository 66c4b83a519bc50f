import csv
import json

import numpy as np

from musclewalk.cli import main
from musclewalk.encoders import load_encoder


def test_see_collect_fit_report_end_to_end(tmp_path, capsys):
    ds, pca, ae, rep = (str(tmp_path / n) for n in ("ds", "pca", "ae", "rep"))
    assert main(["see", "collect", "--out", ds, "--episodes", "4", "--max-episode-steps", "40",
                 "--episodes-per-shard", "2", "--policy", "reference", "--no-progress"]) == 0
    assert main(["see", "fit", "--kind", "pca", "--data", ds, "--out", pca, "--latent-dim", "8", "--stride", "2",
                 "--outlier-z", "none", "--test-fraction", "0.25", "--val-fraction", "0"]) == 0
    cfg = tmp_path / "fit.json"
    cfg.write_text(json.dumps({"latent_dim": 8, "batch_size": 32, "stride": 2, "test_fraction": 0.25,
                               "outlier_z": None, "val_fraction": 0}))
    assert main(["see", "fit", "--kind", "ae", "--data", ds, "--out", ae, "--config", str(cfg), "--epochs", "2",
                 "--no-progress"]) == 0
    enc = load_encoder(ae)
    assert enc.config.epochs == 2 and enc.config.batch_size == 32 and enc.latent_dim == 8
    rec = enc.metrics["preprocessing"]
    assert rec["stride"] == {"k": 2, "rule": "fixed"} and rec["dataset"]["env_id"] == "musclewalk/Walk3D-v2"
    assert len(rec["split"]["test_episodes"]) == 1 and enc.metrics["test"]["n"] > 0
    # the encoder's z-score statistics are those of the raw training split (normalised once, by the encoder)
    assert np.all(np.abs(enc.standardiser.mean) < 1e5) and enc.standardiser.std.max() > 1.0
    assert main(["see", "report", pca, ae, "--out", rep, "--latent-epochs", "2", "--kde-grid", "32"]) == 0
    md = (tmp_path / "rep" / "reconstruction.md").read_text()
    assert "| PCA | pca | 8 |" in md and "0.0023 ± 0.0065" in md and "0.0004 ± 0.0042" in md
    rows = list(csv.DictReader((tmp_path / "rep" / "reconstruction.csv").open()))
    assert [r["method"] for r in rows] == ["PCA", "AE"] and rows[1]["study_mse_mean"] == "0.0004"
    assert float(rows[0]["mse_mean"]) == load_encoder(pca).metrics["test"]["mse_mean"]
    png = (tmp_path / "rep" / "latent_2d.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert "latent_2d.png" in (tmp_path / "rep" / "report.md").read_text()
    assert not list((tmp_path / "rep").glob(".*"))


def test_see_bad_input_is_a_clear_error(tmp_path, capsys):
    assert main(["see", "fit", "--kind", "pca", "--data", str(tmp_path / "missing"), "--out", str(tmp_path / "o")]) == 2
    assert "missing does not exist" in capsys.readouterr().err
    assert main(["see", "fit", "--kind", "pca", "--data", str(tmp_path), "--out", str(tmp_path / "o"),
                 "--epochs", "3"]) == 2
    assert "do not apply to --kind pca" in capsys.readouterr().err
    (tmp_path / "a").mkdir()
    assert main(["see", "report", str(tmp_path / "a"), "--out", str(tmp_path / "r")]) == 2
    assert "artifact.json is missing" in capsys.readouterr().err
