"""Shared helpers of the benchmark scripts: machine description and docs/benchmarks.md."""

from __future__ import annotations

import os
import platform
import shlex
import sys
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"


def versions(*names: str) -> str:
    out = []
    for n in names:
        try:
            out.append(f"{n} {version(n)}")
        except PackageNotFoundError:
            out.append(f"{n} (not installed)")
    return ", ".join(out)


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def command(script: str, argv: list[str] | None) -> str:
    args = sys.argv[1:] if argv is None else argv
    return (
        "python scripts/" + script + (" " + " ".join(shlex.quote(a) for a in args) if args else "")
    )


def header(title: str, script: str, argv: list[str] | None, *packages: str) -> list[str]:
    return [
        f"## {title}",
        "",
        f"Command: `{command(script, argv)}`  ",
        f"Machine: {machine()}; {versions(*packages)}",
        "",
    ]


def record(section: str, marker: str) -> Path:
    """Replace the section that starts with ``marker`` in docs/benchmarks.md (or append it)."""
    DOCS.mkdir(exist_ok=True)
    path = DOCS / "benchmarks.md"
    text = path.read_text() if path.exists() else "# Benchmarks\n"
    start = text.find(marker)
    if start >= 0:
        nxt = text.find("\n## ", start + len(marker))
        text = (
            text[:start].rstrip()
            + "\n\n"
            + section.strip()
            + "\n"
            + ("" if nxt < 0 else text[nxt:])
        )
    else:
        text = text.rstrip() + "\n\n" + section.strip() + "\n"
    path.write_text(text)
    return path


def best_time(fn, repeats: int) -> float:
    """The shortest of ``repeats`` wall times of ``fn()`` (s)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
