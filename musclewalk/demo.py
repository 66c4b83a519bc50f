"""``musclewalk demo``: the end-to-end run on the embedded model and data.

Until the learning pipeline exists it builds the model from the embedded OpenSim file (and checks it equals
the committed MJCF), simulates 2 s of standing from the default pose with a low constant excitation,
compares the first 0.5 s with OpenSim's passive drop, and writes a short report, the rollout as an OpenSim
``.mot`` and the build's MJCF into the output folder.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np

from musclewalk import __version__
from musclewalk.model.assets import MODELS, PASSIVE_DROP_CSV
from musclewalk.model.kinematics import coordinate_values, opensim_coordinates
from musclewalk.model.mjcf_build import build_xml
from musclewalk.model.simulate import constant_excitation, simulate, standing_state
from musclewalk.motion.mot import table_from_rollout, write_mot


@dataclass(frozen=True)
class DemoConfig:
    """Settings of the demo run (single source of its defaults and CLI help)."""

    out: str = "musclewalk_demo"
    model: str = "gait14dof22musc"
    seconds: float = 2.0
    excitation: float = 0.05


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def run_demo(cfg: DemoConfig) -> Path:
    """Run the demo; returns the path of the report (Markdown)."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    xml_path, osim_path = MODELS[cfg.model]
    t0 = time.perf_counter()
    xml = build_xml(osim_path)
    build_s = time.perf_counter() - t0
    identical = xml == xml_path.read_text()
    _atomic_write(out / f"{cfg.model}.xml", xml)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    standing_state(model, data)
    t0 = time.perf_counter()
    log = simulate(model, data, constant_excitation(model.nu, cfg.excitation), cfg.seconds)
    wall = time.perf_counter() - t0
    names = opensim_coordinates(model)
    q = coordinate_values(model, np.asarray(log.qpos))
    write_mot(out / "standing.mot", table_from_rollout(np.asarray(log.time), names, q, name="standing"))

    with open(PASSIVE_DROP_CSV) as f:
        ref_rows = list(csv.DictReader(f))
    ref = {round(float(r["time"]), 2): float(r["pelvis_height_m"]) for r in ref_rows}
    ours = {round(t, 2): h for t, h in zip(log.time, log.pelvis_height)}
    drop_rows = [(t, ref[t], ours[t]) for t in (0.1, 0.2, 0.3, 0.4, 0.5) if t in ours and t in ref]
    summary = {
        "musclewalk_version": __version__,
        "config": asdict(cfg),
        "model": {"nq": model.nq, "nv": model.nv, "muscles": model.nu, "mass_kg": float(model.body_subtreemass[0]),
                  "rebuilt_equals_committed": identical, "build_s": round(build_s, 3)},
        "simulation": {"simulated_s": cfg.seconds, "wall_s": round(wall, 4),
                       "realtime_factor": round(cfg.seconds / wall, 1), "nan": log.nan, "warnings": log.warnings,
                       "max_penetration_upright_mm": round(1e3 * log.max_penetration(0.6), 2),
                       "final_pelvis_height_m": round(log.pelvis_height[-1], 3)},
    }
    _atomic_write(out / "summary.json", json.dumps(summary, indent=2))
    lines = [
        "# musclewalk demo report", "",
        f"musclewalk {__version__}; model `{cfg.model}` built from `{osim_path.name}` in {build_s:.2f} s "
        f"({'identical to' if identical else 'DIFFERENT from'} the committed MJCF).", "",
        f"- {model.nu} muscles, {model.nv} DoF in MuJoCo (14 OpenSim coordinates + coupled slides), "
        f"mass {model.body_subtreemass[0]:.3f} kg",
        f"- {cfg.seconds} s of standing, excitation {cfg.excitation}: {wall:.3f} s wall "
        f"({cfg.seconds / wall:.0f}x real time), NaN: {log.nan}, MuJoCo warnings: {log.warnings}",
        f"- deepest foot penetration while upright: {1e3 * log.max_penetration(0.6):.1f} mm; final pelvis height "
        f"{log.pelvis_height[-1]:.3f} m (unexcited, the model folds as OpenSim's does)", "",
        "| t (s) | OpenSim pelvis height (m) | musclewalk (m) |", "|---|---|---|",
        *[f"| {t:.1f} | {a:.3f} | {b:.3f} |" for t, a, b in drop_rows], "",
        "Files: `standing.mot` (open in the OpenSim GUI), `summary.json`, "
        f"`{cfg.model}.xml`.",
    ]
    report = out / "report.md"
    _atomic_write(report, "\n".join(lines) + "\n")
    return report
