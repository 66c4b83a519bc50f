"""Observation datasets: roll out a behaviour policy in a walking env and store what it saw.

A dataset is a directory::

    DATASET/dataset.json                 provenance: format, complete flag, CollectConfig, env id / version /
                                         kwargs, observation layout, policy description, shard list, versions
    DATASET/shards/shard-00000.npz       episodes [0, episodes_per_shard), then the next shard, ...

Each shard (``np.savez``, uncompressed) holds ``observations`` ``(n, 296)`` float32 (raw env units, the layout
in dataset.json), ``episode`` ``(n,)`` int64 (global episode index), ``step`` ``(n,)`` int64 (control steps
since reset: 0 is the reset observation, ``k`` the one after ``k`` actions), and per episode of the shard
``episode_index``, ``episode_length`` (actions taken), ``terminated``, ``truncated``, ``sim_unstable``. An
episode of ``T`` actions contributes ``T + 1`` rows (the repeated last-good observation the env returns when
the physics blows up is not stored).

Reproducible and resumable: episode ``e`` resets the env with seed ``SeedSequence([seed, e])`` and gives the
policy ``default_rng([seed, e, 1])``, so a shard's content depends only on the config and its episode range.

Perturbed behaviour (``action_noise_max > 0``): episode ``e`` draws one noise level ``sd ~ U(0, action_noise_max)``
and then adds ``N(0, sd^2)`` to every entry of every action, clipped to the action space, both from
``default_rng([seed, e, 2])``. The dataset then holds the walker's recoveries and falls as well as its clean
walk: the states a learner cloned from it visits (DART, Laskey et al. 2017), which an encoder fitted on the clean
walk alone maps far off its code manifold.
Shards are written to a temporary file and renamed into place, dataset.json likewise after every shard; a
re-run with the same config skips the shards already present (a different config is refused, naming the
field) and removes temporary files an interrupted run left. Nothing half-written is ever under a final name.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import io
import os
import re
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from musclewalk.atomic_io import atomic_write_bytes, atomic_write_json
from musclewalk.configs import is_cycle_fraction, read_json_object, read_npz_arrays, require_same_settings

DATASET_FILE = "dataset.json"
SHARD_DIR = "shards"
DATASET_FORMAT = 1
DATASET_KIND = "musclewalk.observations"
_SHARD = re.compile(r"^shard-(\d{5})\.npz$")
#: CollectConfig fields that do not change the data (a resume may change them).
_NOT_DATA = ("progress",)


@dataclass(frozen=True)
class CollectConfig:
    """``musclewalk see collect``: what to roll out and how to store it (single source of defaults and help)."""

    env_id: str = field(default="musclewalk/Walk3D-v2", metadata={
        "help": "registered env id (musclewalk/Walk3D-v2 or musclewalk/Walk2D-v2); sb3 policies use their run's"})
    policy: str = field(default="random", metadata={
        "help": "'random' (smoothed random excitations), 'reference' (PD tracking of the reference), "
                "'sb3:RUN_DIR' (a saved SB3 policy) or 'reflex:PARAMS.json' (the reflex controller, in the "
                "file's env)"})
    episodes: int = field(default=100, metadata={"help": "episodes to collect"})
    max_episode_steps: int = field(default=1000, metadata={"help": "episode length limit (control steps of 0.01 s)"})
    episodes_per_shard: int = field(default=10, metadata={"help": "episodes per shard file (the unit of resuming)"})
    seed: int = field(default=0, metadata={"help": "base seed of env resets and policy noise"})
    init: str = field(default="reference", metadata={
        "help": "env start state: 'reference' (random phase of the reference cycle) or 'default' (ignored by sb3)"})
    reference: str = field(default="overground", metadata={
        "help": "the env's reference motion: 'overground', 'treadmill' or a gait14dof22musc .mot (musclewalk motion "
                "convert) (ignored by sb3, whose run fixes it)"})
    init_phase: float | None = field(default=None, metadata={
        "help": "with init 'reference': every episode starts at this reference phase (cycle fraction in [0, 1), the "
                "env's init_phase; the reset noise still varies the start); none: a random phase (ignored by sb3)"})
    reset_noise_scale: float = field(default=0.05, metadata={
        "help": "uniform reset noise on rotational coordinates and speeds, rad and rad/s (ignored by sb3)"})
    random_tau: float = field(default=0.1, metadata={"help": "random policy: low-pass time constant (s)"})
    random_low: float = field(default=0.0, metadata={"help": "random policy: lowest excitation"})
    random_high: float = field(default=1.0, metadata={"help": "random policy: highest excitation"})
    reference_kp: float = field(default=300.0, metadata={"help": "reference policy: PD stiffness (N m/rad)"})
    reference_kd: float = field(default=30.0, metadata={"help": "reference policy: PD damping (N m s/rad)"})
    reference_ridge: float = field(default=1e3, metadata={"help": "reference policy: ridge weight ((N m)^2)"})
    reference_baseline: float = field(default=0.05, metadata={"help": "reference policy: baseline excitation"})
    sb3_deterministic: bool = field(default=True, metadata={"help": "sb3 policy: act with the distribution mode"})
    action_noise_max: float = field(default=0.0, metadata={
        "help": "perturb the behaviour: each episode draws sd ~ U(0, this) and adds N(0, sd^2) to every action "
                "entry (env action units: excitations), clipped to the action space; 0: none"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar"})

    def __post_init__(self) -> None:
        for f in ("episodes", "max_episode_steps", "episodes_per_shard"):
            if getattr(self, f) < 1:
                raise ValueError(f"{f} must be >= 1, got {getattr(self, f)}")
        if self.init not in ("default", "reference"):
            raise ValueError(f"init must be 'default' or 'reference', got {self.init!r}")
        if not (self.policy in ("random", "reference") or self.policy.startswith(("sb3:", "reflex:"))):
            raise ValueError(f"policy must be 'random', 'reference', 'sb3:RUN_DIR' or 'reflex:PARAMS.json', "
                             f"got {self.policy!r}")
        if self.init_phase is not None and not is_cycle_fraction(self.init_phase):
            raise ValueError(f"init_phase must be a cycle fraction in [0, 1) or none, got {self.init_phase!r}")
        if self.init_phase is not None and self.init != "reference":
            raise ValueError(f"init_phase {self.init_phase!r} needs init 'reference' (the default pose has no phase), "
                             f"got init {self.init!r}")
        if not (np.isfinite(self.action_noise_max) and self.action_noise_max >= 0.0):
            raise ValueError(f"action_noise_max must be a finite number >= 0, got {self.action_noise_max!r}")
        if not 0.0 <= self.random_low <= self.random_high <= 1.0:
            raise ValueError(f"random_low and random_high must satisfy 0 <= random_low <= random_high <= 1, got "
                             f"random_low={self.random_low!r}, random_high={self.random_high!r}")

    def data_dict(self) -> dict[str, Any]:
        """The fields that determine the data (what a resume must agree on)."""
        d = {k: v for k, v in dataclasses.asdict(self).items() if k not in _NOT_DATA}
        if d["init_phase"] is None:  # a random-phase collection records the config it did before the field existed
            del d["init_phase"]
        return d


def make_policy(cfg: CollectConfig) -> Any:
    """The behaviour policy :class:`CollectConfig` names (see :mod:`musclewalk.datasets.policies`)."""
    from musclewalk.datasets.policies import ReferencePD, SB3Policy, SmoothedRandomExcitation, reflex_policy

    own: dict[str, Any] = {} if cfg.reference == "overground" else {"reference": cfg.reference}  # default implicit
    if cfg.init_phase is not None:
        own["init_phase"] = float(cfg.init_phase)
    kw = {"init": cfg.init, "reset_noise_scale": cfg.reset_noise_scale, **own}
    if cfg.policy == "random":
        return SmoothedRandomExcitation(cfg.env_id, kw, cfg.random_tau, cfg.random_low, cfg.random_high)
    if cfg.policy == "reference":
        return ReferencePD(cfg.env_id, kw, cfg.reference_kp, cfg.reference_kd, cfg.reference_ridge,
                           cfg.reference_baseline)
    if cfg.policy.startswith("reflex:"):  # its env (and start) come from the parameter file, reset noise from here
        return reflex_policy(cfg.policy[len("reflex:"):], {"reset_noise_scale": cfg.reset_noise_scale, **own})
    return SB3Policy(cfg.policy[len("sb3:"):], cfg.sb3_deterministic)


def episode_seeds(seed: int, episode: int) -> tuple[int, np.random.Generator]:
    """Env reset seed and policy generator of episode ``episode``."""
    env_seed = int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])
    return env_seed, np.random.default_rng([seed, episode, 1])


@dataclass(frozen=True)
class ActionNoise:
    """Gaussian perturbation of one episode's actions: ``clip(a + N(0, sd^2), low, high)`` entry-wise.

    Attributes:
        sd: the noise standard deviation (env action units).
        rng: the generator of the draws.
    """

    sd: float
    rng: np.random.Generator

    @classmethod
    def for_episode(cls, seed: int, episode: int, sd_max: float) -> ActionNoise | None:
        """The episode's perturbation (level ``U(0, sd_max)``, draws from ``default_rng([seed, episode, 2])``),
        or None when ``sd_max`` is 0."""
        if sd_max <= 0.0:
            return None
        rng = np.random.default_rng([seed, episode, 2])
        return cls(float(rng.uniform(0.0, sd_max)), rng)

    def apply(self, action: NDArray[np.floating], low: NDArray[np.floating], high: NDArray[np.floating]
              ) -> NDArray[np.float32]:
        """``action`` (shape ``(A,)``) perturbed and clipped to ``[low, high]``, float32."""
        a = np.asarray(action, dtype=np.float64)
        return np.clip(a + self.rng.normal(0.0, self.sd, a.shape), low, high).astype(np.float32)


@dataclass(frozen=True)
class Episode:
    """One rollout: observations ``(T + 1, I)`` float32 and how it ended."""

    observations: NDArray[np.float32]
    length: int
    terminated: bool
    truncated: bool
    sim_unstable: bool


def rollout(env: Any, policy: Any, env_seed: int, rng: np.random.Generator,
            noise: ActionNoise | None = None) -> Episode:
    """Run one episode of ``policy`` in ``env`` from ``env.reset(seed=env_seed)``, its actions perturbed by
    ``noise`` where given (the policy still sees every observation it leads to)."""
    obs, _ = env.reset(seed=env_seed)
    policy.reset(env, rng)
    rows = [obs.copy()]
    terminated = truncated = unstable = False
    low, high = env.action_space.low, env.action_space.high
    while not (terminated or truncated):
        action = policy.act(obs)
        if noise is not None:
            action = noise.apply(action, low, high)
        obs, _, terminated, truncated, info = env.step(action)
        unstable = bool(info.get("sim_unstable", False))
        if not unstable:
            rows.append(obs.copy())
    return Episode(np.stack(rows).astype(np.float32, copy=False), len(rows) - 1 + int(unstable),
                   bool(terminated), bool(truncated), unstable)


def shard_path(directory: Path, index: int) -> Path:
    return directory / SHARD_DIR / f"shard-{index:05d}.npz"


def _shard_bytes(episodes: list[Episode], first: int) -> bytes:
    n = [len(e.observations) for e in episodes]
    arrays: dict[str, Any] = {
        "observations": np.concatenate([e.observations for e in episodes]),
        "episode": np.repeat(np.arange(first, first + len(episodes), dtype=np.int64), n),
        "step": np.concatenate([np.arange(k, dtype=np.int64) for k in n]),
        "episode_index": np.arange(first, first + len(episodes), dtype=np.int64),
        "episode_length": np.array([e.length for e in episodes], dtype=np.int64),
        "terminated": np.array([e.terminated for e in episodes]),
        "truncated": np.array([e.truncated for e in episodes]),
        "sim_unstable": np.array([e.sim_unstable for e in episodes]),
    }
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _env_version(env_id: str) -> int | None:
    import gymnasium as gym

    return gym.spec(env_id).version


def _versions() -> dict[str, str]:
    import gymnasium
    import mujoco

    import musclewalk

    return {"musclewalk": musclewalk.__version__, "mujoco": mujoco.__version__, "gymnasium": gymnasium.__version__,
            "numpy": np.__version__}


def _shard_summary(directory: Path, index: int) -> dict[str, Any]:
    with np.load(shard_path(directory, index)) as f:
        return {"file": f"{SHARD_DIR}/{shard_path(directory, index).name}",
                "episodes": [int(f["episode_index"][0]), int(f["episode_index"][-1]) + 1],
                "rows": int(f["observations"].shape[0]),
                "terminated": int(f["terminated"].sum()), "sim_unstable": int(f["sim_unstable"].sum())}


def _valid_shard(directory: Path, index: int, episodes: range, size: int) -> bool:
    """True if the shard file exists, loads, and holds exactly ``episodes`` with ``size`` columns."""
    p = shard_path(directory, index)
    if not p.is_file():
        return False
    try:
        with np.load(p) as f:
            return (list(f["episode_index"]) == list(episodes) and f["observations"].ndim == 2
                    and f["observations"].shape[1] == size)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # damaged: collected again
        return False


def _check_resume(meta: dict[str, Any], path: Path, cfg: CollectConfig, layout: list[dict[str, Any]]) -> None:
    require_same_settings(path, meta.get("config", {}), cfg.data_dict(), field="config field",
                          existing="the existing dataset", this="this run")
    from musclewalk.envs.layout import layout_difference

    diff = layout_difference(meta.get("layout", []), layout)
    if diff is not None:
        raise ValueError(f"{path}: field 'layout' differs from the env's observation layout: {diff}")


@dataclass(frozen=True)
class CollectResult:
    """Where the dataset is and what this call did."""

    path: Path
    n_rows: int
    shards_written: int
    shards_skipped: int


def collect(cfg: CollectConfig, out: str | os.PathLike[str],
            on_shard: Callable[[int], None] | None = None) -> CollectResult:
    """Collect (or resume collecting) the dataset ``cfg`` describes into directory ``out``.

    Args:
        cfg: the collection settings.
        out: dataset directory (created; an existing one must hold a dataset with the same config).
        on_shard: called with the shard index after each shard is written (tests use it to interrupt).

    Returns:
        a :class:`CollectResult`; ``dataset.json`` then has ``"complete": true``.
    """
    out = Path(out)
    meta_path = out / DATASET_FILE
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"{out} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not meta_path.is_file():
        raise FileExistsError(f"{out} is not empty and holds no {DATASET_FILE}; refusing to write a dataset there")
    old_meta = read_meta(out) if meta_path.is_file() else None
    policy = make_policy(cfg)
    env = policy.make_env(cfg.max_episode_steps)
    try:
        u = env.unwrapped
        layout = u.observation_layout.to_list()
        env_id = getattr(policy, "env_id", cfg.env_id)
        if old_meta is not None:
            _check_resume(old_meta, meta_path, cfg, layout)
        (out / SHARD_DIR).mkdir(parents=True, exist_ok=True)
        for stale in (out / SHARD_DIR).glob(".*.tmp"):  # left by an interrupted run
            stale.unlink()
        for stale in out.glob(f".{DATASET_FILE}.*.tmp"):
            stale.unlink()
        meta: dict[str, Any] = {
            "format": DATASET_FORMAT, "kind": DATASET_KIND, "complete": False,
            "config": cfg.data_dict(),
            "env": {"id": env_id, "version": _env_version(env_id), "kwargs": getattr(policy, "env_kwargs", {}),
                    "max_episode_steps": cfg.max_episode_steps, "control_dt": float(u.dt),
                    "walk_config": u.config.to_dict()},
            "layout": layout,
            "observation": {"dtype": "float32", "size": int(u.observation_layout.size), "units": "raw env units",
                            "rows": "step 0 is the reset observation, step k the one after k actions"},
            "policy": policy.describe(),
            "seeding": "episode e: env.reset(seed=SeedSequence([seed, e]).generate_state(1)[0]), "
                       "policy rng default_rng([seed, e, 1]), action noise default_rng([seed, e, 2])",
            "versions": _versions(),
            "created_at": (old_meta or {}).get("created_at")
            or _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "shards": [],
        }
        size = int(u.observation_layout.size)
        n_shards = -(-cfg.episodes // cfg.episodes_per_shard)
        ranges = [range(s * cfg.episodes_per_shard, min(cfg.episodes, (s + 1) * cfg.episodes_per_shard))
                  for s in range(n_shards)]
        done = [_valid_shard(out, s, r, size) for s, r in enumerate(ranges)]
        written = 0
        from tqdm.auto import tqdm

        with tqdm(total=cfg.episodes, initial=sum(len(r) for r, d in zip(ranges, done) if d), unit="episode",
                  desc=f"see collect {cfg.policy}", disable=not cfg.progress) as bar:
            for s, r in enumerate(ranges):
                if done[s]:
                    continue
                episodes = []
                for e in r:
                    env_seed, rng = episode_seeds(cfg.seed, e)
                    noise = ActionNoise.for_episode(cfg.seed, e, cfg.action_noise_max)
                    episodes.append(rollout(env, policy, env_seed, rng, noise))
                    bar.update(1)
                atomic_write_bytes(shard_path(out, s), _shard_bytes(episodes, r.start))
                written += 1
                meta["policy"] = policy.describe()
                meta["shards"] = [_shard_summary(out, i) for i in range(n_shards) if shard_path(out, i).is_file()]
                atomic_write_json(meta_path, meta)
                if on_shard is not None:
                    on_shard(s)
    finally:
        env.close()
    meta["shards"] = [_shard_summary(out, i) for i in range(n_shards)]
    meta["n_episodes"] = cfg.episodes
    meta["n_rows"] = sum(sh["rows"] for sh in meta["shards"])
    meta["complete"] = True
    atomic_write_json(meta_path, meta)
    return CollectResult(out, meta["n_rows"], written, n_shards - written)


# ------------------------------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class Dataset:
    """A loaded dataset: ``observations`` ``(n, I)`` float32 raw units, ``episode`` and ``step`` ``(n,)`` int64,
    the ``layout`` (``ObservationLayout``) and the dataset.json ``meta``."""

    path: Path
    observations: NDArray[np.float32]
    episode: NDArray[np.int64]
    step: NDArray[np.int64]
    layout: Any
    meta: dict[str, Any]

    @property
    def env_id(self) -> str:
        return str(self.meta["env"]["id"])

    def __len__(self) -> int:
        return int(self.observations.shape[0])


def read_meta(directory: str | os.PathLike[str]) -> dict[str, Any]:
    """dataset.json of ``directory``, checked for format; errors name the file."""
    d = Path(directory)
    path = d / DATASET_FILE
    if not d.is_dir():
        raise FileNotFoundError(f"dataset directory {d} does not exist")
    if not path.is_file():
        raise FileNotFoundError(f"{d} is not a musclewalk dataset: {path} is missing")
    meta = read_json_object(path)
    if meta.get("kind") != DATASET_KIND or meta.get("format") != DATASET_FORMAT:
        raise ValueError(f"{path}: not a format-{DATASET_FORMAT} {DATASET_KIND} file "
                         f"(kind {meta.get('kind')!r}, format {meta.get('format')!r})")
    for k, tp in (("layout", list), ("env", dict), ("shards", list), ("config", dict)):
        if k not in meta:
            raise ValueError(f"{path}: field {k!r} is missing")
        if not isinstance(meta[k], tp):
            raise ValueError(f"{path}: field {k!r} is a JSON {type(meta[k]).__name__}, expected a JSON "
                             f"{'list' if tp is list else 'object'}")
    for i, sh in enumerate(meta["shards"]):
        if not isinstance(sh, dict) or not isinstance(sh.get("file"), str):
            raise ValueError(f"{path}: field 'shards[{i}]' is {sh!r}, expected an object with a 'file' path")
    return meta


#: What a shard file holds, for error messages.
_SHARD_EXPECTED = "a see-collect shard .npz: observations (n, I) float32, episode (n,) and step (n,) int"


def _read_shard(p: Path, summary: dict[str, Any], size: int, mpath: Path
                ) -> tuple[NDArray[np.float32], NDArray[np.int64], NDArray[np.int64]]:
    """``(observations, episode, step)`` of the shard at ``p``, checked against the layout size and against its
    entry ``summary`` in dataset.json (``rows``, ``episodes`` where recorded); errors name the file."""
    if not p.is_file():
        raise FileNotFoundError(f"{mpath} lists shard {p}, which is missing")
    f = read_npz_arrays(p, ("observations", "episode", "step"), _SHARD_EXPECTED)
    x, ep, st = f["observations"], f["episode"], f["step"]
    if x.ndim != 2 or x.shape[1] != size:
        raise ValueError(f"{p}: array 'observations' has shape {x.shape}, but field 'layout' of {mpath} "
                         f"describes {size} columns")
    if x.dtype != np.float32:
        raise ValueError(f"{p}: array 'observations' is {x.dtype}, expected float32")
    if ep.shape != (len(x),) or st.shape != (len(x),):
        raise ValueError(f"{p}: arrays 'episode' and 'step' must have shape ({len(x)},)")
    if ep.dtype.kind not in "iu" or st.dtype.kind not in "iu":
        raise ValueError(f"{p}: arrays 'episode' and 'step' must be integers, got {ep.dtype} and {st.dtype}")
    rows = summary.get("rows")
    if isinstance(rows, int) and rows != len(x):
        raise ValueError(f"{p}: holds {len(x)} rows, but {mpath} records {rows} for it (a shard of another "
                         f"dataset, or a damaged file?)")
    eps = summary.get("episodes")
    if isinstance(eps, list) and len(eps) == 2 and all(isinstance(e, int) for e in eps) and len(x):
        first, stop = eps
        if int(ep.min()) < first or int(ep.max()) >= stop:
            raise ValueError(f"{p}: holds episodes {int(ep.min())}..{int(ep.max())}, but {mpath} records episodes "
                             f"[{first}, {stop}) for it (a shard of another dataset, or a damaged file?)")
    return x, ep.astype(np.int64), st.astype(np.int64)


def load_dataset(directory: str | os.PathLike[str], *, allow_incomplete: bool = False) -> Dataset:
    """Read a dataset written by :func:`collect`.

    Raises:
        FileNotFoundError: the directory, dataset.json or a listed shard is missing.
        ValueError: the collection is unfinished (unless ``allow_incomplete``), dataset.json is malformed, or a
            shard is truncated, not an .npz, or does not match the recorded layout, row count or episodes (the
            message names the file and field).
    """
    from musclewalk.envs.layout import ObservationLayout

    d = Path(directory)
    meta = read_meta(d)
    mpath = d / DATASET_FILE
    if not meta.get("complete") and not allow_incomplete:
        raise ValueError(f"{mpath}: the collection is unfinished ('complete' is false); re-run see collect to resume")
    try:
        layout = ObservationLayout.from_list(meta["layout"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{mpath}: field 'layout' is not a valid observation layout: {exc}") from exc
    observation = meta.get("observation", {})
    size = observation.get("size", layout.size) if isinstance(observation, dict) else None
    if isinstance(size, bool) or not isinstance(size, int):
        raise ValueError(f"{mpath}: field 'observation.size' is {size!r}, expected the integer size of an "
                         "observation (field 'observation' an object)")
    if size != layout.size:
        raise ValueError(f"{mpath}: field 'observation.size' is {size} but field 'layout' covers {layout.size} dims")
    obs, ep, st = [], [], []
    for sh in meta["shards"]:
        x, e, k = _read_shard(d / sh["file"], sh, layout.size, mpath)
        obs.append(x)
        ep.append(e)
        st.append(k)
    if not obs:
        raise ValueError(f"{mpath}: field 'shards' is empty")
    return Dataset(d, np.concatenate(obs), np.concatenate(ep), np.concatenate(st), layout, meta)
