"""Controllers that make the model walk, and their tuning: the floor between :mod:`musclewalk.envs` and
:mod:`musclewalk.training`.

- :mod:`~musclewalk.control.policy`: :class:`Policy`, the package's one behaviour-policy interface
  (``make_env``, ``reset``, ``act``, ``describe``), used by data collection and demonstrations.
- :mod:`~musclewalk.control.params`: the reflex controller's 37 (2-D) / 47 (3-D) named parameters, each a
  multiplier of a nominal value with bounds, and the JSON parameter file (:class:`ReflexParams`).
- :mod:`~musclewalk.control.reflex`: :class:`ReflexController`, Song & Geyer's (2015) spinal-reflex
  controller as adapted to gait14dof22musc for Learn to Move 2019 (sensors from the named observation layout,
  a stance / swing state machine per leg, reflex modules, excitations in actuator order).
- :mod:`~musclewalk.control.optimize`: CMA-ES tuning (``musclewalk control optimize``): process pool or Ray,
  resumable after a kill, learning curve, best parameters as JSON.
- :mod:`~musclewalk.control.gait`: ``musclewalk control run`` / ``evaluate``: an episode as ``.mot`` / GIF,
  gait metrics over several starts and the gait cycles against the human reference.

Tuned parameter files: ``assets/controllers/`` (with the commands and seeds that reproduce them).

    import gymnasium as gym
    from musclewalk.control import ReflexController, ReflexParams

    ctrl = ReflexController(ReflexParams.load("assets/controllers/reflex_2d_1.25.json"))
    env = ctrl.make_env(max_episode_steps=3000)
    obs, _ = env.reset(seed=0, options={"phase": 0.0})
    ctrl.reset(env)
    obs, reward, terminated, truncated, info = env.step(ctrl.act(obs))
"""

from musclewalk.control.params import ReflexParams
from musclewalk.control.policy import Policy
from musclewalk.control.reflex import ReflexController

__all__ = ["Policy", "ReflexController", "ReflexParams"]
