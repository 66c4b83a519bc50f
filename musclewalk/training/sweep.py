"""``musclewalk act sweep``: the study's comparison as one command, variants x seeds of ``act train``.

    musclewalk act sweep --out runs/sweep_study --preset study --total-timesteps 5000000 \\
        --encoders none runs/enc_ae runs/enc_vae runs/enc_pca --seeds 0 1 --workers 2

A sweep folder holds one run folder per job, named ``<variant>_s<seed>`` (variant: ``ppo`` for raw observations,
else the encoder artifact's kind, ``ae`` / ``vae`` / ``pca``, or its folder name where two share a kind), and
``sweep.json``: the base config (every TrainConfig field but ``encoder`` and ``seed``), the jobs and, per job, its
state (``pending``, ``done``, ``failed``: with the error) and wall time (summed over the invocations that
trained it, so a skipped run keeps its training time). Jobs run in a process pool of
``workers`` processes (each one run, SB3's own loop; ``torch_threads`` of the config per process), so on 2 cores
2 runs go side by side.

Resumable: re-running the same command skips the runs that reached ``total_timesteps``, continues the ones a kill
interrupted from their latest checkpoint (:func:`musclewalk.training.train.resume`) and starts the rest; a
different base config or job list is refused, naming the field. ``sweep.json`` is written atomically after every
job. The report (per-variant spread over seeds) is :mod:`musclewalk.evaluation.sweep_report`'s; a sweep without
raw-observation runs takes its PPO+IL baseline from another sweep of the same settings (``--baseline-sweep``).
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from musclewalk.atomic_io import atomic_write_json
from musclewalk.configs import read_json_object, require_same_settings
from musclewalk.training.config import TrainConfig

SWEEP_FILE = "sweep.json"
SWEEP_KIND = "musclewalk.sweep"
#: TrainConfig fields a sweep sets per job (the rest is the base config every job shares).
PER_JOB = ("encoder", "seed")
#: Fields that may differ on a resume (they do not change the runs).
_NOT_RUN = ("progress_bar",)


@dataclass(frozen=True)
class SweepJob:
    """One run of a sweep: folder ``name`` (``<variant>_s<seed>``), its ``variant`` and full ``config``."""

    name: str
    variant: str
    config: TrainConfig


def encoder_kind(encoder: str | None) -> str:
    """``ppo`` for raw observations (None), else the kind in the artifact's artifact.json (``ae``, ...)."""
    if encoder is None:
        return "ppo"
    meta = read_json_object(Path(encoder) / "artifact.json")
    kind = meta.get("kind")
    if not isinstance(kind, str) or not kind:
        raise ValueError(f"{Path(encoder) / 'artifact.json'}: field 'kind' is missing or not a string")
    return kind


def plan_sweep(base: TrainConfig, encoders: Sequence[str | None], seeds: Sequence[int]) -> list[SweepJob]:
    """The jobs of ``encoders`` x ``seeds`` on ``base`` (its own ``encoder`` and ``seed`` are replaced).

    Raises ValueError on an empty or repeated encoder or seed list."""
    if not encoders or not seeds:
        raise ValueError("a sweep needs at least one encoder ('none' for raw observations) and one seed")
    for what, items in (("encoders", [str(e) for e in encoders]), ("seeds", [str(s) for s in seeds])):
        if len(set(items)) != len(items):
            raise ValueError(f"--{what} lists an entry twice: {items}")
    kinds = [encoder_kind(e) for e in encoders]
    variants = [k if kinds.count(k) == 1 else f"{k}_{Path(str(e)).name}" for k, e in zip(kinds, encoders)]
    return [SweepJob(f"{v}_s{s}", v, dataclasses.replace(base, encoder=e, seed=int(s)))
            for v, e in zip(variants, encoders) for s in seeds]


def base_record(config: TrainConfig) -> dict[str, Any]:
    """The base config as sweep.json stores it: every field but the per-job and cosmetic ones."""
    return {k: v for k, v in config.to_dict().items() if k not in PER_JOB + _NOT_RUN}


