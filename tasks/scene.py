"""The MJCF scene of one peg-in-hole task: table, hole block, floating compliant wrist, peg, F/T sensor.

Frames: the hole's bottom centre is the world origin, its rim is at ``z = HOLE_DEPTH``. The wrist
is a floating body driven by three slide and three hinge joints whose ``position`` actuators form
a Cartesian impedance *inside* the physics step (no Python per substep); gravity is compensated.
The peg body hangs under the wrist at the grasp pose; its origin is the peg tip. Joint coordinates
of the slides are the end-effector (nominal peg tip) position in world coordinates, which is why
``qpos[:3]`` is the end-effector position everywhere in this package.

Contact settings (measured for tight fits; multi-CCD off for an unchamfered round peg, see
``build_mjcf``): 0.5 ms timestep, ``implicitfast``,
elliptic cones, ``solref="0.001 1"`` (time constant twice the timestep, the least MuJoCo keeps),
``solimp="0.99 0.999 0.0002"``, margin 0, condim 3. Penetration stays at a few micrometres, far
under a tenth of the tightest per-side clearance here (RJ45: 0.15 mm), in the physics tests' presses
(HE-NG episodes on R-0.6 reach one 312 um contact: ``tools/physics_fingerprint.py``).

These settings are one :class:`Physics` value (:data:`PHYSICS`); :func:`use_physics` swaps in another
for a measurement. Issue 30 measured the alternatives against this default side by side
(``tools/physics_speed.py``, CPU time of pi_H plus a random residual, one thread, Zen 2) and
against its behaviour fingerprint (``tests/expected/physics_fingerprint.json``): a 1 ms timestep
with ``solref 0.002`` (and ``solimp 0.9975 0.9995`` to hold the static sink) runs 1.3-1.6x per env
step on the suites and 1.2-1.8x per peg, but raises the peak contact forces of the guarded moves
(median of the touched steps 10.1 -> 11.7 N on ``sim`` HE-NG, 15.9 -> 19.9 N for the ``pegs14``
expert; KS 0.5-0.7) and its impact transient at 1.25 ms and beyond reaches 55 um; pyramidal cones,
``tolerance 1e-6``, fewer iterations and a rest stop of Algorithm 3 gained nothing measurable. So
the default is unchanged.

Impedance: translational stiffness 10 kN/m with critical damping (1.05 kg moving mass, so a
2 mm move in free space comes within 0.1 mm of its goal in about 50 ms, 100 substeps, inside
the 75 ms of an env step); rotational 50 N m/rad about a pivot 30 mm above the peg, with
armature so that the hinges stay stable at 0.5 ms. At 10 kN/m a 2 mm command
into a rigid surface builds 20 N, so Algorithm 3's 10 N guard fires after 1 mm of deflection;
at the few kN/m a free-space-only design would pick, the guard could never fire.
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Iterator
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from dm_control import mjcf

from tasks import geometry
from tasks.pegs import PegSpec

HOLE_DEPTH = 0.015
PEG_LENGTH = 0.040
PEG_CONTACT_LENGTH = 0.020
BLOCK_HALF = 0.040
RING_WIDTH = 0.004
WRIST_MASS = 1.0
PEG_MASS = 0.05
STIFFNESS = 10_000.0
ROT_STIFFNESS = 50.0
ROT_ARMATURE = 0.002
PIVOT_HEIGHT = PEG_LENGTH + 0.03
FRICTION = 0.3


@dataclass(frozen=True)
class Physics:
    """The solver and contact settings of every scene, and when Algorithm 3's loop may stop early.

    One frozen value (:data:`PHYSICS`) is the default; :func:`use_physics` swaps another in for a
    measurement (``tools.physics_speed`` times candidates against the default in one process).
    Compiled scenes are cached per (peg, settings), and ``tasks.executor`` reads the active
    settings at every step, so a swap never mixes two settings in one rollout started under one.
    """

    timestep: float = 0.0005
    solref: tuple[float, float] = (0.001, 1.0)
    solimp: tuple[float, float, float] = (0.99, 0.999, 0.0002)
    cone: str = "elliptic"
    iterations: int = 100
    ls_iterations: int = 50
    tolerance: float = 1e-8
    rest_stop: bool = False
    """Let Algorithm 3 end a move early once the wrist is at rest short of its goal (see
    ``tasks.executor``)."""

    def __post_init__(self) -> None:
        if not self.solref[0] >= 2 * self.timestep * (1 - 1e-9):
            raise ValueError(f"solref time constant {self.solref[0]} < twice the timestep {self.timestep}")
        if self.cone not in ("elliptic", "pyramidal"):
            raise ValueError(f"cone must be 'elliptic' or 'pyramidal', got {self.cone!r}")

    def replace(self, **changes) -> Physics:
        return replace(self, **changes)


PHYSICS = Physics()
"""The default physics settings."""
_ACTIVE = [PHYSICS]


def physics() -> Physics:
    """The physics settings in force (the default unless inside :func:`use_physics`)."""
    return _ACTIVE[-1]


@contextlib.contextmanager
def use_physics(settings: Physics) -> Iterator[Physics]:
    """Build and step scenes under ``settings`` inside the ``with`` block (for measurements)."""
    _ACTIVE.append(settings)
    try:
        yield settings
    finally:
        _ACTIVE.pop()


TIMESTEP = PHYSICS.timestep
SOLREF = PHYSICS.solref
SOLIMP = PHYSICS.solimp

SLIDES = ("x", "y", "z")
HINGES = ("rx", "ry", "rz")


def _prism_vertices(poly: np.ndarray, z0: float, z1: float) -> np.ndarray:
    return np.concatenate([np.c_[poly, np.full(len(poly), z0)], np.c_[poly, np.full(len(poly), z1)]])


def _look_at(pos, target) -> tuple:
    """Camera ``xyaxes`` that look from ``pos`` at ``target`` with z up."""
    fwd = np.subtract(target, pos) / np.linalg.norm(np.subtract(target, pos))
    x = np.cross(fwd, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    return (*x, *np.cross(x, fwd))


def build_mjcf(peg: PegSpec, settings: Physics | None = None) -> mjcf.RootElement:
    """The scene of ``peg`` as an MJCF element tree (see the module docstring for frames), under
    ``settings`` (default: those in force, :func:`physics`)."""
    ph = physics() if settings is None else settings
    root = mjcf.RootElement(model=f"peg_in_hole_{peg.name}")
    _add_options(root, peg, ph)
    _add_stage(root.worldbody)
    _add_block(root, peg)
    _add_wrist_and_peg(root, peg)
    _add_drives(root)
    return root


def _add_options(root: mjcf.RootElement, peg: PegSpec, ph: Physics) -> None:
    """The solver, the contact defaults and the light of the scene."""
    root.compiler.angle = "radian"
    opt = root.option
    opt.timestep = ph.timestep
    opt.integrator = "implicitfast"
    opt.cone = ph.cone
    opt.iterations = ph.iterations
    opt.ls_iterations = ph.ls_iterations
    opt.tolerance = ph.tolerance
    if peg.round_radius > 0 and peg.chamfer == 0:
        # MuJoCo's multi-CCD finds a cylinder's extra contacts by four more penetration searches
        # per touching piece (mesh and box pairs get theirs in one pass): on the rim that made
        # a round peg's step cost twice a square one's. Without it each touching piece gives one
        # contact, and the deepest contact of the physics tests stays at 12-18 um (12-13 with
        # it). A chamfer's 45-degree facets under the peg's round edge do need the extra
        # contacts (30-44 um without, 15 with), so chamfered holes keep them.
        opt.flag.multiccd = "disable"
    root.visual.headlight.ambient = (0.4, 0.4, 0.4)
    g = root.default.geom
    g.solref = ph.solref
    g.solimp = ph.solimp
    g.margin = 0.0
    g.condim = 3
    g.friction = (FRICTION, 0.005, 0.0001)


def _add_stage(wb: mjcf.Element) -> None:
    """The light, the two cameras and the table."""
    wb.add("light", pos=(0.1, -0.1, 0.4), dir=(-0.25, 0.25, -1), diffuse=(0.7, 0.7, 0.7))
    side = (0.085, -0.085, 0.075)
    wb.add("camera", name="side", pos=side, xyaxes=_look_at(side, (0, 0, 0.025)))
    wb.add("camera", name="top", pos=(0, 0, 0.11), xyaxes=(1, 0, 0, 0, 1, 0))
    # Table top (and the hole's floor) fills z < 0.
    wb.add(
        "geom", name="table", type="box", size=(0.2, 0.2, 0.01), pos=(0, 0, -0.01), rgba=(0.55, 0.45, 0.35, 1)
    )


def _add_block(root: mjcf.RootElement, peg: PegSpec) -> None:
    """The board with the peg's hole (see the comment below for how it is cut into pieces)."""
    wb = root.worldbody
    # The block: a ring of convex pieces around the cavity out to a square of half size
    # ``ring``, then four boxes out to BLOCK_HALF. Short pieces have small bounding volumes, so
    # the broad phase hands few pairs to the (costly) convex narrow phase. A chamfer needs a
    # convex outline, whose piece i lies beyond its edge i.
    outline = peg.outline()
    ring = float(np.max(np.abs(outline))) + RING_WIDTH
    blue = (0.35, 0.5, 0.75, 1)
    for i, piece in enumerate(geometry.hole_pieces(outline, ring)):
        verts = _prism_vertices(piece, 0.0, HOLE_DEPTH)
        if peg.chamfer > 0:
            # A 45-degree chamfer on the rim: the piece cut by a plane through its cavity edge,
            # ``chamfer`` below the rim, rising outward (prism minus a half-space: still convex).
            a, b = outline[i], outline[(i + 1) % len(outline)]
            normal = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)
            top = geometry.clip_halfplane(piece, a + normal * peg.chamfer, normal)
            verts = np.concatenate(
                [
                    _prism_vertices(piece, 0.0, HOLE_DEPTH - peg.chamfer),
                    np.c_[top, np.full(len(top), HOLE_DEPTH)],
                ]
            )
        root.asset.add("mesh", name=f"hole{i}", vertex=verts.ravel())
        wb.add("geom", name=f"hole{i}", type="mesh", mesh=f"hole{i}", rgba=blue)
    half_w = (BLOCK_HALF - ring) / 2
    for k, (cx, cy, sx, sy) in enumerate(
        [
            (0, ring + half_w, BLOCK_HALF, half_w),
            (0, -ring - half_w, BLOCK_HALF, half_w),
            (ring + half_w, 0, half_w, ring),
            (-ring - half_w, 0, half_w, ring),
        ]
    ):
        wb.add(
            "geom",
            name=f"frame{k}",
            type="box",
            size=(sx, sy, HOLE_DEPTH / 2),
            pos=(cx, cy, HOLE_DEPTH / 2),
            rgba=blue,
        )


