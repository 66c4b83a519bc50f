"""``see report``: the study's reconstruction table (Table 4.1) and 2-D latent density plot (Figure 4.1).

Phase 1's report reads encoder artifacts and fits small encoders on a collected dataset, so it sits with the
datasets (it uses :mod:`musclewalk.datasets.collect`, ``fit`` and ``preprocess``, and the encoders below them).

Table: for every encoder artifact, the reconstruction MSE mean +/- std on its held-out test episodes
(``metrics["test"]`` written by ``see fit``; per-sample mean over dimensions of the squared error in z-scored
units, population std over samples), next to the study's figures (:data:`STUDY_TABLE_4_1`), as Markdown and CSV.

Latent plot: a 2-D AE and a 2-D VAE (``latent_dim=2``, other settings the kind's defaults but ``epochs``,
``batch_size``, ``seed`` from :class:`ReportConfig`) are fitted on the training split of a dataset pre-processed
as one of the artifacts was (its ``metrics["preprocessing"]["config"]``); the codes of the test split are shown as
kernel-density images (``scipy.stats.gaussian_kde``, Scott's bandwidth; a Gaussian-smoothed 2-D histogram when
the codes are degenerate), one panel per method, saved as PNG atomically (matplotlib Agg).
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from musclewalk.atomic_io import atomic_write_bytes, atomic_write_json, atomic_write_text

#: The study's Table 4.1: test reconstruction MSE (mean, std), z-scored units.
STUDY_TABLE_4_1: dict[str, tuple[float, float]] = {"ae": (0.0004, 0.0042), "vae": (0.0013, 0.0070),
                                                    "pca": (0.0023, 0.0065)}
METHOD_NAMES = {"ae": "AE", "vae": "VAE", "pca": "PCA"}
TABLE_MD, TABLE_CSV, LATENT_PNG, REPORT_MD, REPORT_JSON = (
    "reconstruction.md", "reconstruction.csv", "latent_2d.png", "report.md", "report.json")


@dataclass(frozen=True)
class ReportConfig:
    """``musclewalk see report`` settings (single source of defaults and CLI help)."""

    latent: bool = field(default=True, metadata={"help": "fit 2-D AE/VAE and draw the latent density plot"})
    latent_epochs: int = field(default=50, metadata={"help": "epochs of the 2-D AE and VAE"})
    latent_batch_size: int = field(default=256, metadata={"help": "batch size of the 2-D AE and VAE"})
    latent_seed: int = field(default=0, metadata={"help": "seed of the 2-D AE and VAE"})
    kde_grid: int = field(default=120, metadata={"help": "density image resolution (pixels per axis)"})
    kde_max_points: int = field(default=4000, metadata={"help": "test codes used for the density (subsampled)"})

    def __post_init__(self) -> None:
        if self.latent_epochs < 1 or self.latent_batch_size < 1 or self.kde_grid < 8 or self.kde_max_points < 3:
            raise ValueError("need latent_epochs >= 1, latent_batch_size >= 1, kde_grid >= 8, kde_max_points >= 3")


@dataclass(frozen=True)
class ReconstructionRow:
    """One table row: an artifact's test MSE (z-scored units) and the study's figure for its kind."""

    name: str
    kind: str
    latent_dim: int
    mse_mean: float
    mse_std: float
    n_test: int
    study_mean: float | None
    study_std: float | None
    path: str


def read_artifact_meta(directory: str | os.PathLike[str]) -> dict[str, Any]:
    """``artifact.json`` of an encoder artifact of a known kind, checked
    (:func:`musclewalk.encoders.base.read_artifact_meta`); errors name the file."""
    from musclewalk.encoders.base import read_artifact_meta as read
    from musclewalk.encoders.registry import ENCODER_KINDS

    return read(directory, ENCODER_KINDS)


def reconstruction_row(directory: str | os.PathLike[str]) -> ReconstructionRow:
    """The table row of one artifact (needs ``metrics["test"]``, as ``see fit`` writes).

    The whole artifact is loaded first (:func:`~musclewalk.encoders.load_encoder`), so a truncated or mismatched
    normalisation or weights file is an error naming it, not a row reporting an encoder that cannot be used.
    """
    from musclewalk.encoders.registry import load_encoder

    load_encoder(directory)
    meta = read_artifact_meta(directory)
    test = (meta.get("metrics") or {}).get("test")
    where = Path(directory) / "artifact.json"
    if not isinstance(test, dict) or not {"mse_mean", "mse_std", "n"} <= set(test):
        raise ValueError(f"{where}: field 'metrics.test' (mse_mean, mse_std, n) is missing; fit with "
                         f"'musclewalk see fit' or call Encoder.evaluate(X_test) before save")
    kind = str(meta.get("kind"))
    study = STUDY_TABLE_4_1.get(kind)
    return ReconstructionRow(Path(directory).name, kind, int(meta.get("latent_dim", 0)), float(test["mse_mean"]),
                             float(test["mse_std"]), int(test["n"]), study[0] if study else None,
                             study[1] if study else None, str(directory))


def _pm(mean: float | None, std: float | None) -> str:
    return "-" if mean is None or std is None else f"{mean:.4f} ± {std:.4f}"


def table_markdown(rows: list[ReconstructionRow]) -> str:
    """Markdown table: method, artifact, latent size, this run's test MSE, n, the study's test MSE."""
    lines = ["| method | artifact | latent dim | test MSE (this run) | n test | test MSE (study, Table 4.1) |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {METHOD_NAMES.get(r.kind, r.kind)} | {r.name} | {r.latent_dim} | "
                     f"{_pm(r.mse_mean, r.mse_std)} | {r.n_test} | {_pm(r.study_mean, r.study_std)} |")
    return "\n".join(lines) + "\n"


def table_csv(rows: list[ReconstructionRow]) -> str:
    """CSV with one row per artifact (empty study cells for kinds the study did not report)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["method", "artifact", "latent_dim", "mse_mean", "mse_std", "n_test", "study_mse_mean",
                "study_mse_std", "path"])
    for r in rows:
        w.writerow([METHOD_NAMES.get(r.kind, r.kind), r.name, r.latent_dim, r.mse_mean, r.mse_std,
                    r.n_test, "" if r.study_mean is None else r.study_mean,
                    "" if r.study_std is None else r.study_std, r.path])
    return buf.getvalue()


