"""Golden rollouts: seeded episodes of every registered id, recorded once and replayed by
``tests/test_golden.py`` to show that a change of structure left behaviour bit for bit alone.

Run ``python tests/golden/rollouts.py`` to re-record ``rollouts.npz`` after a deliberate change
of behaviour (and say so in the commit).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("rollouts.npz")
STEPS = 120
DOMAIN_RANDOMIZATION = {
    "mass_scale": 0.1,
    "com_offset": 0.001,
    "tip_radius_mismatch": 5e-4,
    "contact_timeconst": (0.002, 0.003),
    "pose_noise": 0.005,
    "finger_bias": 5e-4,
    "finger_jitter": 5e-5,
    "obs_noise": (2e-4, 0.002),
}
INFO_KEYS = ("is_success", "dropped", "physics_warning", "angle_error", "time")
CASES = [
    (env_id, dr, policy)
    for env_id in (
        "StableSupport/Rotate-v0",
        "StableSupport/RotateRandom-v0",
        "StableSupport/RotateGoal-v0",
    )
    for dr in (False, True)
    for policy in ("scripted", "random")
]


def case_name(env_id: str, dr: bool, policy: str) -> str:
    return f"{env_id.split('/')[1]}-{'dr' if dr else 'nominal'}-{policy}"


def _flat(obs) -> np.ndarray:
    if isinstance(obs, dict):
        return np.concatenate([obs["observation"], obs["achieved_goal"], obs["desired_goal"]])
    return np.asarray(obs)


def rollout(env_id: str, dr: bool, policy: str, seed: int = 3) -> dict[str, np.ndarray]:
    """One seeded episode: observations, rewards, end flags, info values and finger commands."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids
    from stable_support.envs import ScriptedPlanPolicy

    env = gym.make(env_id, domain_randomization=DOMAIN_RANDOMIZATION if dr else None)
    obs, _ = env.reset(seed=seed)
    actor = ScriptedPlanPolicy(env) if policy == "scripted" else None
    rng = np.random.default_rng(seed)
    out: dict[str, list] = {"obs": [_flat(obs)], "reward": [], "end": [], "mocap": []}
    for key in INFO_KEYS:
        out[key] = []
    for _ in range(STEPS):
        if actor is not None:
            action = actor(obs["observation"] if isinstance(obs, dict) else obs)
        else:
            action = rng.uniform(-0.3, 0.3, env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(action)
        out["obs"].append(_flat(obs))
        out["reward"].append(reward)
        out["end"].append((terminated, truncated))
        out["mocap"].append(env.unwrapped.data.mocap_pos.copy())
        for key in INFO_KEYS:
            out[key].append(info[key])
        if terminated or truncated:
            break
    env.close()
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}


def record(path: Path = GOLDEN) -> Path:
    import mujoco

    arrays = {"mujoco_version": np.array(mujoco.__version__)}
    for case in CASES:
        for key, value in rollout(*case).items():
            arrays[f"{case_name(*case)}/{key}"] = value
    np.savez_compressed(path, **arrays)
    return path


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "egl")
    print(f"wrote {record(Path(sys.argv[1]) if len(sys.argv) > 1 else GOLDEN)}")
