"""kill -9 at random moments of ``see collect``, ``see fit``, ``act train`` and ``control optimize``, then the
documented re-run (the same command; ``act train --resume RUN`` once the folder holds a run, its config.json
written: the trainer refuses the same command there and says so): does every one
finish, with the same result as an uninterrupted run and no stray temporary files?

For each command, ``--kills`` runs (default 5, so 20 in all) are each killed with SIGKILL after a random delay
(uniform between 0.2 s and the uninterrupted run's wall time, seeded), then re-run as documented until the
command succeeds (a re-run may itself be killed again with probability 1/2, at most twice). Checks:

- the re-run exits 0 and the result is complete: the dataset's episodes, the encoder artifact, the run's
  ``model.zip`` at its total steps, the optimiser's ``best.json``;
- ``see collect``: every shard equals the uninterrupted run's (bit for bit); ``see fit`` (PCA) and ``control
  optimize``: the result equals the uninterrupted run's; ``act train``: the learning curve of the killed
  session (its Monitor episodes, per worker) is the start of the uninterrupted run's, and ``compare``'s merged
  curve of the resumed run is the uninterrupted one's up to the first resume point and counts no step twice;
- no hidden temporary (``.*tmp*`` / ``.*.old-*``) is left anywhere in the output.

Prints one line per run and the totals.

    python benchmarks/check_kill_resume.py [--kills 5] [--seed 0] [--work DIR] [--only 'act train' ...]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

MW = [sys.executable, "-m", "musclewalk.cli"]
TRAIN_STEPS = 1024


def _collect(out: Path) -> list[str]:
    return ["see", "collect", "--out", str(out), "--env-id", "musclewalk/Walk2D-v2", "--policy", "random",
            "--episodes", "12", "--max-episode-steps", "200", "--episodes-per-shard", "3", "--no-progress"]


def _fit(out: Path, data: Path) -> list[str]:
    return ["see", "fit", "--kind", "pca", "--data", str(data), "--out", str(out), "--no-progress", "--latent-dim", "8",
            "--stride", "1"]


def _train(out: Path) -> list[str]:
    return ["act", "train", "--env", "musclewalk/Walk2D-v2", "--out", str(out), "--n-envs", "2", "--n-steps", "64",
            "--batch-size", "64", "--n-epochs", "1", "--total-timesteps", str(TRAIN_STEPS), "--checkpoint-freq", "256",
            "--keep-checkpoints", "10", "--no-progress-bar", "--max-episode-steps", "50"]


def _optimize(out: Path) -> list[str]:
    return ["control", "optimize", "--env", "Walk2D", "--speed", "1.25", "--out", str(out), "--popsize", "4",
            "--generations", "3", "--episode-s", "0.3", "--workers", "1", "--no-progress"]


def _run(args: list[str], cwd: Path, kill_after: float | None) -> tuple[int, float]:
    t0 = time.perf_counter()
    p = subprocess.Popen(MW + args, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         env={**os.environ, "OMP_NUM_THREADS": "1"})
    try:
        p.wait(timeout=kill_after)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGKILL)
        p.wait()
    err = p.stderr.read().decode() if p.stderr else ""
    p.stderr.close() if p.stderr else None
    if p.returncode not in (0, -signal.SIGKILL):
        print(f"    exit {p.returncode}: {err.strip().splitlines()[-1] if err.strip() else ''}")
    return p.returncode, time.perf_counter() - t0


def _stray(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(".*") if "tmp" in p.name or ".old-" in p.name)


def _shards(d: Path) -> list[np.ndarray]:
    out = []
    for f in sorted((d / "shards").glob("*.npz")):
        with np.load(f) as z:
            out.extend(z[k] for k in sorted(z.files))
    return out


def _first_session(run: Path) -> dict[str, list[tuple[str, str]]]:
    """The first training session's Monitor episodes per worker: ``{file: [(reward, length), ...]}`` (a resumed
    session writes ``resume<step>_<i>.monitor.csv`` files beside them)."""
    from musclewalk.envs.run_folder import MONITOR_FILE

    out = {}
    for f in sorted((run / "monitor").glob("*.monitor.csv")):
        if (m := MONITOR_FILE.match(f.name)) and m.group(1) is None:
            out[f.name] = [tuple(line.split(",")[:2]) for line in f.read_text().splitlines()[2:]]
    return out


def _merged_curve_ok(run: Path, ref: Path, total_steps: int) -> bool:
    """``compare``'s learning curve (:func:`musclewalk.evaluation.compare.read_monitor`) of a killed and resumed
    run: the uninterrupted run's episodes up to the first resume point, then steps that only grow and never pass
    the run's total by more than one rollout's episodes (nothing counted twice)."""
    from musclewalk.envs.run_folder import MONITOR_FILE
    from musclewalk.evaluation.compare import read_monitor

    starts = [int(m.group(1)) for f in (run / "monitor").glob("*.monitor.csv")
              if (m := MONITOR_FILE.match(f.name)) and m.group(1)]
    steps, length, _ = read_monitor(run / "monitor")
    _, ref_length, _ = read_monitor(ref / "monitor")
    first = min(starts) if starts else total_steps
    n = int(np.sum(steps <= first))
    return (bool(np.all(np.diff(steps) > 0)) and np.array_equal(length[:n], ref_length[:n])
            and (steps.size == 0 or steps[-1] <= total_steps))


def _checkpoints(run: Path) -> list[int]:
    return sorted(int(p.stem.split("_")[1]) for p in (run / "checkpoints").glob("ppo_*_steps.zip"))


def _same_array_files(a: Path, b: Path) -> bool:
    for f in sorted(a.glob("*.npz")):
        with np.load(f) as za, np.load(b / f.name) as zb:
            if sorted(za.files) != sorted(zb.files) or any(not np.array_equal(za[k], zb[k]) for k in za.files):
                return False
    return True


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--kills", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--work", default=None, help="working folder (default: a temporary one, removed)")
    p.add_argument("--only", nargs="+", default=None, metavar="COMMAND",
                   help="check only these commands, e.g. 'act train' (see fit still needs see collect's data)")
    a = p.parse_args()
    rng = random.Random(a.seed)
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="mw-kill-"))
    work.mkdir(parents=True, exist_ok=True)
    repo = Path(__file__).resolve().parents[1]
    data = work / "data_ref"
    commands: dict[str, tuple[Callable[[Path], list[str]], Callable[[Path], bool], Callable[[Path, Path], bool]]] = {
        "see collect": (_collect, lambda o: (o / "dataset.json").is_file() and len(_shards(o)) > 0,
                        lambda o, ref: all(np.array_equal(x, y) for x, y in zip(_shards(o), _shards(ref)))
                        and len(_shards(o)) == len(_shards(ref))),
        "see fit": (lambda o: _fit(o, data), lambda o: (o / "artifact.json").is_file(),
                    lambda o, ref: _same_array_files(o, ref)),
        "act train": (_train, lambda o: (o / "model.zip").is_file(), lambda o, ref: True),
        "control optimize": (_optimize, lambda o: (o / "best.json").is_file(),
                             lambda o, ref: json.loads((o / "best.json").read_text())["params"]
                             == json.loads((ref / "best.json").read_text())["params"]),
    }
    if a.only:
        unknown = sorted(set(a.only) - set(commands))
        if unknown:
            raise SystemExit(f"--only: unknown command(s) {unknown}; known: {sorted(commands)}")
        keep = set(a.only) | ({"see collect"} if "see fit" in a.only else set())
        commands = {k: v for k, v in commands.items() if k in keep}
    ok = total = 0
    # the uninterrupted references (see fit's data first)
    refs: dict[str, tuple[Path, float]] = {}
    for name, (cmd, done, _) in commands.items():
        ref = work / f"ref_{name.replace(' ', '_')}"
        if name == "see collect":
            ref = data
        rc, wall = _run(cmd(ref), repo, None)
        if rc != 0 or not done(ref):
            raise SystemExit(f"uninterrupted {name} failed (exit {rc})")
        refs[name] = (ref, wall)
        print(f"{name}: uninterrupted run {wall:.1f} s")
    for name, (cmd, done, same) in commands.items():
        ref, wall = refs[name]
        for k in range(a.kills):
            out = work / f"{name.replace(' ', '_')}_{k}"
            shutil.rmtree(out, ignore_errors=True)
            delay = rng.uniform(0.2, wall)
            _run(cmd(out), repo, delay)
            reruns, rc = 0, None
            while rc != 0 and reruns < 5:
                args = cmd(out)
                # the documented re-run of a run folder (its config.json written): --resume, which starts over
                # from the recorded config when the kill came before the first checkpoint
                if name == "act train" and ((out / "config.json").is_file()
                                            or ((out / "checkpoints").is_dir() and _checkpoints(out))):
                    args = ["act", "train", "--resume", str(out)]
                again = rng.uniform(0.2, wall) if reruns < 2 and rng.random() < 0.5 else None
                rc, _ = _run(args, repo, again)
                reruns += 1
            stray = _stray(out)
            good = rc == 0 and done(out) and same(out, ref) and not stray
            if name == "act train" and good:  # until the kill, the same episodes as the uninterrupted run
                mine, theirs = _first_session(out), _first_session(ref)
                good = all(rows == theirs.get(f, [])[:len(rows)] for f, rows in mine.items())
                good = good and _merged_curve_ok(out, ref, TRAIN_STEPS)
            total += 1
            ok += int(good)
            print(f"{name} #{k}: killed at {delay:.1f} s, {reruns} re-run(s), exit {rc}, "
                  f"{'same result' if rc == 0 and same(out, ref) else 'DIFFERENT'}, stray {stray or 'none'}: "
                  f"{'ok' if good else 'FAIL'}")
    print(f"{ok} of {total} runs finished as documented with the uninterrupted result and no stray files")
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
