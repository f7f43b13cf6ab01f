"""Physical facts of every peg geometry: insertion, blocking, tunnelling, penetration, wrong shapes.

Motions are Algorithm 3 moves (as the env makes them) or a press whose set-point ramps down to
``force / stiffness`` below the surface, so the contact sees the force without an impact.
Penetration is the deepest contact over every substep.
"""

import mujoco
import numpy as np
import pytest

from tasks import executor, geometry, pegs
from tasks.env import EpisodeInit, reset_data
from tasks.scene import HOLE_DEPTH, STIFFNESS, compile_scene

MM = 1e-3
GEOMETRIES = {label: pegs.peg(label) for label in pegs.PEGS14_LABELS}
GEOMETRIES["sim-circle"] = pegs.sim_peg("circle", 16 * MM)
GEOMETRIES["sim-square"] = pegs.sim_peg("square", 16 * MM)


class _PenetrationStepper(executor.SerialStepper):
    """A serial stepper that steps one substep at a time and records the deepest contact."""

    def __init__(self, model, data):
        super().__init__([model], [data])
        self.deepest = 0.0

    def step(self, ids, nstep):
        m, d = self.models[0], self.datas[0]
        for _ in range(nstep):
            mujoco.mj_step(m, d)
            if d.ncon:
                self.deepest = max(self.deepest, -float(d.contact.dist[: d.ncon].min()))


def _setup(peg, xy, height):
    scene = compile_scene(peg)
    model = scene.new_model()
    data = mujoco.MjData(model)
    start = np.array([xy[0], xy[1], HOLE_DEPTH + height])
    init = EpisodeInit(noise=np.zeros(3), grasp=np.zeros(3), start=start)
    reset_data(model, data, init)
    return model, data, _PenetrationStepper(model, data), scene.tare[None]


def _move(stepper, tare, dz, steps):
    filt = np.zeros((1, 6))
    reps = [
        executor.execute(stepper, np.zeros(1, np.int64), np.array([[0.0, 0.0, dz]]), filt, tare)
        for _ in range(steps)
    ]
    return reps


