"""pushcontrol: MPPI over learned pushing dynamics, tasks as data, and their costs.

- :mod:`pushcontrol.mppi`: a batched PyTorch MPPI that knows nothing of pushing (:class:`MPPI`,
  :class:`MPPIConfig`), with integer action dimensions handled by :mod:`pushcontrol.discrete`.
- :mod:`pushcontrol.action_space`: bounds and integer dimensions (:class:`ActionSpace`,
  :func:`push_action_space` for ``u = [p, phi, l]``).
- :mod:`pushcontrol.tasks`: :class:`Task` files (TOML/JSON) and their registry (``forward``, ``rotate``,
  ``obstacle``), re-exported from :mod:`pushdata.tasks` (tasks are plain data, readable without torch).
- :mod:`pushcontrol.costs`: batched goal / obstacle / workspace costs and :class:`TaskCost`.
- :mod:`pushcontrol.metrics`: the success metric :func:`pose_distance` (numpy or torch).
- :mod:`pushcontrol.policy`: the :class:`Policy` protocol (``act(observation, info) -> action``) and
  :class:`MPPIPolicy`, MPPI as one.
- :mod:`pushcontrol.wrappers`: the task's collision rule as a Gymnasium wrapper of
  :class:`pushdata.sim.env.PushEnv` (:class:`ObstacleContact`, :func:`closed_loop_env`).
- :mod:`pushcontrol.run`: the closed loop: :func:`run_episode` runs any policy on the environment,
  :func:`run_task` runs MPPI over a dynamics model on a :class:`pushdata.sim.PushSim`.
- :mod:`pushcontrol.field`: the cost-to-go round a task's obstacles (geodesic grid over ``x, y, theta``);
  :mod:`pushcontrol.navigation`: the planner parts that use it (and null pushes);
  :mod:`pushcontrol.scenes`: seeded random scenes behind obstacles and their benchmark.
- :mod:`pushcontrol.analytic`: :class:`KinematicPushModel`, a hand-written push model (no data needed).
"""

from pushcontrol.action_space import ActionSpace, push_action_space
from pushcontrol.analytic import KinematicPushModel
from pushcontrol.costs import CostWeights, TaskCost
from pushcontrol.errors import TaskError
from pushcontrol.metrics import PoseError, angle_error, pose_distance, pose_error, position_error
from pushcontrol.mppi import DISCRETE_STRATEGIES, MPPI, MPPIConfig
from pushcontrol.policy import MPPIPolicy, Policy
from pushcontrol.run import RunConfig, RunResult, default_mppi_config, run_episode, run_task
from pushcontrol.tasks import Obstacle, Task, get_task, list_tasks, load_task, register_task, save_task
from pushcontrol.wrappers import ObstacleContact, closed_loop_env

__all__ = [
    "ActionSpace",
    "push_action_space",
    "KinematicPushModel",
    "RunConfig",
    "RunResult",
    "default_mppi_config",
    "run_task",
    "run_episode",
    "Policy",
    "MPPIPolicy",
    "ObstacleContact",
    "closed_loop_env",
    "CostWeights",
    "TaskCost",
    "TaskError",
    "PoseError",
    "pose_distance",
    "pose_error",
    "position_error",
    "angle_error",
    "DISCRETE_STRATEGIES",
    "MPPI",
    "MPPIConfig",
    "Obstacle",
    "Task",
    "get_task",
    "list_tasks",
    "load_task",
    "register_task",
    "save_task",
]
