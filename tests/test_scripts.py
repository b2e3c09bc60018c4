"""Each benchmark script runs on a tiny configuration and writes its JSON (no timed assertions)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import stable_support.envs

pytestmark = pytest.mark.slow  # scripts and clients run end to end

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def _run(args, tmp_path):
    res = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=tmp_path, timeout=600
    )
    assert res.returncode == 0, res.stderr
    return res


def _refused(args, tmp_path) -> str:
    """The stderr of a script that refuses its arguments (argparse's exit status 2)."""
    res = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=tmp_path, timeout=600
    )
    assert res.returncode == 2, res.stderr
    return res.stderr


def test_bench_planner_tiny(tmp_path):
    out = tmp_path / "planner.json"
    res = _run(
        [
            str(SCRIPTS / "bench_planner.py"),
            "--sizes",
            "4",
            "8",
            "--repeats",
            "1",
            "--json",
            str(out),
        ],
        tmp_path,
    )
    data = json.loads(out.read_text())
    assert set(data["families"]) == {"ellipse", "near-regular"}
    assert data["env_step_us"] > 0
    for family in data["families"].values():
        rows = family["rows"]
        assert [r["n"] for r in rows] == [4, 8]
        assert all(r["regions_ms"] > 0 and r["four_finger_ms"] > 0 for r in rows)
        assert rows[1]["regions"] > rows[0]["regions"]
    assert res.stdout.count("| 8 | 28 |") == 2  # a row per family
    assert "env steps" in res.stdout


def test_bench_planner_rejects_bad_sizes(tmp_path):
    res = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_planner.py"), "--sizes", "2"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "--sizes" in res.stderr


def test_bench_env_tiny(tmp_path):
    out = tmp_path / "env.json"
    _run(
        [
            str(SCRIPTS / "bench_env.py"),
            "--steps",
            "50",
            "--repeats",
            "1",
            "--frames",
            "3",
            "--timesteps",
            "0.004",
            "--rounds",
            "1",
            "--json",
            str(out),
        ],
        tmp_path,
    )
    data = json.loads(out.read_text())
    s = data["step"]
    assert s["timestep"] == 0.004 and s["frame_skip"] == 5 and 0 < s["ratio"] <= 1.5
    # Against Pusher-v5 in the same run: every id's throughput, Python and ratio, the reset,
    # and the memory per env.
    g = data["gymnasium"]
    assert set(g["rows"]) == {*stable_support.envs.ENV_IDS, "Pusher-v5"}
    assert g["rows"]["Pusher-v5"]["ratio"] == 1.0 and g["rows"]["Pusher-v5"]["python_ratio"] == 1.0
    for row in g["rows"].values():
        assert row["steps_per_s"] > 0 and 0 < row["python_us"] < 1e4
    assert g["random_reset_ms"] > 0 and g["step_us"] > 0
    assert set(g["memory_mb"]) == {"StableSupport/RotateRandom-v0", "Pusher-v5"}
    assert 0 < g["memory_mb"]["StableSupport/RotateRandom-v0"] < 100
    # The scripted policy timed call by call in its own rollout, against the steps it drove.
    pol = data["policy"]
    assert pol["rollout_steps"] == 50 and pol["rollout_episodes"] >= 1
    assert pol["policy_us"] > 0 and pol["rollout_step_us"] > 0 and pol["reset_ms"] > 0
    assert {r["num_envs"] for r in data["vector"]} == {1, 2, 4}
    assert [r["size"] for r in data["render"]] == ["640x480", "320x240"]
    assert all(r["render_fps"] > 0 for r in data["render"])
    # The reset breakdown: every part ran, and the parts (none inside another) fit the reset.
    b = data["breakdown"]
    assert set(b["parts"]) == {
        "polygon draws",
        "plan attempts",
        "trajectory",
        "model",
    }
    assert all(v["ms"] > 0 and v["calls"] >= 1 for v in b["parts"].values())
    assert sum(v["ms"] for v in b["parts"].values()) < b["reset_ms"]
    # MuJoCo's compile, timed inside the model part, and its fixed cost: an empty spec's.
    compile_ = b["within"]["MuJoCo's compile (in the model)"]
    assert compile_["calls"] >= 1 and 0 < compile_["ms"] < b["parts"]["model"]["ms"]
    assert 0 < b["compile_floor_ms"] < compile_["ms"] / compile_["calls"]
    # The planner's own parts, timed inside the plan attempts: each ran, and within them.
    plan_ms = b["parts"]["plan attempts"]["ms"]
    for label in (
        "the permissible regions (in the plan attempts)",
        "the supports' margins (the robust objective's)",
        "the segments' force ratios (the robust objective's)",
    ):
        assert b["within"][label]["calls"] >= 1 and 0 < b["within"][label]["ms"] < plan_ms
    # The Python around MuJoCo's step: a fraction of the step, each of its parts timed (one
    # round here, so a small part's figure may come out below zero).
    p = data["python"]
    assert 0 < p["python_us"] < s["env_step_us"] and p["command_substeps"] == 2
    assert set(p["parts_us"]) == {
        "command pieces (set points and mj_step calls)",
        "observation",
        "evaluation and reward terms",
        "info dict",
        "action check",
    }
    assert all(abs(v) < s["env_step_us"] for v in p["parts_us"].values())


