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

Values: DELTA_T = 75 ms = 150 substeps of 0.5 ms (the paper's 3 s are for a real arm; in
simulation a 2 mm move settles within DELTA in about 35 ms at the chosen impedance), CHUNK = 10
substeps (5 ms, i.e. 15 checks per step, like the paper's 6 Hz over 3 s), DELTA = 0.1 mm,
F_TS = 10 N, A_Z = 3 mm, FILTER_ALPHA = 0.5.

The wrench is the contact wrench *on the peg* (the sensor reading minus the peg's weight, sign
flipped), so ``f_z > 0`` means the world pushes the peg up. Positions are read from ``qpos``
(current after a step) and forces from ``sensordata`` (computed at the last substep's start):
both are identical between the serial and the batched stepper, which is what makes them
bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from tasks.scene import TIMESTEP

DELTA_T = 0.075
CHUNK = 10
DELTA = 1e-4
F_TS = 10.0
A_Z = 0.003
FILTER_ALPHA = 0.5
MAX_CHUNKS = int(round(DELTA_T / TIMESTEP)) // CHUNK
N_WARNINGS = int(mujoco.mjtWarning.mjNWARNING)


class SerialStepper:
    """Steps a list of (MjModel, MjData) pairs one by one with ``mj_step(m, d, nstep)``."""

    def __init__(self, models: list[mujoco.MjModel], datas: list[mujoco.MjData]) -> None:
        self.models, self.datas = models, datas

    def __len__(self) -> int:
        return len(self.datas)

    def step(self, ids: np.ndarray, nstep: int) -> None:
        for i in ids:
            mujoco.mj_step(self.models[i], self.datas[i], nstep)

    def qpos3(self, ids: np.ndarray) -> np.ndarray:
        return np.array([self.datas[i].qpos[:3] for i in ids])

    def sensors(self, ids: np.ndarray) -> np.ndarray:
        return np.array([self.datas[i].sensordata[:6] for i in ids])

    def set_target(self, ids: np.ndarray, target: np.ndarray) -> None:
        for i, t in zip(ids, target, strict=True):
            self.datas[i].ctrl[:3] = t

    def warnings(self, ids: np.ndarray) -> np.ndarray:
        return np.array([[self.datas[i].warning[w].number for w in range(N_WARNINGS)] for i in ids]).sum(1)


class BatchStepper:
    """Steps the simulations of a persistent ``mujoco.batch.Batch`` (several threads, in C)."""

    def __init__(self, batch) -> None:
        self.batch = batch
        self._qpos = batch.bind("qpos")
        self._ctrl = batch.bind("ctrl")

    def __len__(self) -> int:
        return self.batch.nsim

    def step(self, ids: np.ndarray, nstep: int) -> None:
        self.batch.step(ids=ids, nstep=nstep)

    def qpos3(self, ids: np.ndarray) -> np.ndarray:
        return self._qpos[ids, :3]

    def sensors(self, ids: np.ndarray) -> np.ndarray:
        return self.batch.bind("sensordata")[ids, :6]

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


def execute(stepper, ids: np.ndarray, actions: np.ndarray, filt: np.ndarray, tare: np.ndarray) -> StepReport:
    """Run Algorithm 3 for the displacements ``actions`` (n, 3) on simulations ``ids``.

    ``filt`` (n, 6) is the filter state carried across steps (updated in place); ``tare`` (n, 6)
    the F/T reading of each simulation at rest in free space.
    """
    n = len(ids)
    peak = np.zeros(n)
    substeps = np.zeros(n, dtype=np.int64)
    guard = np.zeros(n, dtype=bool)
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


def _run(stepper, ids, goal, filt, tare, peak, substeps, guard, use_guard: bool) -> None:
    active = np.arange(len(ids))
    for _ in range(MAX_CHUNKS):
        sims = ids[active]
        stepper.step(sims, CHUNK)
        substeps[active] += CHUNK
        raw = tare[active] - stepper.sensors(sims)
        filt[active] = FILTER_ALPHA * raw + (1 - FILTER_ALPHA) * filt[active]
        peak[active] = np.maximum(peak[active], np.sqrt(np.einsum("ij,ij->i", raw[:, :3], raw[:, :3])))
        pos = stepper.qpos3(sims)
        err = pos - goal[active]
        done = np.einsum("ij,ij->i", err, err) <= DELTA * DELTA
        if use_guard:
            fired = np.max(np.abs(filt[active, :3]), axis=1) > F_TS
            if fired.any():
                stepper.set_target(sims[fired], pos[fired])
                guard[active[fired]] = True
                done |= fired
        if done.all():
            return
        active = active[~done]
