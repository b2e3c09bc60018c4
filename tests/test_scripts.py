"""Each benchmark script runs on a tiny configuration and writes its JSON (no timed assertions)."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def _run(args, tmp_path):
    res = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=tmp_path, timeout=600
    )
    assert res.returncode == 0, res.stderr
    return res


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
    assert [r["n"] for r in data["rows"]] == [4, 8]
    assert all(r["regions_ms"] > 0 and r["four_finger_ms"] > 0 for r in data["rows"])
    assert data["rows"][1]["regions"] > data["rows"][0]["regions"]
    assert "| 8 | 28 |" in res.stdout


def test_bench_planner_rejects_bad_sizes(tmp_path):
    res = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_planner.py"), "--sizes", "2"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "--sizes" in res.stderr