def _add_wrist_and_peg(root: mjcf.RootElement, peg: PegSpec) -> None:
    """The compliant wrist (three slides, three hinges about the pivot) and the peg it holds."""
    wb = root.worldbody
    wrist = wb.add("body", name="wrist", pos=(0, 0, 0), gravcomp=1)
    wrist.add("inertial", pos=(0, 0, PIVOT_HEIGHT), mass=WRIST_MASS, diaginertia=(1e-3, 1e-3, 1e-3))
    for name, axis in zip(SLIDES, np.eye(3), strict=True):
        wrist.add("joint", name=name, type="slide", axis=axis)
    for name, axis in zip(HINGES, np.eye(3), strict=True):
        wrist.add(
            "joint", name=name, type="hinge", axis=axis, pos=(0, 0, PIVOT_HEIGHT), armature=ROT_ARMATURE
        )
    pegb = wrist.add("body", name="peg", pos=(0, 0, 0), gravcomp=1)
    pegb.add("inertial", pos=(0, 0, PEG_LENGTH / 2), mass=PEG_MASS, diaginertia=(1e-5, 1e-5, 1e-5))
    pegb.add("site", name="ft", pos=(0, 0, PEG_LENGTH), size=(0.002,), group=4)
    orange = (0.85, 0.55, 0.2, 1)
    # Only the lowest PEG_CONTACT_LENGTH can touch the block (the hole is shallower), so the
    # colliding part is that short and a visual-only part shows the rest of the peg.
    vis = dict(rgba=orange, contype=0, conaffinity=0, group=1)
    if peg.round_radius > 0:
        r, lc, lv = peg.round_radius, PEG_CONTACT_LENGTH / 2, (PEG_LENGTH - PEG_CONTACT_LENGTH) / 2
        pegb.add("geom", name="peg0", type="cylinder", size=(r, lc), pos=(0, 0, lc), rgba=orange)
        pegb.add("geom", name="pegvis0", type="cylinder", size=(r, lv), pos=(0, 0, 2 * lc + lv), **vis)
    else:
        for i, piece in enumerate(peg.pieces):
            root.asset.add(
                "mesh", name=f"peg{i}", vertex=_prism_vertices(piece, 0.0, PEG_CONTACT_LENGTH).ravel()
            )
            pegb.add("geom", name=f"peg{i}", type="mesh", mesh=f"peg{i}", rgba=orange)
            root.asset.add(
                "mesh",
                name=f"pegvis{i}",
                vertex=_prism_vertices(piece, PEG_CONTACT_LENGTH, PEG_LENGTH).ravel(),
            )
            pegb.add("geom", name=f"pegvis{i}", type="mesh", mesh=f"pegvis{i}", **vis)


