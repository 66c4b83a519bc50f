"""What a user of OpenSim expects to see: bones, muscles coloured by activation, a camera that follows.

The physics models (``assets/musculoskeletal/*.xml``) draw each body as a capsule or box. For rendering,
:func:`add_bone_meshes` attaches OpenSim's bone surfaces (``assets/meshes/*.stl``, see its ``README.md`` for the
source and the credits) to the bodies of a spec as **visual-only** geoms: ``contype = conaffinity = 0``, no mass,
and the models are compiled with ``inertiafromgeom="false"``, so body masses and inertias do not change (checked
by :func:`add_bone_meshes`). Every OpenSim body frame is the MuJoCo body frame (``assets/musculoskeletal/
README.md``, "Frames") and gait14dof22musc places all its display geometry at the identity transform, so each
mesh sits at the identity in its body. The capsule stand-ins move to geom group :data:`HIDDEN_GROUP`, hidden by
MuJoCo's default visual options.

:class:`BodyRenderer` renders the state of *any* ``mjData`` of the same model through its own compiled copy of
the visual model (bones, :data:`FOLLOW_CAMERA`) and its own ``mjData``: it copies ``qpos`` (and ``act``, for the
muscle colours), recomputes the positions, and draws. The physics model and its data are only read, so a
rendered episode is bit-identical to an unrendered one and a non-rendering environment pays nothing.

Muscles are MuJoCo spatial tendons, each the transmission of one actuator (``actuator_trnid``):
:func:`color_muscles` sets their ``tendon_rgba`` from the activation every frame (:func:`activation_rgba`:
blue at 0, red at 1).
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from musclewalk.model.assets import ASSETS_DIR
from musclewalk.model.render import open_renderer

FloatArray = NDArray[np.float64]

#: ``assets/meshes`` (follows ``MUSCLEWALK_ASSETS``)
MESH_DIR = ASSETS_DIR / "meshes"
#: geom group of the bone meshes (MuJoCo's default visual options draw groups 0-2)
BONE_GROUP = 1
#: geom group the capsule stand-ins move to (not drawn by default; ``MjvOption.geomgroup[4] = 1`` shows them)
HIDDEN_GROUP = 4
#: name of the camera :func:`add_follow_camera` adds
FOLLOW_CAMERA = "follow"
#: colour of the bones (RGBA)
BONE_RGBA = (0.93, 0.9, 0.82, 1.0)
#: muscle colours at activation 0 and 1 (RGBA)
REST_RGBA = (0.15, 0.3, 0.95, 1.0)
ACTIVE_RGBA = (0.95, 0.1, 0.08, 1.0)
#: colour of the contact spheres in a rendering (RGBA)
CONTACT_RGBA = (0.55, 0.55, 0.5, 0.35)


def _leg(s: str) -> dict[str, tuple[str, ...]]:
    return {f"femur_{s}": (f"{s}_femur",), f"tibia_{s}": (f"{s}_tibia", f"{s}_fibula"),
            f"talus_{s}": (f"{s}_talus",), f"calcn_{s}": (f"{s}_foot",), f"toes_{s}": (f"{s}_bofoot",)}


#: body -> the STL files (stems, in :data:`MESH_DIR`) gait14dof22musc's ``.osim`` displays on it
BONE_MESHES: dict[str, tuple[str, ...]] = {
    "pelvis": ("sacrum", "r_pelvis", "l_pelvis"),
    **_leg("r"), **_leg("l"),
    "torso": ("hat_spine", "hat_ribs", "hat_skull", "hat_jaw"),
}


def _is_stand_in(g: mujoco.MjsGeom) -> bool:
    """A capsule/box/sphere drawn for a body: visual-only and not the ground plane or a bone mesh."""
    return (g.contype == 0 and g.conaffinity == 0
            and g.type not in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_MESH))


def add_bone_meshes(spec: mujoco.MjSpec, mesh_dir: str | os.PathLike[str] | None = None,
                    hide_stand_ins: bool = True) -> mujoco.MjSpec:
    """Attach the bone meshes of :data:`BONE_MESHES` to the bodies of ``spec`` (in place; returns ``spec``).

    Each mesh is a geom ``bone_<body>_<stem>`` of type mesh in group :data:`BONE_GROUP`, at the identity in its
    body (OpenSim body frame, m), with ``contype = conaffinity = 0`` and ``mass = 0``: it neither collides nor
    weighs. With ``hide_stand_ins`` the existing visual-only capsules/boxes/spheres move to
    :data:`HIDDEN_GROUP`.

    Args:
        spec: a gait14dof22musc-style spec (:mod:`musclewalk.model.build`); it must keep explicit body
            inertias (``compiler inertiafromgeom="false"``).
        mesh_dir: folder of the STL files (default :data:`MESH_DIR`).
        hide_stand_ins: hide the capsule stand-ins the bones replace.

    Raises:
        FileNotFoundError: a mesh file is missing (named).
        KeyError: a body of :data:`BONE_MESHES` is not in ``spec`` (named).
        ValueError: the spec computes inertias from geoms, so meshes would change the physics.
    """
    folder = Path(mesh_dir) if mesh_dir is not None else MESH_DIR
    if spec.compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE:
        raise ValueError("the spec computes body inertias from its geoms (compiler inertiafromgeom='true'); "
                         "bone meshes would change the physics")
    missing_bodies = [b for b in BONE_MESHES if spec.body(b) is None]
    if missing_bodies:
        raise KeyError(f"bodies {missing_bodies} of musclewalk.model.visuals.BONE_MESHES are not in the model")
    files = {stem: folder / f"{stem}.stl" for stems in BONE_MESHES.values() for stem in stems}
    missing = [str(p) for p in files.values() if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"bone meshes missing: {missing} (they ship in assets/meshes/; set "
                                "MUSCLEWALK_ASSETS to the assets folder of a source checkout)")
    if hide_stand_ins:
        for g in spec.geoms:
            if _is_stand_in(g):
                g.group = HIDDEN_GROUP
    material = spec.add_material(name="musclewalk_bone")
    material.rgba = BONE_RGBA
    material.specular = 0.3
    material.shininess = 0.3
    for stem, path in files.items():
        mesh = spec.add_mesh(name=f"musclewalk_bone_{stem}")
        mesh.file = str(path.resolve())
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL  # some surfaces are open: no volume needed
    for body_name, stems in BONE_MESHES.items():
        body = spec.body(body_name)
        for stem in stems:
            body.add_geom(name=f"bone_{body_name}_{stem}", type=mujoco.mjtGeom.mjGEOM_MESH,
                          meshname=f"musclewalk_bone_{stem}", contype=0, conaffinity=0, group=BONE_GROUP,
                          mass=0.0, density=0.0, material="musclewalk_bone")
    return spec


def add_follow_camera(spec: mujoco.MjSpec, distance: float = 2.6, height: float = 0.05, pitch: float = 3.0,
                      name: str = FOLLOW_CAMERA) -> mujoco.MjSpec:
    """Add a camera ``name`` on the pelvis that tracks the whole body's centre of mass (``trackcom``: its offset
    from the centre of mass and its orientation stay fixed in the world) from the right side (+z), ``distance``
    m from the body, ``height`` m above the pelvis origin of the default pose, looking along -z with y up,
    tilted down by ``pitch`` deg (in place; returns ``spec``). At 2.6 m MuJoCo's 45 deg field of view spans
    2.15 m vertically: the standing body (1.8 m) fills most of the frame.

    Raises:
        ValueError: ``distance`` is not positive.
        KeyError: the spec has no ``pelvis`` body.
    """
    if distance <= 0:
        raise ValueError(f"camera distance must be > 0 m, got {distance}")
    pelvis = spec.body("pelvis")
    if pelvis is None:
        raise KeyError("the model has no body 'pelvis' to follow")
    half = -0.5 * np.deg2rad(pitch)  # a rotation about x by -pitch turns the view axis (-z) downwards
    pelvis.add_camera(name=name, pos=[0.0, height, distance], quat=[np.cos(half), np.sin(half), 0.0, 0.0],
                      mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, fovy=45.0)
    return spec


def muscle_tendons(model: mujoco.MjModel) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Actuators driving a tendon and their tendons: ``(actuator ids, tendon ids)``, shapes ``(n,)``."""
    acts = np.nonzero(model.actuator_trntype == mujoco.mjtTrn.mjTRN_TENDON)[0].astype(np.intp)
    return acts, model.actuator_trnid[acts, 0].astype(np.intp)


