"""The recorded golden rollouts replay bit for bit (tests/golden/rollouts.py records them)."""

import mujoco
import numpy as np
import pytest
from golden.rollouts import CASES, GOLDEN, case_name, rollout


@pytest.fixture(scope="module")
def golden():
    return np.load(GOLDEN)


@pytest.mark.parametrize("case", CASES, ids=[case_name(*c) for c in CASES])
def test_golden_rollout_replays(golden, case):
    name = case_name(*case)
    got = rollout(*case)
    assert len(got["reward"]) > 10  # the episode ran long enough to mean something
    exact = str(golden["mujoco_version"]) == mujoco.__version__
    for key, value in got.items():
        want = golden[f"{name}/{key}"]
        if exact:
            np.testing.assert_array_equal(value, want, err_msg=f"{name}/{key}")
        else:  # another MuJoCo build may round differently; the behaviour must still agree
            np.testing.assert_allclose(value, want, rtol=1e-6, atol=1e-9, err_msg=f"{name}/{key}")


def test_golden_plans_replay_bit_for_bit():
    """Plans, margins and force ratios of 96 seeded planning tasks equal the recorded ones
    exactly (JSON keeps every float's bits), refusals included."""
    import json

    from golden.plans import GOLDEN_PLANS, plans

    want = json.loads(GOLDEN_PLANS.read_text())
    got = json.loads(json.dumps(plans()))
    assert sum(isinstance(p, list) for p in want) > 50  # most tasks have a plan
    assert len(got) == len(want)
    for j, (g, w) in enumerate(zip(got, want, strict=True)):
        assert g == w, f"task {j // 2} (bound {'8' if j % 2 else 'None'}) differs"
