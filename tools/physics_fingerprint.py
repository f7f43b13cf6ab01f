"""The behaviour fingerprint of the physics: what a faster setting must hold (issue 30).

``python -m tools.physics_fingerprint [--quick] [--out FILE]`` measures, on fixed resets (suite
seed 0, sampler seed ``RESET_SEED``: the resets are drawn before any physics runs, so every
setting sees the same ones), and prints or writes as JSON:

* ``rollouts``: per suite (``sim``, ``sim-tasknoise``, ``pegs14``, ``pegs14-loosegrasp``,
  ``sim-authors``, test splits) and policy (``expert``: pi_H on each episode's true goal through
  ``TaskOracle.expert_rollouts``; ``he-ng``: pi_H on the assumed goal; ``he-dg``: pi_H on the last
  state of the suite's demonstration of the task, as ``agents.registry.make('he-dg')`` aims it), the
  episodes, the success rate, the success per peg label, the mean insertion step of the successful
  episodes (1-based), the mean episode length, quantiles of the per-step peak contact force of the
  steps that touched (peak > ``TOUCH_N``) and each episode's largest peak force (``episode_peaks``,
  for a two-sample KS test);
* ``probes``: per peg geometry (the 14 of ``pegs14`` and the ``sim`` circle and square at 16 mm),
  the deepest contact (``-min(data.contact.dist)`` over *every* substep, micrometres) and the tip's
  end or lowest height of three presses made like ``tests/tasks/test_physics.py``'s: an aligned
  peg moved down by Algorithm 3 and pressed 40 N onto the hole's floor (``aligned``); a peg offset
  by its clearance + 0.3 mm pressed onto the rim at 40 N and at 80 N (``rim_40``, ``rim_80``:
  ``below_rim_um`` is how far the lowest tip went under the rim; tunnelling is > 50 um);
* ``episode_penetration``: the deepest contact over every substep of ``PEN_EPISODES`` HE-NG
  episodes per 0.6 mm peg of ``pegs14`` (S, R, SC, T, H, G at 0.6 mm, USB, RJ45), serial.

``--quick`` runs the fast subset the non-slow test compares (fewer episodes, expert on ``pegs14``
and HE-NG on ``sim`` only, probes of the 0.6 mm pegs). The full fingerprint takes a few minutes
on one thread; the committed one is ``tests/expected/physics_fingerprint.json`` (both subsets,
and the commit and physics settings it was measured with).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from agents import catalogue
from tasks import controllers, executor, pegs, scene, suites
from tasks.episode import EpisodeInit, Episodes, apply_episode, draw_episode, reset_data
from tasks.scene import HOLE_DEPTH, STIFFNESS, compile_scene
from tools.fingerprint_compare import EXPERT, MM, QUANTILES, compare

RESET_SEED = 2030
TOUCH_N = 1.0
PEN_EPISODES = 3
PEGS_06 = ("S-0.6", "R-0.6", "SC-0.6", "T-0.6", "H-0.6", "G-0.6", "USB", "RJ45")


def _hand_engineered(uses_demonstration: bool) -> str:
    """The baseline that aims pi_H (the hand-engineered config): at the assumed goal (HE-NG) or at
    the demonstration's end (HE-DG)."""
    return catalogue.only(
        lambda r: (
            r.role == "baseline"
            and r.config == catalogue.HAND_ENGINEERED
            and r.uses_demonstration == uses_demonstration
        )
    )


HE_NG, HE_DG = _hand_engineered(False), _hand_engineered(True)
_SIM, _PEGS = suites.the(suites.PAPER_TEXT), suites.the(suites.PAPER_PEGS)

# (suite, policy) -> episodes per task. Test splits: sim has 20 tasks, pegs14 14. Per base suite
# (by its tag) the episodes of (expert, HE-NG, HE-DG) on it and on each other reading of it; the
# bases first, then the readings in listing order.
_EPISODES = {_SIM: ((5, 10, 10), (3, 5, 5)), _PEGS: ((15, 15, 15), (5, 8, 8))}
_BASE_OF = {r: base for base in _EPISODES for r in suites.readings(base) if r != base}
_ORDER = [(base, own) for base, (own, _) in _EPISODES.items()] + [
    (r, _EPISODES[_BASE_OF[r]][1]) for r in suites.names() if r in _BASE_OF
]
FULL = {
    (suite, policy): episodes
    for suite, counts in _ORDER
    for policy, episodes in zip((EXPERT, HE_NG, HE_DG), counts, strict=True)
}
QUICK = {(_PEGS, EXPERT): 3, (_SIM, HE_NG): 2}


def physics_settings() -> dict:
    """The physics settings of the scene as compiled (read from a compiled model, not the source)."""
    m = compile_scene(pegs.peg("S-0.6")).model
    cone = {
        int(mujoco.mjtCone.mjCONE_PYRAMIDAL): "pyramidal",
        int(mujoco.mjtCone.mjCONE_ELLIPTIC): "elliptic",
    }
    return dict(
        timestep=float(m.opt.timestep),
        chunk_substeps=int(executor.CHUNK),
        integrator=int(m.opt.integrator),
        cone=cone[int(m.opt.cone)],
        iterations=int(m.opt.iterations),
        ls_iterations=int(m.opt.ls_iterations),
        tolerance=float(m.opt.tolerance),
        solref=[float(x) for x in m.geom_solref[0]],
        solimp=[float(x) for x in m.geom_solimp[0]],
    )


