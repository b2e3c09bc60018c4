"""Static data: the base MuJoCo scene and the named polygon library (JSON files in polygons/)."""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

__all__ = ["load_polygon_vertices", "polygon_info", "polygon_names", "scene_path"]

DEFAULT_POLYGON = "fig12_body"


@cache
def _library() -> dict[str, dict]:
    lib = {}
    for entry in resources.files(__package__).joinpath("polygons").iterdir():
        if entry.name.endswith(".json"):
            data = json.loads(entry.read_text())
            lib[entry.name[: -len(".json")]] = data
    return lib


def polygon_names() -> list[str]:
    """Names of the library's polygons, sorted."""
    return sorted(_library())


def polygon_info(name: str) -> dict:
    """The JSON record of a named polygon: ``vertices`` (m), ``description``."""
    lib = _library()
    if name not in lib:
        raise ValueError(
            f"Polygon {name!r} not found. Available polygons: {', '.join(sorted(lib))}"
        )
    return dict(lib[name])


def load_polygon_vertices(name: str) -> list[list[float]]:
    """The vertices (m) of a named polygon, as stored (the polygon class validates them)."""
    return [list(v) for v in polygon_info(name)["vertices"]]


def scene_path() -> str:
    """Path of the base scene MJCF (floor, lights, camera, materials)."""
    return str(resources.files(__package__).joinpath("scene.xml"))