def activation_rgba(activation: FloatArray) -> FloatArray:
    """RGBA of muscles at ``activation`` (shape ``(n,)``, clipped to [0, 1]): :data:`REST_RGBA` at 0 to
    :data:`ACTIVE_RGBA` at 1, linear; shape ``(n, 4)``."""
    a = np.clip(np.asarray(activation, dtype=np.float64), 0.0, 1.0)[:, None]
    return (1.0 - a) * np.asarray(REST_RGBA) + a * np.asarray(ACTIVE_RGBA)


def actuator_activation(model: mujoco.MjModel, data: mujoco.MjData) -> FloatArray:
    """Activation of each actuator, shape ``(nu,)`` in [0, 1]: its ``data.act`` entry (the last one where an
    actuator has several), ``data.ctrl`` for an actuator without activation state."""
    act = np.array(data.ctrl, dtype=np.float64)
    adr, num = model.actuator_actadr, model.actuator_actnum
    stateful = adr >= 0
    act[stateful] = data.act[adr[stateful] + num[stateful] - 1]
    return act


def color_muscles(model: mujoco.MjModel, data: mujoco.MjData, activation: FloatArray | None = None) -> None:
    """Set ``model.tendon_rgba`` of every muscle tendon from its actuator's activation (``activation``, shape
    ``(nu,)``, default :func:`actuator_activation` of ``data``). Changes no physics."""
    acts, tendons = muscle_tendons(model)
    a = actuator_activation(model, data) if activation is None else np.asarray(activation, dtype=np.float64)
    if a.shape != (model.nu,):
        raise ValueError(f"activation must have shape ({model.nu},) (one per actuator), got {a.shape}")
    model.tendon_rgba[tendons] = activation_rgba(a[acts])


