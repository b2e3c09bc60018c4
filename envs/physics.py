"""The physics layer: one compiled model and its data, with named readers and writers.

As in dm_control's ``Physics``, the task and the observation read the simulation only through
these accessors, each of which states its frame and units. World-plane coordinates are MuJoCo's
``(x, z)``: the planner's ``(x, y)``.
"""

from __future__ import annotations

import mujoco
import numpy as np
from stable_support.planner import ConvexPolygon

from .compliance import ContactCompliance
from .model import build_model, update_model
from .randomization import DomainRandomization, ModelRandomizer

__all__ = ["WORKSPACE", "Physics"]

WORKSPACE = (np.array([-0.5, -0.19]), np.array([0.5, 0.5]))
"""The fingers' reach in the world plane, (x, z) low and high corners (m): above the floor."""

_TIP_HEIGHT = 0.5  # the dynamic tip bodies' frames start this high (m)
_TIP_OFFSET = np.array([0.0, _TIP_HEIGHT])  # a servo's set point: (x, z - _TIP_HEIGHT)

_FAULTS = tuple(
    (int(w), w.name.removeprefix("mjWARN_"))
    for w in (
        mujoco.mjtWarning.mjWARN_CONTACTFULL,
        mujoco.mjtWarning.mjWARN_CNSTRFULL,
        mujoco.mjtWarning.mjWARN_BADQPOS,
        mujoco.mjtWarning.mjWARN_BADQVEL,
        mujoco.mjtWarning.mjWARN_BADQACC,
        mujoco.mjtWarning.mjWARN_BADCTRL,
    )
)
"""MuJoCo's warnings that mean the step did not simulate the scene: a full contact or
constraint buffer, or a bad position, velocity, acceleration or control (after which MuJoCo
resets the data)."""


