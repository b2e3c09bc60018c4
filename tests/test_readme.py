"""Every python block of the README runs as it stands, saved as a file and run as a script
in an empty directory (as a user pasting it would)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 3


@pytest.mark.slow
@pytest.mark.parametrize("j", range(len(BLOCKS)))
def test_readme_block_runs_as_a_script(tmp_path, j):
    script = tmp_path / "snippet.py"
    script.write_text(BLOCKS[j])
    res = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=240
    )
    assert res.returncode == 0, f"README block {j} failed:\n{BLOCKS[j]}\n{res.stderr[-2000:]}"
    assert res.stdout.strip(), f"README block {j} printed nothing"  # each shows a result