def density_image(Z: NDArray[np.floating], extent: tuple[float, float, float, float], grid: int,
                  max_points: int = 4000, seed: int = 0) -> NDArray[np.float64]:
    """Kernel density of 2-D codes on a regular grid.

    Args:
        Z: ``(n, 2)`` codes. extent: ``(x0, x1, y0, y1)`` of the grid. grid: pixels per axis.
        max_points: codes used (a seeded random subset beyond that).

    Returns:
        ``(grid, grid)`` density, rows along y (``imshow(..., origin="lower")``), integrating to ~1 over the
        grid; ``gaussian_kde`` with Scott's bandwidth, or a 2-D histogram smoothed by a 1.5-pixel Gaussian
        when the codes' covariance is singular.
    """
    from scipy import ndimage, stats

    Z = np.asarray(Z, dtype=np.float64)
    if Z.ndim != 2 or Z.shape[1] != 2 or len(Z) < 1:
        raise ValueError(f"need (n, 2) codes, got shape {Z.shape}")
    if len(Z) > max_points:
        Z = Z[np.random.default_rng(seed).choice(len(Z), max_points, replace=False)]
    x0, x1, y0, y1 = extent
    xs, ys = np.linspace(x0, x1, grid), np.linspace(y0, y1, grid)
    try:
        kde = stats.gaussian_kde(Z.T)
        gx, gy = np.meshgrid(xs, ys)
        return kde(np.vstack([gx.ravel(), gy.ravel()])).reshape(grid, grid)
    except (np.linalg.LinAlgError, ValueError):
        h, _, _ = np.histogram2d(Z[:, 1], Z[:, 0], bins=grid, range=[[y0, y1], [x0, x1]], density=True)
        return ndimage.gaussian_filter(h, 1.5)


def _extent(Z: NDArray[np.floating]) -> tuple[float, float, float, float]:
    lo, hi = np.percentile(Z, [0.5, 99.5], axis=0)
    pad = 0.15 * np.maximum(hi - lo, 1e-6)
    return float(lo[0] - pad[0]), float(hi[0] + pad[0]), float(lo[1] - pad[1]), float(hi[1] + pad[1])


