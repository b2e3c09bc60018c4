"""The MuJoCo model: a convex polygon prism in the vertical plane and mocap point fingers.

Built with ``mujoco.MjSpec`` on the base scene ``assets/scene.xml`` (floor, lights, camera
looking along +y, materials). Planner ``(x, y)`` is world ``(x, z)``; the object moves in the
plane y = 0.

* Body ``object`` sits at the world origin with its frame at the polygon's centroid. Joints
  ``object_x`` and ``object_z`` (slide) and ``object_theta`` (hinge about (0, -1, 0), so theta is
  counter-clockwise as the default camera sees it): their qpos are the COM's world x, z and the
  orientation theta. The polygon is extruded into a prism mesh of ``thickness`` along y; mass and
  inertia about the hinge are set from ``ConvexPolygon`` (the mesh carries none).
* Fingers ``finger0`` ... are mocap bodies (the commands). Three ways to make their tips touch
  the object:

  - ``finger_mode="mocap"``: the sphere tip geom sits on the mocap body itself.
  - ``finger_mode="weld"``: the tip is a dynamic body (``tip0`` ...) of ``WELD_TIP_MASS``
    (0.1 kg, gravity compensated) on slide joints in the plane, held to its mocap body by a
    ``connect`` equality, as MuJoCo's documentation recommends, since contacts with a mocap
    body lack its velocity. That matters most for friction: MuJoCo's contact solver gives a
    mocap body no velocity, so a mocap tip's friction brakes the object against the world
    rather than against the tip. A mocap plate moving at 0.2 m/s under a box (mu = 1) for
    0.5 s leaves the box where it was; a welded plate carries it 0.19 m. Friction therefore
    needs weld or servo tips (``EnvConfig`` refuses ``finger_friction`` on mocap ones). The
    equality's stiffness scales with the tip's mass (about ``m / timeconst^2``): a 0.01 kg
    tip gave about 2500 N/m, Fig. 12's squeeze of 14.8 times the weight pushed it back by
    millimetres and the closed loop dropped that task in 10 of 10 episodes; at 0.1 kg it
    held all 10, and 100 RotateRandom-v0 tasks under fingertip friction mu = 0.2 succeeded
    on 90 % where mocap tips managed 46 % (0.05 and 0.2 kg measured alike).

  - ``finger_mode="servo"``: the tip is a body on slide joints driven by position actuators
    (``finger{j}_x``, ``finger{j}_z``) of stiffness ``SERVO_STIFFNESS`` (2e4 N/m per axis) with
    critically damped joint damping: a finger servo of finite stiffness, so that a servo error
    or a calibration offset presses the object with a force of k times it rather than with the
    contact's own, far stiffer response. 3000 N/m was tried first: under the default task's
    squeeze (14.8 times the weight) the tips gave way by 2 mm and the wedged object slipped
    through them.

  ``"mocap"`` stays the default by measurement on 200 seeded RotateRandom-v0 tasks with the
  closed-loop executor (``scripts/bench_robustness.py --finger-mode servo``, see
  docs/benchmarks.md): without perturbation mocap tips succeeded on 100 % with a median
  largest lag behind the plan of 0.72 deg, servo tips on 97.5 % with 0.78 deg; under the
  realistic perturbation set mocap 84.5 %, servo 81.0 %. The finger commands move smoothly
  within each control period (``command_substeps``), which takes the blows out of stiff mocap
  tips that a servo's compliance would otherwise have to absorb. Welded and servo tips sit
  behind their set points by load over stiffness, so the scripted policy feeds its command
  law the hand's own set points on them (``stable_support.envs.command.SetpointFeedback``);
  with that, servo tips succeed on 100 % and 98.5 % of the same tasks (mocap 99.0 %) and hold
  Rotate-v0's squeeze of 14.8 times the weight (docs/benchmarks.md).

  ``"mocap"`` and ``"weld"`` (then with 0.01 kg tips) were measured on the default polygon's
  -45 to 180 deg rotation at 0.4 rad/s with the open-loop trajectory (1 ms steps, the contact
  softness below): plain mocap tips kept the orientation within 0.85 deg of the plan, welded
  tips within 2.4 deg, since the connect equality adds its own compliance and lag between
  command and tip; plain tips also move exactly where commanded and cost less per step.
  ``"mocap"`` is the default for frictionless tips, the paper's model; ``"weld"`` is the
  finger for friction (``scripts/bench_success.py --finger-mode weld``).
* Contacts are frictionless (condim 1 on the object and the tips; a pair takes the larger
  condim) unless ``DomainRandomization.finger_friction`` makes the tips' condim 3. Fingers collide only with the object, the floor only with the object.
* Sensor ``finger{j}_force`` (a touch sensor on a site around each tip) reads the normal force
  the finger exerts, ``sensordata[j]``.
* The default contact softness ``solref = (0.002, 1.0)`` at a 1 ms timestep was chosen by
  measurement on the same rotation: with MuJoCo's default 0.02 s time constant the tracking
  error grew to 3.6 deg and the object sank 0.5 mm (welded tips dropped it within 0.2 s); at
  4 ms it tracked within 1.0 deg, at 2 ms within 0.85 deg with 0.005 mm of sinking.
* ``joint_damping`` (default 1e-3 N m s/rad and N s/m, about 2 % of the gravity torque at the
  planned speed) stands for air drag and joint friction; without it the frictionless support
  keeps oscillating and the final error after the rotation was 0.7 deg instead of 0.001 deg.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import mujoco
import numpy as np
from stable_support.assets import scene_path
from stable_support.planner import ConvexPolygon
from stable_support.planner.checks import (
    MAX_FINGER_RADIUS,
    check_choice,
    check_integer,
    check_number,
    check_output_file,
)
from stable_support.planner.geometry import next_rows
from stable_support.planner.output import write_text_atomic
from stable_support.planner.trajectory import MAX_FINGERS

__all__ = [
    "FINGER_MODES",
    "TEXTURES",
    "build_model",
    "build_spec",
    "hold_at",
    "model_xml",
    "update_model",
    "write_model_xml",
]

FINGER_MODES = ("mocap", "weld", "servo")
WELD_TIP_MASS = 0.1  # kg: a welded tip's moving mass, which sets its connect's stiffness
SERVO_STIFFNESS = 2.0e4
"""Position-servo stiffness of a ``"servo"`` finger per axis (N/m)."""
SERVO_TIP_MASS = 0.05  # kg
THICKNESS = 0.02
CONTACT_TIMECONST = 0.002
"""s: the contacts' (and the weld equalities') solref time constant where the timestep allows
it; MuJoCo clamps shorter ones to twice the timestep (``contact_solref``)."""
"""The prism's default extrusion along y (m)."""
SERVO_DAMPING = 2.0 * math.sqrt(SERVO_STIFFNESS * SERVO_TIP_MASS)  # critical (N s/m)
# Collision bits: the object collides with the floor (bit 2) and with finger tips (bit 4).
_FLOOR_BIT, _FINGER_BIT = 2, 4


