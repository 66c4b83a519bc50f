"""A spinal-reflex walking controller (Song & Geyer 2015, as adapted to gait14dof22musc for Learn to Move).

musclewalk's own implementation of the controller of Song & Geyer, "A neural circuitry that emphasizes
spinal feedback generates diverse behaviours of human locomotion" (J Physiol 2015), in the reduced form
Seungmoon Song wrote for osim-rl's NeurIPS 2019 "Learn to Move" challenge (``loco_reflex_song2019``). Three
layers, per leg, every control step:

1. **Sensors** (:class:`SensorReader`): read by name from the env's observation layout and converted to
   Song's angle conventions (radians; larger = more extended):
   ``phi_hip = pi - hip_flexion``, ``phi_knee = pi + knee_angle``, ``phi_ankle = pi/2 - ankle_angle``, the leg
   angle ``alpha = phi_hip - phi_knee / 2`` and its rate (hip *flexion* velocity; osim-rl read a locked
   coordinate's speed there), the frontal leg angle ``alpha_f = pi/2 + hip_adduction`` (the *angle*; osim-rl's
   adapter fed a velocity), trunk pitch ``theta = -pelvis_tilt`` (forward lean > 0) and roll
   ``theta_f = +-pelvis_list`` (sign per leg), the pelvis velocity in its heading frame, the foot load
   ``vertical GRF / (m g)`` (contact: load > 0.1) and fibre forces over ``F_max`` (positive force feedback).
2. **Supraspinal layer** (:func:`leg_commands`): leg-placement targets
   ``alpha_tgt = c0 - cv v_forward - theta`` and (3-D) ``alpha_tgt_f = c0_f +- cv_f v_lat - theta_f`` with
   ``v_lat = v_left + ch_f (v_left_world - v_left) + cy_f y_left`` (steering, parameter version 2: the
   world-frame lateral speed and the leftward displacement since the reset, which the controller integrates;
   ``ch_f = cy_f = 0`` is osim-rl's heading-frame ``v_left``),
   ``hip_tgt = alpha_tgt + knee_tgt / 2``, and in double support the trailing leg (larger
   ``alpha - alpha_tgt``) is told to start its swing.
3. **Spinal layer**: a stance / swing state machine per leg (:class:`LegPhase`, :func:`update_phase`) gates
   reflex modules (:func:`leg_stimulation`):
   M1 positive force feedback of the anti-gravity muscles (VAS, RF, SOL, GAS) in stance; M2 knee
   hyperextension guard (VAS inhibited, BFSH excited beyond ``knee_off_st``); M3 trunk balance by the stance
   hip (HFL, GLU, HAM; HAB, HAD in 3-D) weighted by the leg's load; M4 swing: knee flexion (BFSH), leg
   stop (HAM, BFSH), knee hold (RF, BFSH); M5 ankle flexor (TA, inhibited by SOL in stance); M6 swing leg
   placement (HFL, GLU; HAB, HAD in 3-D) towards ``alpha_tgt``; and late-swing hip and knee holds
   (the ``*_10`` terms). Every stimulation gets a 0.01 pre-stimulation and is clipped to [0.01, 1].

Excitations come out in the env's actuator order (``env.unwrapped.muscles``; names ``<muscle>_<side>``). In
2-D (no frontal plane) the hip abductors hold 0.1 and the adductors 0.1 * F_max,add / F_max,abd, as in
osim-rl. One deliberate change from osim-rl's module BFSH_8 (knee hold): its gain multiplies the knee
*velocity* (osim-rl subtracted the ``knee_off_st`` angle from it, mixing units, and read the wrong gain).

Parameters: :mod:`musclewalk.control.params` (every one named, with nominal value, scale and bounds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from musclewalk.control.params import ReflexParams

#: Song's muscle groups and the gait14dof22musc muscle each drives (``<muscle>_r`` / ``<muscle>_l``).
MUSCLE_GROUPS: dict[str, str] = {
    "HAB": "abd", "HAD": "add", "HAM": "hamstrings", "BFSH": "bifemsh", "GLU": "glut_max", "HFL": "iliopsoas",
    "RF": "rect_fem", "VAS": "vasti", "GAS": "gastroc", "SOL": "soleus", "TA": "tib_ant",
}
SIDES: tuple[str, str] = ("r", "l")
#: Every stimulation's baseline and floor.
PRE_STIM = 0.01
#: A foot is in contact when its vertical load exceeds this share of body weight.
CONTACT_LOAD = 0.1
#: 2-D: the hip abductors' constant excitation (the adductors get it scaled by F_max,abd / F_max,add).
PLANAR_ABD = 0.1
GRAVITY = 9.81


# -- sensors -----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BodySensors:
    """Trunk (pelvis) state in Song's conventions.

    Attributes:
        theta: forward pitch (rad; ``-pelvis_tilt``, leaning forward > 0). dtheta: its rate (rad/s).
        roll: rightward roll (rad; ``pelvis_list``). droll: its rate (rad/s).
        v_forward: pelvis speed along its heading (m/s). v_left: to the left of the heading (m/s).
        v_left_world: pelvis speed to the left of the world's forward (+X) axis (m/s; 0 in 2-D).
        y_left: leftward pelvis displacement since the reset (m): not observed, the controller integrates
            ``v_left_world`` (:meth:`ReflexController.act`); 0 as read from one observation.
    """

    theta: float
    dtheta: float
    roll: float
    droll: float
    v_forward: float
    v_left: float
    v_left_world: float = 0.0
    y_left: float = 0.0


@dataclass(frozen=True)
class LegSensors:
    """One leg's inputs (angles in rad, Song's convention: larger = more extended).

    Attributes:
        load: vertical ground reaction on this foot / body weight (1). load_contra: the other foot's.
        contact, contact_contra: ``load > 0.1``.
        phi_hip, phi_knee, phi_ankle: joint angles; dphi_knee: knee rate (rad/s).
        alpha: sagittal leg angle ``phi_hip - phi_knee / 2``; dalpha its rate (rad/s).
        alpha_f: frontal leg angle ``pi / 2 + hip_adduction`` (rad; pi/2 in 2-D).
        f_rf, f_vas, f_gas, f_sol: fibre force / max isometric force (1).
        foot_height: height of the foot's lower body origin (calcn or toes) above the ground (m; the start rule
            uses it when no foot is loaded yet).
    """

    load: float
    load_contra: float
    contact: bool
    contact_contra: bool
    phi_hip: float
    phi_knee: float
    phi_ankle: float
    dphi_knee: float
    alpha: float
    dalpha: float
    alpha_f: float
    f_rf: float
    f_vas: float
    f_gas: float
    f_sol: float
    foot_height: float = 0.0


class SensorReader:
    """Reads :class:`BodySensors` and per-leg :class:`LegSensors` from observations, by name.

    Args:
        layout: the env's :class:`~musclewalk.envs.layout.ObservationLayout`.
        muscles: actuator names (for the F_max of the force-feedback muscles).
        max_isometric_force: N, shape ``(n_muscles,)``, actuator order.
        body_weight: N (total mass * g).
        frontal: read the frontal plane (3-D); False: roll, lateral speed and hip adduction read as 0.
    """

    def __init__(self, layout: Any, muscles: tuple[str, ...], max_isometric_force: NDArray[np.floating],
                 body_weight: float, frontal: bool) -> None:
        if not (math.isfinite(body_weight) and body_weight > 0):
            raise ValueError(f"body weight must be > 0 N, got {body_weight}")
        self.frontal = frontal
        self.body_weight = float(body_weight)
        jp = lambda c: layout.index("joint_pos", c)  # noqa: E731
        jv = lambda c: layout.index("joint_vel", c)  # noqa: E731
        self._tilt, self._dtilt = jp("pelvis_tilt"), jv("pelvis_tilt")
        self._list, self._dlist = jp("pelvis_list"), jv("pelvis_list")
        self._yaw = jp("pelvis_rotation")
        self._vx, self._vz = jv("pelvis_tx"), jv("pelvis_tz")
        fy = {s: layout.index(f"foot_{s}_force", "y") for s in SIDES}
        self._legs = {}
        fmax = dict(zip(muscles, (float(f) for f in max_isometric_force)))
        for s in SIDES:
            fib = {g: layout.index("muscle_fiber_force", f"{MUSCLE_GROUPS[g]}_{s}")
                   for g in ("RF", "VAS", "GAS", "SOL")}
            inv = {g: 1.0 / fmax[f"{MUSCLE_GROUPS[g]}_{s}"] for g in fib}
            self._legs[s] = (fy[s], fy["l" if s == "r" else "r"], jp(f"hip_flexion_{s}"), jv(f"hip_flexion_{s}"),
                             jp(f"knee_angle_{s}"), jv(f"knee_angle_{s}"), jp(f"ankle_angle_{s}"),
                             jp(f"hip_adduction_{s}"), fib, inv,
                             (layout.index("body_pos", f"calcn_{s}.y"), layout.index("body_pos", f"toes_{s}.y")))

    def body(self, obs: NDArray[np.floating], y_left: float = 0.0) -> BodySensors:
        """The trunk's sensors from one observation; ``y_left``: the controller's displacement estimate (3-D)."""
        yaw = float(obs[self._yaw]) if self.frontal else 0.0
        vx, vz = float(obs[self._vx]), float(obs[self._vz])
        c, s = math.cos(yaw), math.sin(yaw)
        # heading frame: rotation about +Y by yaw maps forward X to (cos, 0, -sin) and right Z to (sin, 0, cos)
        v_fwd, v_right = vx * c - vz * s, vx * s + vz * c
        roll, droll = (float(obs[self._list]), float(obs[self._dlist])) if self.frontal else (0.0, 0.0)
        return BodySensors(-float(obs[self._tilt]), -float(obs[self._dtilt]), roll, droll, v_fwd,
                           -v_right if self.frontal else 0.0, -vz if self.frontal else 0.0,
                           y_left if self.frontal else 0.0)

    def leg(self, obs: NDArray[np.floating], side: str) -> LegSensors:
        fy, fyc, hip, dhip, knee, dknee, ankle, add, fib, inv, (hc, ht) = self._legs[side]
        load, load_c = float(obs[fy]) / self.body_weight, float(obs[fyc]) / self.body_weight
        phi_hip = math.pi - float(obs[hip])
        phi_knee = math.pi + float(obs[knee])
        dphi_knee = float(obs[dknee])
        return LegSensors(
            load=load, load_contra=load_c, contact=load > CONTACT_LOAD, contact_contra=load_c > CONTACT_LOAD,
            phi_hip=phi_hip, phi_knee=phi_knee, phi_ankle=0.5 * math.pi - float(obs[ankle]), dphi_knee=dphi_knee,
            alpha=phi_hip - 0.5 * phi_knee, dalpha=-float(obs[dhip]) - 0.5 * dphi_knee,
            alpha_f=0.5 * math.pi + (float(obs[add]) if self.frontal else 0.0),
            f_rf=float(obs[fib["RF"]]) * inv["RF"], f_vas=float(obs[fib["VAS"]]) * inv["VAS"],
            f_gas=float(obs[fib["GAS"]]) * inv["GAS"], f_sol=float(obs[fib["SOL"]]) * inv["SOL"],
            foot_height=min(float(obs[hc]), float(obs[ht])))


# -- supraspinal layer -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LegCommand:
    """Supraspinal targets for one leg (rad). ``swing_init``: start the swing (double support only)."""

    theta_tgt: float
    alpha_tgt: float
    alpha_delta: float
    alpha_tgt_f: float
    hip_tgt: float
    knee_tgt: float
    knee_sw_tgt: float
    knee_off_st: float
    ankle_tgt: float
    swing_init: bool = False


def leg_commands(p: dict[str, float], body: BodySensors, legs: dict[str, LegSensors]) -> dict[str, LegCommand]:
    """Leg-placement targets for both legs from the physical parameters ``p`` (:func:`params.physical`) and the
    sensors (the steering terms use ``body.v_left_world`` and ``body.y_left``); in double support the leg with
    the larger ``alpha - alpha_tgt`` (the trailing one) gets ``swing_init``."""
    alpha_tgt = p["c0"] - p["cv"] * body.v_forward - body.theta
    v_lat = (body.v_left + p.get("ch_f", 0.0) * (body.v_left_world - body.v_left)
             + p.get("cy_f", 0.0) * body.y_left)
    out = {}
    for s in SIDES:
        sign = 1.0 if s == "r" else -1.0
        alpha_tgt_f = (p.get("c0_f", 0.5 * math.pi) + sign * p.get("cv_f", 0.0) * v_lat - sign * body.roll)
        out[s] = LegCommand(theta_tgt=p["theta_tgt"], alpha_tgt=alpha_tgt, alpha_delta=p["alpha_delta"],
                            alpha_tgt_f=alpha_tgt_f, hip_tgt=alpha_tgt + 0.5 * p["knee_tgt"],
                            knee_tgt=p["knee_tgt"], knee_sw_tgt=p["knee_sw_tgt"], knee_off_st=p["knee_off_st"],
                            ankle_tgt=p["ankle_tgt"])
    if legs["r"].contact and legs["l"].contact:
        lead = "r" if legs["r"].alpha - out["r"].alpha_tgt > legs["l"].alpha - out["l"].alpha_tgt else "l"
        out[lead] = replace(out[lead], swing_init=True)
    return out


# -- spinal state machine ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class LegPhase:
    """One leg's control state (Song's phases; flags, several may hold at once).

    Attributes:
        in_contact: the foot was in contact at the previous update.
        stance: stance control on. stance_contra_swing: stance and the other leg in the air (single support).
        stance_swing_init: stance and the brain asks for swing (pre-swing). stance_stay: stance, not pre-swing.
        swing: swing control on. swing_flex_knee: early swing, flex the knee until ``phi_knee < knee_sw_tgt``.
        swing_hold_knee: then hold it until ``alpha < alpha_tgt``. swing_stop_leg: ``alpha`` has come within
        ``alpha_delta`` of the target: brake the leg. swing_hold_leg: the leg has begun to retract: hold the hip
        and knee at their targets until touch-down.
    """

    in_contact: bool = False
    stance: bool = False
    stance_contra_swing: bool = False
    stance_swing_init: bool = False
    stance_stay: bool = False
    swing: bool = False
    swing_flex_knee: bool = False
    swing_hold_knee: bool = False
    swing_stop_leg: bool = False
    swing_hold_leg: bool = False

    @classmethod
    def start(cls, contact: bool, s: LegSensors | None = None, cmd: LegCommand | None = None) -> LegPhase:
        """Initial state: stance if the foot is loaded; else the swing sub-phase the leg's posture shows (with
        ``s`` and ``cmd``): leg already within ``alpha_delta`` of its target: late swing (stop leg); knee flexed
        past ``knee_sw_tgt``: hold knee; otherwise (or without sensors) early swing, flex knee."""
        if contact:
            return cls(in_contact=True, stance=True, stance_stay=True)
        if s is not None and cmd is not None:
            if s.alpha < cmd.alpha_tgt + cmd.alpha_delta:
                return cls(in_contact=False, swing=True, swing_stop_leg=True)
            if s.phi_knee < cmd.knee_sw_tgt:
                return cls(in_contact=False, swing=True, swing_hold_knee=True)
        return cls(in_contact=False, swing=True, swing_flex_knee=True)

    @property
    def name(self) -> str:
        """The most specific phase: ``stance``, ``pre-swing``, ``swing: flex knee`` ... ``swing: hold leg``."""
        if self.stance:
            return "pre-swing" if self.stance_swing_init else "stance"
        if self.swing_hold_leg:
            return "swing: hold leg"
        if self.swing_stop_leg:
            return "swing: stop leg"
        if self.swing_flex_knee:
            return "swing: flex knee"
        return "swing: hold knee" if self.swing_hold_knee else "swing"


def update_phase(ph: LegPhase, s: LegSensors, cmd: LegCommand) -> LegPhase:
    """The next state of one leg's machine (pure).

    Touch-down (contact after none) starts stance and clears every swing flag; lift-off starts swing in its
    knee-flexion sub-phase. During stance: single support while the other foot is off, pre-swing while
    ``cmd.swing_init``. During swing: knee flexion ends when ``phi_knee < knee_sw_tgt`` (then hold knee);
    hold knee ends when ``alpha < alpha_tgt``; stop leg starts when ``alpha < alpha_tgt + alpha_delta`` (after
    the flexion sub-phase) and hold leg once stopping and ``dalpha > 0``. Stop and hold leg last to touch-down.
    """
    f = {k: getattr(ph, k) for k in ph.__dataclass_fields__}
    if not ph.in_contact and s.contact:  # touch-down
        f.update(stance=True, swing=False, swing_flex_knee=False, swing_hold_knee=False, swing_stop_leg=False,
                 swing_hold_leg=False)
    if f["stance"]:
        f.update(stance_contra_swing=not s.contact_contra, stance_swing_init=cmd.swing_init,
                 stance_stay=not cmd.swing_init)
    if ph.in_contact and not s.contact:  # lift-off
        f.update(stance=False, stance_contra_swing=False, stance_swing_init=False, stance_stay=False, swing=True,
                 swing_flex_knee=True)
    if f["swing"]:
        if f["swing_flex_knee"]:
            if s.phi_knee < cmd.knee_sw_tgt:
                f.update(swing_flex_knee=False, swing_hold_knee=True)
        else:
            if f["swing_hold_knee"] and s.alpha < cmd.alpha_tgt:
                f["swing_hold_knee"] = False
            if s.alpha < cmd.alpha_tgt + cmd.alpha_delta:
                f["swing_stop_leg"] = True
            if f["swing_stop_leg"] and s.dalpha > 0:
                f["swing_hold_leg"] = True
    f["in_contact"] = s.contact
    return LegPhase(**f)


# -- reflex modules ----------------------------------------------------------------------------------------
def _pos(x: float) -> float:
    return x if x > 0.0 else 0.0


def leg_stimulation(p: dict[str, float], s: LegSensors, body: BodySensors, ph: LegPhase, cmd: LegCommand,
                    side: str, frontal: bool) -> dict[str, float]:
    """Stimulation of the 11 muscle groups of one leg (keys of :data:`MUSCLE_GROUPS`), each in [0.01, 1].

    ``p``: physical parameters (:func:`musclewalk.control.params.physical`). In 2-D (``frontal`` False) HAB
    and HAD are the constants of the module docstring. Terms (``[x]+ = max(x, 0)``, phases as 0/1):

    - stance gate ``G_st = stance_stay + stance_swing_init (1 - load_contra)``, swing-drive gate
      ``G_sw = stance_swing_init load_contra + swing``;
    - HFL = 0.01 + stance load [-HFL_3_PG (theta - theta_tgt) - HFL_3_DG dtheta]+
      + G_sw [HFL_6_PG (alpha - alpha_tgt) + HFL_6_DG dalpha]+ + hold_leg [HFL_10_PG (phi_hip - hip_tgt)]+;
    - GLU likewise with the signs flipped (GLU_3_*, GLU_6_*, GLU_10_PG); HAM = 0.01 + HAM_3_GLU S_GLU_3
      + stop_leg [-HAM_9_PG (alpha - alpha_tgt - alpha_delta)]+;
    - RF = 0.01 + G_st [RF_1_FG F_RF]+ + hold_knee [-RF_8_DG_knee dphi_knee]+;
    - VAS = 0.01 + G_st [VAS_1_FG F_VAS]+ - G_st [VAS_2_PG (phi_knee - knee_off_st)]+
      + hold_leg [-VAS_10_PG (phi_knee - knee_tgt)]+;
    - BFSH = 0.01 + G_st [BFSH_2_PG (phi_knee - knee_off_st)]+
      + (stance_swing_init load_contra + flex_knee) [-BFSH_7_DG_alpha dalpha + BFSH_7_PG (phi_knee - knee_sw_tgt)]+
      + hold_knee [BFSH_8_DG dphi_knee BFSH_8_PG (alpha - alpha_tgt)]+
      + [BFSH_9_G_HAM (S_HAM_9 - BFSH_9_HAM0)]+ + hold_leg [BFSH_10_PG (phi_knee - knee_tgt)]+;
    - GAS = 0.01 + stance [GAS_2_FG F_GAS]+; SOL = 0.01 + stance [SOL_1_FG F_SOL]+;
    - TA = 0.01 + [TA_5_PG (phi_ankle - ankle_tgt)]+ - stance [TA_5_G_SOL S_SOL_1]+;
    - 3-D, with ``theta_f = +-roll`` (+ right leg): HAB = 0.01 + stance load [-HAB_3_PG theta_f - HAB_3_DG dtheta_f]+
      + G_sw [HAB_6_PG (alpha_f - alpha_tgt_f)]+; HAD = 0.01 + stance load [HAD_3_PG theta_f + HAD_3_DG dtheta_f]+
      + G_sw [-HAD_6_PG (alpha_f - alpha_tgt_f)]+.
    """
    st, sw0, stay = float(ph.stance), float(ph.stance_swing_init), float(ph.stance_stay)
    g_st = stay + sw0 * (1.0 - s.load_contra)
    g_sw = sw0 * s.load_contra + float(ph.swing)
    hold_leg, stop_leg, hold_knee = float(ph.swing_hold_leg), float(ph.swing_stop_leg), float(ph.swing_hold_knee)
    d_theta = body.theta - cmd.theta_tgt
    d_alpha = s.alpha - cmd.alpha_tgt
    d_hip = s.phi_hip - cmd.hip_tgt
    st_load = st * s.load

    glu_3 = st_load * _pos(p["GLU_3_PG"] * d_theta + p["GLU_3_DG"] * body.dtheta)
    ham_9 = stop_leg * _pos(-p["HAM_9_PG"] * (d_alpha - cmd.alpha_delta))
    sol_1 = st * _pos(p["SOL_1_FG"] * s.f_sol)
    stim = {
        "HFL": st_load * _pos(-p["HFL_3_PG"] * d_theta - p["HFL_3_DG"] * body.dtheta)
        + g_sw * _pos(p["HFL_6_PG"] * d_alpha + p["HFL_6_DG"] * s.dalpha) + hold_leg * _pos(p["HFL_10_PG"] * d_hip),
        "GLU": glu_3 + g_sw * _pos(-p["GLU_6_PG"] * d_alpha - p["GLU_6_DG"] * s.dalpha)
        + hold_leg * _pos(-p["GLU_10_PG"] * d_hip),
        "HAM": p["HAM_3_GLU"] * glu_3 + ham_9,
        "RF": g_st * _pos(p["RF_1_FG"] * s.f_rf) + hold_knee * _pos(-p["RF_8_DG_knee"] * s.dphi_knee),
        "VAS": g_st * _pos(p["VAS_1_FG"] * s.f_vas) - g_st * _pos(p["VAS_2_PG"] * (s.phi_knee - cmd.knee_off_st))
        + hold_leg * _pos(-p["VAS_10_PG"] * (s.phi_knee - cmd.knee_tgt)),
        "BFSH": g_st * _pos(p["BFSH_2_PG"] * (s.phi_knee - cmd.knee_off_st))
        + (sw0 * s.load_contra + float(ph.swing_flex_knee))
        * _pos(-p["BFSH_7_DG_alpha"] * s.dalpha + p["BFSH_7_PG"] * (s.phi_knee - cmd.knee_sw_tgt))
        + hold_knee * _pos(p["BFSH_8_DG"] * s.dphi_knee * p["BFSH_8_PG"] * d_alpha)
        + _pos(p["BFSH_9_G_HAM"] * (ham_9 - p["BFSH_9_HAM0"]))
        + hold_leg * _pos(p["BFSH_10_PG"] * (s.phi_knee - cmd.knee_tgt)),
        "GAS": st * _pos(p["GAS_2_FG"] * s.f_gas),
        "SOL": sol_1,
        "TA": _pos(p["TA_5_PG"] * (s.phi_ankle - cmd.ankle_tgt)) - st * _pos(p["TA_5_G_SOL"] * sol_1),
    }
    if frontal:
        sign = 1.0 if side == "r" else -1.0
        th_f, dth_f = sign * body.roll, sign * body.droll
        d_af = s.alpha_f - cmd.alpha_tgt_f
        stim["HAB"] = st_load * _pos(-p["HAB_3_PG"] * th_f - p["HAB_3_DG"] * dth_f) + g_sw * _pos(p["HAB_6_PG"] * d_af)
        stim["HAD"] = st_load * _pos(p["HAD_3_PG"] * th_f + p["HAD_3_DG"] * dth_f) + g_sw * _pos(-p["HAD_6_PG"] * d_af)
    out = {g: min(max(PRE_STIM + v, PRE_STIM), 1.0) for g, v in stim.items()}
    if not frontal:
        out["HAB"] = PLANAR_ABD
        out["HAD"] = p["_planar_add"]
    return out


# -- the controller ----------------------------------------------------------------------------------------
class ReflexController:
    """The reflex controller as a behaviour policy (:class:`musclewalk.control.policy.Policy`).

    ``act(obs)`` maps one observation (shape ``(296,)``, the env's layout) to excitations (shape
    ``(n_muscles,)``, float32, actuator order, in [0.01, 1]). The state machine starts at the first ``act``
    after :meth:`reset` from the feet's contact (a loaded foot in stance, the other in the swing sub-phase its
    posture shows, :meth:`LegPhase.start`); if neither foot carries any load yet (a reset whose contacts have
    not built up force), the lower foot (by the height of its calcn / toes origin) counts as the loaded one.
    In 3-D it also integrates the pelvis' world-frame lateral speed into :attr:`y_left` (the steering's
    displacement estimate, reset to 0 by :meth:`reset`), so it must see every observation of an episode.

    Args:
        params: the parameter set (its dimension must match the env's: 3-D needs hip adduction free).
        env_id, env_kwargs: the env :meth:`make_env` builds (default: those stored in ``params``).
    """

    name = "reflex"

    def __init__(self, params: ReflexParams, env_id: str | None = None,
                 env_kwargs: dict[str, Any] | None = None) -> None:
        self.params = params
        self.env_id = env_id or params.env_id
        self.env_kwargs = dict(params.env_kwargs if env_kwargs is None else env_kwargs)
        self.frontal = params.dimension == 3
        self._params = dict(params.values)
        self._env: Any = None
        self.reader: SensorReader | None = None
        self.phases: dict[str, LegPhase] = {}
        self.stimulation: dict[str, dict[str, float]] = {}
        #: The steering's estimate of the leftward displacement since the reset (m).
        self.y_left = 0.0
        self._dt = 0.0

    def make_env(self, max_episode_steps: int) -> gym.Env:
        import musclewalk.envs  # noqa: F401  (registers the ids)

        return gym.make(self.env_id, max_episode_steps=max_episode_steps, **self.env_kwargs)

    def bind(self, env: Any) -> None:
        """Read the layout, muscles, forces and body weight of ``env`` (its ``unwrapped``)."""
        u = env.unwrapped
        if u is self._env:
            return
        free = set(u.physics.free_coordinates)
        planar = "hip_adduction_r" not in free
        if self.frontal and planar:
            raise ValueError(f"3-D reflex parameters need a 3-D env; {self.env_id} has no free hip adduction "
                             "(use 2-D parameters, or musclewalk/Walk3D-v1)")
        if not self.frontal and not planar:
            raise ValueError("2-D reflex parameters cannot balance the 3-D model's frontal plane; extend them to "
                             "3-D (musclewalk.control.params.extend) or use musclewalk/Walk2D-v1")
        muscles = tuple(u.muscles)
        wanted = [f"{m}_{s}" for s in SIDES for m in MUSCLE_GROUPS.values()]
        missing = [m for m in wanted if m not in muscles]
        extra = [m for m in muscles if m not in wanted]
        if missing or extra:
            raise ValueError(f"the reflex controller drives gait14dof22musc's 22 muscles; env lacks {missing}, "
                             f"has unknown {extra}")
        fmax = np.asarray(u.physics.muscle_parameters.max_isometric_force, dtype=np.float64)
        weight = float(np.sum(u.physics.model.body_mass)) * GRAVITY
        self.reader = SensorReader(u.observation_layout, muscles, fmax, weight, self.frontal)
        f = dict(zip(muscles, fmax))
        self._params["_planar_add"] = PLANAR_ABD * f["add_r"] / f["abd_r"] if f["abd_r"] > 0 else PLANAR_ABD
        self._dt = float(u.dt)
        self._order = [(m.rsplit("_", 1)[1], {v: k for k, v in MUSCLE_GROUPS.items()}[m.rsplit("_", 1)[0]])
                       for m in muscles]
        self._env = u

    def reset(self, env: gym.Env, rng: np.random.Generator | None = None) -> None:
        """Bind to ``env`` (already reset) and restart the state machine at the next :meth:`act`."""
        self.bind(env)
        self.phases = {}
        self.y_left = 0.0

    def act(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        if self.reader is None:
            raise RuntimeError("call reset(env, rng) before act(obs)")
        rd = self.reader
        body = rd.body(obs, self.y_left)  # the displacement so far; this step's speed moves it on afterwards
        self.y_left += body.v_left_world * self._dt  # (0 in 2-D)
        legs = {s: rd.leg(obs, s) for s in SIDES}
        if not self.phases:
            if not (legs["r"].contact or legs["l"].contact):  # no ground force yet: the lower foot stands
                low = min(SIDES, key=lambda s: legs[s].foot_height)
                legs = {s: replace(legs[s], contact=s == low, contact_contra=s != low) for s in SIDES}
            cmd0 = leg_commands(self._params, body, legs)
            self.phases = {s: LegPhase.start(legs[s].contact, legs[s], cmd0[s]) for s in SIDES}
        cmd = leg_commands(self._params, body, legs)
        for s in SIDES:
            self.phases[s] = update_phase(self.phases[s], legs[s], cmd[s])
            self.stimulation[s] = leg_stimulation(self._params, legs[s], body, self.phases[s], cmd[s], s, self.frontal)
        st = self.stimulation
        return np.array([st[side][group] for side, group in self._order], dtype=np.float32)

    def __call__(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        return self.act(obs)

    def describe(self) -> dict[str, Any]:
        return {"kind": self.name, "controller": "Song & Geyer 2015 reflex (Learn-to-Move 2019 form)",
                "dimension": self.params.dimension, "env_id": self.env_id, "env_kwargs": self.env_kwargs,
                "params": self.params.to_dict()["params"], "provenance": self.params.provenance}