def test_bench_success_tiny(tmp_path):
    out = tmp_path / "success.json"
    res = _run(
        [
            str(SCRIPTS / "bench_success.py"),
            "--random",
            "1",
            "--seed",
            "1",
            "--no-named",
            "--variants",
            "default",
            "no_tip_compensation",
            "--json",
            str(out),
            "--plots",
            str(tmp_path),
        ],
        tmp_path,
    )
    data = json.loads(out.read_text())
    assert set(data["summary"]) == {"default", "no_tip_compensation"}
    s = data["summary"]["default"]
    # The seeded random task is plannable, and the default execution succeeds on it.
    assert (s["tasks"], s["planned"], s["success"], s["dropped"]) == (1, 1, 1, 0)
    assert (tmp_path / "success_by_variant.png").exists()
    assert "| default |" in res.stdout


def test_bench_theory_tiny(tmp_path):
    out = tmp_path / "theory.json"
    _run(
        [str(SCRIPTS / "bench_theory.py"), "--foci", "6", "--radii", "3", "--json", str(out)],
        tmp_path,
    )
    data = json.loads(out.read_text())
    assert set(data) == {"3 mm, 1 ms", "3 mm, 4 ms"}  # the same foci at each timestep
    for case in data.values():
        clear, near = np.array(case["clear"]), np.array(case["near"])
        assert clear.sum() + near.sum() == 6
        # Rows: the theory's verdict (stable, unstable); columns: MuJoCo's (held, lost). Away
        # from the constraint boundaries the two agree on every focus drawn (4, both verdicts).
        assert clear[0, 1] == 0 and clear[1, 0] == 0
        assert clear[0, 0] >= 1 and clear[1, 1] >= 1 and np.trace(clear) >= 4


def test_bench_theory_three_contacts_tiny(tmp_path):
    """``--three``: the same confusion cells for random three-contact supports; MuJoCo holds
    each support the theory calls stable clear of a boundary."""
    out = tmp_path / "three.json"
    res = _run(
        [str(SCRIPTS / "bench_theory.py"), "--three", "--foci", "12", "--radii", "3"]
        + ["--timesteps", "1", "--json", str(out)],
        tmp_path,
    )
    assert "three-contact supports" in res.stdout
    (case,) = json.loads(out.read_text()).values()
    clear, near = np.array(case["clear"]), np.array(case["near"])
    assert clear.sum() + near.sum() == 12
    assert clear[0, 0] >= 1 and clear[0, 1] == 0  # stable: all held
    assert clear[1].sum() >= 1  # some drawn with a force that would have to pull


def test_scripts_have_help():
    for script in ("bench_planner.py", "bench_env.py", "bench_success.py", "bench_theory.py"):
        res = subprocess.run(
            [sys.executable, str(SCRIPTS / script), "--help"], capture_output=True, text=True
        )
        assert res.returncode == 0 and "usage" in res.stdout