def _press(stepper, data, surface_z, force, ramp=0.1, hold=0.2):
    """Ramp the set-point to ``force / STIFFNESS`` below ``surface_z``, hold; return the lowest tip z."""
    chunks_ramp = int(ramp / 0.0005) // 10
    z0, z1 = data.ctrl[2], surface_z - force / STIFFNESS
    lowest = data.qpos[2]
    for k in range(chunks_ramp + int(hold / 0.0005) // 10):
        data.ctrl[2] = z0 + (z1 - z0) * min(1.0, (k + 1) / chunks_ramp)
        stepper.step(None, 10)
        lowest = min(lowest, data.qpos[2])
    return lowest


def _penetration_message(label, peg, stepper):
    return (
        f"{label}: penetration {stepper.deepest * 1e6:.1f} um >= 10 % of the "
        f"{peg.per_side_clearance * 1e3:.2f} mm per-side clearance"
    )


def _contact_force(data, tare):
    return -(data.sensordata[2] - tare[0, 2])


@pytest.mark.parametrize("label", sorted(GEOMETRIES))
def test_aligned_peg_reaches_full_depth_without_deep_penetration(label):
    peg = GEOMETRIES[label]
    model, data, stepper, tare = _setup(peg, (0.0, 0.0), 2 * MM)
    # Eight 2 mm moves (each ends within DELTA of its goal) take the tip from 2 mm above the rim
    # to 1-2 mm above the floor; then press.
    _move(stepper, tare, -2 * MM, 8)
    assert data.qpos[2] < 2 * MM, f"{label}: the aligned peg stuck at {data.qpos[2] * 1e3:.2f} mm"
    _press(stepper, data, 0.0, 40.0)
    assert abs(data.qpos[2]) < 0.05 * MM, f"{label}: tip at {data.qpos[2] * 1e3:.3f} mm, not at full depth"
    assert _contact_force(data, tare) > 35.0
    assert stepper.deepest < 0.1 * peg.per_side_clearance, _penetration_message(label, peg, stepper)


@pytest.mark.parametrize("label", sorted(GEOMETRIES))
def test_offset_peg_is_blocked_at_the_rim_and_a_40N_press_does_not_tunnel(label):
    peg = GEOMETRIES[label]
    model, data, stepper, tare = _setup(peg, (peg.clearance + 0.3 * MM, 0.0), 2 * MM)
    reps = _move(stepper, tare, -2 * MM, 3)
    assert any(r.guard[0] for r in reps), f"{label}: the force guard never fired on the rim"
    lowest = _press(stepper, data, HOLE_DEPTH, 40.0)
    assert lowest > HOLE_DEPTH - 0.05 * MM, f"{label}: offset peg went {(HOLE_DEPTH - lowest) * 1e3:.3f} mm"
    assert _contact_force(data, tare) > 35.0, "the press did not load the rim"
    assert stepper.deepest < 0.1 * peg.per_side_clearance, _penetration_message(label, peg, stepper)


def test_square_peg_does_not_enter_a_triangular_hole_of_the_same_size():
    side = 16 * MM
    tri = geometry.offset_polygon(pegs.triangle(side)[0], 0.3 * MM)
    wrong = pegs.define_peg("square-in-triangle", pegs.square(side), 0.6 * MM, cavity=[tri])
    for peg, enters in ((wrong, False), (pegs.peg("S-0.6"), True)):
        model, data, stepper, tare = _setup(peg, (0.0, 0.0), 0.01 * MM)
        lowest = _press(stepper, data, 0.0 if enters else HOLE_DEPTH, 40.0, ramp=0.2)
        if enters:  # the same square in its own hole goes in: the blocking is the shape's doing
            assert lowest < 0.05 * MM
        else:
            assert lowest > HOLE_DEPTH - 0.05 * MM


@pytest.mark.parametrize("label", ["S-0.6", "R-0.6", "H-0.6", "USB"])
def test_a_chamfer_guides_a_peg_that_a_sharp_rim_blocks(label):
    offset = pegs.peg(label).per_side_clearance + 0.5 * MM
    for chamfer, enters in ((0.0, False), (1.0 * MM, True)):
        peg = pegs.peg(label, chamfer=chamfer)
        model, data, stepper, tare = _setup(peg, (offset, 0.0), 0.01 * MM)
        lowest = _press(stepper, data, 0.0, 40.0, ramp=0.2, hold=0.3)
        assert (lowest < 1 * MM) == enters, f"{label} chamfer {chamfer}: tip at {lowest * 1e3:.2f} mm"
        assert stepper.deepest < 0.1 * peg.per_side_clearance, _penetration_message(label, peg, stepper)


def test_force_guard_stops_and_lifts_a_misaligned_peg():
    peg = pegs.peg("S-0.6")
    model, data, stepper, tare = _setup(peg, (2 * MM, 0.0), 0.5 * MM)
    z0 = data.qpos[2]
    (rep,) = _move(stepper, tare, -2 * MM, 1)
    assert rep.guard[0] and rep.lifted[0]
    assert rep.peak_force[0] > executor.F_TS
    assert data.qpos[2] > z0 + 1 * MM, "the peg was not lifted after the guard fired"


def test_free_space_move_of_2mm_completes_within_delta_t():
    peg = pegs.peg("S-2")
    model, data, stepper, tare = _setup(peg, (0.0, 0.0), 20 * MM)
    rep = executor.execute(
        stepper, np.zeros(1, np.int64), np.array([[2 * MM, -2 * MM, 2 * MM]]), np.zeros((1, 6)), tare
    )
    assert not rep.guard[0] and rep.substeps[0] < executor.MAX_CHUNKS * executor.CHUNK
    assert np.linalg.norm(data.qpos[:3] - [2 * MM, -2 * MM, HOLE_DEPTH + 22 * MM]) <= executor.DELTA
