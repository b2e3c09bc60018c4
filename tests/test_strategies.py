"""The strategy registry: every strategy name dispatches through it, each with its traits; no
layer compares strategy names to choose code."""

import math
import re
from pathlib import Path

import gymnasium as gym
import pytest
import stable_support.envs  # noqa: F401
from stable_support.planner import ConvexPolygon, plan_rotation
from stable_support.planner.plan import STRATEGIES, STRATEGY_TRAITS, strategy_for_fingers
from stable_support.planner.strategies import STRATEGY_REGISTRY, get_strategy

ROOT = Path(__file__).resolve().parent.parent


def test_the_registry_holds_every_strategy_with_its_traits():
    assert tuple(STRATEGY_REGISTRY) == STRATEGIES == ("four_finger", "three_finger")
    for name, s in STRATEGY_REGISTRY.items():
        assert s.name == name
        assert (s.n_fingers, s.kept_contacts, s.monotone) == tuple(STRATEGY_TRAITS[name])
    assert STRATEGY_REGISTRY["four_finger"].n_fingers == 4
    assert STRATEGY_REGISTRY["three_finger"].kept_contacts == 1


@pytest.mark.parametrize("name", STRATEGIES)
def test_each_strategy_plans_and_its_envs_have_its_fingers(name):
    poly = ConvexPolygon.from_name("fig12_body")
    plan = plan_rotation(poly, -math.pi / 4, math.pi, strategy=name, finger_radius=0.003)
    assert plan.strategy == name
    kept = {seg.hand_off for seg in plan.segments[1:]}
    assert kept == {name}
    env = gym.make("StableSupport/Rotate-v0", strategy=name)
    assert env.unwrapped.n_fingers == STRATEGY_REGISTRY[name].n_fingers
    env.close()


def test_an_unknown_strategy_is_refused_naming_the_registered_ones():
    with pytest.raises(ValueError, match="strategy must be one of 'four_finger', 'three_finger'"):
        get_strategy("five_finger")
    with pytest.raises(ValueError, match="strategy must be one of"):
        plan_rotation(ConvexPolygon.from_name("square"), 0.0, 1.0, strategy="five_finger")


@pytest.mark.parametrize(
    "n,want", [(2, "three_finger"), (3, "three_finger"), (4, "four_finger"), (8, "four_finger")]
)
def test_a_hand_runs_the_strategy_its_fingers_allow(n, want):
    assert strategy_for_fingers(n) == want


def test_no_layer_chooses_code_by_comparing_strategy_names():
    """Strategy names are compared nowhere (hand-off kinds, which share the names, are)."""
    pattern = re.compile(
        r"""(==|!=)\s*["'](four|three)_finger["']|["'](four|three)_finger["']\s*(==|!=|if)"""
    )
    hits = []
    for folder in ("planner", "envs", "app"):
        for path in (ROOT / folder).glob("*.py"):
            for k, line in enumerate(path.read_text().splitlines(), 1):
                if pattern.search(line) and "hand_off" not in line:
                    hits.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert hits == []
