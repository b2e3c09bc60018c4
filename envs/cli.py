"""The ``stable-support`` command line (degrees on the command line, radians in the API)."""

from __future__ import annotations

import argparse
import math
import sys

from stable_support.assets import DEFAULT_POLYGON, polygon_names
from stable_support.planner import (
    ConvexPolygon,
    InvalidPolygonError,
    permissible_regions,
    supportable_orientations,
    unsupportable_orientations,
)
from stable_support.planner.regions import BELOW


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
            raise argparse.ArgumentTypeError(str(exc)) from None
    raise argparse.ArgumentTypeError(
        f"unknown polygon {text!r}; use one of {', '.join(polygon_names())} "
        "or vertices as 'x0,y0 x1,y1 ...' in metres"
    )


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
    lines.append(
        "unsupportable orientations (deg): "
        + (", ".join(f"[{math.degrees(a):.2f}, {math.degrees(b):.2f}]" for a, b in gaps) or "none")
    )
    return "\n".join(lines)


def _cmd_demo(args: argparse.Namespace) -> int:
    print(format_regions(args.polygon, args.finger_radius / 1000.0, args.include_boundaries))
    return 0


def _cmd_regions(args: argparse.Namespace) -> int:
    print(format_regions(args.polygon, args.finger_radius / 1000.0, args.include_boundaries))
    return 0


def _cmd_export_xml(args: argparse.Namespace) -> int:
    from stable_support.envs.model import write_model_xml

    path = write_model_xml(
        args.polygon, args.out, n_fingers=args.n_fingers, finger_radius=args.finger_radius / 1000.0
    )
    print(f"wrote {path} (open it with: python -m mujoco.viewer --mjcf={path})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stable-support",
        description="Stably supported rotations of a planar polygon with two frictionless contacts.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--polygon",
            type=_polygon_arg,
            default=DEFAULT_POLYGON,
            help=f"library name ({', '.join(polygon_names())}) or 'x0,y0 x1,y1 ...' (m); "
            f"default {DEFAULT_POLYGON}",
        )
        p.add_argument(
            "--finger-radius", type=float, default=0.0, help="tip radius in mm (default 0)"
        )
        p.add_argument(
            "--include-boundaries",
            action="store_true",
            help="keep the unstable equilibrium boundaries (paper sec. 5)",
        )

    demo = sub.add_parser("demo", help="the default polygon's regions and supportable orientations")
    common(demo)
    demo.set_defaults(func=_cmd_demo)
    regions = sub.add_parser("regions", help="table of a polygon's permissible regions")
    common(regions)
    regions.set_defaults(func=_cmd_regions)
    export = sub.add_parser("export-xml", help="write the generated MuJoCo model (MJCF) to a file")
    common(export)
    export.add_argument(
        "--out", default="stable_support_model.xml", help="output path (default %(default)s)"
    )
    export.add_argument("--n-fingers", type=int, default=4, help="number of fingers (default 4)")
    export.set_defaults(func=_cmd_export_xml, finger_radius=3.0)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not math.isfinite(args.finger_radius) or args.finger_radius < 0:
        parser.error(
            f"argument --finger-radius: must be a number >= 0 (mm), got {args.finger_radius}"
        )
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
