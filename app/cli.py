"""The ``stable-support`` command line (degrees on the command line, radians in the API).

    stable-support demo [--out DIR]             the default polygon's rotation: video, figures, summary
    stable-support plan --start -45 --goal 180  the plan as a table (or --json)
    stable-support regions [--out FIG.png]      regions table (and the regions figure)
    stable-support figures --out DIR            the four paper-style figures
    stable-support video --out X.mp4            a rendered rotation with the theory overlays
    stable-support export-xml --out model.xml   the generated MuJoCo model

Bad arguments exit with code 2 and a message that names the argument.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import time
from pathlib import Path

from stable_support.assets import DEFAULT_POLYGON, polygon_names
from stable_support.planner import (
    ConvexPolygon,
    InvalidPolygonError,
    NoPlanError,
    permissible_regions,
    plan_rotation,
    supportable_orientations,
    unsupportable_orientations,
)
from stable_support.planner.checks import check_output_dir, check_output_file
from stable_support.planner.output import atomic_output
from stable_support.planner.plan import STRATEGIES
from stable_support.planner.regions import BELOW

DEMO_START, DEMO_GOAL = -45.0, 180.0  # the paper's Fig. 12 rotation, degrees
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
MAX_FINGER_RADIUS_MM = 50.0  # the env's bound (0.05 m)
FPS_RANGE = (1.0, 240.0)
DEFAULT_MAX_TURNS = 2.0  # as the env's max_turns
DEFAULT_TIP_MM = 3.0  # every command, as the env's finger_radius (0: the paper's point contacts)
MIN_FINGER_RADIUS_MM = 0.1  # below this (but above 0) a radius is surely metres given as mm
FIGURE_PREFIX = "stable_support_"  # demo and figures name their files alike
SIGPIPE_EXIT = 141  # 128 + SIGPIPE: what a shell reports for a Unix tool whose reader left
INTERRUPT_EXIT = 130  # 128 + SIGINT
TERM_EXIT = 143  # 128 + SIGTERM
MAX_HELD_DEG = 720.0  # the model's held orientation: two turns either way
REPLACES = (
    " (existing files are replaced once the new ones are complete; an interrupted or "
    "failed run leaves them as they were)"
)


def _polygon_arg(text: str) -> ConvexPolygon:
    """A library name, or vertices as 'x0,y0 x1,y1 ...' in metres."""
    if text in polygon_names():
        return ConvexPolygon.from_name(text)
    if any(ch.isdigit() for ch in text):
        try:
            verts = [[float(c) for c in pt.split(",")] for pt in text.split()]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"cannot read vertices {text!r}: expected 'x0,y0 x1,y1 ...' in metres"
            ) from None
        try:
            return ConvexPolygon(verts)
        except InvalidPolygonError as exc:
            hint = (
                "; quote the vertex list so that it is one argument: --polygon '0,0 0.1,0 0,0.1'"
                if len(verts) < 3
                else ""
            )
            raise argparse.ArgumentTypeError(f"{exc}{hint}") from None
    raise argparse.ArgumentTypeError(
        f"unknown polygon {text!r}; use one of {', '.join(polygon_names())} or vertices as 'x0,y0 x1,y1 ...' in metres"
    )


def _size_arg(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT in pixels, e.g. 640x480, got {text!r}"
        ) from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"size must be between 16x16 and 4096x4096, got {text!r}")
    return w, h


def _deg(iv: tuple[float, float]) -> str:
    return f"({math.degrees(iv[0]):7.2f}, {math.degrees(iv[1]):7.2f})"


def format_regions(
    poly: ConvexPolygon, finger_radius: float = 0.0, include_boundaries: bool = False
) -> str:
    """A readable table of a polygon, its permissible regions and supportable orientations."""
    regions = permissible_regions(poly, finger_radius, include_boundaries)
    lines = [repr(poly), "vertices (body frame, m):"]
    lines += [f"  {j:2d}: ({x:+.4f}, {y:+.4f})" for j, (x, y) in enumerate(poly.vertices)]
    lines.append(f"radius of gyration rho: {poly.radius_of_gyration:.4f} m")
    lines.append("")
    lines.append(f"permissible regions (finger radius {finger_radius * 1000:.1f} mm):")
    lines.append(f"  {'edges':>8}  {'side':>5}  {'psi range (deg)':>20}  {'area (cm^2)':>11}")
    for r in regions:
        side = "below" if r.side == BELOW else "above"
        lines.append(
            f"  {str(r.edges):>8}  {side:>5}  {_deg(r.psi):>20}  {r.shape.area * 1e4:11.3f}"
        )
    sup = supportable_orientations(poly, finger_radius, include_boundaries, regions=regions)
    gaps = unsupportable_orientations(poly, finger_radius, include_boundaries, regions=regions)
    lines.append("")
    lines.append("supportable orientations (deg): " + ", ".join(_deg(iv) for iv in sup))
    ranges = [(a, b) for a, b in gaps if b - a > 1e-9]
    points = [a for a, b in gaps if b - a <= 1e-9]
    lines.append(
        "unsupportable ranges (deg): "
        + (
            ", ".join(f"[{math.degrees(a):.2f}, {math.degrees(b):.2f}]" for a, b in ranges)
            or "none"
        )
    )
    lines.append(
        "single unsupportable orientations (deg; passable with --include-boundaries): "
        + (", ".join(f"{math.degrees(a):.2f}" for a in points) or "none")
    )
    return "\n".join(lines)


def _plan(args: argparse.Namespace):
    return plan_rotation(
        args.polygon,
        math.radians(args.start),
        math.radians(args.goal),
        strategy=args.strategy,
        finger_radius=args.finger_radius / 1000.0,
        include_boundaries=args.include_boundaries,
        max_turns=args.max_turns,
    )


def _cmd_regions(args: argparse.Namespace) -> int:
    print(format_regions(args.polygon, args.finger_radius / 1000.0, args.include_boundaries))
    if args.out:
        from stable_support.app.figures import plot_regions, pyplot

        fig = plot_regions(args.polygon, args.finger_radius / 1000.0, args.include_boundaries)
        with atomic_output(args.out) as tmp:
            fig.savefig(tmp, dpi=110)
        pyplot().close(fig)
        print(f"wrote {args.out}")
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    plan = _plan(args)
    print(plan.to_json(indent=1) if args.json else plan.table())
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    from stable_support.app.figures import save_figures

    for path in save_figures(_plan(args), args.out, prefix=FIGURE_PREFIX):
        print(f"wrote {path}")
    return 0


def _video(args: argparse.Namespace, out: Path, progress: bool = True):
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids
    from stable_support.envs import ScriptedPlanPolicy
    from stable_support.envs.video import record_video

    radius = args.finger_radius / 1000.0
    env = gym.make(
        "StableSupport/Rotate-v0",
        polygon=args.polygon,
        start=math.radians(args.start),
        goal=math.radians(args.goal),
        strategy=args.strategy,
        finger_radius=radius,
        include_boundaries=args.include_boundaries,
        max_turns=args.max_turns,
        render_mode="rgb_array",
        width=args.size[0],
        height=args.size[1],
    )
    try:
        return record_video(
            env, ScriptedPlanPolicy(env), out, fps=args.fps, progress=progress
        ), env.unwrapped.plan
    finally:
        env.close()


def _summary(result, plan) -> str:
    info = result.info
    return "\n".join(
        [
            plan.table(),
            "",
            f"executed in MuJoCo: success={info['is_success']} dropped={info['dropped']} "
            f"final error {math.degrees(info['angle_error']):+.3f} deg after {info['time']:.2f} s",
            f"video: {result.path} ({result.frames} frames, {result.size[0]}x{result.size[1]}, {result.fps:.0f} fps)",
        ]
    )


def _cmd_video(args: argparse.Namespace) -> int:
    result, plan = _video(args, Path(args.out))
    print(_summary(result, plan))
    return 0 if result.info.get("is_success") else 1


def _cmd_demo(args: argparse.Namespace) -> int:
    from stable_support.app.figures import save_figures

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    print(format_regions(args.polygon, args.finger_radius / 1000.0, args.include_boundaries))
    print()
    result, plan = _video(args, out / "stable_support_demo.mp4")
    paths = save_figures(plan, out, prefix=FIGURE_PREFIX)
    print(_summary(result, plan))
    print("figures: " + ", ".join(str(p) for p in paths))
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 0 if result.info.get("is_success") else 1


def _cmd_export_xml(args: argparse.Namespace) -> int:
    from stable_support.envs.model import write_model_xml

    path = write_model_xml(
        args.polygon,
        args.out,
        held=math.radians(args.start),
        n_fingers=args.n_fingers,
        finger_radius=args.finger_radius / 1000.0,
    )
    print(
        f"wrote {path}, held at {args.start:g} deg (open it with: python -m mujoco.viewer "
        f"--mjcf={path})"
    )
    return 0


def _polygon_args(p: argparse.ArgumentParser, radius: float, boundaries: bool = True) -> None:
    p.add_argument(
        "--polygon",
        type=_polygon_arg,
        default=DEFAULT_POLYGON,
        help=f"library name ({', '.join(polygon_names())}) or 'x0,y0 x1,y1 ...' (m)",
    )
    p.add_argument(
        "--finger-radius",
        type=float,
        default=radius,
        help=f"tip radius in mm: 0 (the paper's point contacts) or {MIN_FINGER_RADIUS_MM:g} to "
        f"{MAX_FINGER_RADIUS_MM:g}; the default is the env's",
    )
    if boundaries:
        p.add_argument(
            "--include-boundaries",
            action="store_true",
            help="allow hand-offs through unstable boundaries (paper sec. 5)",
        )


def _task_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--start", type=float, default=DEMO_START, help="start orientation (deg)")
    p.add_argument(
        "--goal", type=float, default=DEMO_GOAL, help="goal orientation (deg, unwrapped)"
    )
    p.add_argument(
        "--max-turns",
        type=float,
        default=DEFAULT_MAX_TURNS,
        help="the longest rotation accepted, in turns of 360 deg",
    )
    p.add_argument(
        "--strategy",
        choices=list(STRATEGIES),
        default="four_finger",
        help="hand-off strategy: four fingers (sec. 4.1) or three keeping one contact (sec. 4.2)",
    )


def _render_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fps", type=float, default=25.0, help="video frame rate, 1 to 240")
    p.add_argument("--size", type=_size_arg, default="640x480", help="WIDTHxHEIGHT in pixels")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stable-support",
        description="Stably supported rotations of a planar polygon with two frictionless contacts "
        "(Abell & Erdmann), planned and executed in MuJoCo. Angles in degrees, the tip radius in "
        "mm, polygon vertices in metres.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    # Every option's help ends with its default.
    formatter = {"formatter_class": argparse.ArgumentDefaultsHelpFormatter}

    demo = sub.add_parser(
        "demo",
        help="the default polygon's Fig. 12-like rotation: video, figures and a summary",
        **formatter,
    )
    _polygon_args(demo, DEFAULT_TIP_MM)
    _task_args(demo)
    _render_args(demo)
    demo.add_argument(
        "--out", default=".", help="output directory; its video and figures are replaced" + REPLACES
    )
    demo.set_defaults(func=_cmd_demo)

    plan = sub.add_parser("plan", help="plan a rotation and print it", **formatter)
    _polygon_args(plan, DEFAULT_TIP_MM)
    _task_args(plan)
    plan.add_argument("--json", action="store_true", help="print the plan as JSON")
    plan.set_defaults(func=_cmd_plan)

    regions = sub.add_parser(
        "regions",
        help="table of a polygon's permissible regions (and a figure with --out)",
        **formatter,
    )
    _polygon_args(regions, DEFAULT_TIP_MM)
    regions.add_argument(
        "--out", help="also write the regions figure (.png, .pdf, .svg, .jpg)" + REPLACES
    )
    regions.set_defaults(func=_cmd_regions)

    figures = sub.add_parser(
        "figures",
        help=f"write the four paper-style figures for a rotation ({FIGURE_PREFIX}*.png)",
        **formatter,
    )
    _polygon_args(figures, DEFAULT_TIP_MM)
    _task_args(figures)
    figures.add_argument(
        "--out", default=".", help="output directory; its figures are replaced" + REPLACES
    )
    figures.set_defaults(func=_cmd_figures)

    video = sub.add_parser(
        "video", help="render a planned rotation executed in MuJoCo", **formatter
    )
    _polygon_args(video, DEFAULT_TIP_MM)
    _task_args(video)
    _render_args(video)
    video.add_argument("--out", default="stable_support.mp4", help="output .mp4 or .gif" + REPLACES)
    video.set_defaults(func=_cmd_video)

    export = sub.add_parser(
        "export-xml", help="write the generated MuJoCo model (MJCF) to a file", **formatter
    )
    _polygon_args(export, DEFAULT_TIP_MM, boundaries=False)
    export.add_argument(
        "--out", default="stable_support_model.xml", help="output .xml path" + REPLACES
    )
    export.add_argument("--n-fingers", type=int, default=4, help="number of fingers, 2 to 8")
    export.add_argument(
        "--start",
        type=float,
        default=DEMO_START,
        help="the orientation the model starts held at (deg)",
    )
    export.set_defaults(func=_cmd_export_xml)
    parser.subcommands = sub.choices  # type: ignore[attr-defined]
    return parser


def _validate(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Post-parse checks; each error prints the subcommand's usage and exits with code 2."""
    sub = parser.subcommands[args.command]  # type: ignore[attr-defined]
    r = args.finger_radius
    if not (math.isfinite(r) and 0 <= r <= MAX_FINGER_RADIUS_MM):
        sub.error(
            f"argument --finger-radius: must be a number in [0, {MAX_FINGER_RADIUS_MM:g}] (mm), got {r}"
        )
    if 0 < r < MIN_FINGER_RADIUS_MM:
        sub.error(
            f"argument --finger-radius: {r:g} mm is a {r * 1000:g} um tip, surely metres given "
            f"as mm: the radius is in mm (did you mean {r * 1000:g}?), 0 for point contacts or "
            f"{MIN_FINGER_RADIUS_MM:g} to {MAX_FINGER_RADIUS_MM:g}"
        )
    for name in ("start", "goal"):
        v = getattr(args, name, None)
        if v is not None and not math.isfinite(v):
            sub.error(f"argument --{name}: must be a finite number of degrees, got {v}")
    if args.command == "export-xml" and abs(args.start) > MAX_HELD_DEG:
        sub.error(
            f"argument --start: must be in [-{MAX_HELD_DEG:g}, {MAX_HELD_DEG:g}] deg, got {args.start:g}"
        )
    if getattr(args, "goal", None) is not None:
        turns = abs(args.goal - args.start) / 360.0
        if not (math.isfinite(args.max_turns) and 0 < args.max_turns <= 100):
            sub.error(f"argument --max-turns: must be in (0, 100], got {args.max_turns}")
        if turns > args.max_turns:
            sub.error(
                f"argument --goal: --goal - --start = {args.goal - args.start:g} deg "
                f"({turns:.3g} turns) exceeds --max-turns {args.max_turns:g} (angles are in degrees)"
            )
    fps = getattr(args, "fps", None)
    if fps is not None and not (FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        sub.error(
            f"argument --fps: must be in [{FPS_RANGE[0]:g}, {FPS_RANGE[1]:g}] frames/s, got {fps}"
        )
    if args.command in ("video", "demo", "export-xml") and r <= 0:
        sub.error("argument --finger-radius: the simulated tips need a radius > 0 (mm)")
    if args.command == "export-xml" and not 2 <= args.n_fingers <= 8:
        sub.error(f"argument --n-fingers: must be an integer in [2, 8], got {args.n_fingers}")
    suffixes = {"video": (".mp4", ".gif"), "regions": FIGURE_SUFFIXES, "export-xml": (".xml",)}
    if args.command in ("demo", "figures"):
        _check_out_dir(sub, Path(args.out))
    elif args.command in suffixes and args.out is not None:
        _check_out_file(sub, Path(args.out), suffixes[args.command])


def _check_out_dir(sub: argparse.ArgumentParser, out: Path) -> None:
    """An output directory: created if missing, but not an existing file."""
    try:
        check_output_dir("argument --out", out, parents=True)  # made with its parents
    except ValueError as exc:
        sub.error(str(exc))


def _check_out_file(sub: argparse.ArgumentParser, out: Path, suffixes: tuple[str, ...]) -> None:
    """An output file: a known type, in an existing directory, not a directory itself."""
    try:
        check_output_file("argument --out", out, suffixes)
    except ValueError as exc:
        sub.error(str(exc))


def _reader_left() -> int:
    """The reader of our output closed it (``stable-support plan --json | head -n 1``): stop
    quietly, as Unix tools do, with the status a shell gives one that SIGPIPE ended."""
    try:  # the rest of the output, flushed at exit, goes nowhere rather than failing again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # pragma: no cover - stdout without a file descriptor
        pass
    return SIGPIPE_EXIT


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (1 when no plan exists or the execution
    fails, 2 for bad arguments, which print the subcommand's usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _validate(parser, args)
    sub = parser.subcommands[args.command]  # type: ignore[attr-defined]
    try:
        with _terminate_as_exit():
            code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return code
    except BrokenPipeError:
        return _reader_left()
    except NoPlanError as exc:
        print(f"stable-support {args.command}: no plan: {exc}", file=sys.stderr)
        return 1
    except ValueError as exc:  # an argument the checks of the library refused
        sub.error(str(exc))
    except OSError as exc:
        print(f"stable-support {args.command}: cannot write the output: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"stable-support {args.command}: interrupted; nothing written", file=sys.stderr)
        return INTERRUPT_EXIT
    return 2  # pragma: no cover - sub.error exits


@contextlib.contextmanager
def _terminate_as_exit():
    """SIGTERM (a job scheduler's stop, ``kill``) raises ``SystemExit(143)`` while the command
    runs, as Ctrl-C raises ``KeyboardInterrupt``, so that the writers' clean-up runs: no
    partial file is left under the asked name (``stable_support.planner.output``). Outside the
    main thread, or where the signal cannot be set, the default stays."""
    try:
        previous = signal.signal(signal.SIGTERM, _exit_on_term)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _exit_on_term(signum, frame):
    raise SystemExit(TERM_EXIT)


if __name__ == "__main__":
    sys.exit(main())