def _policy(suite: suites.Suite, name: str):
    if name == HE_NG:
        return controllers.HandEngineeredPolicy()
    if name == HE_DG:
        goals = {t: controllers.demonstration_goal(suite.demonstration(t)) for t in suite.task_ids}
        return controllers.HandEngineeredPolicy(goals=goals)
    raise KeyError(name)


def rollout_stats(suite_name: str, policy: str, episodes: int) -> dict:
    """Success, insertion steps and peak forces of ``policy`` on the fixed resets of ``suite_name``."""
    suite = suites.load(suite_name, "test", 0)
    sampler = suite.sampler(RESET_SEED)
    if policy == EXPERT:
        trajs = suite.oracle().expert_rollouts(sampler, suite.task_ids, episodes)
    else:
        trajs = sampler.rollouts(suite.task_ids, _policy(suite, policy), episodes)
    success = np.array([t.succeeded for t in trajs])  # the suite's episode-end reading scores it
    insertion = np.array([t.insertion_step for t in trajs if t.succeeded])
    per_label: dict[str, list[int]] = {}
    for t, s in zip(trajs, success, strict=True):
        per_label.setdefault(suite.label(t.task_id), [0, 0])
        per_label[suite.label(t.task_id)][0] += int(s)
        per_label[suite.label(t.task_id)][1] += 1
    step_peaks = np.concatenate([t.info["peak_force"] for t in trajs])
    touched = step_peaks[step_peaks > TOUCH_N]
    episode_peaks = np.array([float(t.info["peak_force"].max()) for t in trajs])
    return dict(
        episodes=len(trajs),
        success=float(success.mean()),
        success_per_label={k: v for k, v in sorted(per_label.items())},
        mean_insertion_step=float(insertion.mean()) if len(insertion) else None,
        mean_length=float(np.mean([len(t) for t in trajs])),
        touched_steps=int(len(touched)),
        step_peak_quantiles=[round(float(q), 3) for q in np.quantile(touched, QUANTILES)]
        if len(touched)
        else None,
        episode_peaks=[round(float(x), 3) for x in episode_peaks],
    )


class _DeepestStepper(executor.SerialStepper):
    """A serial stepper that steps one substep at a time and records the deepest contact (m)."""

    def __init__(self, models, datas):
        super().__init__(models, datas)
        self.deepest = 0.0

    def step(self, ids, nstep):
        for i in ids:
            m, d = self.models[i], self.datas[i]
            for _ in range(nstep):
                mujoco.mj_step(m, d)
                if d.ncon:
                    self.deepest = max(self.deepest, -float(d.contact.dist[: d.ncon].min()))


def _probe_setup(peg, x: float, height: float):
    sc = compile_scene(peg)
    model = sc.new_model()
    data = mujoco.MjData(model)
    init = EpisodeInit(noise=np.zeros(3), grasp=np.zeros(3), start=np.array([x, 0.0, HOLE_DEPTH + height]))
    reset_data(model, data, init)
    return data, _DeepestStepper([model], [data]), sc.tare[None]


def _press(stepper, data, surface_z: float, force: float, ramp: float = 0.1, hold: float = 0.2) -> float:
    """Ramp the set-point to ``force / STIFFNESS`` below ``surface_z`` over ``ramp`` s, hold ``hold`` s,
    in chunks of ``executor.CHUNK`` substeps; the lowest tip height (m)."""
    chunk_s = executor.CHUNK * stepper.models[0].opt.timestep
    n_ramp = int(round(ramp / chunk_s))
    n_hold = int(round(hold / chunk_s))
    z0, z1 = data.ctrl[2], surface_z - force / STIFFNESS
    lowest = float(data.qpos[2])
    for k in range(n_ramp + n_hold):
        data.ctrl[2] = z0 + (z1 - z0) * min(1.0, (k + 1) / n_ramp)
        stepper.step([0], executor.CHUNK)
        lowest = min(lowest, float(data.qpos[2]))
    return lowest


def probe(peg) -> dict:
    """Deepest contacts and tip heights of the aligned insertion and the two rim presses of ``peg``."""
    out = {}
    data, st, tare = _probe_setup(peg, 0.0, 2 * MM)
    filt = np.zeros((1, 6))
    for _ in range(8):
        executor.execute(st, np.zeros(1, np.int64), np.array([[0.0, 0.0, -2 * MM]]), filt, tare)
    _press(st, data, 0.0, 40.0)
    out["aligned"] = dict(
        deepest_um=round(st.deepest * 1e6, 2), end_depth_um=round(float(data.qpos[2]) * 1e6, 2)
    )
    for force in (40.0, 80.0):
        data, st, tare = _probe_setup(peg, peg.clearance + 0.3 * MM, 0.01 * MM)
        lowest = _press(st, data, HOLE_DEPTH, force)
        force_now = -(float(data.sensordata[2]) - float(tare[0, 2]))
        out[f"rim_{int(force)}"] = dict(
            deepest_um=round(st.deepest * 1e6, 2),
            below_rim_um=round((HOLE_DEPTH - lowest) * 1e6, 2),
            force_n=round(force_now, 2),
        )
    return out


