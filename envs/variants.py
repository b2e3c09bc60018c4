"""Variants of the rotation task: random polygons (RotateRandom-v0) and goal-conditioned
(RotateGoal-v0)."""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from stable_support.planner import random_convex_polygon

from .rotate import StableSupportRotateEnv, _check_number

__all__ = ["StableSupportRotateGoalEnv", "StableSupportRotateRandomEnv"]


def _check_range(name: str, value: object, lo: float, hi: float, integer: bool = False) -> tuple:
    try:
        a, b = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (lo, hi), got {value!r}") from None
    conv = int if integer else float
    try:
        a, b = conv(a), conv(b)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair of numbers (lo, hi), got {value!r}") from None
    if not (lo <= a <= b <= hi) or (not integer and not (math.isfinite(a) and math.isfinite(b))):
        raise ValueError(f"{name} must satisfy {lo} <= lo <= hi <= {hi}, got {value!r}")
    return a, b


class StableSupportRotateRandomEnv(StableSupportRotateEnv):
    r"""``StableSupport/RotateRandom-v0``: a new random polygon and rotation at every reset.

    As ``StableSupport/Rotate-v0`` (see its documentation for actions, rewards and episode
    end), except that each reset draws, from ``self.np_random``:

    * a convex polygon with a vertex count uniform in ``n_vertices`` (default 3 to 8) and a
      diameter uniform in ``size`` (default 6 to 12 cm), areal density ``density``;
    * a start orientation uniform in ``[-pi, pi)`` and a rotation of magnitude uniform in
      ``rotation`` (default 45 to 360 deg) and random sign, redrawn until the planner finds a
      stably supported plan for it (``env.unwrapped.plan``).

    The MuJoCo model is rebuilt for every polygon (the old model and data are released; the
    renderer, if any, is rebuilt on the next ``render()``). ``env.unwrapped.polygon`` is the
    current ``ConvexPolygon``.

    ## Observation space

    The Rotate-v0 observation (``12 + 3 n`` entries), followed by the polygon as a fixed-size
    block: ``3 * max_vertices`` entries, the body-frame vertices (x, y per vertex, m, CCW from
    vertex 0, zero-padded) and then a mask (1 for a real vertex, 0 for padding).

    ## Arguments

    Those of Rotate-v0 except ``polygon``, ``start`` and ``goal``, plus ``n_vertices``,
    ``size``, ``rotation`` (rad), ``density`` and ``max_vertices`` (default 8, at least the
    largest vertex count).

    ## Version history

    * v0: initial version.
    """

    def __init__(
        self,
        n_vertices: tuple[int, int] = (3, 8),
        size: tuple[float, float] = (0.06, 0.12),
        rotation: tuple[float, float] = (math.pi / 4, 2 * math.pi),
        density: float = 10.0,
        max_vertices: int = 8,
        **kwargs,
    ):
        for fixed in ("polygon", "start", "goal"):
            if fixed in kwargs:
                raise ValueError(
                    f"{fixed!r} is drawn at every reset in RotateRandom-v0; use StableSupport/Rotate-v0 to fix it"
                )
        self.n_vertices = _check_range("n_vertices", n_vertices, 3, 64, integer=True)
        self.size = _check_range("size", size, 0.01, 0.3)
        self.rotation_range = _check_range("rotation", rotation, 0.0, 8 * math.pi)
        self.density = _check_number("density", density, 0.0, lo_open=True)
        if (
            isinstance(max_vertices, bool)
            or not isinstance(max_vertices, (int, np.integer))
            or max_vertices < self.n_vertices[1]
        ):
            raise ValueError(
                f"max_vertices must be an integer >= the largest vertex count {self.n_vertices[1]}, got {max_vertices!r}"
            )
        self.max_vertices = int(max_vertices)
        # A placeholder task until the first reset draws one.
        placeholder = random_convex_polygon(
            np.random.default_rng(0), self.n_vertices, self.size, self.density
        )
        super().__init__(polygon=placeholder, start=0.0, goal=0.0, **kwargs)

    @classmethod
    def _accepted_kwargs(cls) -> list[str]:
        base = [
            k
            for k in StableSupportRotateEnv._accepted_kwargs()
            if k not in ("polygon", "start", "goal")
        ]
        return base + ["n_vertices", "size", "rotation", "density", "max_vertices"]

    def _make_observation_space(self) -> spaces.Box:
        base = super()._make_observation_space()
        m = self.max_vertices
        lo = np.concatenate([base.low, np.full(2 * m, -0.3), np.zeros(m)])
        hi = np.concatenate([base.high, np.full(2 * m, 0.3), np.ones(m)])
        return spaces.Box(lo, hi, dtype=np.float64)

    def _sample_task(self) -> None:
        rng = self.np_random
        for _ in range(200):
            poly = random_convex_polygon(rng, self.n_vertices, self.size, self.density)
            for _ in range(10):
                start = float(rng.uniform(-math.pi, math.pi))
                turn = float(rng.uniform(*self.rotation_range)) * float(rng.choice([-1.0, 1.0]))
                if self._try_task(poly, start, start + turn):
                    self._set_polygon(poly)
                    return
        raise RuntimeError(
            "no plannable random task found in 2000 draws; widen n_vertices or rotation"
        )

    def _set_polygon(self, poly) -> None:
        self.polygon = poly
        self._build(poly)
        block = np.zeros(3 * self.max_vertices)
        block[: 2 * poly.n] = poly.vertices.ravel()
        block[2 * self.max_vertices : 2 * self.max_vertices + poly.n] = 1.0
        self._polygon_block = block

    def _obs(self) -> np.ndarray:
        return np.concatenate([super()._obs(), self._polygon_block])


