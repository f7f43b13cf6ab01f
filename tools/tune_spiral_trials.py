"""What the spiral's rule across trials (``agents.probe_baselines.SearchPlan.after``) measured on sim
train tasks, against the same search repeated.

``python -m tools.tune_spiral_trials [--out results/spiral_trials_tuning] [--sessions 5] [--trials 8]``

(the defaults are the arguments of the run that wrote ``results/spiral_trials_tuning/sim-train.csv``)

The rule was fixed beforehand (after a failed trial, the spiral at ``FINE_SEARCH`` of its pitch and
arc step, turned by the golden angle), not swept, so this tool compares two rules only: ``repeat``
(every trial HE-Spiral's search, as ``he-spiral`` adapts) and ``finer-after-failure`` (the shipped
rule, as ``he-spiral-trials`` adapts). Each runs ``--sessions`` sessions of ``--trials`` trials on
each of the 40 ``train`` tasks of ``sim`` (suite seed 0), session s of task t on the sampler seed
``1000 t + s`` for both rules, so trial 0 is the same episode under both. The test split is never
read, and ``pegs14`` has no train split. Each row gives the success of trial 0, the mean success of
the later trials and the success per trial.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from agents.interface import Adapter
from agents.probe_baselines import SpiralConfig, SpiralTrialsAdapter
from benchmark import store
from benchmark.runner.sessions import Session, run_together
from tasks import suites
from tasks.controllers import demonstration_goal
from tasks.trajectory import Trajectory

SUITE, SPLIT, SUITE_SEED = suites.the(suites.PAPER_TEXT), "train", 0
RULES = ("repeat", "finer-after-failure")
COLUMNS = ("rule", "sessions", "trials", "trial0_success", "later_success", "success_by_trial")


class _Repeat(SpiralTrialsAdapter):
    """HE-Spiral-Trials' adapter that never changes its plan: every trial HE-Spiral's search."""

    def observe(self, trial: Trajectory) -> None:
        pass


class _RuleAgent:
    """What ``Session`` needs of an agent: per task, the adapter of ``he-spiral-trials`` (the shipped
    rule) or one that repeats HE-Spiral's search."""

    uses_demonstration = True

    def __init__(self, rule: str) -> None:
        self._rule = rule

    def adapter(self, task_id: int, demonstration: Trajectory) -> Adapter:
        kind = SpiralTrialsAdapter if self._rule == "finer-after-failure" else _Repeat
        return kind(SpiralConfig(), task_id, demonstration_goal(demonstration))


def score(rule: str, sessions: int, trials: int) -> dict:
    """One row: the success of trial 0, of the later trials, and per trial, under ``rule``."""
    suite = suites.load(SUITE, SPLIT, SUITE_SEED)
    runs = [
        Session(_RuleAgent(rule), suite, t, 1000 * t + s, suite.demonstration(t), 1)
        for t in suite.task_ids
        for s in range(sessions)
    ]
    success = np.array([[tr.succeeded for tr, _ in run] for run in run_together(runs, trials)], float)
    return dict(
        rule=rule,
        sessions=len(runs),
        trials=trials,
        trial0_success=float(success[:, 0].mean()),
        later_success=float(success[:, 1:].mean()),
        success_by_trial=" ".join(f"{p:.3f}" for p in success.mean(0)),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/spiral_trials_tuning"))
    parser.add_argument("--sessions", type=int, default=5, help="sessions per train task and rule")
    parser.add_argument("--trials", type=int, default=8, help="trials per session (at least 2)")
    args = parser.parse_args(argv)
    if args.sessions < 1 or args.trials < 2:
        parser.error(f"--sessions must be >= 1 and --trials >= 2, got {args.sessions} and {args.trials}")
    rows = []
    for rule in RULES:
        rows.append(score(rule, args.sessions, args.trials))
        row = rows[-1]
        print(f"{rule}: trial 0 {row['trial0_success']:.3f}, later trials {row['later_success']:.3f}")
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{SUITE}-{SPLIT}.csv"
    store.write_atomic(path, store.csv_bytes(COLUMNS, [[row[c] for c in COLUMNS] for row in rows]))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