def probe_geometries(quick: bool) -> dict:
    labels = PEGS_06 if quick else pegs.PEGS14_LABELS
    geoms = {label: pegs.peg(label) for label in labels}
    if not quick:
        geoms["sim-circle-16"] = pegs.sim_peg("circle", 16 * MM)
        geoms["sim-square-16"] = pegs.sim_peg("square", 16 * MM)
    return {label: probe(peg) for label, peg in geoms.items()}


def episode_penetration(episodes: int = PEN_EPISODES) -> dict:
    """The deepest contact (um) over every substep of HE-NG episodes on each 0.6 mm peg of ``pegs14``."""
    suite = suites.load(_PEGS, "test", 0)
    out = {}
    for tid in suite.task_ids:
        spec = suite.spec(tid)
        if spec.label not in PEGS_06:
            continue
        rng = np.random.default_rng([RESET_SEED, tid])
        deepest, success = 0.0, 0
        for _ in range(episodes):
            init = draw_episode(spec, rng)
            sc = compile_scene(spec.peg)
            model = sc.new_model()
            apply_episode(model, sc.peg_body, init)
            data = mujoco.MjData(model)
            reset_data(model, data, init)
            st = _DeepestStepper([model], [data])
            eps = Episodes([spec], [init], [(np.arange(1), st)], sc.tare[None])
            policy = controllers.HandEngineeredPolicy()
            policy.reset([tid])
            t = 0
            while not eps.done:
                eps.step(policy.act(eps.state(), t))
                t += 1
            success += int(eps.insertion_step[0] > 0)
            deepest = max(deepest, st.deepest)
        out[spec.label] = dict(deepest_um=round(deepest * 1e6, 2), successes=success, episodes=episodes)
    return out


def fingerprint(quick: bool, log=print, probes: dict | None = None) -> dict:
    """The fingerprint (full or ``quick``); ``probes`` of the full one, when given, supply the quick
    subset's (they are deterministic and the same calls)."""
    plan = QUICK if quick else FULL
    out: dict = {"rollouts": {}}
    for (suite_name, policy), episodes in plan.items():
        start = time.perf_counter()
        out["rollouts"][f"{suite_name}/{policy}"] = r = rollout_stats(suite_name, policy, episodes)
        log(
            f"{suite_name}/{policy}: {r['episodes']} episodes, success {r['success']:.3f}, "
            f"insertion step {r['mean_insertion_step']}, {time.perf_counter() - start:.0f} s"
        )
    start = time.perf_counter()
    out["probes"] = {k: probes[k] for k in PEGS_06} if probes and quick else probe_geometries(quick)
    log(f"probes: {time.perf_counter() - start:.0f} s")
    if not quick:
        start = time.perf_counter()
        out["episode_penetration"] = episode_penetration()
        log(f"episode penetration: {time.perf_counter() - start:.0f} s")
    return out


def _commit() -> str:
    repo = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True)
        dirty = subprocess.run(
            ["git", "-C", str(repo), "status", "--porcelain", "tasks"], capture_output=True, text=True
        )
    except OSError:
        return "unknown"
    return (
        head.stdout.strip() + ("+dirty-tasks" if dirty.stdout.strip() else "")
        if head.returncode == 0
        else "unknown"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tools.physics_fingerprint", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--quick", action="store_true", help="the fast subset only")
    parser.add_argument("--both", action="store_true", help="the full fingerprint and the fast subset")
    parser.add_argument("--out", type=Path, default=None, help="write the JSON here (default: print it)")
    parser.add_argument("--commit", default=None, help="the commit to record (default: this checkout's HEAD)")
    parser.add_argument(
        "--physics",
        default=None,
        help="measure under these settings (a name of tools.physics_speed.CANDIDATES)",
    )
    parser.add_argument(
        "--compare",
        type=Path,
        default=None,
        help="compare with this recorded fingerprint and print the verdict",
    )
    args = parser.parse_args(argv)
    if args.physics:
        from tools.physics_speed import CANDIDATES

        with scene.use_physics(CANDIDATES[args.physics]):
            return _main(args)
    return _main(args)


def _main(args) -> int:
    record = dict(commit=args.commit or _commit(), reset_seed=RESET_SEED, physics=physics_settings())
    if args.both or not args.quick:
        record["full"] = fingerprint(False)
    if args.both or args.quick:
        record["quick"] = fingerprint(True, probes=None if not args.both else record["full"]["probes"])
    if args.compare is not None:
        expected = json.loads(args.compare.read_text(encoding="utf-8"))
        for part in ("full", "quick"):
            if part in record:
                problems = compare(expected[part], record[part])
                print(f"{part}: {'HOLDS' if not problems else f'{len(problems)} departures'}")
                for line in problems:
                    print("  " + line)
    text = json.dumps(record, indent=1)
    if args.out is None:
        print(text)
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
