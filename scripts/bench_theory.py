"""Does MuJoCo confirm the theory's stable / unstable verdict? A confusion matrix on random foci.

    python scripts/bench_theory.py [--foci 200] [--seed 0] [--radii 0.5 5] [--timesteps 1 4] [--json out.json] [--record]
    python scripts/bench_theory.py --three [...]

For random convex polygons (3-8 vertices, 6-12 cm) and random edge pairs, foci are drawn in
the body frame and kept where an equilibrium exists with both contacts on their edges (at least
1 mm from the edge ends) and a contact-force sum under 10 weights. The theory's verdict is
``is_stable_support`` (eq. 16 for edge lines offset by the tip radius); MuJoCo's is
``hold_test``: tips fixed at the eq. 17 contacts, a 0.05 rad/s kick, 5 s, held if the body stays
within 3 deg and 1 cm, at each MuJoCo timestep of ``--timesteps`` (ms; the contacts' time
constant 2 ms or twice the step): the same foci at each. Foci near a boundary (``|r / r_max - 1| < 0.15`` on the stability circle,
within 5 deg of the equilibrium cone's edge) are reported apart: near them an unstable
equilibrium diverges too slowly for a finite simulation to call. Each focus is drawn from its
own seed, ``(--seed, k)``, so ``--engine serial|process|ray`` give the same matrix; ``--results
FILE.jsonl`` and ``--resume`` as in scripts/_engines.py.

``--three`` asks the same of three-contact supports (``stable_support.planner.three``): three
distinct edges of a random polygon, a random orientation and random contact positions on the
edges, forces from the three equilibrium equations (at most 10 weights in all); the theory
calls the support stable where every force is positive, MuJoCo's verdict is
``hold_test_three`` (the same kick, 3 s). Supports whose smallest force is within 5 % of the
weight of 0 are reported apart.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import stable_support.envs  # noqa: F401 - first: it chooses the headless GL backend before mujoco loads

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _engines as engines  # noqa: E402
from _common import check_outputs, finish, header  # noqa: E402

MARKER = "## Theory against physics: stability verdicts on random foci"
THREE_MARKER = "## Theory against physics: three-contact supports"


def draw_focus(rng, radius):
    """A random (polygon, edges, focus, near_boundary) with a feasible equilibrium."""
    from stable_support.planner import equilibrium_orientation, random_convex_polygon
    from stable_support.planner.regions import gravity_direction, pair_geometry

    while True:
        poly = random_convex_polygon(rng)
        pairs = poly.independent_pairs()
        edges = pairs[int(rng.integers(len(pairs)))]
        geom = pair_geometry(poly, edges, radius)
        c = rng.uniform(-1.0, 1.0, 2) * poly.circumradius
        psi = equilibrium_orientation(poly, edges, c)
        if psi is None or np.hypot(*c) < 1e-3:
            continue
        t = geom.tangents @ c
        if not ((t > geom.extents[:, 0] + 1e-3) & (t < geom.extents[:, 1] - 1e-3)).all():
            continue
        if geom.force_ratio(psi) > 10:
            continue
        g = gravity_direction(psi)
        r = float(c @ g)
        r_max = 0.5 * float(geom.virtual_vertex @ g)
        near_cone = math.degrees(min(psi - geom.psi_lo, geom.psi_lo + geom.psi_span - psi)) < 5.0
        near_circle = r > 0 and abs(r / r_max - 1.0) < 0.15
        return poly, edges, c, psi, near_cone or near_circle


def verdict(job: tuple) -> dict:
    """One focus, from its own seed: ``(seed, k, tip radius in mm, timestep in ms)`` draws the
    k-th focus (``numpy.random.default_rng((seed, k))``) and returns both verdicts."""
    from stable_support.envs.validation import hold_test
    from stable_support.planner import is_stable_support

    seed, k, radius_mm, step_ms = job
    radius = radius_mm / 1000.0
    poly, edges, c, psi, near = draw_focus(np.random.default_rng((seed, k)), radius)
    theory = bool(is_stable_support(poly, edges, c, finger_radius=radius))
    held = hold_test(poly, edges, c, finger_radius=radius, psi=psi, timestep=step_ms / 1000.0)
    sim = bool(held.held)
    return {"near": bool(near), "theory": theory, "sim": sim}


def draw_three(rng, radius):
    """A random (polygon, ``ThreeContactHold``, near_boundary): three distinct edges of a
    random polygon, an orientation uniform on the circle and contact positions uniform on the
    edges (1 mm plus the tip radius from their ends), kept where the normal lines are not
    concurrent and the forces sum to at most 10 weights. Near a boundary: the smallest force
    within ``MIN_FORCE`` (5 % of the weight) of 0, where the contact may open or not."""
    from stable_support.planner.three import MIN_FORCE, random_three_contact

    poly, hold = random_three_contact(rng, edge_margin=1e-3 + radius, max_force_ratio=10.0)
    return poly, hold, abs(hold.margin) < MIN_FORCE


def verdict_three(job: tuple) -> dict:
    """``verdict`` of the k-th random three-contact support (``draw_three``): the theory's
    (every force positive) and MuJoCo's (``hold_test_three``)."""
    from stable_support.envs.validation import hold_test_three

    seed, k, radius_mm, step_ms = job
    radius = radius_mm / 1000.0
    poly, hold, near = draw_three(np.random.default_rng((seed, k)), radius)
    held = hold_test_three(poly, hold, finger_radius=radius, timestep=step_ms / 1000.0)
    return {"near": bool(near), "theory": hold.margin > 0, "sim": bool(held.held)}