def visual_spec(model_file: str | os.PathLike[str], bones: bool = True, camera_distance: float = 2.6,
                multisamples: int = 0, physics: str | None = None) -> mujoco.MjSpec:
    """The spec of ``model_file`` (MJCF) dressed for rendering: bone meshes (``bones``, :func:`add_bone_meshes`),
    :data:`FOLLOW_CAMERA` at ``camera_distance`` m, muscles a little wider (6 mm) so that their colour reads at
    that distance, translucent grey contact spheres (:data:`CONTACT_RGBA`, not the muscles' blue), world lights
    that track the body's centre of mass, a 2048-pixel shadow map and ``multisamples`` anti-aliasing samples
    (0: none; under software GL, llvmpipe, 0 renders a 640 x 480 frame in about 0.2 s, 4 in 0.5 s). Only
    visual attributes change, after the model edits of ``physics`` (:func:`~musclewalk.model.stepping.
    physics_spec`; None: none), so that a state of that physics' model fits.

    Raises:
        FileNotFoundError: ``model_file`` (or a mesh) does not exist.
        ValueError: ``multisamples`` is negative, or ``physics`` is unknown.
    """
    path = Path(model_file)
    if not path.is_file():
        raise FileNotFoundError(f"model file {path} does not exist")
    if multisamples < 0:
        raise ValueError(f"multisamples must be >= 0, got {multisamples}")
    spec = mujoco.MjSpec.from_file(str(path))
    if physics is not None:
        from musclewalk.model.stepping import physics_spec

        physics_spec(physics, spec)
    if bones:
        add_bone_meshes(spec)
    add_follow_camera(spec, distance=camera_distance)
    spec.visual.quality.offsamples = int(multisamples)
    spec.visual.quality.shadowsize = 2048
    for t in spec.tendons:
        t.width = max(t.width, 0.006)
    for g in spec.geoms:
        if (g.contype or g.conaffinity) and g.type != mujoco.mjtGeom.mjGEOM_PLANE:
            g.material = ""
            g.rgba = CONTACT_RGBA
    for light in spec.lights:  # the lights go with the walker: a fixed spotlight leaves it in the dark metres on
        if light.parent == spec.worldbody and light.mode == mujoco.mjtCamLight.mjCAMLIGHT_FIXED:
            light.mode = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    return spec


class BodyRenderer:
    """Offscreen renderer of a model's state with bones, activation-coloured muscles and a following camera.

    It owns a compiled visual copy of the model (:func:`visual_spec`) and its ``mjData``; :meth:`render` copies
    the source state in, so the source model and data are never written.

    Args:
        model_file: the MJCF the simulated model was compiled from (same joints: checked in :meth:`render`).
        width, height: frame size (pixels).
        bones: draw the bone meshes (else the capsule stand-ins).
        camera_distance: distance of :data:`FOLLOW_CAMERA` from the body (m).
        multisamples: anti-aliasing samples (0: none, fastest; 4 for a still).
        physics: the simulated model's physics, whose model edits the visual copy repeats (None: none).

    Raises:
        RenderingUnavailable: no OpenGL context could be started (``MUJOCO_GL=egl`` or ``osmesa`` without a
            display).
    """

    def __init__(self, model_file: str | os.PathLike[str], width: int = 640, height: int = 480,
                 bones: bool = True, camera_distance: float = 2.6, multisamples: int = 0,
                 physics: str | None = None) -> None:
        self.model = visual_spec(model_file, bones=bones, camera_distance=camera_distance,
                                 multisamples=multisamples, physics=physics).compile()
        self.data = mujoco.MjData(self.model)
        self.model_file = Path(model_file)
        self._renderer: mujoco.Renderer | None = open_renderer(self.model, height, width)

    def sync(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Copy ``data``'s ``qpos``, ``qvel`` and ``act`` into the visual copy, recompute its positions and colour
        the muscles by ``data``'s activation."""
        if (model.nq, model.nv, model.na, model.nu) != (self.model.nq, self.model.nv, self.model.na, self.model.nu):
            raise ValueError(f"the model to render (nq {model.nq}, nv {model.nv}, na {model.na}, nu {model.nu}) is "
                             f"not the one compiled from {self.model_file} (nq {self.model.nq}, nv {self.model.nv}, "
                             f"na {self.model.na}, nu {self.model.nu})")
        v = self.data
        v.qpos[:] = data.qpos
        v.qvel[:] = data.qvel
        v.act[:] = data.act
        v.ctrl[:] = data.ctrl
        v.time = data.time
        mujoco.mj_fwdPosition(self.model, v)
        color_muscles(self.model, v, actuator_activation(model, data))

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, camera: str = FOLLOW_CAMERA) -> NDArray[np.uint8]:
        """The frame of ``data``'s state (of ``model``) from ``camera``: shape ``(height, width, 3)`` uint8."""
        if self._renderer is None:
            raise RuntimeError("the renderer is closed")
        self.sync(model, data)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def close(self) -> None:
        """Release the GL context (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