def test_train_ppo_tiny_run_writes_its_evaluation(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "ppo"
    _run(
        [
            str(SCRIPTS / "train_ppo.py"),
            "--total-timesteps",
            "256",
            "--n-envs",
            "2",
            "--eval-episodes",
            "2",
            "--no-video",
            "--out",
            str(out),
        ],
        tmp_path,
    )
    data = json.loads((out / "evaluation.json").read_text())
    assert data["success_rate"] == data["ppo"]["success_rate"]
    assert data["scripted"]["success_rate"] == 1.0  # the planner's own rotation succeeds
    for who in ("ppo", "scripted", "random"):
        assert data[who]["episodes"] == 2
        assert {
            "success_rate",
            "mean_final_error_deg",
            "median_final_error_deg",
            "drop_rate",
            "mean_episode_length",
        } <= set(data[who])
    assert data["scripted"]["success_rate"] == 1.0
    assert (out / "model.zip").exists() and (out / "progress.csv").exists()


def test_train_bc_tiny_run_writes_its_evaluation(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "bc"
    _run(
        [
            str(SCRIPTS / "train_bc.py"),
            "--episodes",
            "2",
            "--epochs",
            "4",
            "--dagger-iters",
            "1",
            "--dagger-episodes",
            "1",
            "--eval-episodes",
            "1",
            "--finetune-timesteps",
            "256",
            "--n-envs",
            "2",
            "--no-eval-perturbation",
            "--out",
            str(out),
        ],
        tmp_path,
    )
    data = json.loads((out / "evaluation.json").read_text())
    # The last stage trained (PPO fine-tuning) is the agent the top level reports.
    assert data["agent"] == "bc_ppo" and data["success_rate"] == data["bc_ppo"]["success_rate"]
    assert data["finetune_timesteps"] == 256 and (out / "bc_ppo_model.zip").exists()
    # 4 epochs of cloning, then 1 DAgger round of 4 // 4 epochs on the grown data set.
    assert data["transitions"] > 100 and len(data["bc_loss"]) == 5
    assert data["bc_loss"][3] < data["bc_loss"][0]
    assert {"bc", "dagger", "scripted"} <= set(data)
    assert data["scripted"]["success_rate"] == 1.0


def test_train_bc_residual_tiny_run(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "residual"
    args = [
        "--residual",
        "--residual-timesteps",
        "256",
        "--n-envs",
        "2",
        "--eval-episodes",
        "1",
        "--out",
        str(out),
    ]
    _run([str(SCRIPTS / "train_bc.py"), *args], tmp_path)
    data = json.loads((out / "evaluation.json").read_text())
    assert data["residual_timesteps"] == 256 and data["residual"]["episodes"] == 1
    assert (out / "residual_model.zip").exists() and (out / "learning_curve.png").exists()


def test_bench_robustness_tiny(tmp_path):
    _run(
        [
            str(SCRIPTS / "bench_robustness.py"),
            "--episodes",
            "2",
            "--points",
            "nominal",
            "finger_bias",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
            "--plots",
            str(tmp_path),
        ],
        tmp_path,
    )
    data = json.loads((tmp_path / "robustness.json").read_text())
    names = [p["name"] for p in data["points"]]
    assert names == ["nominal"] + ["finger_bias"] * 4
    nominal = data["points"][0]
    # Both seeded tasks succeed without perturbation; the baseline ran on the same seeds.
    assert nominal["current"]["success_rate"] == 1.0 and nominal["current"]["failed_seeds"] == []
    assert nominal["baseline"]["episodes"] == 2
    assert nominal["current"]["max_force_ratio"] <= 8.0
    assert (tmp_path / "robustness.png").stat().st_size > 10_000


def test_bench_robustness_counts_the_draws_each_margin_accepts(tmp_path):
    """--acceptance resets RotateRandom-v0 over the seeds at each margin and counts the tasks
    its sampler tried: a stricter margin accepts a subset of what a looser one does on the
    same seeded draws, so it tries at least as many; and the counts are the env's own."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401

    out = tmp_path / "acceptance.json"
    res = _run(
        [
            str(SCRIPTS / "bench_robustness.py"),
            "--acceptance",
            "0",
            "0.003",
            "--episodes",
            "4",
            "--json",
            str(out),
        ],
        tmp_path,
    )
    data = json.loads(out.read_text())
    loose, strict = data["margins"]
    assert (loose["min_margin"], strict["min_margin"]) == (0.0, 0.003)
    assert loose["accepted"] == strict["accepted"] == 4
    assert 4 <= loose["tries"] <= strict["tries"]
    assert sum(loose["per_seed"]) == loose["tries"] and sum(strict["per_seed"]) == strict["tries"]
    assert all(a <= b for a, b in zip(loose["per_seed"], strict["per_seed"], strict=True))
    assert strict["other_task"] == sum(
        a != b for a, b in zip(loose["per_seed"], strict["per_seed"], strict=True)
    )
    env = gym.make("StableSupport/RotateRandom-v0", min_margin=0.003)
    for seed in range(10_000, 10_004):
        env.reset(seed=seed)
    assert env.unwrapped.task.tries == strict["tries"]
    assert f"| 3 | 4 | {strict['tries']} |" in res.stdout
    bad = _refused([str(SCRIPTS / "bench_robustness.py"), "--acceptance", "0.5"], tmp_path)
    assert "margins must be in [0, 0.02] m" in bad
    out = tmp_path / "margin.json"
    _run(
        [
            str(SCRIPTS / "bench_robustness.py"),
            *("--episodes", "2", "--points", "nominal", "--no-baseline", "--workers", "1"),
            *("--min-margin", "0.004", "--json", str(out)),
        ],
        tmp_path,
    )
    data = json.loads(out.read_text())
    assert data["min_margin"] == 0.004 and data["points"][0]["current"]["success_rate"] == 1.0
    wrong = _refused(
        [str(SCRIPTS / "bench_robustness.py"), "--env-id", "direct", "--min-margin", "0.003"],
        tmp_path,
    )
    assert "RotateRandom-v0's only" in wrong


def test_bench_robustness_at_another_timestep(tmp_path):
    """``--timestep`` runs every episode at that MuJoCo timestep (dt kept), and is bounded."""
    out = tmp_path / "r.json"
    args = ["--episodes", "1", "--points", "nominal", "--no-baseline", "--workers", "1"]
    _run(
        [str(SCRIPTS / "bench_robustness.py"), *args, "--timestep", "0.002", "--json", str(out)],
        tmp_path,
    )
    data = json.loads(out.read_text())
    assert data["timestep"] == 0.002
    assert data["points"][0]["current"]["timesteps"] == [0.002]  # what the env ran
    assert data["points"][0]["current"]["success_rate"] == 1.0
    bad = _refused([str(SCRIPTS / "bench_robustness.py"), "--timestep", "0.02"], tmp_path)
    assert "--timestep: must be in (0, 0.01] s" in bad


def test_bench_robustness_on_tasks_given_directly(tmp_path):
    """``--env-id direct`` gives Rotate-v0 a random polygon and rotation per seed; the tasks
    the env refuses are counted as offered, not as failures, and the same seeds give the same
    tasks (``direct_task``)."""
    _run(
        [
            str(SCRIPTS / "bench_robustness.py"),
            "--env-id",
            "direct",
            "--episodes",
            "4",
            "--points",
            "nominal",
            "--no-baseline",
            "--engine",
            "serial",
            "--out",
            str(tmp_path),
        ],
        tmp_path,
    )
    data = json.loads((tmp_path / "robustness.json").read_text())
    cur = data["points"][0]["current"]
    assert cur["offered"] == 4 and 1 <= cur["episodes"] <= 4
    assert cur["success_rate"] == 1.0
    sys.path.insert(0, str(SCRIPTS))
    from bench_robustness import direct_task

    a, b = direct_task(10_001), direct_task(10_001)
    assert a == b and math.radians(45) <= abs(a["goal"] - a["start"]) <= math.radians(180)


def test_recorded_commands_name_no_output_path():
    """A recorded command leaves out where copies of the results went (``--json``, ``--out``,
    ``--results``): the section reproduces without them, and no private path is published."""
    sys.path.insert(0, str(SCRIPTS))
    from _common import command

    got = command(
        "bench_env.py", ["--record", "--json", "/tmp/a.json", "--plots", "docs/img", "--out=/x"]
    )
    assert got == "python scripts/bench_env.py --record --plots docs/img"
