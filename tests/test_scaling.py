"""Sweeps on every engine give the same per-task results; a stopped sweep resumes; RLlib trains.

The Ray tests start a local instance with 2 CPUs and skip where Ray (the scale extra) is not
installed; the others need no Ray."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # scripts and clients run end to end

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
ROBUSTNESS = [str(SCRIPTS / "bench_robustness.py"), "--points", "nominal", "--baseline"]


def _run(args, cwd, check=True):
    res = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )
    if check:
        assert res.returncode == 0, res.stderr[-3000:]
    return res


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _sweep(tmp_path: Path, name: str, *extra: str) -> dict:
    results = tmp_path / f"{name}.jsonl"
    _run([*ROBUSTNESS, "--episodes", "2", "--results", str(results), *extra], tmp_path)
    lines = _lines(results)
    assert len(lines) == 4  # 2 seeds x (current, baseline)
    return {e["key"]: _outcome(e["result"]) for e in lines}


def _outcome(result: dict) -> dict:
    """Every value of a task's result but the measured cost of a policy call (us), which no
    two runs share."""
    return {k: v for k, v in result.items() if k != "policy_us"}


def test_serial_and_process_engines_give_identical_per_task_results(tmp_path):
    serial = _sweep(tmp_path, "serial", "--engine", "serial")
    process = _sweep(tmp_path, "process", "--engine", "process", "--workers", "2")
    assert serial == process
    assert all(r["success"] for r in serial.values())  # the nominal tasks succeed
    assert {r["seed"] for r in serial.values()} == {10_000, 10_001}


def test_serial_and_ray_engines_give_identical_per_task_results(tmp_path):
    pytest.importorskip("ray")
    serial = _sweep(tmp_path, "serial", "--engine", "serial")
    ray = _sweep(tmp_path, "ray", "--engine", "ray", "--workers", "2")
    assert serial == ray


def test_a_stopped_sweep_resumes_without_redoing_finished_tasks(tmp_path):
    results = tmp_path / "sweep.jsonl"
    args = [*ROBUSTNESS, "--episodes", "3", "--engine", "serial", "--results", str(results)]
    proc = subprocess.Popen(
        [sys.executable, *args], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if results.exists() and len(results.read_text().splitlines()) >= 2:
            break
        time.sleep(0.1)
    os.kill(proc.pid, signal.SIGKILL)  # as a crash or a lost machine: no clean-up
    proc.wait()
    before = _lines(results)
    assert 2 <= len(before) < 6
    # A crash can cut the last line short: the resumed sweep must skip it, not choke on it.
    with results.open("a") as f:
        f.write('{"key": "nominal=0.0/current/mocap/seed=')
    res = _run([*args, "--resume"], tmp_path)
    assert "nominal" in res.stdout
    after = [json.loads(line) for line in results.read_text().splitlines() if line.endswith("}")]
    keys = [e["key"] for e in after]
    assert len(keys) == 6 and len(set(keys)) == 6  # every task once: none was redone
    assert after[: len(before)] == before
    # The resumed results are those of an uninterrupted sweep.
    fresh = tmp_path / "fresh.jsonl"
    _run([*args[:-1], str(fresh)], tmp_path)
    assert {e["key"]: _outcome(e["result"]) for e in _lines(fresh)} == {
        e["key"]: _outcome(e["result"]) for e in after
    }


def test_bench_theory_engines_agree_and_stream(tmp_path):
    out = {}
    for engine in ("serial", "process"):
        results = tmp_path / f"{engine}.jsonl"
        json_out = tmp_path / f"{engine}.json"
        args = [
            str(SCRIPTS / "bench_theory.py"),
            "--foci",
            "3",
            "--radii",
            "0.5",
            "--timesteps",
            "1",
        ]
        args += ["--engine", engine, "--results", str(results), "--json", str(json_out)]
        _run(args, tmp_path)
        assert len(_lines(results)) == 3
        out[engine] = json.loads(json_out.read_text())
    assert out["serial"] == out["process"]
    cells = out["serial"]["0.5 mm, 1 ms"]
    assert sum(map(sum, cells["clear"])) + sum(map(sum, cells["near"])) == 3


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--resume"], "--resume: needs --results"),
        (["--results", "x.json"], "must end in .jsonl"),
        (["--results", "missing/x.jsonl"], "does not exist"),
        (["--ray-address", "auto"], "only with --engine ray"),
        (["--workers", "0"], "--workers: must be >= 1"),
    ],
)
def test_engine_arguments_are_checked_before_any_work(tmp_path, extra, message):
    res = _run([*ROBUSTNESS, "--episodes", "1", *extra], tmp_path, check=False)
    assert res.returncode == 2 and message in res.stderr


def test_existing_results_need_resume(tmp_path):
    (tmp_path / "done.jsonl").write_text("")
    res = _run([*ROBUSTNESS, "--results", "done.jsonl"], tmp_path, check=False)
    assert res.returncode == 2 and "pass --resume" in res.stderr


def test_engine_ray_without_ray_says_how_to_install_it(tmp_path):
    code = (
        "import runpy, sys; sys.modules['ray'] = None; "
        f"sys.argv = ['bench_theory.py', '--engine', 'ray']; "
        f"runpy.run_path({str(SCRIPTS / 'bench_theory.py')!r}, run_name='__main__')"
    )
    res = _run(["-c", code], tmp_path, check=False)
    assert res.returncode == 2
    assert 'pip install -e ".[scale]"' in res.stderr


def test_tiny_rllib_run_writes_its_evaluation(tmp_path):
    pytest.importorskip("ray.rllib")
    pytest.importorskip("torch")
    out = tmp_path / "rllib"
    args = [str(SCRIPTS / "train_rllib.py"), "--iterations", "1", "--env-runners", "1"]
    args += ["--num-cpus", "2", "--batch-size", "256", "--minibatch-size", "128", "--epochs", "1"]
    args += ["--eval-episodes", "1", "--curve-episodes", "1", "--out", str(out)]
    _run(args, tmp_path)
    data = json.loads((out / "evaluation.json").read_text())
    assert data["success_rate"] == data["ppo"]["success_rate"]
    assert data["total_timesteps"] >= 256 and data["cluster_cpus"] == 2.0
    assert data["scripted"]["success_rate"] == 1.0 and data["ppo"]["episodes"] == 1
    assert len(data["curve"]) == 1 and (out / "learning_curve.png").stat().st_size > 1000


def test_bench_scaling_tiny_measures_every_engine_ray_where_installed(tmp_path):
    out = tmp_path / "scaling.json"
    _run(
        [
            str(SCRIPTS / "bench_scaling.py"),
            "--episodes",
            "2",
            "--workers",
            "2",
            "--json",
            str(out),
        ],
        tmp_path,
    )
    data = json.loads(out.read_text())
    engines = {"serial", "process"} | ({"ray"} if _has("ray") else set())
    assert set(data["engines"]) == engines
    for name, r in data["engines"].items():
        assert r["same_results"] is True, name
        assert r["episodes_per_s"] == pytest.approx(2 / r["wall_s"])
    assert data["success_rate"] == 1.0 and data["serial_s_per_episode"] > 0


def _has(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


def test_bench_success_gives_the_same_tasks_serially_and_on_the_process_pool(tmp_path):
    rows = {}
    for engine in ("serial", "process"):
        results = tmp_path / f"{engine}.jsonl"
        args = [str(SCRIPTS / "bench_success.py"), "--random", "2", "--seed", "1", "--no-named"]
        args += ["--variants", "default", "open_loop", "--engine", engine]
        args += ["--workers", "2", "--results", str(results)]
        _run(args, tmp_path)
        rows[engine] = {e["key"]: e["result"] for e in _lines(results)}
        for r in rows[engine].values():
            r.pop("wall_s", None)  # the one field that is a time, not a result
    assert rows["serial"] == rows["process"] and len(rows["serial"]) == 4
    assert all(r["planned"] and r["success"] for r in rows["serial"].values())
    assert set(rows["serial"]) == {
        f"{v}/task={k}/seed={1 + k}" for v in ("default", "open_loop") for k in range(2)
    }


def test_ctrl_c_stops_a_process_pool_sweep_and_it_resumes(tmp_path):
    results = tmp_path / "sweep.jsonl"
    args = [*ROBUSTNESS, "--episodes", "3", "--engine", "process", "--workers", "2"]
    args += ["--results", str(results)]
    proc = subprocess.Popen(
        [sys.executable, *args],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    while proc.poll() is None and not (results.exists() and results.read_text().count("\n") >= 1):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    if proc.returncode != 0:  # stopped before the end (it may have finished first)
        assert b"KeyboardInterrupt" in err or proc.returncode == -signal.SIGINT
    _run([*args, "--resume"], tmp_path)
    keys = [e["key"] for e in _lines(results)]
    assert len(keys) == 6 and len(set(keys)) == 6
