"""Variants of the rotation task: random polygons (RotateRandom-v0) and goal-conditioned
(RotateGoal-v0). Each is the Rotate-v0 adapter with another task (``stable_support.envs.task``)
and, for the goal env, a ``Dict`` observation."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_support.planner.planning import check_rotation_length

from .config import GoalTaskConfig, RandomTaskConfig, RotateConfig, signature_of, split_kwargs
from .rotate import StableSupportRotateEnv
from .task import GoalTask, RandomPolygonTask

__all__ = ["StableSupportRotateGoalEnv", "StableSupportRotateRandomEnv"]

ROTATE_ONLY_REWARD = (
    "progress_weight",
    "success_bonus",
    "effort_weight",
    "alive_bonus",
    "posture_weight",
)
"""Rotate-v0's reward weights, which the goal env's reward does not use (refused there)."""

MIN_MARGIN = 0.003
"""m: random tasks whose plan brings the focus closer than this to its region's boundary are
drawn again (a 1 mm finger bias moves the focus by about that much, a COM offset by its
size). Chosen by measurement on the development seeds 70000 to 70199 under the realistic
perturbation set: 1.5, 3 and 4 mm gave 94.0, 96.5 and 99.0 % success with 22.1, 18.7 and
14.2 % of the draws accepted (``scripts/bench_robustness.py --seed 70000 --points realistic
--no-baseline --min-margin M`` and ``--acceptance 0.0015 0.003 0.004 --seed 70000``); 3 mm
keeps the acceptance within 5 points of 1.5 mm's."""


class StableSupportRotateRandomEnv(StableSupportRotateEnv):
    r"""``StableSupport/RotateRandom-v0``: a new random polygon and rotation at every reset.

    As ``StableSupport/Rotate-v0`` (see its documentation for actions, rewards and episode
    end), except that each reset draws, from ``self.np_random``:

    * a convex polygon with a vertex count uniform in ``n_vertices`` (default 3 to 8) and a
      diameter uniform in ``size`` (default 6 to 12 cm), areal density ``density``;
    * a start orientation uniform in ``[-pi, pi)`` and a rotation of magnitude uniform in
      ``rotation`` (default 45 to 360 deg) and random sign, redrawn until the planner finds a
      stably supported plan for it (``env.unwrapped.plan``) whose two contact forces stay under
      ``max_force_ratio`` (default 8) times the weight and whose force focus keeps
      ``min_margin`` (default 3 mm) from its region's boundary: tasks a finger servo can
      hold, with room for a calibration error and a COM offset.

    The env keeps one MuJoCo model and data per vertex count and turns them into each new
    polygon's in place (every array as a fresh compile would give it, ``update_model``), so
    ``env.unwrapped.model`` is the same object for polygons of equal vertex count; the
    renderer, if any, moves to it and uploads only the new mesh. ``env.unwrapped.polygon`` is
    the current ``ConvexPolygon``.

    ## Observation space

    The Rotate-v0 observation (``12 + 3 n`` entries), followed by the polygon as a fixed-size
    block: ``3 * max_vertices`` entries, the body-frame vertices (x, y per vertex, m, CCW from
    vertex 0, zero-padded) and then a mask (1 for a real vertex, 0 for padding);
    ``env.unwrapped.layout.vertices`` and ``.vertex_mask`` are their slices.

    ## Arguments

    Those of Rotate-v0 except ``polygon``, ``start`` and ``goal``, plus ``n_vertices`` (3 to
    64), ``size`` (m, 0.03 to 0.2), ``rotation`` (rad, up to ``max_turns`` turns), ``density``
    (kg/m^2, 1 to 100; polygons outside the 4 to 300 g the fingers handle are drawn again) and
    ``max_vertices`` (default 8, from the largest vertex count to 64); ``max_force_ratio``
    defaults to 8 and ``min_margin`` to 3 mm here.

    ## Version history

    * v0: initial version.
    """

    def __init__(self, **kwargs: Any):
        name = type(self).__name__
        base, task = split_kwargs(name, kwargs, RandomTaskConfig, ("polygon", "start", "goal"))
        task_config = RandomTaskConfig.create(**task)
        base.setdefault("min_margin", MIN_MARGIN)
        placeholder = RandomPolygonTask.placeholder(task_config)
        config = RotateConfig.create(polygon=placeholder, start=0.0, goal=0.0, **base)
        check_rotation_length(task_config.rotation[1], config.max_turns, "rotation[1]")
        self._setup(config, task_config, max_vertices=task_config.max_vertices)

    def _make_task(self, config, task_config) -> RandomPolygonTask:
        return RandomPolygonTask(config, task_config)

    @property
    def max_vertices(self) -> int:
        return self.task.task_config.max_vertices


