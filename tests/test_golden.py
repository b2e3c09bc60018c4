"""The recorded golden rollouts and plans replay under the cross-machine contract: outcomes
and plan structure exactly, values within measured tolerances (``tests/golden/rollouts.py`` and
``tests/golden/plans.py`` state the tolerances and the measurements behind them). Bit for bit
is the contract within one machine (``test_env.py::test_same_seed_same_rollout``), not across
machines: numpy's kernels and MuJoCo's releases round differently.

The contract is itself tested: it passes recordings whose numbers moved by a few ulps, and
fails a rollout whose policy acts 0.1 % differently, one started from another seed's noise, a
different termination, and a plan with one segment's side changed."""

import json

import numpy as np
import pytest
from golden import plans as golden_plans
from golden import rollouts as golden_rollouts
from golden.rollouts import CASES, case_name, rollout

pytestmark = pytest.mark.portability


@pytest.fixture(scope="module")
def recorded():
    return golden_rollouts.load()


@pytest.fixture(scope="module")
def recorded_plans():
    return json.loads(golden_plans.GOLDEN_PLANS.read_text())


@pytest.mark.parametrize("case", CASES, ids=[case_name(*c) for c in CASES])
def test_golden_rollout_replays(recorded, case):
    name = case_name(*case)
    want = recorded[name]
    got = rollout(*case)
    assert int(want["steps"]) > 10  # the episode ran long enough to mean something
    assert golden_rollouts.compare(got, want, name) == []


def test_the_rollouts_cover_success_and_drops(recorded):
    ends = sorted({str(r["termination"]) for r in recorded.values()})
    assert ends == ["dropped", "success"]
    assert all(r["final_success"] for n, r in recorded.items() if n.endswith("scripted"))


def _ulps(value: np.ndarray, n: int) -> np.ndarray:
    """``value`` moved by ``n`` units in the last place, away from zero."""
    out = np.asarray(value, dtype=np.float64)
    for _ in range(n):
        out = np.nextafter(out, np.copysign(np.inf, out))
    return out


def test_the_rollout_contract_passes_last_bit_differences(recorded):
    for name, want in recorded.items():
        got = {k: (_ulps(v, 4) if k in golden_rollouts.VALUE_KEYS else v) for k, v in want.items()}
        assert any((got[k] != want[k]).any() for k in ("obs", "reward"))
        assert golden_rollouts.compare(got, want, name) == []
        # An end a step off (a threshold crossed one control period sooner) is the same end.
        assert golden_rollouts.compare(got | {"steps": want["steps"] + 1}, want, name) == []


@pytest.mark.parametrize("change", [{"gain": 0.999}, {"seed": 4}])
def test_the_rollout_contract_fails_a_change_of_behaviour(recorded, change):
    """A 0.1 % change of every action, or another seed's start, breaks every case."""
    for case in CASES[:4]:
        name = case_name(*case)
        problems = golden_rollouts.compare(rollout(*case, **change), recorded[name], name)
        assert problems, f"{name} with {change} passed the golden contract"


def test_the_rollout_contract_fails_another_outcome(recorded):
    name = case_name(*CASES[0])
    want = recorded[name]
    for key, value in [
        ("termination", np.array("dropped")),
        ("final_success", np.array(False)),
        ("truncated", np.array(True)),
        ("steps", want["steps"] + golden_rollouts.STEP_SLACK + 1),
    ]:
        problems = golden_rollouts.compare(want | {key: value}, want, name)
        assert len(problems) == 1 and (key in problems[0] or "ended after" in problems[0])


def test_golden_plans_replay(recorded_plans):
    """Plans, margins and force ratios of 96 seeded planning tasks agree with the recorded
    ones: every structure and refusal exactly, every number within the stated tolerance."""
    got = json.loads(json.dumps(golden_plans.plans()))
    assert sum(isinstance(p, list) for p in recorded_plans) > 50  # most tasks have a plan
    assert sum(isinstance(p, str) for p in recorded_plans) > 5  # and some are refused
    assert golden_plans.compare(got, recorded_plans) == []


def _edit_numbers(plan: list, n: int) -> list:
    d, margins, ratios = json.loads(json.dumps(plan))
    for seg in d["segments"]:
        seg["focus_start"] = [float(_ulps(x, n)) for x in seg["focus_start"]]
        seg["psi_end"] = float(_ulps(seg["psi_end"], n))
    return [d, [float(_ulps(m, n)) for m in margins], ratios]


def test_the_plan_contract_passes_last_bit_differences_and_fails_real_ones(recorded_plans):
    j = next(j for j, p in enumerate(recorded_plans) if isinstance(p, list))
    plan = recorded_plans[j]
    moved = list(recorded_plans)
    moved[j] = _edit_numbers(plan, 4)
    assert moved[j] != plan
    assert golden_plans.compare(moved, recorded_plans) == []

    flipped = json.loads(json.dumps(plan))
    seg = flipped[0]["segments"][-1]
    seg["side"] = "above" if seg["side"] == "below" else "below"
    changed = list(recorded_plans)
    changed[j] = flipped
    assert "structure" in " ".join(golden_plans.compare(changed, recorded_plans))

    focus = json.loads(json.dumps(plan))
    focus[0]["segments"][0]["focus_end"][0] += 1e-6  # a focus 1 um away
    changed[j] = focus
    assert golden_plans.compare(changed, recorded_plans) != []

    k = next(k for k, p in enumerate(recorded_plans) if isinstance(p, str))
    refused = list(recorded_plans)
    refused[k] = recorded_plans[k].replace("unsupportable", "unreachable", 1)
    assert golden_plans.compare(refused, recorded_plans) != []
