import subprocess
import sys
from pathlib import Path

import pytest
from stable_support.app.cli import main


def test_regions_of_the_gap_triangle_lists_ranges_and_single_gaps_apart(capsys):
    assert main(["regions", "--polygon", "triangle_gaps", "--finger-radius", "0"]) == 0
    out = capsys.readouterr().out
    ranges = out.split("unsupportable ranges (deg): ")[1].splitlines()[0]
    points = out.split("single unsupportable orientations (deg")[1].splitlines()[0]
    assert ranges.startswith("[210.94, 228.87], [353.57, 360.00]")
    assert "164.05" in points and "164.05" not in ranges
    assert "below" in out and "above" in out  # sides print as words


def test_every_command_defaults_to_the_envs_tip_radius():
    import stable_support.envs  # noqa: F401
    from stable_support.app.cli import build_parser
    from stable_support.envs import RotateConfig

    parser = build_parser()
    defaults = {name: sub.get_default("finger_radius") for name, sub in parser.subcommands.items()}
    assert set(defaults) == {"demo", "plan", "regions", "figures", "video", "export-xml"}
    assert set(defaults.values()) == {RotateConfig().finger_radius * 1000}


def test_an_unquoted_vertex_list_says_to_quote_it(capsys):
    with pytest.raises(SystemExit):
        main(["regions", "--polygon", "0,0", "1,0", "0,1"])
    err = capsys.readouterr().err
    assert "at least 3 vertices, got 1" in err and "quote the vertex list" in err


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


def test_a_closed_pipe_ends_quietly():
    """``stable-support plan --json | head -n 1``: the reader leaves before the plan is
    written; the command stops without a traceback or usage text, with SIGPIPE's status."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "stable_support.app.cli", "plan", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # the reader is gone before anything is written
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert err == ""


def test_the_json_side_is_a_word_and_old_signs_still_load(capsys):
    import json

    from stable_support.planner import Plan

    assert main(["plan", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    sides = [seg["side"] for seg in d["segments"]]
    assert set(sides) <= {"below", "above"} and sides[0] == "below"
    plan = Plan.from_dict(d)
    for seg in d["segments"]:  # as written before 0.1: the sign of eq. 12
        seg["side"] = 1 if seg["side"] == "below" else -1
    assert Plan.from_dict(d) == plan
    d["segments"][0]["side"] = "beside"
    with pytest.raises(ValueError, match="field 'side' must be 'below' or 'above'"):
        Plan.from_dict(d)


@pytest.mark.parametrize("radius", ["0.003", "0.05", "0.09"])
def test_a_tip_radius_surely_given_in_metres_is_refused(capsys, radius):
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--finger-radius", radius])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "surely metres given as mm" in err and f"did you mean {float(radius) * 1000:g}" in err


def test_every_option_shows_its_default_in_help():
    import argparse

    from stable_support.app.cli import build_parser

    for name, sub in build_parser().subcommands.items():
        text = sub.format_help()
        for action in sub._actions:
            if action.default in (None, argparse.SUPPRESS) or not action.option_strings:
                continue
            assert f"(default: {action.default})" in " ".join(text.split()), (name, action.dest)
    assert "(default: fig12_body)" in build_parser().subcommands["plan"].format_help()


def test_export_xml_takes_no_planner_option(capsys):
    with pytest.raises(SystemExit):
        main(["export-xml", "--include-boundaries"])
    assert "unrecognized arguments: --include-boundaries" in capsys.readouterr().err


def test_train_bc_help_gives_every_option_a_help_and_its_default():
    root = Path(__file__).resolve().parent.parent
    res = subprocess.run(
        [sys.executable, str(root / "scripts" / "train_bc.py"), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0
    options = " ".join(res.stdout.split("options:")[1].split())
    import re

    names = re.findall(r"(?:^| )(--[a-z-]+)(?: [A-Z_{][^ ]*)?(?=,| )", options)
    flags = sorted({n for n in names if not n.startswith("--no-")} - {"--help"})
    assert len(flags) >= 20
    for flag in flags:
        chunk = options.split(flag, 1)[1]
        following = [f for f in flags if f != flag and f in chunk]
        text = chunk.split(min(following, key=chunk.index))[0] if following else chunk
        assert "(default:" in text, f"{flag} shows no default"