class StableSupportRotateGoalEnv(StableSupportRotateEnv):
    r"""``StableSupport/RotateGoal-v0``: goal-conditioned rotation in Gymnasium-Robotics style.

    The polygon is fixed (default ``"fig12_body"``); each reset draws a goal orientation
    ``start + U(rotation) * (+-1)`` (redrawn until the planner finds a plan whose contact
    forces stay under ``max_force_ratio``, default 8, times the weight) and, with
    ``random_start=True``, a start uniform in ``[-pi, pi)``. Goals are orientations modulo
    2 pi, so the reward depends on achieved and desired goal alone, as hindsight experience
    replay needs.

    ## Observation space

    ``Dict``: ``observation`` is the Rotate-v0 observation without its goal-dependent entries
    (sin and cos of the goal and the angle error: ``9 + 3 n`` entries), so that a relabelled
    ``desired_goal`` never contradicts it; ``achieved_goal`` is ``(cos theta, sin theta)`` of
    the object, ``desired_goal`` is ``(cos goal, sin goal)``.

    ## Rewards

    ``compute_reward(achieved_goal, desired_goal, info)`` is vectorised over leading axes:
    ``reward_type="sparse"`` (default) gives ``-1`` where the angle between them exceeds
    ``distance_threshold`` (default 1 deg) and ``0`` where it does not; ``"dense"`` gives minus
    that angle (rad). The step reward is exactly ``compute_reward(achieved_goal,
    desired_goal, info)`` of the step: ``drop_penalty`` defaults to 0 here, so that a
    relabelled transition's reward follows from its goals alone; with ``drop_penalty > 0``,
    ``compute_reward`` subtracts it where ``info["dropped"]`` (SB3's ``HerReplayBuffer`` then
    needs ``copy_info_dict=True`` to hand it the infos). ``info`` holds the parts,
    ``reward_goal`` and ``reward_drop``.
    ``info["is_success"]`` is 1 when the object is within the threshold and nearly at rest for
    0.2 s (the episode then terminates), and ``info["angle_error"]`` is the unwrapped error
    along the plan.

    ## Arguments

    Those of Rotate-v0 except ``goal``, plus ``rotation`` (rad, default 45 to 270 deg),
    ``random_start`` (default False), ``reward_type`` and ``distance_threshold`` (rad).

    ## Version history

    * v0: initial version.
    """

    _goal_in_observation = False

    def __init__(self, **kwargs: Any):
        name = type(self).__name__
        unused = [k for k in ROTATE_ONLY_REWARD if k in kwargs]
        if unused:
            raise ValueError(
                f"{', '.join(map(repr, unused))} {'does' if len(unused) == 1 else 'do'} not apply "
                "to StableSupport/RotateGoal-v0: "
                "its reward is compute_reward's (reward_type 'sparse' or 'dense', "
                "distance_threshold) plus drop_penalty"
            )
        base, task = split_kwargs(name, kwargs, GoalTaskConfig, ("goal",))
        task_config = GoalTaskConfig.create(**task)
        base.setdefault("drop_penalty", 0.0)  # the reward depends on the goals alone (HER)
        config = RotateConfig.create(**base)
        check_rotation_length(task_config.rotation[1], config.max_turns, "rotation[1]")
        self._setup(config, task_config)
        goal_box = spaces.Box(-1.0, 1.0, (2,), dtype=np.float64)
        self.observation_space = spaces.Dict(
            {
                "observation": self.layout.space(),
                "achieved_goal": goal_box,
                "desired_goal": goal_box,
            }
        )

    def _make_task(self, config, task_config) -> GoalTask:
        return GoalTask(config, task_config)

    @staticmethod
    def goal_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Angle (rad) between orientations given as (cos, sin), over leading axes."""
        return GoalTask.goal_distance(achieved_goal, desired_goal)

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """The goal reward (see Rewards), vectorised over leading axes."""
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def _observe(self):
        return {
            "observation": super()._observe(),
            "achieved_goal": GoalTask.achieved_goal(self.physics),
            "desired_goal": self.task.desired_goal(),
        }


StableSupportRotateRandomEnv.__init__.__signature__ = signature_of(  # type: ignore[attr-defined]
    RotateConfig,
    RandomTaskConfig,
    drop=("polygon", "start", "goal"),
    defaults={"min_margin": MIN_MARGIN},
)
StableSupportRotateGoalEnv.__init__.__signature__ = signature_of(  # type: ignore[attr-defined]
    RotateConfig,
    GoalTaskConfig,
    drop=("goal", *ROTATE_ONLY_REWARD),
    defaults={"drop_penalty": 0.0},
)