def _prism_vertices(poly: ConvexPolygon, thickness: float) -> np.ndarray:
    v = poly.vertices
    half = thickness / 2
    front = np.column_stack([v[:, 0], np.full(poly.n, -half), v[:, 1]])
    back = np.column_stack([v[:, 0], np.full(poly.n, half), v[:, 1]])
    return np.concatenate([front, back])


def _plate_inertia(poly: ConvexPolygon, thickness: float) -> np.ndarray:
    """Diagonal inertia (kg m^2) of the prism in the body frame: (Ixx, Iyy, Izz).

    Iyy is the in-plane moment ``ConvexPolygon.inertia`` (about the hinge axis); Ixx and Izz add
    the second moments of area about the planner's x and y axes to the extrusion's ``m T^2 / 12``
    (they play no part in the planar motion).
    """
    v = poly.vertices
    w = next_rows(v)
    c = v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]
    sxx = float(np.sum(c * (v[:, 0] ** 2 + v[:, 0] * w[:, 0] + w[:, 0] ** 2))) / 12.0  # ∫ x^2 dA
    syy = float(np.sum(c * (v[:, 1] ** 2 + v[:, 1] * w[:, 1] + w[:, 1] ** 2))) / 12.0  # ∫ y^2 dA
    m = poly.mass
    ext = m * thickness**2 / 12.0
    return np.array([poly.density * syy + ext, poly.inertia, poly.density * sxx + ext])


TEXTURES = ("builtin", "baked", "none")
"""How ``build_spec`` gives the scene's textures: MuJoCo's builtin definitions (as the scene
file has them), ``baked`` into the pixels MuJoCo generates for them (the same compiled model,
compiled a third faster, but not writable to MJCF), or ``none`` (no textures: the physics and
the geometry only, for ``update_model``)."""


