"""Golden rollouts: a seeded episode of every registered id, nominal and randomised, scripted
and random, recorded once and replayed by ``tests/test_golden.py``.

The contract (``compare``) is the one that holds across machines and dependency versions:

* outcomes exactly: why the episode ended (``info["termination"]``), success, the
  terminated/truncated flags, and the step it ended on within ``STEP_SLACK`` steps;
* values within tolerances, over the first ``VALUE_STEPS`` steps: observations, rewards,
  finger commands and info values within ``ATOL`` (absolute, in the quantities' own SI
  units) plus ``RTOL`` of their size.

Why these numbers (measured 2026-12-17 on this repository's 2-core x86-64 machine, all 12
cases): mujoco 4.0.1 with numpy 2.0.2 against mujoco 4.1.0 with numpy 2.4.6 differ over the
first ``VALUE_STEPS`` steps by at most 4.3e-7 N in a contact force (1e-7 of its size), 2.3e-7
rad/s in the angular velocity and 2.5e-9 m in a position (``MEASURED_DRIFT`` is the largest),
and never in an outcome or an end step; numpy's baseline kernels against its X86_V3 ones
(``NPY_DISABLE_CPU_FEATURES=X86_V3``) gave identical rollouts. ``ATOL`` is 40 times the
angular velocity's drift, and with ``RTOL`` 140 times a 5 N contact force's; and a 0.1 % change of
the policy's actions still breaks it in every case (``tests/test_golden.py``). Over whole
episodes contact-rich dynamics amplify any difference, so past ``VALUE_STEPS`` only the
outcomes are compared.

Run ``python tests/golden/rollouts.py`` to re-record ``rollouts.npz`` after a deliberate change
of behaviour (and say so in the commit); ``python tests/golden/rollouts.py --drift OTHER.npz``
prints the largest difference between a recording of another set-up and the golden one.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("rollouts.npz")
MAX_STEPS = 4000  # the registered time limit
VALUE_STEPS = 120  # values are compared over the first 2.4 s of each episode
STEP_SLACK = 2  # control periods: a threshold crossed one step sooner or later is the same end
MEASURED_DRIFT = 4.3e-7
ATOL = 1e-5
RTOL = 1e-5
DOMAIN_RANDOMIZATION = {
    "mass_scale": 0.1,
    "com_offset": 0.001,
    "tip_radius_mismatch": 5e-4,
    "contact_timeconst": (0.008, 0.012),
    "pose_noise": 0.005,
    "finger_bias": 5e-4,
    "finger_jitter": 5e-5,
    "obs_noise": (2e-4, 0.002),
}
INFO_KEYS = ("is_success", "dropped", "physics_warning", "angle_error", "time")
VALUE_KEYS = ("obs", "reward", "mocap", *INFO_KEYS)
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


def rollout(env_id: str, dr: bool, policy: str, seed: int = 3, gain: float = 1.0) -> dict:
    """One seeded episode to its end: the values of every step (observations, rewards, info
    values and finger commands) and the outcome (``termination``, ``steps``, ``terminated``,
    ``truncated``, ``is_success``). ``gain`` scales the policy's actions (1: unchanged), for
    the test that a change of behaviour is caught."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids
    from stable_support.envs import ScriptedPlanPolicy

    env = gym.make(
        env_id,
        domain_randomization=DOMAIN_RANDOMIZATION if dr else None,
        max_episode_steps=MAX_STEPS,
    )
    obs, _ = env.reset(seed=seed)
    actor = ScriptedPlanPolicy(env) if policy == "scripted" else None
    rng = np.random.default_rng(seed)
    out: dict[str, list] = {key: [] for key in VALUE_KEYS}
    out["obs"].append(_flat(obs))
    terminated = truncated = False
    info: dict = {}
    steps = 0
    while not (terminated or truncated):
        if actor is not None:
            action = actor(obs["observation"] if isinstance(obs, dict) else obs)
        else:
            action = rng.uniform(-0.3, 0.3, env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(gain * np.asarray(action))
        steps += 1
        if len(out["reward"]) < VALUE_STEPS:
            out["obs"].append(_flat(obs))
            out["reward"].append(reward)
            out["mocap"].append(env.unwrapped.data.mocap_pos.copy())
            for key in INFO_KEYS:
                out[key].append(info[key])
    env.close()
    values = {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}
    return values | {
        "termination": np.array(str(info["termination"])),
        "steps": np.array(steps),
        "terminated": np.array(bool(terminated)),
        "truncated": np.array(bool(truncated)),
        "final_success": np.array(bool(info["is_success"])),
    }


OUTCOME_KEYS = ("termination", "terminated", "truncated", "final_success")


def compare(got: dict, want: dict, name: str = "") -> list[str]:
    """What differs between two rollouts under the golden contract (module docstring): every
    outcome exactly, the end step within ``STEP_SLACK``, values within ``ATOL`` and ``RTOL``.
    An empty list means they agree."""
    problems = [
        f"{name}: {key} is {got[key]}, recorded {want[key]}"
        for key in OUTCOME_KEYS
        if got[key].item() != want[key].item()
    ]
    if abs(int(got["steps"]) - int(want["steps"])) > STEP_SLACK:
        problems.append(
            f"{name}: ended after {int(got['steps'])} steps, recorded {int(want['steps'])} "
            f"(slack {STEP_SLACK})"
        )
    for key in VALUE_KEYS:
        a, b = np.asarray(got[key]), np.asarray(want[key])
        if a.shape != b.shape:
            problems.append(f"{name}: {key} has shape {a.shape}, recorded {b.shape}")
            continue
        excess = np.where(a == b, 0.0, np.abs(a - b) - (ATOL + RTOL * np.abs(b)))
        if not (excess <= 0).all():
            j = np.unravel_index(int(np.argmax(np.nan_to_num(excess, nan=np.inf))), a.shape)
            problems.append(
                f"{name}: {key}[{', '.join(map(str, j))}] is {a[j]!r}, recorded {b[j]!r} "
                f"(tolerance {ATOL:g} + {RTOL:g} x |value|)"
            )
    return problems


def load(path: Path = GOLDEN) -> dict[str, dict]:
    """The recorded rollouts, by case name."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    return {
        case_name(*case): {
            k.split("/", 1)[1]: v for k, v in arrays.items() if k.startswith(case_name(*case) + "/")
        }
        for case in CASES
    }


def drift(a: dict[str, dict], b: dict[str, dict]) -> tuple[float, int, list[str]]:
    """The largest absolute value difference over the compared steps, the largest end-step
    difference, and the outcomes that differ between two recordings."""
    worst, steps, outcomes = 0.0, 0, []
    for name, want in b.items():
        got = a[name]
        for key in VALUE_KEYS:
            if got[key].shape == want[key].shape:
                worst = max(worst, float(np.abs(got[key] - want[key]).max(initial=0.0)))
            else:
                outcomes.append(f"{name}: {key} shape")
        steps = max(steps, abs(int(got["steps"]) - int(want["steps"])))
        outcomes += [f"{name}: {k}" for k in OUTCOME_KEYS if got[k].item() != want[k].item()]
    return worst, steps, outcomes


def record(path: Path = GOLDEN) -> Path:
    import mujoco

    arrays = {
        "mujoco_version": np.array(mujoco.__version__),
        "numpy_version": np.array(np.__version__),
    }
    for case in CASES:
        for key, value in rollout(*case).items():
            arrays[f"{case_name(*case)}/{key}"] = value
    np.savez_compressed(path, **arrays)
    return path


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "egl")
    if len(sys.argv) > 2 and sys.argv[1] == "--drift":
        worst, steps, outcomes = drift(load(Path(sys.argv[2])), load())
        print(
            f"largest value difference {worst:.3g}, end steps within {steps}, outcomes differ: {outcomes}"
        )
    else:
        print(f"wrote {record(Path(sys.argv[1]) if len(sys.argv) > 1 else GOLDEN)}")
