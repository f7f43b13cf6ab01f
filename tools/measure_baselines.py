"""Zero-trial success and insertion steps of the baselines that learn nothing, on the test splits.

``python -m tools.measure_baselines [--out results/baselines] [--suites sim,sim-authors,pegs14]
[--methods he-probe,he-spiral,he-ng,he-dg] [--trials 100] [--seed 0]``

Each method is built and adapted as the runner builds and adapts it (``benchmark.runner.sessions``:
``make_agent``, then a ``Session`` per trial whose adapter reads the suite's demonstration when the
method uses one, and whose sampler draws the resets), and only its zero-trial is rolled out. Per
suite (its test split, suite seed 0), every method meets the same resets: session k of task t
draws them from ``suite.sampler(seed_kt)`` with ``seed_kt`` from ``SeedSequence([seed, t, k])``,
whatever the method, so the methods are compared on the same episodes. ``--trials`` is the least
number of trials per suite and method, spread evenly over the test tasks (sim: 20 tasks x 5,
pegs14: 14 tasks x 8 for 100).

Writes ``<out>/zero_trial.csv``: one row per suite and method (reward reading, trials, successes,
success rate, its binomial standard error, mean and median insertion step over the successful
trials), and prints the table.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from agents import catalogue
from benchmark import store
from benchmark.runner import sessions
from benchmark.runner.seeds import sequence_seed
from tasks import suites

COLUMNS = (
    "suite",
    "reward",
    "method",
    "trials",
    "successes",
    "success",
    "success_se",
    "mean_insertion_step",
    "median_insertion_step",
)
DEFAULT_SUITES = tuple(suites.the(tag) for tag in (suites.PAPER_TEXT, suites.AUTHORS_TASK, suites.PAPER_PEGS))
"""The paper's simulated suite, the authors' code's task and the paper's pegs (by their tags)."""
DEFAULT_METHODS = catalogue.ZERO_TRIAL_BASELINES


def zero_trials(method: str, suite: suites.Suite, per_task: int, seed: int) -> list:
    """The zero-trial of ``per_task`` sessions of ``method`` on every task of ``suite``."""
    agent = sessions.make_agent(method, 0, "cpu", None, None, (suite,))
    draws = [(task, sequence_seed(seed, task, k)) for task in suite.task_ids for k in range(per_task)]
    return sessions.zero_trials(agent, suite, draws)


def measure(suite_name: str, methods: list[str], trials: int, seed: int) -> list[dict]:
    suite = suites.load(suite_name, "test", 0)
    per_task = math.ceil(trials / len(suite.task_ids))
    rows = []
    for method in methods:
        start = time.perf_counter()
        outcomes = zero_trials(method, suite, per_task, seed)
        steps = [t.insertion_step for t in outcomes if t.succeeded]
        n, k = len(outcomes), len(steps)
        p = k / n
        rows.append(
            dict(
                suite=suite_name,
                reward=suite.reward,
                method=method,
                trials=n,
                successes=k,
                success=p,
                success_se=math.sqrt(p * (1 - p) / n),
                mean_insertion_step=float(np.mean(steps)) if steps else math.nan,
                median_insertion_step=float(np.median(steps)) if steps else math.nan,
            )
        )
        print(
            f"{suite_name:>12} ({suite.reward}) {method:>10}: success {p:.3f} "
            f"+- {rows[-1]['success_se']:.3f} "
            f"({k}/{n}), insertion step {rows[-1]['mean_insertion_step']:.1f} "
            f"({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    return rows


def write(rows: list[dict], out: Path) -> Path:
    """The rows as one CSV, written atomically with the results store's exact float format."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "zero_trial.csv"
    store.write_atomic(path, store.csv_bytes(COLUMNS, [[row[c] for c in COLUMNS] for row in rows]))
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/baselines"))
    parser.add_argument("--suites", default=",".join(DEFAULT_SUITES))
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS))
    parser.add_argument("--trials", type=int, default=100, help="least trials per suite and method")
    parser.add_argument("--seed", type=int, default=0, help="the seed of the sessions' resets")
    args = parser.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    rows = [
        row
        for name in args.suites.split(",")
        if name
        for row in measure(name, methods, args.trials, args.seed)
    ]
    print(f"wrote {write(rows, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
