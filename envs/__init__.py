"""MuJoCo model generation, execution, gymnasium environments, rendering and video.

Importing this package registers the gymnasium ids ``StableSupport/Rotate-v0``.
"""

from .render import setup_headless_gl

setup_headless_gl()  # before mujoco is imported

from gymnasium.envs.registration import register, registry  # noqa: E402

from .model import build_model, build_spec, model_xml, write_model_xml  # noqa: E402
from .policies import ScriptedPlanPolicy  # noqa: E402
from .rotate import StableSupportRotateEnv  # noqa: E402

__all__ = [
    "ScriptedPlanPolicy",
    "StableSupportRotateEnv",
    "build_model",
    "build_spec",
    "model_xml",
    "write_model_xml",
]

MAX_EPISODE_STEPS = 8000

if "StableSupport/Rotate-v0" not in registry:
    register(
        id="StableSupport/Rotate-v0",
        entry_point="stable_support.envs.rotate:StableSupportRotateEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
