"""The comparison tables of docs/agents.md, from the evaluation.json files the training scripts wrote.

    python scripts/agents_table.py runs/dagger_handoff runs/ppo_single ... [--img docs/img] [--record]

One table per task (in the order the runs first name it). Each learned agent's row comes from
the run that trained it, with the exact command of that run; the scripted plan and the random
agent are evaluated on the same seeds in every run (the first run of each task is shown).
Success under the realistic perturbation set is given beside the scripted plan's on the same
seeds, where the run measured it. ``--img`` copies each run's learning curve to
``agents_<run directory name>.png`` there and links it; ``--record`` replaces the tables in
docs/agents.md (between its ``<!-- agents table -->`` markers).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from stable_support.planner.output import write_text_atomic

LABELS = {
    "random": "random agent",
    "scripted": "scripted plan (ScriptedPlanPolicy, closed loop)",
    "ppo": "PPO from scratch",
    "bc": "behaviour cloning",
    "dagger": "behaviour cloning + DAgger",
    "bc_ppo": "behaviour cloning + PPO fine-tuning",
    "residual": "residual PPO on the scripted plan",
}
TASK_TITLES = {
    "single_pair": "Single segment: fig12_body from -45 to 0 deg, one edge pair (Rotate-v0, 300 steps)",
    "handoff": "Hand-offs: fig12_body from -45 to 180 deg, the full Fig. 12 rotation (Rotate-v0, 1200 steps)",
    "random": "Random polygons: RotateRandom-v0, 3 to 8 vertices, 45 to 90 deg (600 steps)",
}
DOCS = Path(__file__).resolve().parent.parent / "docs"
BEGIN, END = "<!-- agents table -->", "<!-- /agents table -->"
HEAD = (
    "| agent | observation | training budget | success | drops | median final error (deg) "
    "| success, realistic perturbations (scripted plan) | curve | command |\n"
    "|---|---|---|---:|---:|---:|---:|---|---|"
)


def budget(name: str, data: dict) -> str:
    text = _budget(name, data)
    if name in ("bc", "dagger") and data.get("train_perturbation") == "realistic":
        text += "; expert and DAgger episodes under the realistic set"
    return text


def _budget(name: str, data: dict) -> str:
    if name == "ppo":
        extra = [data.get("reward_type", "progress") + " reward"]
        if data.get("normalize"):
            extra.append("normalised observations")
        return f"{data['total_timesteps']:,} env steps ({', '.join(extra)})"
    if name == "bc":
        return f"{data.get('bc_transitions', data['transitions']):,} expert transitions"
    if name == "dagger":
        return (
            f"{data['dagger_iters']} rounds, {data['env_steps']:,} env steps, "
            f"{data['train_seconds'] / 60:.1f} min"
        )
    if name == "bc_ppo":
        return f"BC + {data['finetune_timesteps']:,} env steps"
    if name == "residual":
        return f"{data['residual_timesteps']:,} env steps"
    return "-"


def row(name: str, data: dict, curve: str, command: str) -> str:
    r = data[name]
    realistic = "-"
    if f"{name}_realistic" in data and "scripted_realistic" in data:
        realistic = (
            f"{100 * data[f'{name}_realistic']['success_rate']:.0f} % "
            f"({100 * data['scripted_realistic']['success_rate']:.0f} %)"
        )
    observation = "-"
    if name not in ("random", "scripted"):
        observation = "env + plan reference" if data.get("plan_reference") else "env"
    return (
        f"| {LABELS.get(name, name)} | {observation} | {budget(name, data)} "
        f"| {100 * r['success_rate']:.0f} % | {100 * r['drop_rate']:.0f} % "
        f"| {r['median_final_error_deg']:.2f} | {realistic} | {curve} | {command} |"
    )


def tables(runs: list[Path], img: Path | None) -> str:
    by_task: dict[str, list[str]] = {}
    seeds: dict[str, list[int]] = {}
    for run in runs:
        path = run / "evaluation.json"
        if not path.exists():
            raise FileNotFoundError(
                f"{path} does not exist; run the training script with --out {run}"
            )
        data = json.loads(path.read_text())
        task = data["task"]
        lines = by_task.setdefault(task, [])
        if task not in seeds:
            seeds[task] = data["eval_seeds"]
            for name in ("random", "scripted"):
                if name in data:
                    lines.append(row(name, data, "-", "-"))
        elif data["eval_seeds"] != seeds[task]:
            raise ValueError(f"{run} was evaluated on other seeds than the first {task} run")
        curve = "-"
        if img is not None and (run / "learning_curve.png").exists():
            img.mkdir(parents=True, exist_ok=True)
            target = img / f"agents_{run.name}.png"
            shutil.copyfile(run / "learning_curve.png", target)
            curve = f"[curve](img/{target.name})"
        command = f"`{data['command']}`" if "command" in data else "-"
        agent = data.get("agent") or next(
            n for n in ("ppo", "bc_ppo", "residual", "dagger", "bc") if n in data
        )
        names = [agent]
        if agent == "dagger" and "bc" in data:
            names = ["bc", "dagger"]  # the run's cloning stage is its own row
        for name in names:
            lines.append(row(name, data, curve, command))
    out = []
    for task, lines in by_task.items():
        s = seeds[task]
        out += [
            f"### {TASK_TITLES.get(task, task)}",
            "",
            HEAD,
            *lines,
            "",
            f"Evaluation seeds {s[0]} to {s[-1]} ({len(s)} episodes, deterministic actions).",
            "",
        ]
    return "\n".join(out).rstrip() + "\n"


def record(text: str) -> Path:
    path = DOCS / "agents.md"
    doc = path.read_text()
    if BEGIN not in doc or END not in doc:
        raise ValueError(f"{path} has no {BEGIN} ... {END} markers to replace")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    write_text_atomic(path, f"{head}{BEGIN}\n{text}{END}{tail}")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="directories holding evaluation.json")
    parser.add_argument("--img", type=Path, help="copy the learning curves here (docs/img)")
    parser.add_argument(
        "--record", action="store_true", help="write the tables into docs/agents.md"
    )
    args = parser.parse_args(argv)
    try:
        text = tables(args.runs, args.img)
    except (FileNotFoundError, ValueError) as exc:
        parser.error(str(exc))
    print(text)
    if args.record:
        print(f"wrote {record(text)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
