"""``musclewalk see ...`` commands (phase 1): ``collect``, ``fit``, ``report``.

The option sets come from the config dataclasses (:class:`~musclewalk.datasets.collect.CollectConfig`,
:class:`~musclewalk.datasets.preprocess.PreprocessConfig`, the encoders' ``AEConfig`` / ``VAEConfig`` /
``PCAConfig``, :class:`~musclewalk.datasets.report.ReportConfig`); heavy packages (torch, gymnasium, SB3) are
imported inside the handlers only.
"""

from __future__ import annotations

import argparse
import dataclasses


def _cmd_collect(a: argparse.Namespace) -> int:
    from musclewalk.configs import dataclass_from_namespace, load_config
    from musclewalk.datasets.collect import CollectConfig, collect

    base = load_config(CollectConfig, a.config) if a.config else None
    cfg = dataclass_from_namespace(CollectConfig, a, base)
    r = collect(cfg, a.out)
    print(f"{r.path}: {r.n_rows} observations, {cfg.episodes} episodes "
          f"({r.shards_written} shards written, {r.shards_skipped} already there)")
    return 0


def _encoder_config_classes() -> tuple[type, ...]:
    from musclewalk.encoders.config import AEConfig, PCAConfig, VAEConfig

    return (VAEConfig, AEConfig, PCAConfig)


def _cmd_fit(a: argparse.Namespace) -> int:
    from musclewalk.datasets.fit import encoder_config_fields, fit_encoder, read_fit_config
    from musclewalk.datasets.preprocess import PreprocessConfig

    given = vars(a)
    enc_names = encoder_config_fields(a.kind)
    all_enc = {f.name for c in _encoder_config_classes() for f in dataclasses.fields(c)}
    wrong = sorted(k for k in all_enc - enc_names if k in given)
    if wrong:
        raise ValueError(f"option(s) {['--' + k.replace('_', '-') for k in wrong]} do not apply to --kind {a.kind}")
    enc_cfg, pre_cfg = read_fit_config(a.config, a.kind) if a.config else ({}, {})
    enc_cfg.update({k: given[k] for k in enc_names if k in given})
    for f in dataclasses.fields(PreprocessConfig):
        if f.name in given:
            pre_cfg[f.name] = given[f.name]
    from musclewalk.threads import torch_threads

    with torch_threads(a.torch_threads):
        enc = fit_encoder(a.kind, a.data, a.out, enc_cfg, PreprocessConfig(**pre_cfg), progress=a.progress)
    t = enc.metrics["test"]
    st = enc.metrics["preprocessing"]["stride"]
    print(f"{a.out}: {a.kind} {enc.input_dim}->{enc.latent_dim}, test MSE {t['mse_mean']:.4g} ± {t['mse_std']:.4g} "
          f"(n={t['n']}, z-scored units; stride k={st['k']} ({st['rule']}))")
    return 0


def _cmd_report(a: argparse.Namespace) -> int:
    from musclewalk.configs import dataclass_from_namespace
    from musclewalk.datasets.report import ReportConfig, write_report

    cfg = dataclass_from_namespace(ReportConfig, a)
    paths = write_report(a.artifacts, a.out, a.data, cfg)
    for p in paths.values():
        print(p)
    return 0


def add_see_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``see collect``, ``see fit`` and ``see report``."""
    from musclewalk.configs import add_dataclass_arguments
    from musclewalk.datasets.collect import CollectConfig
    from musclewalk.datasets.preprocess import PreprocessConfig
    from musclewalk.datasets.report import ReportConfig

    c = sub.add_parser("collect", help="roll out a policy in a walking env and store its observations (resumable)")
    c.add_argument("--out", required=True, help="dataset directory (a re-run with the same options resumes)")
    c.add_argument("--config", help="JSON file of CollectConfig fields (options given here override it)")
    add_dataclass_arguments(c, CollectConfig)
    c.set_defaults(func=_cmd_collect)

    f = sub.add_parser("fit", help="pre-process a dataset and fit an encoder; stores test MSE and the record")
    f.add_argument("--kind", required=True, choices=["ae", "vae", "pca"], help="encoder kind")
    f.add_argument("--data", required=True, help="dataset directory (see collect)")
    f.add_argument("--out", required=True, help="encoder artifact directory (written atomically)")
    f.add_argument("--config", help="JSON file of encoder-config and pre-processing fields (options override it)")
    f.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True, help="epoch progress bar")
    f.add_argument("--torch-threads", type=int, default=1, help="torch threads (0: torch's default; see "
                   "musclewalk.threads) (default: 1)")
    seen: set[str] = set()
    for cls in _encoder_config_classes():
        add_dataclass_arguments(f, cls, skip=tuple(seen))
        seen |= {fl.name for fl in dataclasses.fields(cls)}
    add_dataclass_arguments(f, PreprocessConfig)
    f.set_defaults(func=_cmd_fit)

    r = sub.add_parser("report", help="reconstruction table (Table 4.1) and 2-D latent density plot (Figure 4.1)")
    r.add_argument("artifacts", nargs="+", metavar="DIR", help="encoder artifact directories (see fit)")
    r.add_argument("--out", required=True, help="report directory")
    r.add_argument("--data", help="dataset for the 2-D AE/VAE (default: the one the first artifact was fitted on)")
    add_dataclass_arguments(r, ReportConfig)
    r.set_defaults(func=_cmd_report)