class Physics:
    """A stable-support model (``build_model``) and its ``MjData``.

    Attributes:
        model, data: the ``mujoco.MjModel`` and ``mujoco.MjData``.
        n_fingers: number of fingers.
        finger_mode: ``"mocap"`` or ``"weld"`` (see ``stable_support.envs.model``).
        randomizer: applies a ``DomainRandomization`` to the model at reset.
        compliance: the nominal (compiled, unrandomised) model's ``ContactCompliance``.
    """

    def __init__(
        self,
        polygon: ConvexPolygon,
        n_fingers: int,
        finger_radius: float,
        finger_mode: str,
        timestep: float = 0.001,
    ):
        self.polygon = polygon
        self.n_fingers = n_fingers
        self.finger_radius = finger_radius
        self.finger_mode = finger_mode
        self._timestep = float(timestep)  # the compiled one (model.opt.timestep may change)
        self.model = m = build_model(
            polygon,
            n_fingers=n_fingers,
            finger_radius=finger_radius,
            finger_mode=finger_mode,
            timestep=timestep,
        )
        self.data = d = mujoco.MjData(m)
        self.randomizer = ModelRandomizer(m, finger_radius, n_fingers, polygon)
        self.compliance = ContactCompliance.of(m)
        names = ("object_x", "object_z", "object_theta")
        qadr = [m.joint(n).qposadr[0] for n in names]
        vadr = [m.joint(n).dofadr[0] for n in names]
        self.object_geom = m.geom("object_geom").id
        tips = np.array([m.geom(f"finger{j}_tip").id for j in range(n_fingers)])
        touch = [m.sensor(f"finger{j}_force").adr[0] for j in range(n_fingers)]
        # build_spec puts the object's joints first, its geom before the tips and the touch
        # sensors in finger order, so that slices (views of the data's fixed buffers) read them.
        assert qadr == [0, 1, 2] and vadr == [0, 1, 2]
        assert (tips > self.object_geom).all() and (np.diff(tips) == 1).all()
        assert touch == list(range(touch[0], touch[0] + n_fingers))
        self.tip_geoms = tips
        self._finger_of_geom = {int(g): j for j, g in enumerate(tips)}
        self._tips = slice(int(tips[0]), int(tips[-1]) + 1)
        self.qpos, self.qvel, self._geom_xpos = d.qpos, d.qvel, d.geom_xpos
        self._tip_xz, self._com_xz = d.geom_xpos[self._tips, ::2], d.qpos[0:2]  # views
        self._mocap_xz = d.mocap_pos[:n_fingers, ::2]  # a view the finger commands write
        self._ctrl = d.ctrl.reshape(n_fingers, 2) if finger_mode == "servo" else None
        self._piece_plans: dict = {}
        self._model_views: dict = {}  # update_model's, of this model
        self._warnings = d.warning.number  # a view: take_faults reads and clears it
        self.touch = d.sensordata[touch[0] : touch[0] + n_fingers]
        if finger_mode != "mocap":
            self._tip_qadr = np.array(
                [
                    [m.joint(f"tip{j}_x").qposadr[0], m.joint(f"tip{j}_z").qposadr[0]]
                    for j in range(n_fingers)
                ]
            )

    def set_polygon(self, polygon: ConvexPolygon) -> bool:
        """Make this the physics of ``polygon``, in place: the same ``model`` and ``data``
        objects, their arrays those a new ``Physics`` would compile (``update_model``), the
        data reset. False, with nothing changed, where the compiled sizes differ (another
        vertex count): then make a new ``Physics``."""
        if not update_model(
            self.model,
            polygon,
            n_fingers=self.n_fingers,
            finger_radius=self.finger_radius,
            views=self._model_views,
            finger_mode=self.finger_mode,
            timestep=self._timestep,
        ):
            return False
        self.polygon = polygon
        self.randomizer = ModelRandomizer(self.model, self.finger_radius, self.n_fingers, polygon)
        self.compliance = ContactCompliance.of(self.model)
        mujoco.mj_resetData(self.model, self.data)
        return True

    # -- readers ---------------------------------------------------------------------------------

    @property
    def timestep(self) -> float:
        """MuJoCo's timestep (s)."""
        return float(self.model.opt.timestep)

    @property
    def weight(self) -> float:
        """The object's weight (N), with its randomised mass."""
        return float(self.model.body("object").mass[0] * -self.model.opt.gravity[2])

    def object_pose(self) -> np.ndarray:
        """(x, z, theta): the object's COM in the world (m) and orientation (rad, unwrapped)."""
        return self.qpos[0:3].copy()

    def tip_radius(self, finger: int) -> float:
        """The radius (m) of a finger's tip sphere in the model (randomised or not)."""
        return float(self.model.geom_size[self.tip_geoms[finger], 0])

    def finger_positions(self) -> np.ndarray:
        """(n, 2) finger tip centres in the world plane (x, z) (m)."""
        return self._geom_xpos[self._tips, ::2].copy()

    def finger_offsets(self, out: np.ndarray) -> np.ndarray:
        """Tip centres minus the object's COM, world axes (m), written into ``out`` (n, 2)."""
        return np.subtract(self._tip_xz, self._com_xz, out=out)

    def finger_of_geom(self, geom: int) -> int | None:
        """The finger whose tip is geom ``geom``, or None."""
        return self._finger_of_geom.get(int(geom))

    def finger_contacts(self):
        """Yield ``(finger, position, normal, force)`` for each finger-object contact: world
        position (3,), the unit normal pushing the object away from the finger (3,), and the
        normal force (N)."""
        m, d = self.model, self.data
        force = np.zeros(6)
        for c in range(d.ncon):
            con = d.contact[c]
            g1, g2 = int(con.geom1), int(con.geom2)
            if self.object_geom not in (g1, g2):
                continue
            finger = self.finger_of_geom(g2 if g1 == self.object_geom else g1)
            if finger is None:
                continue
            mujoco.mj_contactForce(m, d, c, force)
            normal = con.frame[:3].copy()
            # The contact normal points from geom1 to geom2.
            if g1 == self.object_geom:
                normal = -normal
            yield finger, con.pos.copy(), normal, float(force[0])

    def take_faults(self) -> tuple[str, ...]:
        """The MuJoCo warnings (``_FAULTS``, e.g. ``"BADQVEL"``) raised since the last call,
        read from the data's warning counters (so that every step is covered, whatever the
        clock does), which are then cleared."""
        counts = self._warnings  # a view of the data's counters
        if not any(counts.tolist()):
            return ()
        names = tuple(name for index, name in _FAULTS if counts[index] > 0)
        counts[:] = 0
        return names

    # -- writers ---------------------------------------------------------------------------------

    def reset(self, dr: DomainRandomization | None, rng: np.random.Generator) -> dict:
        """Reset the data and apply one draw of ``dr`` to the model; returns what was drawn."""
        mujoco.mj_resetData(self.model, self.data)
        return self.randomizer.apply(self.data, dr, rng)

    def set_object_pose(self, pose: np.ndarray) -> None:
        """Put the object's COM at world (x, z) (m) with orientation theta (rad)."""
        self.qpos[0:3] = pose

    def set_fingers(self, positions: np.ndarray) -> None:
        """Command the fingers to world-plane positions (n, 2) (m): the mocap bodies, and in
        servo mode the position actuators' set points too."""
        self._mocap_xz[...] = positions
        if self._ctrl is not None:
            np.subtract(positions, _TIP_OFFSET, out=self._ctrl)

    def place_tips(self, positions: np.ndarray) -> None:
        """Put the dynamic tip bodies (weld and servo modes; else a no-op) at world-plane
        positions: their slide joints count from the bodies' initial height."""
        if self.finger_mode != "mocap":
            self.qpos[self._tip_qadr[:, 0]] = positions[:, 0]
            self.qpos[self._tip_qadr[:, 1]] = positions[:, 1] - _TIP_HEIGHT

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    def step(self, nstep: int) -> None:
        mujoco.mj_step(self.model, self.data, nstep=nstep)

    def step_fingers(self, start: np.ndarray, end: np.ndarray, nstep: int, pieces: int) -> None:
        """Run ``nstep`` steps while the finger commands move linearly from ``start`` to ``end``
        (n, 2) in ``pieces`` equal pieces, as a servo tracks a moving set point (one piece: the
        command jumps to ``end`` at once)."""
        m, d = self.model, self.data
        if pieces <= 1:
            self.set_fingers(end)
            mujoco.mj_step(m, d, nstep=nstep)
            return
        key = (nstep, pieces)
        plan = self._piece_plans.get(key)
        if plan is None:
            bounds = [(nstep * k) // pieces for k in range(pieces + 1)]
            fractions = np.array([k / pieces for k in range(1, pieces + 1)])[:, None, None]
            points = np.empty((pieces, self.n_fingers, 2))  # kept: the set points' buffer
            plan = (np.diff(bounds).tolist(), fractions, points, list(points), np.empty_like(end))
            self._piece_plans[key] = plan
        counts, fractions, points, rows, change = plan
        # Every piece's set point at once: start + (end - start) * (k / pieces), k = 1..pieces.
        np.multiply(np.subtract(end, start, out=change), fractions, out=points)
        np.add(start, points, out=points)
        mocap, ctrl, step = self._mocap_xz, self._ctrl, mujoco.mj_step
        for point, count in zip(rows, counts, strict=True):
            mocap[...] = point  # set_fingers, inlined: this runs every piece
            if ctrl is not None:
                np.subtract(point, _TIP_OFFSET, out=ctrl)
            if count > 0:
                step(m, d, count)

    def step_setpoints(self, points: np.ndarray, counts: np.ndarray) -> None:
        """Run ``counts[k]`` steps with the finger set points at ``points[k]`` (n, 2), for each
        k in turn."""
        m, d = self.model, self.data
        for point, count in zip(points, counts.tolist(), strict=True):
            self.set_fingers(point)
            mujoco.mj_step(m, d, nstep=int(count))

    # -- state -----------------------------------------------------------------------------------

    def get_state(self) -> tuple[np.ndarray, dict]:
        """The full integration state and the randomised model fields, for pickling."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        full = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, full, spec)
        return full, {k: getattr(self.model, k).copy() for k in ModelRandomizer.FIELDS}

    def set_state(self, state: tuple[np.ndarray, dict]) -> None:
        """Restore what ``get_state`` returned."""
        full, model_fields = state
        for k, v in model_fields.items():
            getattr(self.model, k)[:] = v
        mujoco.mj_setConst(self.model, self.data)  # before the state: it resets qpos
        mujoco.mj_setState(self.model, self.data, full, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