def _add_drives(root: mjcf.RootElement) -> None:
    """The wrist's position actuators (critically damped) and the force-torque sensor."""
    kv = 2 * np.sqrt(STIFFNESS * (WRIST_MASS + PEG_MASS))
    for name in SLIDES:
        root.actuator.add("position", name=f"a{name}", joint=name, kp=STIFFNESS, kv=kv)
    rot_kv = 2 * np.sqrt(ROT_STIFFNESS * ROT_ARMATURE)
    for name in HINGES:
        root.actuator.add("position", name=f"a{name}", joint=name, kp=ROT_STIFFNESS, kv=rot_kv)
    root.sensor.add("force", name="force", site="ft")
    root.sensor.add("torque", name="torque", site="ft")


@dataclass(frozen=True)
class CompiledScene:
    """A compiled scene and the facts about it that the executor needs."""

    xml: str
    assets: dict
    model: mujoco.MjModel
    peg_body: int
    tare: np.ndarray  # (6,) F/T reading at rest in free space: the peg's weight

    def new_model(self) -> mujoco.MjModel:
        """A private copy of the model (grasp errors edit the peg body's pose)."""
        return copy.copy(self.model)


_CACHE: dict[tuple, CompiledScene] = {}


def _compile(peg: PegSpec, settings: Physics) -> CompiledScene:
    root = build_mjcf(peg, settings)
    xml = root.to_xml_string()
    assets = root.get_assets()
    model = mujoco.MjModel.from_xml_string(xml, assets)
    data = mujoco.MjData(model)
    data.qpos[2] = HOLE_DEPTH + 0.05
    data.ctrl[2] = data.qpos[2]
    mujoco.mj_forward(model, data)
    tare = data.sensordata[:6].copy()
    peg_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "peg")
    return CompiledScene(xml=xml, assets=assets, model=model, peg_body=peg_body, tare=tare)


def compile_scene(peg: PegSpec) -> CompiledScene:
    """Compile (once per geometry and settings) the scene of ``peg`` under the settings in force; the
    result is shared, never edit its model."""
    settings = physics()
    key = (peg.key(), settings)
    if key not in _CACHE:
        if len(_CACHE) > 512:
            _CACHE.clear()
        _CACHE[key] = _compile(peg, settings)
    return _CACHE[key]