class StableSupportRotateGoalEnv(StableSupportRotateEnv):
    r"""``StableSupport/RotateGoal-v0``: goal-conditioned rotation in Gymnasium-Robotics style.

    The polygon is fixed (default ``"fig12_body"``); each reset draws a goal orientation
    ``start + U(rotation) * (+-1)`` (redrawn until the planner finds a plan) and, with
    ``random_start=True``, a start uniform in ``[-pi, pi)``. Goals are orientations modulo
    2 pi, so the reward depends on achieved and desired goal alone, as hindsight experience
    replay needs.

    ## Observation space

    ``Dict``: ``observation`` is the Rotate-v0 observation (``12 + 3 n``), ``achieved_goal`` is
    ``(cos theta, sin theta)`` of the object, ``desired_goal`` is ``(cos goal, sin goal)``.

    ## Rewards

    ``compute_reward(achieved_goal, desired_goal, info)`` is vectorised over leading axes:
    ``reward_type="sparse"`` (default) gives ``-1`` where the angle between them exceeds
    ``distance_threshold`` (default 1 deg) and ``0`` where it does not; ``"dense"`` gives minus
    that angle (rad). The step reward is ``reward_goal`` (that function) plus ``reward_drop``
    (``-drop_penalty`` on the step the object is dropped), both in ``info``. ``info["is_success"]`` is 1 when the object is within the threshold and
    nearly at rest for 0.2 s (the episode then terminates), and ``info["angle_error"]`` is the
    unwrapped error along the plan.

    ## Arguments

    Those of Rotate-v0, plus ``rotation`` (rad, default 45 to 270 deg), ``random_start``
    (default False), ``reward_type`` and ``distance_threshold`` (rad).

    ## Version history

    * v0: initial version.
    """

    def __init__(
        self,
        rotation: tuple[float, float] = (math.pi / 4, 1.5 * math.pi),
        random_start: bool = False,
        reward_type: str = "sparse",
        distance_threshold: float = math.pi / 180,
        **kwargs,
    ):
        if "goal" in kwargs:
            raise ValueError(
                "'goal' is drawn at every reset in RotateGoal-v0; use StableSupport/Rotate-v0 to fix it"
            )
        self.rotation_range = _check_range("rotation", rotation, 0.0, 8 * math.pi)
        self.random_start = bool(random_start)
        if reward_type not in ("sparse", "dense"):
            raise ValueError(f"reward_type must be 'sparse' or 'dense', got {reward_type!r}")
        self.reward_type = reward_type
        self.distance_threshold = _check_number(
            "distance_threshold", distance_threshold, 0.0, math.pi, lo_open=True
        )
        start = kwargs.pop("start", -math.pi / 4)
        super().__init__(start=start, goal=start, **kwargs)
        self._fixed_start = self.start
        base = super()._make_observation_space()
        goal_box = spaces.Box(-1.0, 1.0, (2,), dtype=np.float64)
        self.observation_space = spaces.Dict(
            {"observation": base, "achieved_goal": goal_box, "desired_goal": goal_box}
        )

    @classmethod
    def _accepted_kwargs(cls) -> list[str]:
        base = [k for k in StableSupportRotateEnv._accepted_kwargs() if k != "goal"]
        return base + ["rotation", "random_start", "reward_type", "distance_threshold"]

    def _sample_task(self) -> None:
        rng = self.np_random
        for _ in range(200):
            start = (
                float(rng.uniform(-math.pi, math.pi)) if self.random_start else self._fixed_start
            )
            turn = float(rng.uniform(*self.rotation_range)) * float(rng.choice([-1.0, 1.0]))
            if self._try_task(self.polygon, start, start + turn):
                return
        raise RuntimeError(
            "no plannable goal found in 200 draws for this polygon; check start and rotation"
        )

    @staticmethod
    def goal_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Angle (rad) between orientations given as (cos, sin), over leading axes."""
        a = np.asarray(achieved_goal, dtype=float)
        b = np.asarray(desired_goal, dtype=float)
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        dot = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
        return np.abs(np.arctan2(cross, dot))

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        d = self.goal_distance(achieved_goal, desired_goal)
        if self.reward_type == "sparse":
            return -(d > self.distance_threshold).astype(np.float64)
        return -d

    def _goal_obs(self, obs: np.ndarray) -> dict:
        th = float(self.data.qpos[self._qadr[2]])
        return {
            "observation": obs,
            "achieved_goal": np.array([math.cos(th), math.sin(th)]),
            "desired_goal": np.array([math.cos(self.goal), math.sin(self.goal)]),
        }

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        return self._goal_obs(obs), info

    def step(self, action):
        obs, _, terminated, truncated, info = super().step(action)
        goal_obs = self._goal_obs(obs)
        for k in ("progress", "success", "effort"):
            info.pop(f"reward_{k}")
        info["reward_goal"] = float(
            self.compute_reward(goal_obs["achieved_goal"], goal_obs["desired_goal"], info)
        )
        reward = info["reward_goal"] + info["reward_drop"]
        return goal_obs, reward, terminated, truncated, info
