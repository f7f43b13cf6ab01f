"""Side-by-side speed of physics settings: env steps/s of a fixed workload, base and candidate alternated.

``python -m tools.physics_speed CANDIDATE [--base BASE] [--rounds 3] [--cases sim,pegs14,R-0.6,...]``
times, in one process and in alternating order, each case under the ``base`` settings (default:
``baseline``, the physics before issue 30) and under ``CANDIDATE`` (names in :data:`CANDIDATES`),
and prints each case's env steps/s under both and the median over the rounds of their ratio
(candidate / base; > 1 is faster). Per env step, because a setting may change how long episodes run;
in CPU time of the process (``time.process_time``), since the machine is shared and wall time
counts the other jobs' share of the cores.

Workload: pi_H plus a uniform random residual of +-2 mm (what an untrained MRPL policy adds; the same
draws under every setting), on one thread. A suite case rolls out every test task of the suite,
``SUITE_EPISODES`` each, batched (``mujoco.batch``, as training's rollouts); a peg case rolls out the
``pegs14`` task of that peg, ``PEG_EPISODES`` episodes, serially (the ``SeparateSims`` path of one env).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from tasks import controllers, pegs, scene, suites
from tasks.controllers import ACTION_LIMIT

SUITE_EPISODES = 1
PEG_EPISODES = 2
SUITES = tuple(suites.names())

BASELINE = scene.Physics(
    timestep=0.0005,
    solref=(0.001, 1.0),
    solimp=(0.99, 0.999, 0.0002),
    cone="elliptic",
    iterations=100,
    ls_iterations=50,
    tolerance=1e-8,
    rest_stop=False,
)
"""The physics of main before issue 30."""

CANDIDATES: dict[str, scene.Physics] = {
    "baseline": BASELINE,
    "default": scene.PHYSICS,
    "dt1ms": BASELINE.replace(timestep=0.001, solref=(0.002, 1.0)),
    "dt1ms-stiff": BASELINE.replace(timestep=0.001, solref=(0.002, 1.0), solimp=(0.9975, 0.9995, 0.0002)),
    "pyramidal": BASELINE.replace(cone="pyramidal"),
    "tol1e-6": BASELINE.replace(tolerance=1e-6),
    "iter20": BASELINE.replace(iterations=20, ls_iterations=10),
    "rest": BASELINE.replace(rest_stop=True),
}
for _dt, _chunk in ((0.00125, "dt1.25ms"), (0.0016666666666666668, "dt1.67ms"), (0.0025, "dt2.5ms")):
    _k = (_dt / 0.0005) ** 2  # the steady penetration goes with (1 - dmin) * time constant ** 2
    CANDIDATES[_chunk] = BASELINE.replace(timestep=_dt, solref=(2 * _dt, 1.0))
    CANDIDATES[_chunk + "-stiff"] = BASELINE.replace(
        timestep=_dt, solref=(2 * _dt, 1.0), solimp=(1 - 0.01 / _k, 1 - 0.001 / _k, 0.0002)
    )
for _name, _changes in {
    "pyramidal": dict(cone="pyramidal"),
    "tol1e-6": dict(tolerance=1e-6),
    "iter20": dict(iterations=20, ls_iterations=10),
    "rest": dict(rest_stop=True),
}.items():
    CANDIDATES[f"dt1ms-stiff+{_name}"] = CANDIDATES["dt1ms-stiff"].replace(**_changes)
    CANDIDATES[f"dt1ms+{_name}"] = CANDIDATES["dt1ms"].replace(**_changes)


class ResidualPolicy:
    """pi_H plus a uniform residual of +-ACTION_LIMIT per axis, drawn from ``seed`` anew at each reset."""

    def __init__(self, seed: int = 0) -> None:
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self, task_ids) -> None:
        self.rng = np.random.default_rng(self.seed)

    def act(self, obs: np.ndarray, step: int) -> np.ndarray:
        return controllers.pi_h(obs, step) + self.rng.uniform(-ACTION_LIMIT, ACTION_LIMIT, obs.shape)


def _case(name: str):
    """(suite, task ids, episodes, batched) of a case: a suite name or a peg label of the paper's pegs."""
    if name in SUITES:
        suite = suites.load(name, "test", 0)
        return suite, suite.task_ids, SUITE_EPISODES, True
    suite = suites.load(suites.the(suites.PAPER_PEGS), "test", 0)
    tid = next(t for t in suite.task_ids if suite.label(t) == name)
    return suite, [tid], PEG_EPISODES, False


def timed(case: str, settings: scene.Physics) -> tuple[int, float, int]:
    """(env steps, seconds, successes) of ``case``'s workload under ``settings``."""
    suite, tids, episodes, batched = _case(case)
    with scene.use_physics(settings):
        # Scenes compiled outside the timing.
        for t in tids:
            from tasks.scene import compile_scene

            compile_scene(suite.spec(t).peg)
        sampler = suite.sampler(7, batched=batched, threads=1)
        start = time.process_time()
        trajs = sampler.rollouts(tids, ResidualPolicy(0), episodes)
        seconds = time.process_time() - start
    return sum(len(t) for t in trajs), seconds, sum(bool(t.success.any()) for t in trajs)


def compare(base: scene.Physics, cand: scene.Physics, cases, rounds: int, log=print) -> dict:
    out = {}
    for case in cases:
        ratios, rb, rc = [], [], []
        for r in range(rounds):
            order = [(0, base), (1, cand)] if r % 2 == 0 else [(1, cand), (0, base)]
            res = {}
            for k, ph in order:
                res[k] = timed(case, ph)
            (sb, tb, _), (sc, tc, _) = res[0], res[1]
            rb.append(sb / tb)
            rc.append(sc / tc)
            ratios.append((sc / tc) / (sb / tb))
        out[case] = dict(
            base_steps_per_s=statistics.median(rb),
            cand_steps_per_s=statistics.median(rc),
            ratio=statistics.median(ratios),
            ratios=ratios,
            steps=(res[0][0], res[1][0]),
            successes=(res[0][2], res[1][2]),
        )
        log(
            f"{case}: base {statistics.median(rb):.0f} steps/s, candidate {statistics.median(rc):.0f}, "
            f"ratio {statistics.median(ratios):.2f} ({', '.join(f'{x:.2f}' for x in ratios)}); "
            f"steps {res[0][0]}/{res[1][0]}, successes {res[0][2]}/{res[1][2]}"
        )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tools.physics_speed", description=__doc__.splitlines()[0]
    )
    parser.add_argument("candidate", choices=sorted(CANDIDATES))
    parser.add_argument("--base", default="baseline", choices=sorted(CANDIDATES))
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--cases", default=",".join((*SUITES, *pegs.PEGS14_LABELS)))
    args = parser.parse_args(argv)
    print(
        f"base {args.base}: {CANDIDATES[args.base]}\ncandidate {args.candidate}: {CANDIDATES[args.candidate]}"
    )
    compare(CANDIDATES[args.base], CANDIDATES[args.candidate], args.cases.split(","), args.rounds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