def run(n: int, seed: int, radii_mm: list[float], args, steps_ms=(1.0,), three=False) -> dict:
    """Per tip radius and timestep (``"R mm, T ms"``): the confusion cells, clear of and near
    a boundary, of random foci (two contacts) or, with ``three``, random three-contact
    supports."""
    cases = [(r, t) for r in radii_mm for t in steps_ms]
    tasks = [
        (
            f"{radius_mm:g}mm/seed={seed}/{'three' if three else 'focus'}={k}"
            + ("" if step_ms == 1.0 else f"/timestep={step_ms:g}ms"),
            (seed, k, radius_mm, step_ms),
        )
        for radius_mm, step_ms in cases
        for k in range(n)
    ]
    job = verdict_three if three else verdict
    verdicts = iter(engines.run(job, tasks, args, desc="supports" if three else "foci"))
    out = {}
    for radius_mm, step_ms in cases:
        cells = {"clear": np.zeros((2, 2), int), "near": np.zeros((2, 2), int)}
        for _ in range(n):
            v = next(verdicts)
            cells["near" if v["near"] else "clear"][int(not v["theory"]), int(not v["sim"])] += 1
        out[f"{radius_mm:g} mm, {step_ms:g} ms"] = {k: v.tolist() for k, v in cells.items()}
    return out


def markdown(result: dict, argv, three: bool = False) -> str:
    marker = THREE_MARKER if three else MARKER
    what = "supports" if three else "foci"
    lines = header(marker[3:], "bench_theory.py", argv, "mujoco", "shapely") + [
        "Rows: the theory's verdict; columns: MuJoCo's. Agreement = (stable-held + unstable-lost) / all.",
        "",
        f"| tips, MuJoCo timestep | {what} | theory stable: held / lost | theory unstable: held / lost | stable held | unstable lost | agreement |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for radius, cells in result.items():
        for kind in ("clear", "near"):
            (sh, sl), (uh, ul) = cells[kind]
            total = sh + sl + uh + ul
            if not total:
                continue
            rate = lambda a, b: f"{100 * a / (a + b):.1f} %" if a + b else "-"  # noqa: E731
            lines.append(
                f"| {radius} | {'clear of' if kind == 'clear' else 'near'} a boundary ({total}) | {sh} / {sl} | {uh} / {ul} | {rate(sh, sl)} | {rate(ul, uh)} | "
                f"**{100 * (sh + ul) / total:.1f} %** |"
            )
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--foci", type=int, default=200, help="foci per tip radius (default 200)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--radii", type=float, nargs="+", default=[0.5, 5.0], help="tip radii in mm (default 0.5 5)"
    )
    parser.add_argument(
        "--timesteps",
        type=float,
        nargs="+",
        default=[1.0, 4.0],
        help="MuJoCo timesteps in ms (default 1 4: the weld and servo fingers' and the mocap "
        "fingers' defaults)",
    )
    parser.add_argument(
        "--three",
        action="store_true",
        help="three-contact supports instead of the paper's pairs (planner.three; --foci "
        "counts supports)",
    )
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument(
        "--record", action="store_true", help="write the table into docs/benchmarks.md"
    )
    engines.add_arguments(parser)
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    engines.check_arguments(parser, args)
    if args.foci < 1:
        parser.error("argument --foci: must be >= 1")
    if any(not (0 < r <= 20) for r in args.radii):
        parser.error("argument --radii: tip radii must be in (0, 20] mm")
    if any(not (0 < t <= 10) for t in args.timesteps):
        parser.error("argument --timesteps: timesteps must be in (0, 10] ms")
    result = run(args.foci, args.seed, args.radii, args, args.timesteps, args.three)
    table = markdown(result, argv, args.three)
    return finish(table, result, args, THREE_MARKER if args.three else MARKER)


if __name__ == "__main__":
    sys.exit(main())
