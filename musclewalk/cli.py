"""The ``musclewalk`` command line: a thin layer over the package."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

if "DISPLAY" not in os.environ:  # offscreen rendering on a headless machine; must precede importing mujoco
    os.environ.setdefault("MUJOCO_GL", "egl")


def _cmd_model_build(a: argparse.Namespace) -> int:
    from musclewalk.model.build import write_xml

    print(write_xml(a.osim, a.out))
    return 0


def _cmd_model_info(a: argparse.Namespace) -> int:
    from musclewalk.model.info import describe, describe_worn

    if a.device is None and a.impairment is None:
        from musclewalk.model.assets import load_model

        print(describe(load_model(a.model)))
    else:
        print(describe_worn(a.model, device=a.device, impairment=a.impairment))
    return 0


def _cmd_model_render(a: argparse.Namespace) -> int:
    import mujoco

    from musclewalk.model.assets import load_model, resolve_model
    from musclewalk.model.render import RenderingUnavailable, render_png
    from musclewalk.model.simulate import standing_state

    model = load_model(a.model)
    data = mujoco.MjData(model)
    standing_state(model, data)
    try:
        print(render_png(model, data, a.out, camera=a.camera, source=resolve_model(a.model), bones=a.bones))
    except RenderingUnavailable as exc:
        print(f"musclewalk model render: {exc}", file=sys.stderr)
        return 2
    return 0


def _cmd_demo(a: argparse.Namespace) -> int:
    from musclewalk.configs import dataclass_from_namespace
    from musclewalk.demo import DemoConfig, run_demo

    cfg = dataclass_from_namespace(DemoConfig, a)
    report = run_demo(cfg)
    print(report.read_text())
    print(f"report written to {report}")
    return 0


def _cmd_motion_info(a: argparse.Namespace) -> int:
    from musclewalk.motion.mot import read_mot

    if a.file.lower().endswith(".amc"):  # ASF/AMC motion capture, retargeted to gait14dof22musc
        from musclewalk.motion.acclaim import amc_to_table

        if not a.asf:
            raise ValueError(f"{a.file}: an .amc motion needs its skeleton: --asf FILE.asf")
        t = amc_to_table(a.file, a.asf, fps=a.fps)
    else:
        t = read_mot(a.file)
    time = t.data[:, 0]
    print(f"{a.file}: {t.name!r}, {t.data.shape[0]} rows x {len(t.columns)} columns, "
          f"t = {time[0]:.3f}..{time[-1]:.3f} s, inDegrees={t.in_degrees}")
    for j, c in enumerate(t.columns[1:], start=1):
        print(f"  {c:24s} {t.data[:, j].min():10.4f} .. {t.data[:, j].max():10.4f}")
    return 0


def _cmd_motion_convert(a: argparse.Namespace) -> int:
    if a.file.lower().endswith((".mot", ".sto")):  # another OpenSim model's motion
        from musclewalk.motion.convert import convert_opensim, read_mapping
        from musclewalk.motion.mot import MotionFileError, check_angle_units, read_mot, write_mot

        knee = {"auto": None, "yes": True, "no": False}[a.knee_flexion_positive]
        source, mapping = read_mot(a.file), read_mapping(a.from_)
        check_angle_units(source, a.file)  # degrees flagged as radians would be converted to nonsense
        try:
            t = convert_opensim(source, mapping=mapping, knee_flexion_positive=knee, belt_speed=a.belt_speed,
                                fill_missing=a.fill_missing)
        except MotionFileError:
            raise
        except (KeyError, ValueError) as exc:  # they name the motion by its table name: name the file too
            raise ValueError(f"{a.file}: {exc.args[0] if exc.args else exc}") from exc
        write_mot(a.out, t, precision=8)
        print(f"wrote {a.out} ({t.n_rows} rows, gait14dof22musc's {len(t.columns) - 1} coordinates, knee flexion "
              "negative, degrees)")
        return 0
    from musclewalk.motion.acclaim import convert_amc

    if not a.asf:
        raise ValueError(f"{a.file}: an .amc motion needs its skeleton: --asf FILE.asf")
    t = convert_amc(a.file, a.asf, a.out, fps=a.fps)
    print(f"wrote {a.out} ({t.n_rows} rows, {len(t.columns)} columns, {a.fps:g} Hz)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from musclewalk import __version__
    from musclewalk.configs import add_dataclass_arguments
    from musclewalk.demo import DemoConfig

    p = argparse.ArgumentParser(prog="musclewalk", description=__doc__)
    p.add_argument("--version", action="version", version=f"musclewalk {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    model = sub.add_parser("model", help="OpenSim import, MJCF build, model read-outs")
    msub = model.add_subparsers(dest="model_command", required=True)
    b = msub.add_parser("build", help="build an MJCF model from an .osim file")
    b.add_argument("--osim", required=True, help="OpenSim model file (.osim, 3.x layout)")
    b.add_argument("--out", required=True, help="MJCF file to write")
    b.set_defaults(func=_cmd_model_build)
    i = msub.add_parser("info", help="print bodies, coordinates and muscles")
    i.add_argument("--model", default="gait14dof22musc", help="model name or MJCF path")
    i.add_argument("--device", default=None, help="an exoskeleton worn (hip, ankle, hip_knee, hip_knee_ankle): "
                   "lists its actuators, limits and cuffs, and the model with them")
    i.add_argument("--impairment", default=None, help="an impairment profile (stroke_r, stroke_l, elderly, "
                   "slow_activation) or JSON file: the muscles as impaired")
    i.set_defaults(func=_cmd_model_info)
    r = msub.add_parser("render", help="render the standing model to PNG (MUJOCO_GL=egl or osmesa)")
    r.add_argument("--model", default="gait14dof22musc", help="model name or MJCF path")
    r.add_argument("--out", default="model.png")
    r.add_argument("--camera", default="follow", choices=["follow", "side", "front"],
                   help="follow: close, from the right, tracking the body; side / front: the model's own, far")
    r.add_argument("--bones", action=argparse.BooleanOptionalAction, default=True,
                   help="draw OpenSim's bone meshes (--no-bones: the capsules of the physics model)")
    r.set_defaults(func=_cmd_model_render)

    d = sub.add_parser("demo", help="small end-to-end run on the embedded model and data")
    add_dataclass_arguments(d, DemoConfig)
    d.set_defaults(func=_cmd_demo)

    motion = sub.add_parser("motion", help="reference-motion files")
    mo = motion.add_subparsers(dest="motion_command", required=True)
    mi = mo.add_parser("info", help="summarise an OpenSim .mot/.sto file")
    mi.add_argument("file")
    mi.set_defaults(func=_cmd_motion_info)
    # ASF/AMC motion capture (musclewalk.motion.acclaim)
    mi.add_argument("--asf", help="skeleton for an .amc FILE (retargeted to gait14dof22musc)")
    mi.add_argument("--fps", type=float, default=120.0, help="frame rate of an .amc FILE in Hz (CMU: 120)")
    mc = mo.add_parser("convert", help="convert an OpenSim .mot of another model, or retarget an ASF/AMC motion, to "
                       "a gait14dof22musc .mot file")
    mc.add_argument("file", help="motion (.mot / .sto of an OpenSim model, or .amc)")
    mc.add_argument("--asf", help="the .amc's skeleton (.asf)")
    mc.add_argument("--from", dest="from_", default="opensim", help="a .mot's model: 'opensim' (gait2392, "
                    "Rajagopal 2016, LaiArnold: gait14dof22musc's coordinate names) or a JSON file mapping "
                    "gait14dof22musc coordinates to the file's columns (default: opensim)")
    mc.add_argument("--knee-flexion-positive", choices=("auto", "yes", "no"), default="auto",
                    help="a .mot's knee sign convention (auto: from the knee angles' range)")
    mc.add_argument("--belt-speed", type=float, default=0.0,
                    help="treadmill belt speed (m/s) added to pelvis_tx over time (default 0: overground)")
    mc.add_argument("--fill-missing", action="store_true",
                    help="coordinates the .mot lacks become 0 (a planar model's frontal plane) instead of an error")
    mc.add_argument("--out", required=True, help=".mot file to write")
    mc.add_argument("--fps", type=float, default=120.0, help="frame rate in Hz (default 120, the CMU rate)")
    mc.set_defaults(func=_cmd_motion_convert)

    # Each group's commands live next to the code they drive; those modules import heavy packages (torch, SB3)
    # inside their handlers only, so that building the parser stays fast.
    from musclewalk.control.commands import add_control_commands
    from musclewalk.datasets.commands import add_see_commands
    from musclewalk.evaluation.commands import (
        add_act_evaluation_commands,
        add_act_sweep_command,
        add_compare_command,
        add_exo_evaluate_command,
    )
    from musclewalk.exo.commands import add_exo_commands
    from musclewalk.training.commands import add_act_training_commands, add_train_parser

    see = sub.add_parser("see", help="phase 1, learn to see: observation datasets and encoders")
    add_see_commands(see.add_subparsers(dest="see_command", required=True))
    act = sub.add_parser("act", help="phase 2, learn to act: PPO training, evaluation, rendering")
    act_sub = act.add_subparsers(dest="act_command", required=True)
    add_act_training_commands(act_sub)
    add_act_evaluation_commands(act_sub)
    add_act_sweep_command(act_sub)
    add_compare_command(sub)
    control = sub.add_parser("control", help="reflex controller: CMA-ES tuning, runs, gait evaluation")
    add_control_commands(control.add_subparsers(dest="control_command", required=True))
    exo = sub.add_parser("exo", help="exoskeleton assistance for an impaired wearer: training, evaluation")
    add_exo_commands(exo.add_subparsers(dest="exo_command", required=True), add_train_parser=add_train_parser,
                     add_evaluate_command=add_exo_evaluate_command)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, FileNotFoundError, KeyError) as exc:
        print(f"musclewalk: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