@functools.cache
def _scene_spec(textures: str = "builtin") -> mujoco.MjSpec:
    """The parsed scene (``scene_path()``) with its textures as ``textures`` says (see
    ``TEXTURES``), once per process; ``build_spec`` copies it."""
    spec = mujoco.MjSpec.from_file(scene_path())
    if textures == "baked":
        model = spec.compile()
        for tex in spec.textures:
            k = model.texture(tex.name).id
            w, h, c = (int(x[k]) for x in (model.tex_width, model.tex_height, model.tex_nchannel))
            adr = int(model.tex_adr[k])
            tex.builtin = mujoco.mjtBuiltin.mjBUILTIN_NONE
            tex.width, tex.height, tex.nchannel = w, h, c
            tex.data = model.tex_data[adr : adr + w * h * c].tobytes()
    elif textures == "none":
        for tex in list(spec.textures):
            spec.delete(tex)
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
    return spec


def contact_solref(timestep: float) -> tuple[float, float]:
    """The contacts' ``solref`` (time constant, damping ratio) at ``timestep`` (s):
    ``CONTACT_TIMECONST`` critically damped, or twice the timestep where that is longer.
    MuJoCo clamps a positive time constant to at least twice the timestep (below it the
    constraint's reference acceleration overshoots in one step and the contact chatters), so
    the model states the value it runs with instead of leaving it to the clamp."""
    return (max(CONTACT_TIMECONST, 2.0 * float(timestep)), 1.0)


