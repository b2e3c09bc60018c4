"""Where the sweep scripts run their tasks: in this process, on the local cores, or on Ray.

    --engine serial|process|ray   (default process: the local cores)
    --workers N                   (process, and a local Ray instance: default the core count)
    --ray-address ADDRESS         (ray: "auto" joins the running cluster; none starts a local one)
    --results FILE.jsonl          (each task's result, appended as it finishes)
    --resume                      (skip the tasks FILE.jsonl already holds)

A sweep is a list of ``(key, job)``: ``key`` a unique string naming the task, ``job`` the
arguments of a module-level function that computes the task's result from the job alone (its
own seed, never shared state), so that every engine gives the same results. The results come
back in the order of the list whatever order the tasks finish in. With ``--results`` each
finished task is written at once as one JSON line ``{"key": ..., "result": ...}`` (flushed),
so a sweep that crashes or is stopped loses only the tasks in flight, and ``--resume`` runs only
the rest; a last line cut short by a crash is ignored. Ray lives in the ``scale`` extra.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

ENGINES = ("serial", "process", "ray")
RAY_MISSING = (
    '--engine ray needs Ray, which the scale extra installs: pip install -e ".[scale]" '
    "(or pip install 'ray[default]')"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The engine options every sweep script takes."""
    group = parser.add_argument_group("engine")
    group.add_argument(
        "--engine",
        choices=ENGINES,
        default="process",
        help="serial (this process), process (the local cores, default) or ray",
    )
    group.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="processes (process engine) or CPUs of a local Ray instance (default: the cores)",
    )
    group.add_argument(
        "--ray-address",
        default=None,
        help='Ray cluster to join ("auto": the running one; default: start a local instance)',
    )
    group.add_argument(
        "--results", type=Path, help="append each task's result to this JSON-lines file"
    )
    group.add_argument(
        "--resume", action="store_true", help="skip the tasks --results already holds"
    )


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse what cannot run, before any work: exit 2 naming the argument."""
    if args.workers < 1:
        parser.error("argument --workers: must be >= 1")
    if args.resume and args.results is None:
        parser.error("argument --resume: needs --results FILE.jsonl to resume from")
    if args.results is not None:
        if args.results.suffix != ".jsonl":
            parser.error(f"argument --results: must end in .jsonl, got {str(args.results)!r}")
        if not args.results.parent.is_dir():
            parser.error(
                f"argument --results: directory {str(args.results.parent)!r} does not exist"
            )
        if args.results.exists() and not args.resume:
            parser.error(
                f"argument --results: {str(args.results)!r} exists; pass --resume to continue "
                "that sweep, or name another file"
            )
    if args.ray_address is not None and args.engine != "ray":
        parser.error("argument --ray-address: only with --engine ray")
    if args.engine == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            parser.error(RAY_MISSING)


def read_results(path: Path | None) -> dict[str, Any]:
    """The results a JSON-lines file holds, by key (a last line cut short is skipped)."""
    done: dict[str, Any] = {}
    if path is None or not path.exists():
        return done
    for line in path.read_text().splitlines():
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            continue  # the line a crash cut short
        done[entry["key"]] = entry["result"]
    return done


class _Stream:
    """Appends finished results to the JSON-lines file (one flushed line each)."""

    def __init__(self, path: Path | None):
        self.file = None
        if path is not None:
            # A line cut short by a crash must not run into the next one.
            tail = path.read_bytes()[-1:] if path.exists() else b"\n"
            self.file = path.open("a")
            if tail not in (b"\n", b""):
                self.file.write("\n")

    def write(self, key: str, result: Any) -> None:
        if self.file is not None:
            self.file.write(json.dumps({"key": key, "result": result}) + "\n")
            self.file.flush()

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


def run(
    fn: Callable[[Any], Any],
    tasks: Sequence[tuple[str, Any]],
    args: argparse.Namespace,
    desc: str = "tasks",
) -> list[Any]:
    """``fn(job)`` for every ``(key, job)`` of ``tasks`` on ``args.engine``; the results in the
    order of ``tasks``. ``fn`` must be a module-level function (the process engine pickles it)."""
    from tqdm import tqdm

    keys = [k for k, _ in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("task keys must be unique")
    done = read_results(args.results) if args.resume else {}
    todo = [(k, job) for k, job in tasks if k not in done]
    stream = _Stream(args.results)
    bar = tqdm(
        total=len(tasks),
        initial=len(tasks) - len(todo),
        desc=desc,
        unit="task",
        file=sys.stderr,
        mininterval=1.0,
    )
    results = dict(done)

    def finished(key: str, result: Any) -> None:
        results[key] = result
        stream.write(key, result)
        bar.update(1)

    try:
        if args.engine == "serial" or not todo:
            for key, job in todo:
                finished(key, fn(job))
        elif args.engine == "process":
            _run_processes(fn, todo, args.workers, finished)
        else:
            _run_ray(fn, todo, args, finished)
    finally:
        bar.close()
        stream.close()
    return [results[k] for k in keys]


def _run_processes(fn, todo, workers: int, finished) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)))
    try:
        futures = {pool.submit(fn, job): key for key, job in todo}
        for future in as_completed(futures):
            finished(futures[future], future.result())
    except BaseException:
        # Stopped (Ctrl-C) or a task failed: drop the queued tasks instead of running them all
        # before exiting; what finished is in the results file already.
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _run_ray(fn, todo, args, finished) -> None:
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError(RAY_MISSING) from exc

    started = False
    if not ray.is_initialized():
        if args.ray_address is None:
            ray.init(num_cpus=args.workers, include_dashboard=False, logging_level="ERROR")
        else:
            ray.init(address=args.ray_address, logging_level="ERROR")
        started = True
    try:
        remote = ray.remote(num_cpus=1)(fn)
        pending = {remote.remote(job): key for key, job in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                finished(pending.pop(ref), ray.get(ref))
    finally:
        if started:
            ray.shutdown()
