"""The comparison table of docs/agents.md, from the evaluation.json files the training scripts wrote.

    python scripts/agents_table.py runs/ppo_single runs/dagger_single runs/residual_single

Each agent's row comes from the run that trained it; the scripted plan and the random agent
are evaluated on the same seeds in every run (the first run's numbers are shown).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

LABELS = {
    "random": "random agent",
    "scripted": "scripted plan (ScriptedPlanPolicy, closed loop)",
    "ppo": "PPO from scratch",
    "bc": "behaviour cloning",
    "dagger": "behaviour cloning + DAgger",
    "bc_ppo": "behaviour cloning + PPO fine-tuning",
    "residual": "residual PPO on the scripted plan",
}


def row(name: str, r: dict, budget: str) -> str:
    return (
        f"| {LABELS.get(name, name)} | {budget} | {100 * r['success_rate']:.0f} % | {100 * r['drop_rate']:.0f} % | "
        f"{r['mean_final_error_deg']:.2f} | {r['median_final_error_deg']:.2f} | {r['mean_episode_length']:.0f} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="directories holding evaluation.json")
    args = parser.parse_args(argv)
    lines = [
        "| agent | training budget | success | drops | mean final error (deg) | median final error (deg) | episode length (steps) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    baselines_done = False
    for run in args.runs:
        path = run / "evaluation.json"
        if not path.exists():
            parser.error(f"{path} does not exist; run the training script with --out {run}")
        data = json.loads(path.read_text())
        if not baselines_done:
            for name in ("random", "scripted"):
                if name in data:
                    lines.append(row(name, data[name], "-"))
            baselines_done = True
        for name in ("ppo", "bc", "dagger", "bc_ppo", "residual"):
            if name not in data or (name == "bc" and "dagger" in data):
                continue  # a DAgger run's plain-BC stage repeats the BC run
            if name == "ppo":
                budget = f"{data['total_timesteps']:,} env steps"
            elif name == "bc":
                budget = (
                    f"{data['transitions']:,} expert transitions"
                    if "dagger" not in data
                    else "40 expert episodes"
                )
            elif name == "dagger":
                budget = (
                    f"{data['dagger_iters']} rounds, {data['transitions']:,} labelled transitions"
                )
            elif name == "bc_ppo":
                budget = f"BC + {data['finetune_timesteps']:,} env steps"
            else:
                budget = f"{data['residual_timesteps']:,} env steps"
            lines.append(row(name, data[name], budget))
    seeds = json.loads((args.runs[0] / "evaluation.json").read_text())["eval_seeds"]
    lines += [
        "",
        f"Evaluation seeds: {seeds[0]} to {seeds[-1]} ({len(seeds)} episodes, deterministic actions).",
    ]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
