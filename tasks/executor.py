"""Algorithm 3 of the paper (the impedance controller scheme), in simulated time, over many simulations.

One env step executes one displacement u' (already clipped to +-2 mm per axis):

1. ``s_goal = s_cur + u'`` becomes the impedance set-point (the wrist's position actuators).
2. Physics runs in chunks of ``CHUNK`` substeps (all substeps in C, ``mj_step(m, d, nstep)`` or
   ``mujoco.batch.Batch.step``). After each chunk the F/T reading is low-pass filtered
   (first-order, ``FILTER_ALPHA`` per chunk) and the loop ends when ``|s_cur - s_goal| <= DELTA``,
   when the filtered ``|f|_inf > F_TS`` (then the set-point is frozen at ``s_cur``: "stop"), or
   when ``DELTA_T`` of simulated time has passed. At least one chunk always runs, so even a zero
   action advances the physics.
3. If then ``f_z > F_TS`` (the peg pressed down on a surface), the set-point is raised by
   ``A_Z`` above ``s_cur`` and run *synchronously* the same way (reach within DELTA or DELTA_T),
   without the force guard.

A chunk is ``CHUNK_TIME`` = 5 ms of simulated time whatever the timestep (``chunk_substeps``), so
the filter and the guard keep their timing under another ``tasks.scene.Physics``; with its
``rest_stop`` a move also ends once the wrist is at rest short of its goal with no force above
F_TS and the filter settled (``_at_rest``; off by default: on ``sim`` it saved under 1 % of the
substeps and cost more Python than that).

Values: DELTA_T = 75 ms = 150 substeps of 0.5 ms (the paper's 3 s are for a real arm; in
simulation a 2 mm move comes within DELTA in about 50 ms at the chosen impedance, so a free
move ends early, at about 100 substeps, and a blocked one at the guard or at 150), CHUNK = 10
substeps (5 ms, i.e. 15 checks per step, like the paper's 6 Hz over 3 s), DELTA = 0.1 mm,
F_TS = 10 N, A_Z = 3 mm, FILTER_ALPHA = 0.5.

The executor reaches the simulations only through a ``Stepper`` (``SerialStepper``: one MjData
each; ``BatchStepper``: a ``mujoco.batch.Batch``); a ``SeparateSims`` stepper gets the cheaper
per-simulation path on Python floats.

The wrench is the contact wrench *on the peg* (the sensor reading minus the peg's weight, sign
flipped), so ``f_z > 0`` means the world pushes the peg up. Positions are read from ``qpos``
(current after a step) and forces from ``sensordata`` (computed at the last substep's start):
both are identical between the serial and the batched stepper, which is what makes them
bit-identical.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

from tasks import scene

DELTA_T = 0.075
CHUNK_TIME = 0.005
DELTA = 1e-4
F_TS = 10.0
A_Z = 0.003
FILTER_ALPHA = 0.5
MAX_CHUNKS = int(round(DELTA_T / CHUNK_TIME))
V_REST = 1e-4
W_REST = 1e-3
F_SETTLED = 0.05


def chunk_substeps(settings: scene.Physics | None = None) -> int:
    """Substeps in one chunk of ``CHUNK_TIME`` under ``settings`` (default: those in force)."""
    ph = scene.physics() if settings is None else settings
    return int(round(CHUNK_TIME / ph.timestep))


CHUNK = chunk_substeps(scene.PHYSICS)
"""Substeps per chunk under the default physics."""
N_WARNINGS = int(mujoco.mjtWarning.mjNWARNING)


class Stepper(Protocol):
    """The simulations Algorithm 3 drives, addressed by index: all the physics the executor touches.

    ``ids`` are indices into the stepper's simulations; ``qpos3``, ``qvel6`` and ``sensors`` return
    (k, 3), (k, 6) and (k, 6) arrays (the wrist position, its velocity and the raw F/T reading),
    ``set_target`` writes (k, 3) impedance set-points, ``warnings`` (k,) counts of MuJoCo warnings
    raised so far.
    """

    def __len__(self) -> int: ...

    def step(self, ids: np.ndarray, nstep: int) -> None: ...

    def qpos3(self, ids: np.ndarray) -> np.ndarray: ...

    def qvel6(self, ids: np.ndarray) -> np.ndarray: ...

    def sensors(self, ids: np.ndarray) -> np.ndarray: ...

    def set_target(self, ids: np.ndarray, target: np.ndarray) -> None: ...

    def warnings(self, ids: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class SeparateSims(Stepper, Protocol):
    """A ``Stepper`` whose simulation i is its own ``MjData``, current between ``step`` calls.

    For such a stepper ``execute`` runs each simulation to the end of its step on Python floats,
    reading and writing the MjData directly and advancing it only through ``step`` (so a subclass
    that records or sub-divides ``step`` still sees every substep). That is cheaper than the
    array path for the one or few simulations a serial stepper holds.
    """

    def data(self, i: int) -> mujoco.MjData: ...


class SerialStepper:
    """Steps a list of (MjModel, MjData) pairs one by one with ``mj_step(m, d, nstep)``."""

    def __init__(self, models: Sequence[mujoco.MjModel], datas: Sequence[mujoco.MjData]) -> None:
        self.models, self.datas = list(models), list(datas)

    def __len__(self) -> int:
        return len(self.datas)

    def data(self, i: int) -> mujoco.MjData:
        return self.datas[i]

    def step(self, ids: np.ndarray, nstep: int) -> None:
        for i in ids:
            mujoco.mj_step(self.models[i], self.datas[i], nstep)

    def qpos3(self, ids: np.ndarray) -> np.ndarray:
        return np.array([self.datas[i].qpos[:3] for i in ids])

    def qvel6(self, ids: np.ndarray) -> np.ndarray:
        return np.array([self.datas[i].qvel[:6] for i in ids])

    def sensors(self, ids: np.ndarray) -> np.ndarray:
        return np.array([self.datas[i].sensordata[:6] for i in ids])

    def set_target(self, ids: np.ndarray, target: np.ndarray) -> None:
        for i, t in zip(ids, target, strict=True):
            self.datas[i].ctrl[:3] = t

    def warnings(self, ids: np.ndarray) -> np.ndarray:
        return np.array([[self.datas[i].warning[w].number for w in range(N_WARNINGS)] for i in ids]).sum(1)


class BatchStepper:
    """Steps the simulations of a persistent ``mujoco.batch.Batch`` (several threads, in C).

    Between chunks the executor runs in Python on one core while the batch's threads wait, so this
    path is kept lean: a call on every simulation passes no ids (the batch skips their checks), and
    the bound arrays are looked up once.
    """

    def __init__(self, batch) -> None:
        self.batch = batch
        self._qpos = batch.bind("qpos")
        self._qvel = batch.bind("qvel")
        self._ctrl = batch.bind("ctrl")
        self._sensordata = batch.bind("sensordata")
        self._nsim = batch.nsim

    def __len__(self) -> int:
        return self._nsim

    def step(self, ids: np.ndarray, nstep: int) -> None:
        if len(ids) == self._nsim:  # ids are sorted and unique: every simulation
            self.batch.step(nstep=nstep)
        else:
            self.batch.step(ids=ids, nstep=nstep)

    def qpos3(self, ids: np.ndarray) -> np.ndarray:
        return self._qpos[ids, :3]

    def qvel6(self, ids: np.ndarray) -> np.ndarray:
        return self._qvel[ids, :6]

    def sensors(self, ids: np.ndarray) -> np.ndarray:
        return self._sensordata[ids, :6]

    def set_target(self, ids: np.ndarray, target: np.ndarray) -> None:
        self._ctrl[ids, :3] = target

    def warnings(self, ids: np.ndarray) -> np.ndarray:
        return _batch_warnings(self.batch, ids)


def _batch_warnings(batch, ids: np.ndarray) -> np.ndarray:
    return np.array([sum(batch.get_data(int(i)).warning[w].number for w in range(N_WARNINGS)) for i in ids])


@dataclass
class StepReport:
    """What one execution of Algorithm 3 saw, per simulation."""

    wrench: np.ndarray  # (n, 6) filtered contact wrench on the peg at the end
    peak_force: np.ndarray  # (n,) largest unfiltered |f| (N) seen between chunks
    substeps: np.ndarray  # (n,) physics substeps taken
    guard: np.ndarray  # (n,) bool, the force guard stopped the move
    lifted: np.ndarray  # (n,) bool, the peg was lifted by A_Z


def execute(
    stepper: Stepper, ids: np.ndarray, actions: np.ndarray, filt: np.ndarray, tare: np.ndarray
) -> StepReport:
    """Run Algorithm 3 for the displacements ``actions`` (n, 3) on simulations ``ids``.

    ``filt`` (n, 6) is the filter state carried across steps (updated in place); ``tare`` (n, 6)
    the F/T reading of each simulation at rest in free space. A ``SeparateSims`` stepper runs each
    simulation to the end of its step on Python floats (cheapest between chunks); other steppers
    run all simulations chunk by chunk on arrays. Both evaluate the same expressions in the same
    order, so they decide identically and return identical numbers.
    """
    n = len(ids)
    peak = np.zeros(n)
    substeps = np.zeros(n, dtype=np.int64)
    guard = np.zeros(n, dtype=bool)
    lifted = np.zeros(n, dtype=bool)
    if _separate_sims(stepper):
        for k in range(n):
            peak[k], substeps[k], guard[k], lifted[k] = _execute_one(
                stepper, ids[k : k + 1], actions[k], filt[k], tare[k]
            )
        return StepReport(wrench=filt.copy(), peak_force=peak, substeps=substeps, guard=guard, lifted=lifted)
    goal = stepper.qpos3(ids) + actions
    stepper.set_target(ids, goal)
    _run(stepper, ids, goal, filt, tare, peak, substeps, guard, use_guard=True)
    lifted = filt[:, 2] > F_TS
    if lifted.any():
        sub = np.flatnonzero(lifted)
        lgoal = stepper.qpos3(ids[sub]) + np.array([0.0, 0.0, A_Z])
        stepper.set_target(ids[sub], lgoal)
        f2, p2, s2 = filt[sub], peak[sub], substeps[sub]
        _run(stepper, ids[sub], lgoal, f2, tare[sub], p2, s2, np.zeros(len(sub), bool), use_guard=False)
        filt[sub], peak[sub], substeps[sub] = f2, p2, s2
    return StepReport(wrench=filt.copy(), peak_force=peak, substeps=substeps, guard=guard, lifted=lifted)


_SEPARATE: dict[type, bool] = {}


def _separate_sims(stepper: Stepper) -> bool:
    """``isinstance(stepper, SeparateSims)``, cached per class (that isinstance check costs ~10 us a step)."""
    cls = type(stepper)
    known = _SEPARATE.get(cls)
    if known is None:
        known = _SEPARATE[cls] = isinstance(stepper, SeparateSims)
    return known


_B = 1 - FILTER_ALPHA
_D2 = DELTA * DELTA


def _run(stepper: Stepper, ids, goal, filt, tare, peak, substeps, guard, use_guard: bool) -> None:
    """The chunk loop of Algorithm 3 on arrays, for the simulations ``ids`` (outputs updated in place).

    The running rows are held as compact arrays that shrink as rows finish, and each row's results
    are written back once, when it finishes: the Python between two Batch calls runs on one core
    while the batch's threads wait, so it is kept to a fixed, small number of array operations.
    """
    chunk = chunk_substeps()
    rest_stop = scene.physics().rest_stop
    active = np.arange(len(ids))
    sims, g, ta, f, pk = ids, goal, tare, filt.copy(), peak.copy()
    for c in range(1, MAX_CHUNKS + 1):
        stepper.step(sims, chunk)
        raw = ta - stepper.sensors(sims)
        f = FILTER_ALPHA * raw + _B * f
        sq = raw[:, :3] * raw[:, :3]
        np.maximum(pk, np.sqrt((sq[:, 0] + sq[:, 1]) + sq[:, 2]), out=pk)
        pos = stepper.qpos3(sims)
        e = pos - g
        e *= e
        done = (e[:, 0] + e[:, 1]) + e[:, 2] <= _D2
        if use_guard:
            fired = np.abs(f[:, :3]).max(axis=1) > F_TS
            fired &= ~done
            if fired.any():
                stepper.set_target(sims[fired], pos[fired])
                guard[active[fired]] = True
                done |= fired
        if rest_stop and not done.all():
            done |= _at_rest(stepper.qvel6(sims), raw, f)
        if c == MAX_CHUNKS or done.all():
            filt[active], peak[active], substeps[active] = f, pk, substeps[active] + c * chunk
            return
        if done.any():
            fin, keep = active[done], ~done
            filt[fin], peak[fin], substeps[fin] = f[done], pk[done], substeps[fin] + c * chunk
            active, sims, g, ta, f, pk = active[keep], sims[keep], g[keep], ta[keep], f[keep], pk[keep]


def _at_rest(qvel: np.ndarray, raw: np.ndarray, f: np.ndarray) -> np.ndarray:
    """(k,) rows whose move may end early: the wrist at rest (every slide slower than ``V_REST``,
    every hinge than ``W_REST``), no contact force component above ``F_TS`` (so the guard cannot
    fire later: the filter only moves towards the reading) and the filter settled within
    ``F_SETTLED`` of the reading. More chunks would then leave the state and the wrench as they are."""
    return (
        (np.abs(qvel[:, :3]).max(axis=1) < V_REST)
        & (np.abs(qvel[:, 3:6]).max(axis=1) < W_REST)
        & (np.abs(raw[:, :3]).max(axis=1) <= F_TS)
        & (np.abs(f - raw).max(axis=1) < F_SETTLED)
    )


def _execute_one(
    stepper: SeparateSims, one: np.ndarray, action, filt_row, tare_row
) -> tuple[float, int, bool, bool]:
    """Algorithm 3 for simulation ``one[0]`` on Python floats (the ``SeparateSims`` path of ``execute``)."""
    d = stepper.data(int(one[0]))
    q = d.qpos[:3].tolist()
    a = action.tolist()
    goal = [q[0] + a[0], q[1] + a[1], q[2] + a[2]]
    d.ctrl[:3] = goal
    f = filt_row.tolist()
    tare = tare_row.tolist()
    peak, sub, guard = _run_one(stepper, one, d, goal, f, tare, True)
    lifted = f[2] > F_TS
    if lifted:
        q = d.qpos[:3].tolist()
        goal = [q[0] + 0.0, q[1] + 0.0, q[2] + A_Z]
        d.ctrl[:3] = goal
        peak2, sub2, _ = _run_one(stepper, one, d, goal, f, tare, False)
        peak, sub = max(peak, peak2), sub + sub2
    filt_row[:] = f
    return peak, sub, guard, lifted


def _run_one(stepper: SeparateSims, one, d, goal, f, tare, use_guard: bool) -> tuple[float, int, bool]:
    gx, gy, gz = goal
    peak, sub = 0.0, 0
    step = stepper.step
    chunk = chunk_substeps()
    rest_stop = scene.physics().rest_stop
    for _ in range(MAX_CHUNKS):
        step(one, chunk)
        sub += chunk
        s = d.sensordata[:6].tolist()
        r = [tare[k] - s[k] for k in range(6)]
        for k in range(6):
            f[k] = FILTER_ALPHA * r[k] + _B * f[k]
        mag = math.sqrt((r[0] * r[0] + r[1] * r[1]) + r[2] * r[2])
        if mag > peak:
            peak = mag
        q = d.qpos[:3].tolist()
        ex, ey, ez = q[0] - gx, q[1] - gy, q[2] - gz
        if (ex * ex + ey * ey) + ez * ez <= _D2:
            return peak, sub, False
        if use_guard and (abs(f[0]) > F_TS or abs(f[1]) > F_TS or abs(f[2]) > F_TS):
            d.ctrl[:3] = q
            return peak, sub, True
        if rest_stop:
            v = d.qvel[:6].tolist()
            if (
                max(abs(v[0]), abs(v[1]), abs(v[2])) < V_REST
                and max(abs(v[3]), abs(v[4]), abs(v[5])) < W_REST
                and max(abs(r[0]), abs(r[1]), abs(r[2])) <= F_TS
                and max(abs(f[k] - r[k]) for k in range(6)) < F_SETTLED
            ):
                return peak, sub, False
    return peak, sub, False
