"""MuJoCo model generation, execution, gymnasium environments, rendering and video.

Importing this package registers the gymnasium ids ``StableSupport/Rotate-v0``,
``StableSupport/RotateRandom-v0`` and ``StableSupport/RotateGoal-v0``.
"""

from .render import import_mujoco, setup_headless_gl

setup_headless_gl()  # before mujoco is imported
import_mujoco()

from gymnasium.envs.registration import register, registry  # noqa: E402

from .config import (  # noqa: E402
    MAX_EPISODE_STEPS,
    GoalTaskConfig,
    RandomTaskConfig,
    RotateConfig,
)
from .model import build_model, build_spec, model_xml, write_model_xml  # noqa: E402
from .observation import ObservationLayout  # noqa: E402
from .physics import Physics  # noqa: E402
from .policies import ScriptedPlanPolicy  # noqa: E402
from .randomization import DomainRandomization  # noqa: E402
from .rotate import StableSupportRotateEnv  # noqa: E402
from .task import GoalTask, RandomPolygonTask, RotationTask  # noqa: E402
from .variants import StableSupportRotateGoalEnv, StableSupportRotateRandomEnv  # noqa: E402
from .wrappers import PlanReferenceObservation  # noqa: E402

__all__ = [
    "ENV_IDS",
    "MAX_EPISODE_STEPS",
    "DomainRandomization",
    "GoalTask",
    "GoalTaskConfig",
    "ObservationLayout",
    "Physics",
    "PlanReferenceObservation",
    "RandomPolygonTask",
    "RandomTaskConfig",
    "RotateConfig",
    "RotationTask",
    "ScriptedPlanPolicy",
    "StableSupportRotateEnv",
    "StableSupportRotateGoalEnv",
    "StableSupportRotateRandomEnv",
    "build_model",
    "build_spec",
    "model_xml",
    "write_model_xml",
]

ENV_IDS = {
    "StableSupport/Rotate-v0": "stable_support.envs.rotate:StableSupportRotateEnv",
    "StableSupport/RotateRandom-v0": "stable_support.envs.variants:StableSupportRotateRandomEnv",
    "StableSupport/RotateGoal-v0": "stable_support.envs.variants:StableSupportRotateGoalEnv",
}

for _id, _entry in ENV_IDS.items():
    if _id not in registry:
        register(id=_id, entry_point=_entry, max_episode_steps=MAX_EPISODE_STEPS)