def plot_latent_densities(codes: dict[str, NDArray[np.floating]], path: str | os.PathLike[str],
                          cfg: ReportConfig | None = None, subtitles: dict[str, str] | None = None) -> Path:
    """One kernel-density panel per method of 2-D test codes (``codes[kind]``: ``(n, 2)``), PNG, atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = cfg or ReportConfig()
    fig, axes = plt.subplots(1, len(codes), figsize=(4.6 * len(codes), 4.2), squeeze=False)
    for ax, (kind, Z) in zip(axes[0], codes.items()):
        ext = _extent(np.asarray(Z))
        img = density_image(Z, ext, cfg.kde_grid, cfg.kde_max_points, cfg.latent_seed)
        im = ax.imshow(img, origin="lower", extent=ext, aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="density")
        ax.set_title(f"{METHOD_NAMES.get(kind, kind)}, 2-D latent (test data)"
                     + (f"\n{subtitles[kind]}" if subtitles and kind in subtitles else ""), fontsize=10)
        ax.set_xlabel("z1")
        ax.set_ylabel("z2")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _check_layouts(dirs: list[str], layout: Any, dataset_file: Path) -> None:
    from musclewalk.envs.layout import canonical_layout, layout_difference

    exp = canonical_layout(layout)
    for d in dirs:
        meta = read_artifact_meta(d)
        if meta.get("layout") is None:
            continue
        diff = layout_difference(meta["layout"], exp)
        if diff is not None:
            raise ValueError(f"{Path(d) / 'artifact.json'}: field 'layout' does not match field 'layout' of "
                             f"{dataset_file}: {diff}")


def fit_latent_2d(data: str | os.PathLike[str], preprocess_config: dict[str, Any] | None, cfg: ReportConfig
                  ) -> tuple[dict[str, NDArray[np.float32]], dict[str, dict[str, float]]]:
    """Fit 2-D AE and VAE on ``data``'s training split; their test codes ``(n, 2)`` and test MSE (z-scored)."""
    from musclewalk.datasets.collect import load_dataset
    from musclewalk.datasets.fit import prepare
    from musclewalk.datasets.preprocess import PreprocessConfig
    from musclewalk.encoders.registry import make_encoder

    ds = load_dataset(data)
    pp = prepare(ds, PreprocessConfig(**(preprocess_config or {})))
    codes, mse = {}, {}
    for kind in ("ae", "vae"):
        enc = make_encoder(kind, {"latent_dim": 2, "epochs": cfg.latent_epochs, "batch_size": cfg.latent_batch_size,
                                  "seed": cfg.latent_seed}, layout=ds.layout, env_id=ds.env_id)
        enc.fit(pp.train.X)
        codes[kind] = enc.encode(pp.test.X)
        mse[kind] = enc.evaluate(pp.test.X).as_dict()
    return codes, mse


def write_report(dirs: list[str], out: str | os.PathLike[str], data: str | os.PathLike[str] | None = None,
                 cfg: ReportConfig | None = None) -> dict[str, Path]:
    """Write the reconstruction table (``.md``, ``.csv``), the latent plot (``.png``), ``report.md`` and
    ``report.json`` into ``out``.

    Args:
        dirs: encoder artifact directories (``see fit`` output).
        out: report directory.
        data: dataset for the 2-D models; default the dataset recorded in the first artifact that records one.
        cfg: report settings.

    Returns:
        ``{"table_md", "table_csv", "latent_png" (if drawn), "report_md", "report_json"}`` -> path.
    """
    cfg = cfg or ReportConfig()
    if not dirs:
        raise ValueError("see report needs at least one encoder artifact directory")
    out = Path(out)
    rows = [reconstruction_row(d) for d in dirs]
    paths = {"table_md": atomic_write_text(out / TABLE_MD, table_markdown(rows)),
             "table_csv": atomic_write_text(out / TABLE_CSV, table_csv(rows))}
    md = ["# Phase 1 (learn to see): encoder report", "",
          "## Reconstruction (cf. the study's Table 4.1)", "",
          "Per-sample MSE over the observation dimensions, mean ± std over the held-out test episodes, in "
          "z-scored units (training-split statistics).", "", table_markdown(rows)]
    summary: dict[str, Any] = {"rows": [r.__dict__ for r in rows], "study_table_4_1": STUDY_TABLE_4_1}
    if cfg.latent:
        pre_cfg, source = None, None
        for d in dirs:
            rec = (read_artifact_meta(d).get("metrics") or {}).get("preprocessing")
            if rec:
                pre_cfg, source = rec.get("config"), rec.get("dataset", {}).get("path")
                break
        data = data if data is not None else source
        if data is None:
            raise ValueError("the latent plot needs a dataset: pass --data DATASET (no artifact records one)")
        from musclewalk.datasets.collect import DATASET_FILE, read_meta
        from musclewalk.envs.layout import ObservationLayout

        _check_layouts(dirs, ObservationLayout.from_list(read_meta(data)["layout"]), Path(data) / DATASET_FILE)
        codes, mse = fit_latent_2d(data, pre_cfg, cfg)
        subtitles = {k: f"test MSE {v['mse_mean']:.4f} ± {v['mse_std']:.4f}" for k, v in mse.items()}
        paths["latent_png"] = plot_latent_densities(codes, out / LATENT_PNG, cfg, subtitles)
        md += ["## 2-D latent space (cf. the study's Figure 4.1)", "",
               f"AE and VAE with a 2-D code, {cfg.latent_epochs} epochs, fitted on the training split of `{data}`; "
               f"kernel density of the test codes.", "", f"![2-D latent densities]({LATENT_PNG})", "",
               "| method | test MSE (2-D) | n test |", "|---|---:|---:|"]
        md += [f"| {METHOD_NAMES[k]} | {_pm(v['mse_mean'], v['mse_std'])} | {int(v['n'])} |" for k, v in mse.items()]
        md.append("")
        summary["latent_2d"] = {"data": str(data), "epochs": cfg.latent_epochs, "test": mse}
    paths["report_md"] = atomic_write_text(out / REPORT_MD, "\n".join(md) + "\n")
    paths["report_json"] = atomic_write_json(out / REPORT_JSON, summary)
    return paths
