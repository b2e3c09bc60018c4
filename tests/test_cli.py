import subprocess
import sys
from pathlib import Path

import pytest
from stable_support.app.cli import main


def test_regions_of_the_gap_triangle_lists_gaps(capsys):
    assert main(["regions", "--polygon", "triangle_gaps"]) == 0
    out = capsys.readouterr().out
    gaps = out.split("unsupportable orientations (deg): ")[1]
    assert "[210.9" in gaps


def test_vertices_on_the_command_line(capsys):
    assert main(["regions", "--polygon", "0,0 0.1,0 0.1,0.1 0,0.1"]) == 0
    assert "n=4" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv,match",
    [
        (["regions", "--polygon", "blob"], "unknown polygon 'blob'"),
        (["regions", "--polygon", "0,0 0.05,0 0.1,0 0,0.1"], "vertex 1 is collinear"),
        (["regions", "--finger-radius", "-1"], "--finger-radius"),
        (["nonsense"], "invalid choice"),
    ],
)
def test_bad_arguments_exit_2(argv, match, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


def test_console_script_runs(tmp_path):
    script = Path(sys.executable).with_name("stable-support")
    assert script.exists(), "the console script is installed beside the interpreter"
    res = subprocess.run(
        [str(script), "plan", "--start", "-45", "--goal", "180"],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    )
    assert "four_finger" in res.stdout and "hand-off" in res.stdout
    assert list(tmp_path.iterdir()) == []  # a planner command writes nothing


def test_planner_commands_load_neither_mujoco_nor_gymnasium():
    code = (
        "import sys\n"
        "from stable_support.app.cli import main\n"
        "main(['plan', '--goal', '90'])\n"
        "main(['regions', '--polygon', 'square'])\n"
        "print(sorted(m for m in ('mujoco', 'gymnasium') if m in sys.modules))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_export_xml_writes_a_loadable_model(tmp_path, capsys):
    import mujoco

    out = tmp_path / "model.xml"
    assert main(["export-xml", "--polygon", "hexagon", "--out", str(out), "--n-fingers", "3"]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nmocap == 3 and m.geom("finger0_tip").size[0] == 0.003
    assert "mujoco.viewer" in capsys.readouterr().out
