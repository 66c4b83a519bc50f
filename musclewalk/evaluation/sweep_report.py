"""The report of an ``act sweep`` (:mod:`musclewalk.training.sweep`): each variant's spread over its seeds, beside
the study's claims.

Every finished run is evaluated once (``RUN/eval_final``: :func:`musclewalk.evaluation.evaluate.evaluate_run`, the
same deterministic protocol as ``act evaluate``; an existing evaluation is reused). Per variant, over its seeds:
mean, standard deviation (population, ``ddof=0``), min and max of each run's mean episode duration (s), mean
cumulative reward, cumulative RMSE (deg) and episodes walking 10 s; and the study's comparison, the gain of the
variant's mean over the PPO variant's mean (``100 (mean / mean_ppo - 1)``, %), next to the study's claims (AE
+131 % and VAE +102 % episode duration, +23 % and +9 % cumulative reward). Written atomically to
``SWEEP/sweep_report.json`` and ``SWEEP/sweep_report.md``.

A sweep without raw-observation runs (no ``none`` encoder) can take its PPO baseline from another sweep's report
(``baseline``: that sweep's folder, holding ``sweep.json`` with the same base config and ``sweep_report.json`` with
a ``ppo`` variant): its row is shown, marked with the folder, and the gains are over it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from musclewalk.atomic_io import atomic_write_json, atomic_write_text
from musclewalk.configs import read_json_object
from musclewalk.evaluation.compare import STUDY_CUMULATIVE_RMSE_DEG, STUDY_GAIN_OVER_PPO_PCT, gain_pct
from musclewalk.evaluation.evaluate import EVALUATION_FILE, evaluate_run

REPORT_JSON = "sweep_report.json"
REPORT_MD = "sweep_report.md"
EVAL_DIR = "eval_final"
#: (evaluation.json key, report name, unit) of the per-run figures summarised over seeds.
METRICS: tuple[tuple[str, str, str], ...] = (
    ("mean_episode_duration_s", "mean_episode_duration", "s"),
    ("mean_cumulative_reward", "mean_cumulative_reward", "1"),
    ("cumulative_rmse_deg", "cumulative_rmse", "deg"),
    ("walking_10s", "walking_10s", "episodes"),
)


def spread(values: list[float]) -> dict[str, float]:
    """``{"mean", "sd", "min", "max", "n"}`` of ``values`` (sd with ``ddof=0``; NaN entries are left out)."""
    v = np.asarray([x for x in values if x == x], dtype=np.float64)
    if v.size == 0:
        return {"mean": float("nan"), "sd": float("nan"), "min": float("nan"), "max": float("nan"), "n": 0}
    return {"mean": float(v.mean()), "sd": float(v.std()), "min": float(v.min()), "max": float(v.max()),
            "n": int(v.size)}


def evaluations(sweep_dir: Path, episodes: int, max_steps: int | None = None) -> dict[str, dict[str, Any]]:
    """Job name -> its evaluation (evaluated now where missing) for every job sweep.json marks done."""
    from musclewalk.training.sweep import SWEEP_FILE

    record = read_json_object(sweep_dir / SWEEP_FILE)
    out: dict[str, dict[str, Any]] = {}
    for job in record.get("jobs", []):
        if job.get("state") != "done":
            continue
        ev = sweep_dir / job["name"] / EVAL_DIR / EVALUATION_FILE
        if not ev.is_file():
            evaluate_run(sweep_dir / job["name"], episodes, out=ev.parent, max_steps=max_steps)
        out[job["name"]] = {**read_json_object(ev), "_variant": job["variant"], "_seed": job["seed"]}
    return out


def baseline_ppo(base_config: Mapping[str, Any], baseline: str | os.PathLike[str]) -> dict[str, Any]:
    """The ``ppo`` variant of the report of sweep folder ``baseline``, for a sweep of base config ``base_config``
    (sweep.json's ``base_config``): the baseline's sweep.json must hold the same one (ValueError naming the first
    field that differs, or the missing file or variant)."""
    from musclewalk.training.sweep import SWEEP_FILE

    path = Path(baseline) / SWEEP_FILE
    theirs = read_json_object(path).get("base_config", {})
    for k in sorted(set(base_config) | set(theirs)):
        if base_config.get(k, "<missing>") != theirs.get(k, "<missing>"):
            raise ValueError(f"{path}: base config field {k!r} is {theirs.get(k, '<missing>')!r}, this sweep has "
                             f"{base_config.get(k, '<missing>')!r}; a baseline sweep must share the sweep's settings")
    report = read_json_object(Path(baseline) / REPORT_JSON)
    ppo = report.get("variants", {}).get("ppo")
    if not isinstance(ppo, dict):
        raise ValueError(f"{Path(baseline) / REPORT_JSON}: field 'variants' has no 'ppo' variant (raw observations)")
    return {**ppo, "from": str(baseline)}


def summarise(evals: dict[str, dict[str, Any]], baseline: dict[str, Any] | None = None) -> dict[str, Any]:
    """The per-variant spreads and gains over PPO (see the module docstring) of ``evaluations``' result; the gains
    are over ``baseline`` (:func:`baseline_ppo`) where ``evals`` have no ``ppo`` variant."""
    variants: dict[str, dict[str, Any]] = {}
    for name, ev in evals.items():
        v = variants.setdefault(ev["_variant"], {"runs": [], "seeds": []})
        v["runs"].append(name)
        v["seeds"].append(ev["_seed"])
    for v in variants.values():
        for key, metric, unit in METRICS:
            v[metric] = {**spread([float(evals[r][key]) for r in v["runs"]]), "unit": unit}
    base = variants.get("ppo")
    if baseline is not None:
        if base is not None:
            raise ValueError(f"the sweep has its own PPO variant (runs {base['runs']}): drop the baseline "
                             f"{baseline.get('from')}")
        base = baseline
        variants = {"ppo": baseline, **variants}
    for name, v in variants.items():
        if name == "ppo" and "from" in v:
            continue
        kind = name.split("_", 1)[0].upper()
        v["study_cumulative_rmse_deg"] = STUDY_CUMULATIVE_RMSE_DEG.get(kind)
        for metric in ("mean_episode_duration", "mean_cumulative_reward"):
            gain = None if base is None else gain_pct(v[metric]["mean"], base[metric]["mean"])
            v[f"{metric}_over_ppo_pct"] = {"ours": gain, "study": STUDY_GAIN_OVER_PPO_PCT[metric].get(kind)}
    return {"variants": variants}


def _cell(s: dict[str, float], nd: int) -> str:
    if s["n"] == 0:
        return "n/a"
    return f"{s['mean']:.{nd}f} ± {s['sd']:.{nd}f} ({s['min']:.{nd}f}-{s['max']:.{nd}f})"


def _pct(x: float | None) -> str:
    return "n/a" if x is None or x != x else f"{x:+.0f} %"


def report_markdown(summary: dict[str, Any], title: str) -> str:
    """The report's tables (mean ± sd (min-max) over seeds; the gains beside the study's)."""
    md = [f"# {title}", "", "Per variant over its seeds: mean ± sd (min-max) of each run's figure on `act evaluate`'s "
          "protocol (deterministic episodes, reset seeds 0..N-1).", "",
          "| variant | seeds | mean episode duration (s) | mean cumulative reward | cumulative RMSE (deg) | "
          "study RMSE | walking 10 s (episodes) |", "|---|---|---|---|---|---|---|"]
    for name, v in summary["variants"].items():
        study = v["study_cumulative_rmse_deg"]
        if "from" in v:
            name = f"{name} (from `{v['from']}`)"
        md.append(f"| {name} | {', '.join(str(s) for s in v['seeds'])} | {_cell(v['mean_episode_duration'], 2)} | "
                  f"{_cell(v['mean_cumulative_reward'], 1)} | {_cell(v['cumulative_rmse'], 1)} | "
                  f"{'n/a' if study is None else f'{study:.1f}'} | {_cell(v['walking_10s'], 1)} |")
    md += ["", "The study's comparison: each variant's mean against the PPO variant's mean.", "",
           "| variant | episode duration over PPO | study | cumulative reward over PPO | study |",
           "|---|---|---|---|---|"]
    for name, v in summary["variants"].items():
        d, r = v["mean_episode_duration_over_ppo_pct"], v["mean_cumulative_reward_over_ppo_pct"]
        md.append(f"| {name} | {_pct(d['ours'])} | {_pct(d['study'])} | {_pct(r['ours'])} | {_pct(r['study'])} |")
    return "\n".join(md) + "\n"


def write_report(sweep_dir: str | os.PathLike[str], episodes: int = 5, max_steps: int | None = None,
                 baseline: str | os.PathLike[str] | None = None) -> Path:
    """Evaluate the sweep's finished runs and write its report (gains over ``baseline``'s PPO variant where the
    sweep has none: :func:`baseline_ppo`); returns the path of sweep_report.md."""
    from musclewalk.training.sweep import SWEEP_FILE

    d = Path(sweep_dir)
    base = None if baseline is None else baseline_ppo(read_json_object(d / SWEEP_FILE).get("base_config", {}),
                                                      baseline)
    summary = summarise(evaluations(d, episodes, max_steps), base)
    summary["episodes_per_run"] = episodes
    atomic_write_json(d / REPORT_JSON, summary)
    atomic_write_text(d / REPORT_MD, report_markdown(summary, f"Sweep {d.name}"))
    return d / REPORT_MD