def build_spec(
    poly: ConvexPolygon,
    n_fingers: int = 4,
    finger_radius: float = 0.003,
    thickness: float = THICKNESS,
    finger_mode: str = "mocap",
    solref: tuple[float, float] | None = None,
    timestep: float = 0.001,
    joint_damping: float = 1e-3,
    textures: str = "builtin",
) -> mujoco.MjSpec:
    """The model as an ``MjSpec`` (see the module docstring); ``build_model`` compiles it.

    Args:
        poly: the body; its density sets the mass (areal density x area).
        n_fingers: number of fingers, >= 2.
        finger_radius: tip sphere radius (m), > 0.
        thickness: prism extrusion along y (m).
        finger_mode: ``"mocap"`` or ``"weld"`` (see the module docstring).
        solref: contact ``(timeconst, dampratio)`` of object and tips (None:
            ``contact_solref(timestep)``).
        timestep: simulation timestep (s).
        joint_damping: viscous damping on the object's joints (N s/m, N m s/rad), air drag.
        textures: ``"builtin"``, ``"baked"`` or ``"none"`` (see ``TEXTURES``): ``build_model``
            bakes them, ``model_xml`` keeps the builtin ones (MuJoCo writes no texture buffers
            to MJCF).
    """
    if not isinstance(poly, ConvexPolygon):
        raise ValueError(f"poly must be a ConvexPolygon, got {type(poly).__name__}")
    n_fingers = check_integer("n_fingers", n_fingers, lo=2, hi=MAX_FINGERS)
    finger_radius = check_number(
        "finger_radius", finger_radius, lo=0.0, hi=MAX_FINGER_RADIUS, lo_open=True, unit="m"
    )
    thickness = check_number("thickness", thickness, lo=0.0, hi=1.0, lo_open=True, unit="m")
    timestep = check_number("timestep", timestep, lo=0.0, hi=0.1, lo_open=True, unit="s")
    joint_damping = check_number("joint_damping", joint_damping, lo=0.0, hi=1e3)
    check_choice("finger_mode", finger_mode, FINGER_MODES)
    if solref is None:
        solref = contact_solref(timestep)
    try:
        solref = (float(solref[0]), float(solref[1]))
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"solref must be (timeconst, dampratio), got {solref!r}") from None
    if not all(math.isfinite(x) and 0 < x <= 1e3 for x in solref):
        raise ValueError(
            f"solref must be two positive numbers (timeconst, dampratio), got {solref!r}"
        )

    check_choice("textures", textures, TEXTURES)
    spec = _scene_spec(textures).copy()
    spec.option.timestep = timestep
    spec.add_mesh(name="object_prism")

    obj = spec.worldbody.add_body(name="object", pos=[0, 0, 0])
    obj.simple = 0  # domain randomisation may move the COM off the body frame at run time
    obj.explicitinertial = True
    obj.ipos = [0, 0, 0]
    for name, jtype, axis in (
        ("object_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
        ("object_z", mujoco.mjtJoint.mjJNT_SLIDE, [0, 0, 1]),
        ("object_theta", mujoco.mjtJoint.mjJNT_HINGE, [0, -1, 0]),
    ):
        obj.add_joint(name=name, type=jtype, axis=axis, damping=joint_damping)
    obj.add_geom(
        name="object_geom",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="object_prism",
        material="object",
        contype=0,
        conaffinity=_FLOOR_BIT | _FINGER_BIT,
        condim=1,
        solref=list(solref),
        density=0,
    )
    obj.add_site(name="object_com", size=[0.002, 0.002, 0.002], rgba=[0.1, 0.1, 0.1, 1])

    for j in range(int(n_fingers)):
        _add_finger(spec, j, finger_radius, finger_mode, solref, contact_solref(timestep))
    _set_polygon(spec, poly, thickness, finger_radius)
    return spec


def _set_polygon(
    spec: mujoco.MjSpec, poly: ConvexPolygon, thickness: float, finger_radius: float
) -> None:
    """Everything of ``build_spec``'s spec that depends on the polygon: the model's name, the
    prism mesh, the object's mass and inertia, and the camera framing it."""
    spec.modelname = f"stable_support_{poly.name or 'polygon'}"
    spec.mesh("object_prism").uservert = _prism_vertices(poly, thickness).ravel().tolist()
    obj = spec.body("object")
    obj.mass = poly.mass
    obj.inertia = _plate_inertia(poly, thickness).tolist()
    _frame_camera(spec.camera("front"), poly.circumradius + finger_radius)


def _frame_camera(camera, reach: float) -> None:
    """Move the front camera along -y so that its view spans the fingers' working circle
    (the polygon's circumscribed circle plus the tips' 2 cm keep-out margin) with a quarter
    to spare: the object fills the frame whatever its size."""
    half_height = 1.25 * (reach + 0.02)
    distance = half_height / math.tan(math.radians(camera.fovy) / 2)
    camera.pos = [0.0, -max(0.2, distance), camera.pos[2]]


def _add_finger(
    spec: mujoco.MjSpec,
    j: int,
    finger_radius: float,
    finger_mode: str,
    solref: tuple,
    weld_solref: tuple,
) -> None:
    """Finger j: a mocap body, its sphere tip (on it, or on a welded tip body held by an
    equality of softness ``weld_solref``), a touch site and the ``finger{j}_force`` touch
    sensor."""
    mocap = spec.worldbody.add_body(name=f"finger{j}", mocap=True, pos=[0, 0, 0.5])
    tip_parent = mocap
    if finger_mode == "servo":
        tip_parent = _servo_tip(spec, j)
    elif finger_mode == "weld":
        tip_parent = spec.worldbody.add_body(name=f"tip{j}", pos=[0, 0, 0.5], gravcomp=1.0)
        tip_parent.explicitinertial = True
        tip_parent.mass = WELD_TIP_MASS
        tip_parent.inertia = [1e-6, 1e-6, 1e-6]
        tip_parent.add_joint(name=f"tip{j}_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        tip_parent.add_joint(name=f"tip{j}_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
        spec.add_equality(
            name=f"tip{j}_hold",
            type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=f"tip{j}",
            name2=f"finger{j}",
            data=[0.0] * 12,
            solref=list(weld_solref),
        )
    tip_parent.add_geom(
        name=f"finger{j}_tip",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[finger_radius, 0, 0],
        material="finger",
        contype=_FINGER_BIT,
        conaffinity=0,
        condim=1,
        solref=list(solref),
        density=0 if finger_mode == "mocap" else 1000,
    )
    # A touch sensor sums the normal forces of contacts inside this site (sensordata[j]).
    tip_parent.add_site(
        name=f"finger{j}_touch", size=[finger_radius * 1.5 + 0.001, 0, 0], rgba=[0, 0, 0, 0]
    )
    spec.add_sensor(
        name=f"finger{j}_force",
        type=mujoco.mjtSensor.mjSENS_TOUCH,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=f"finger{j}_touch",
    )


def _servo_tip(spec: mujoco.MjSpec, j: int) -> mujoco.MjsBody:
    """A light tip body on two slide joints, each driven by a position actuator
    (``finger{j}_x``, ``finger{j}_z``: ctrl is the commanded world x, and z minus 0.5 m, the
    body's initial height) with critically damped joint damping (integrated implicitly)."""
    tip = spec.worldbody.add_body(name=f"tip{j}", pos=[0, 0, 0.5], gravcomp=1.0)
    tip.explicitinertial = True
    tip.mass = SERVO_TIP_MASS
    tip.inertia = [1e-6, 1e-6, 1e-6]
    for axis_name, axis in (("x", [1, 0, 0]), ("z", [0, 0, 1])):
        tip.add_joint(
            name=f"tip{j}_{axis_name}",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=axis,
            damping=SERVO_DAMPING,
        )
        act = spec.add_actuator(
            name=f"finger{j}_{axis_name}",
            target=f"tip{j}_{axis_name}",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
        )
        act.set_to_position(kp=SERVO_STIFFNESS)
    return tip


def build_model(
    poly: ConvexPolygon, n_fingers: int = 4, finger_radius: float = 0.003, **kwargs
) -> mujoco.MjModel:
    """Compile the model (see ``build_spec`` for the arguments; textures baked by default)."""
    kwargs.setdefault("textures", "baked")
    return build_spec(poly, n_fingers=n_fingers, finger_radius=finger_radius, **kwargs).compile()


_SCENE_ONLY_SIZES = ("nbuffer", "nnames", "nnames_map", "ntex", "ntexdata", "npaths")
"""Model sizes that the textures change (``update_model`` compares all the others)."""


_POLYGON_PARTS = ("mesh_", "geom_", "body_", "dof_", "bvh_", "cam_", "light_", "actuator_")
"""The model structures a new polygon (of the same vertex count and settings) can change: the
mesh, the object's geom and body, and what the compiler derives from them (body and dof
constants, the bounding-volume hierarchy, the camera framing and the cameras' and lights'
positions relative to the centres of mass; the actuators' constants for safety). The rest
(materials, joints, sites, sensors, equalities, options, the mass-matrix layout) follows from
the settings alone; ``tests/test_model.py`` checks every array against a fresh compile."""


@functools.cache
def _polygon_fields() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The ``MjModel`` array fields ``update_model`` copies (those of ``_POLYGON_PARTS``) and
    the size fields it compares (all but the textures' and names')."""
    model = mujoco.MjModel.from_xml_string("<mujoco/>")
    arrays, sizes = [], []
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name, None)
        if isinstance(value, np.ndarray):
            if name.startswith(_POLYGON_PARTS):
                arrays.append(name)
        elif isinstance(value, int) and name.startswith("n") and name not in _SCENE_ONLY_SIZES:
            sizes.append(name)
    return tuple(arrays), tuple(sizes)


_NONEMPTY_FIELDS: dict[tuple[int, ...], tuple[str, ...]] = {}
"""The fields of ``_polygon_fields`` that hold any value, by the model's sizes: the others are
empty arrays in every model of those sizes."""

_GEOMETRY_SPECS: dict[tuple, mujoco.MjSpec] = {}
"""``update_model``'s spec without textures, one per vertex count and build settings, turned
into each new polygon's by ``_set_polygon`` and compiled again."""


def _geometry_spec(poly: ConvexPolygon, n_fingers, finger_radius, kwargs) -> mujoco.MjSpec:
    key = (poly.n, n_fingers, finger_radius, repr(sorted(kwargs.items())))  # lists too
    spec = _GEOMETRY_SPECS.get(key)
    if spec is None:
        kwargs = {**kwargs, "textures": "none"}
        spec = build_spec(poly, n_fingers=n_fingers, finger_radius=finger_radius, **kwargs)
        if len(_GEOMETRY_SPECS) >= 64:
            _GEOMETRY_SPECS.clear()
        _GEOMETRY_SPECS[key] = spec
    else:
        _set_polygon(spec, poly, kwargs.get("thickness", THICKNESS), finger_radius)
    return spec


def update_model(
    model: mujoco.MjModel,
    poly: ConvexPolygon,
    n_fingers: int = 4,
    finger_radius: float = 0.003,
    views: dict | None = None,
    **kwargs,
) -> bool:
    """Make ``model``, compiled by ``build_model`` with the same arguments for another
    polygon, the model of ``poly`` in place: the same arrays as ``build_model(poly, ...)``
    would compile, value for value, without compiling the scene's textures again nor making a
    new ``MjData`` (``tests/test_model.py`` compares every array with a fresh compile). Only
    the geometry is compiled (a scene without textures, its spec kept per vertex count and
    settings with the polygon's parts replaced) and the arrays of the structures a polygon can
    change (``_POLYGON_PARTS``) copied over. False,
    with ``model`` untouched, where the sizes differ (another vertex count, or a hull MuJoCo
    triangulates differently): then build a new model. Reset the data (``mj_resetData``,
    ``mj_setConst``) after it. ``views``: an empty dict the caller keeps with ``model``, in
    which its sizes and array views are kept from one call to the next."""
    kwargs.pop("textures", None)
    fresh = _geometry_spec(poly, n_fingers, finger_radius, kwargs).compile()
    arrays, sizes = _polygon_fields()
    shape = tuple(getattr(fresh, n) for n in sizes)
    views = {} if views is None else views
    if "shape" not in views:
        views["shape"] = tuple(getattr(model, n) for n in sizes)
    if views["shape"] != shape:
        return False
    names = _NONEMPTY_FIELDS.get(shape)
    if names is None:
        names = _NONEMPTY_FIELDS[shape] = tuple(n for n in arrays if getattr(fresh, n).size)
    if "arrays" not in views:
        views["arrays"] = [getattr(model, name) for name in names]
    for target, name in zip(views["arrays"], names, strict=True):
        target[...] = getattr(fresh, name)
    for name in ("center", "extent", "meaninertia", "meanmass", "meansize"):
        setattr(model.stat, name, getattr(fresh.stat, name))
    return True


def model_xml(poly: ConvexPolygon, held: float | None = None, **kwargs) -> str:
    """The generated MJCF text (mesh vertices inline), loadable with
    ``mujoco.MjModel.from_xml_string``; ``held`` (rad) adds the held pose (``hold_at``)."""
    spec = build_spec(poly, **kwargs)
    if held is not None:
        held = check_number("held", held, -math.pi * 4, math.pi * 4, unit="rad")
        hold_at(spec, poly, held, kwargs.get("n_fingers", 4), kwargs.get("finger_radius", 0.003))
    spec.compile()
    return spec.to_xml()


def write_model_xml(
    poly: ConvexPolygon, path: str | Path, held: float | None = -math.pi / 4, **kwargs
) -> Path:
    """Write the generated MJCF to ``path`` so it can be opened in MuJoCo's viewer. By default
    the model starts held at -45 deg (Rotate-v0's start; ``held=None``: unsupported at 0)."""
    path = check_output_file("path", path)
    return write_text_atomic(path, model_xml(poly, held=held, **kwargs))


def hold_at(
    spec: mujoco.MjSpec, poly: ConvexPolygon, theta: float, n_fingers: int, finger_radius: float
) -> None:
    """Make the model start held at orientation ``theta`` (rad): the object turned to it (its
    hinge's ``ref`` is theta, so qpos still reads the world orientation), the first finger pair
    at the contacts of a stable support of theta (the planner's hold plan) and the other
    fingers parked, as Rotate-v0 starts; the same state is keyframe ``held``. In weld and servo
    modes only the keyframe holds (the tips' joints count from their bodies' frames).

    Raises NoPlanError when no stable support holds theta.
    """
    from stable_support.planner import contact_points, plan_rotation, rotation_matrix
    from stable_support.planner.plan import strategy_for_fingers
    from stable_support.planner.trajectory import finger_trajectory

    theta = check_number("theta", theta, -math.pi * 4, math.pi * 4, unit="rad")
    strategy = strategy_for_fingers(n_fingers)
    plan = plan_rotation(
        poly, theta, theta, strategy=strategy, finger_radius=finger_radius, max_force_ratio=16.0
    )
    if n_fingers >= 3:
        fingers = finger_trajectory(plan, n_fingers=n_fingers, com=(0.0, 0.0)).at(0.0).fingers
    else:  # two fingers: the pair itself
        seg = plan.segments[0]
        body = contact_points(poly, seg.edges, np.asarray(seg.focus_start), finger_radius)
        fingers = body @ rotation_matrix(theta).T
    body = spec.body("object")
    body.quat = [math.cos(theta / 2), 0.0, -math.sin(theta / 2), 0.0]  # about the hinge, -y
    spec.joint("object_theta").ref = theta
    mpos = []
    for j, (x, z) in enumerate(fingers):
        spec.body(f"finger{j}").pos = [float(x), 0.0, float(z)]
        mpos += [float(x), 0.0, float(z)]
    qpos = [0.0, 0.0, theta]
    for j, (x, z) in enumerate(fingers):  # weld and servo tips count from z = _TIP_HEIGHT
        if spec.joint(f"tip{j}_x") is not None:
            qpos += [float(x), float(z) - 0.5]
    spec.add_key(name="held", qpos=qpos, mpos=mpos)
