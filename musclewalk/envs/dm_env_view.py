"""A ``dm_env`` view of the walking tasks: drive ``musclewalk/Walk3D-v3`` and the others from dm_control, Acme or
any agent written against DeepMind's ``dm_env.Environment`` interface.

Why it exists: ``dm-control`` is a declared dependency of musclewalk (``pyproject.toml``) and brings ``dm_env``
with it; this module is where musclewalk uses it. It turns one gymnasium env into a ``dm_env.Environment`` with
named observations, as ``dm_control.suite`` gives them, so dm-style agents need no gymnasium adapter of their own.
The gymnasium env stays the source of truth: the physics, rewards and episode ends are its own, unchanged.

## Building one

    from musclewalk.envs.dm_env_view import DmEnvView

    env = DmEnvView("musclewalk/Walk3D-v3", seed=0, init="reference")   # gymnasium.make(id, **kwargs)
    env = DmEnvView(gymnasium.make("musclewalk/Walk2D-v2"), seed=0)     # or an env you already have
    ts = env.reset()                        # dm_env.TimeStep, step_type FIRST, reward and discount None
    while not ts.last():
        ts = env.step(policy(ts.observation))
    ts.observation["joint_pos"]             # (17,) float32, rad (pelvis_tx, _ty, _tz: m)
    env.last_info["reward_imitation"]       # the gymnasium info of the last step (reward terms)
    env.physics.pelvis_height()             # musclewalk's WalkPhysics: read-outs by name
    env.flatten(ts.observation)             # (296,) float32: the gymnasium observation, for SB3-trained policies

A string is an env id, built with ``gymnasium.make(env, **make_kwargs)`` (``max_episode_steps=N`` included);
an existing gymnasium env is used as it is (no ``make_kwargs`` then). ``seed`` (int or None) is passed to the
first gymnasium ``reset`` only; later resets continue that env's random stream, so the same seed and the same
actions give the same episodes. ``reset_options`` (a dict, e.g. ``{"phase": 0.3}``) is passed to every reset.

## Specs
``observation_spec()``: an ``OrderedDict`` block name -> ``specs.Array(shape=(size,), dtype, name=block)``, one
entry per block of ``env.unwrapped.observation_layout`` in layout order (:mod:`musclewalk.envs.layout`), dtype
the gymnasium observation's (float32 for musclewalk's envs). For ``Walk3D-v3`` / ``Walk2D-v2`` (296 values):

| block                 | shape   | units       | content                                                  |
|-----------------------|---------|-------------|----------------------------------------------------------|
| body_pos              | (39,)   | m           | 13 body origins x y z (x, z relative to the pelvis)      |
| body_vel              | (39,)   | m/s         | their linear velocities, ground frame                    |
| body_pos_rot          | (39,)   | rad         | orientations, body-fixed XYZ Euler angles                |
| body_vel_rot          | (39,)   | rad/s       | angular velocities, ground frame                         |
| muscle_fiber_force    | (22,)   | N           | fibre tension                                            |
| muscle_fiber_length   | (22,)   | m           | fibre length                                             |
| muscle_fiber_velocity | (22,)   | m/s         | fibre lengthening velocity                               |
| muscle_activation     | (22,)   | 1           | activation in [0.01, 1]                                  |
| joint_pos             | (17,)   | rad, m      | the 17 OpenSim coordinates                               |
| joint_vel             | (17,)   | rad/s, m/s  | their speeds                                             |
| mass_center_pos       | (3,)    | m           | whole-body centre of mass                                |
| mass_center_vel       | (3,)    | m/s         | its velocity                                             |
| foot_r_force          | (3,)    | N           | ground reaction force on the right foot                  |
| foot_r_torque         | (3,)    | N m         | its moment                                               |
| foot_l_force          | (3,)    | N           | ground reaction force on the left foot                   |
| foot_l_torque         | (3,)    | N m         | its moment                                               |

With ``phase_observation=True`` a 17th block ``phase`` (2,) (unitless: sin, cos of 2 pi phase) follows; the
exoskeleton tasks add their own blocks. Element labels and per-block units are in :attr:`DmEnvView.observation_layout`
(``layout["joint_pos"].labels``). An env without an ``observation_layout`` gives one entry ``"observation"``.
:meth:`DmEnvView.flatten` concatenates an observation dict back into the gymnasium vector (bit-identical).

``action_spec()``: ``specs.BoundedArray`` of the gymnasium action Box (shape, dtype, per-element minimum and
maximum). For the walking envs it is named ``"excitation"``: ``(22,)`` float32 in [0, 1], muscle excitations in
actuator order (:attr:`DmEnvView.action_names`: abd_r, add_r, hamstrings_r, bifemsh_r, glut_max_r, iliopsoas_r,
rect_fem_r, vasti_r, gastroc_r, soleus_r, tib_ant_r, then the same for the left leg), held for 0.01 s. Other
action spaces (an :class:`~musclewalk.envs.make.ExcitationAction` wrapper's ``[-1, 1]``, the exoskeleton's
torques) keep their own bounds; the name is ``"excitation"`` when the action has one entry per muscle and
``"action"`` otherwise (``action_name=`` sets it). Actions go to the gymnasium ``step`` unchanged and are not
checked against the spec: out-of-range values are clipped by the env as in gymnasium, a NaN or a wrong shape
raises its ``ValueError``.

``reward_spec()``: dm_env's default, a float64 scalar (the gymnasium reward, per 0.01 s control step).
``discount_spec()``: dm_env's default, a float64 scalar in [0, 1].

## How episodes end
The gymnasium env decides; the view maps its flags onto dm_env step types:

- ``terminated`` (pelvis origin below ``min_pelvis_height``, 0.6 m; or the tracking error past
  ``max_tracking_rmse``): ``dm_env.termination``, ``StepType.LAST`` with discount 0.
- ``truncated`` only (gymnasium's ``TimeLimit``, 1000 steps = 10 s by default, ``max_episode_steps=N`` at
  build; or a physics blow-up, ``last_info["sim_unstable"]``): ``dm_env.truncation``, ``StepType.LAST`` with
  discount 1 (the episode was cut, not ended: bootstrap from the last observation).
- neither: ``dm_env.transition``, ``StepType.MID`` with discount 1.

As the dm_env contract asks, ``step`` on a fresh view or after a ``LAST`` step resets instead (the action is
ignored) and returns the ``FIRST`` step.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

import dm_env
import gymnasium as gym
import numpy as np
from dm_env import specs
from gymnasium import spaces
from numpy.typing import NDArray

from musclewalk.envs import DEFAULT_ENV_ID
from musclewalk.envs.layout import ObservationLayout

#: Name of the single observation entry of an env without an ``observation_layout``.
FLAT_OBSERVATION = "observation"

__all__ = ["FLAT_OBSERVATION", "DmEnvView"]


class DmEnvView(dm_env.Environment):
    """One gymnasium env seen through ``dm_env.Environment`` (see the module docstring for the manual).

    Args:
        env: a gymnasium env id (default ``musclewalk/Walk3D-v3``), built with ``gymnasium.make(env,
            **make_kwargs)``, or a gymnasium env (then no ``make_kwargs``).
        seed: passed to the first gymnasium ``reset`` (None: unseeded).
        reset_options: passed as ``options`` to every gymnasium ``reset`` (e.g. ``{"phase": 0.3}``).
        action_name: name of the action spec (default ``"excitation"`` when the action has one entry per muscle
            of ``env.unwrapped.muscles``, else ``"action"``).
        **make_kwargs: keyword arguments of ``gymnasium.make`` (WalkConfig fields, ``max_episode_steps``).

    Attributes:
        gym_env: the gymnasium env driven (with its wrappers).
        observation_layout: its named layout (:class:`~musclewalk.envs.layout.ObservationLayout`), or None.
        action_names: one name per action element (the muscles, for excitations), or None.
        last_info: the gymnasium ``info`` of the last reset or step (reward terms, ``pelvis_height``, ...).
    """

    def __init__(self, env: str | gym.Env = DEFAULT_ENV_ID, *, seed: int | None = None,
                 reset_options: Mapping[str, Any] | None = None, action_name: str | None = None,
                 **make_kwargs: Any) -> None:
        if isinstance(env, str):
            env = gym.make(env, **make_kwargs)
        elif make_kwargs:
            raise TypeError(f"keyword arguments {sorted(make_kwargs)} are for gymnasium.make; pass an env id, "
                            "or an already built env without them")
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium env id or a gymnasium.Env, got {type(env).__name__}")
        obs_space, act_space = env.observation_space, env.action_space
        if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
            raise TypeError(f"DmEnvView needs a flat Box observation space, got {obs_space}")
        if not isinstance(act_space, spaces.Box):
            raise TypeError(f"DmEnvView needs a Box action space, got {act_space}")
        self.gym_env = env
        self._seed = seed
        self._reset_options = dict(reset_options) if reset_options is not None else None
        self._reset_next_step = True
        self._first_reset = True
        self.last_info: dict[str, Any] = {}
        self._size = int(obs_space.shape[0])
        self._obs_dtype = np.dtype(obs_space.dtype)

        layout = getattr(env.unwrapped, "observation_layout", None)
        if layout is not None and layout.size != self._size:
            raise ValueError(f"the env's observation_layout covers {layout.size} values, its observation space "
                             f"{self._size}")
        self.observation_layout: ObservationLayout | None = layout
        blocks = ([(b.name, b.slice) for b in layout] if layout is not None
                  else [(FLAT_OBSERVATION, slice(0, self._size))])
        self._blocks: tuple[tuple[str, slice], ...] = tuple(blocks)
        self._observation_spec = OrderedDict(
            (name, specs.Array(shape=(sl.stop - sl.start,), dtype=self._obs_dtype, name=name))
            for name, sl in self._blocks)

        muscles: Any = getattr(env.unwrapped, "muscles", None)
        per_muscle = muscles is not None and act_space.shape == (len(muscles),)
        self.action_names: tuple[str, ...] | None = tuple(muscles) if per_muscle else None
        self._action_spec = specs.BoundedArray(
            shape=act_space.shape, dtype=act_space.dtype, minimum=act_space.low.copy(),
            maximum=act_space.high.copy(),
            name=action_name if action_name is not None else ("excitation" if per_muscle else "action"))

    # -- dm_env API --------------------------------------------------------------------------------------
    def reset(self) -> dm_env.TimeStep:
        """Reset the gymnasium env (with ``seed`` the first time); ``StepType.FIRST``, no reward or discount."""
        seed = self._seed if self._first_reset else None
        obs, info = self.gym_env.reset(seed=seed, options=self._reset_options)
        self._first_reset = False
        self._reset_next_step = False
        self.last_info = info
        return dm_env.restart(self._observation(obs))

    def step(self, action: Any) -> dm_env.TimeStep:
        """One gymnasium step with ``action`` (passed unchanged): ``MID`` (discount 1), or ``LAST`` with discount 0
        (terminated) or 1 (truncated). On a fresh view or after ``LAST``: :meth:`reset` (``action`` ignored)."""
        if self._reset_next_step:
            return self.reset()
        obs, reward, terminated, truncated, info = self.gym_env.step(action)
        self.last_info = info
        observation = self._observation(obs)
        reward = float(reward)
        if terminated:
            self._reset_next_step = True
            return dm_env.termination(reward, observation)
        if truncated:
            self._reset_next_step = True
            return dm_env.truncation(reward, observation, discount=1.0)
        return dm_env.transition(reward, observation, discount=1.0)

    def observation_spec(self) -> OrderedDict[str, specs.Array]:
        """Block name -> ``specs.Array((size,), dtype)``, in layout order (a new dict each call)."""
        return OrderedDict(self._observation_spec)

    def action_spec(self) -> specs.BoundedArray:
        """The gymnasium action Box as a ``specs.BoundedArray`` (``"excitation"``: (22,) float32 in [0, 1])."""
        return self._action_spec

    def close(self) -> None:
        self.gym_env.close()

    # -- pass-throughs and helpers ----------------------------------------------------------------------------
    @property
    def physics(self) -> Any:
        """The env's physics (:class:`~musclewalk.envs.physics.WalkPhysics` for the walking tasks): named read-outs
        such as ``coordinate_values()``, ``pelvis_height()``, ``sphere_loads()``, and ``model`` / ``data``."""
        try:
            return self.gym_env.unwrapped.physics  # type: ignore[attr-defined]
        except AttributeError:
            raise AttributeError(f"{type(self.gym_env.unwrapped).__name__} has no physics") from None

    def render(self) -> NDArray[np.uint8] | None:
        """The gymnasium env's ``render()`` (an RGB image with ``render_mode="rgb_array"`` at build, else None)."""
        return self.gym_env.render()  # type: ignore[return-value]

    def flatten(self, observation: Mapping[str, NDArray[Any]]) -> NDArray[Any]:
        """The observation dict back as the gymnasium vector: its blocks concatenated in layout order, shape
        ``(size,)`` (296 for the walking envs), the spec's dtype."""
        return np.concatenate([np.asarray(observation[name], dtype=self._obs_dtype) for name, _ in self._blocks])

    def _observation(self, obs: NDArray[Any]) -> OrderedDict[str, NDArray[Any]]:
        flat = np.array(obs, dtype=self._obs_dtype, copy=True)  # the env may keep (and reuse) its own array
        if flat.shape != (self._size,):
            raise ValueError(f"the env returned an observation of shape {flat.shape}, expected ({self._size},)")
        return OrderedDict((name, flat[sl]) for name, sl in self._blocks)

    def __repr__(self) -> str:
        return f"DmEnvView({self.gym_env})"