def run_job(job: SweepJob, out: str | os.PathLike[str]) -> dict[str, Any]:
    """Train, continue or skip one job's run in ``out / job.name``; returns its state record."""
    from musclewalk.envs.run_folder import MODEL_FILE
    from musclewalk.training.train import is_run, resume, saved_timesteps, train

    run = Path(out) / job.name
    t0 = time.perf_counter()
    model = run / MODEL_FILE
    saved = saved_timesteps(model) if model.is_file() else 0
    if saved >= job.config.total_timesteps:
        action, steps = "skipped (complete)", saved
    elif is_run(run):
        action, steps = "resumed", resume(run).num_timesteps
    else:
        action, steps = "trained", train(job.config, run).num_timesteps
    return {"state": "done", "action": action, "timesteps": int(steps), "wall_s": round(time.perf_counter() - t0, 1)}


def _job_entry(job: SweepJob, out: str) -> dict[str, Any]:
    try:
        return run_job(job, out)
    except Exception as exc:  # reported in sweep.json; the other jobs go on
        return {"state": "failed", "error": f"{type(exc).__name__}: {exc}"}


def _check_resume(path: Path, record: dict[str, Any]) -> dict[str, Any]:
    old = read_json_object(path)
    if old.get("kind") != SWEEP_KIND:
        raise ValueError(f"{path}: field 'kind' is {old.get('kind')!r}, not {SWEEP_KIND!r}")
    require_same_settings(path, old.get("base_config", {}), record["base_config"], field="base config field",
                          existing="the existing sweep", this="this one")
    if [j["name"] for j in old.get("jobs", [])] != [j["name"] for j in record["jobs"]]:
        raise ValueError(f"{path}: field 'jobs' lists {[j['name'] for j in old.get('jobs', [])]}, this sweep "
                         f"{[j['name'] for j in record['jobs']]}; use the same --encoders and --seeds to resume")
    return old


def run_sweep(jobs: Sequence[SweepJob], out: str | os.PathLike[str], workers: int = 1,
              on_job: Callable[[str, dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run (or resume) ``jobs`` into the sweep folder ``out`` with ``workers`` processes; returns sweep.json's
    content. ``on_job(name, state)`` is called after each job (the CLI prints it)."""
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    if not jobs:
        raise ValueError("a sweep needs at least one job")
    bases = {repr(base_record(j.config)) for j in jobs}
    if len(bases) != 1:
        raise ValueError("the jobs of a sweep must share every config field but encoder and seed")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / SWEEP_FILE
    record: dict[str, Any] = {
        "kind": SWEEP_KIND, "format": 1, "base_config": base_record(jobs[0].config),
        "jobs": [{"name": j.name, "variant": j.variant, "encoder": j.config.encoder, "seed": j.config.seed,
                  "state": "pending"} for j in jobs]}
    if path.is_file():
        old = _check_resume(path, record)
        for new, prev in zip(record["jobs"], old["jobs"]):
            new.update({k: v for k, v in prev.items() if k not in ("state", "action", "error")})
    atomic_write_json(path, record)
    by_name = {j["name"]: j for j in record["jobs"]}

    def finish(name: str, state: dict[str, Any]) -> None:
        if "wall_s" in state:  # summed over the sweep's invocations: a skipped run adds 0, a resumed one its part
            state = {**state, "wall_s": round(float(by_name[name].get("wall_s", 0.0)) + state["wall_s"], 1)}
        by_name[name].update(state)
        atomic_write_json(path, record)
        if on_job is not None:
            on_job(name, state)

    if workers == 1:
        for job in jobs:
            finish(job.name, _job_entry(job, str(out)))
        return record
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(_job_entry, job, str(out)): job.name for job in jobs}
        for f in as_completed(futures):
            finish(futures[f], f.result())
    return record
